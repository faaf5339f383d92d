"""health_node: one OK / WARN / ERROR / STALE for the whole graph (ptz_common.health).

Subscribes /diagnostics (every node's DiagnosticArray) and publishes, every ``period`` s,
/diagnostics_agg: a DiagnosticArray whose first status, ``ptz_hrl: graph``, is the graph's
verdict with the one-line reason, followed by every status heard (STALE where it went quiet for
``stale_after`` s). Each change of the verdict is logged (INFO when OK, WARN otherwise).

Parameters: ``stale_after`` (5.0 s), ``expect`` (status names that must report; [] = none),
``period`` (1.0 s)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from ptz_common.health import LEVEL_NAMES, OK, GraphHealth, level_value
from ptz_common.params import config_from_values, dataclass_defaults
from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

GRAPH = 'ptz_hrl: graph'


@dataclass(frozen=True)
class HealthConfig:
    stale_after: float = 5.0                       # s without a report before a status is STALE
    expect: list = field(default_factory=list)     # status names that must report
    period: float = 1.0                            # s between /diagnostics_agg messages

    def validate(self) -> None:
        if not (math.isfinite(self.period) and self.period > 0):
            raise ValueError(f'health_node parameters: period must be a finite number > 0, got {self.period}')
        GraphHealth(stale_after=self.stale_after)   # raises with the reason


def array_to_updates(msg: DiagnosticArray) -> list[tuple[str, int, str]]:
    """(name, level, message) of each status of a DiagnosticArray."""
    return [(s.name, level_value(s.level), s.message) for s in msg.status]


def summary_to_array(summary, stamp) -> DiagnosticArray:
    top = DiagnosticStatus(name=GRAPH, hardware_id='ptz_hrl', level=bytes([summary.level]),
                           message=summary.line())
    top.values = [KeyValue(key=e.name, value=LEVEL_NAMES[e.level]) for e in summary.entries]
    arr = DiagnosticArray(status=[top] + [
        DiagnosticStatus(name=e.name, level=bytes([e.level]), message=e.message) for e in summary.entries])
    arr.header.stamp = stamp
    return arr


class HealthNode(Node):
    def __init__(self, **node_options):
        super().__init__('health_node', **node_options)
        descriptor = ParameterDescriptor(dynamic_typing=True)
        values = {}
        for name, default in dataclass_defaults(HealthConfig).items():
            value = self.declare_parameter(name, default, descriptor).value
            values[name] = [] if value is None and isinstance(default, list) else value
        self.cfg = cfg = config_from_values(HealthConfig, values, 'health_node')
        self.health = GraphHealth(stale_after=cfg.stale_after, expect=tuple(cfg.expect))
        self.last_level = None
        self.create_subscription(DiagnosticArray, '/diagnostics', self.on_diagnostics, 100)
        self.pub = self.create_publisher(DiagnosticArray, '/diagnostics_agg', 10)
        self.create_timer(cfg.period, self.publish)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        now = self.now()
        for name, level, message in array_to_updates(msg):
            if name != GRAPH:
                self.health.update(name, level, message, now)

    def publish(self) -> None:
        s = self.health.summary(self.now())
        self.pub.publish(summary_to_array(s, self.get_clock().now().to_msg()))
        if s.level != self.last_level:
            self.last_level = s.level
            if s.level == OK:
                self.get_logger().info(f'graph {s.line()}')
            else:
                self.get_logger().warning(f'graph {s.line()}')


def main(args=None) -> None:
    init_for_clean_shutdown(args=args)
    node = None
    try:
        node = HealthNode()
        spin_node(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f'health_node: error: {exc}', flush=True)
        raise SystemExit(2)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
