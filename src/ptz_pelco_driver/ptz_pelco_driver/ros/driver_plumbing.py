"""Node plumbing both driver nodes share, so that they publish, report and exit alike."""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from ptz_common.ros.ptz import joint_state_to_msg, state_to_msg
from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from rclpy.executors import ExternalShutdownException

from .params import ConfigError


def require_positive_rates(values: dict, names) -> None:
    for name in names:
        if not values[name] > 0:
            raise ConfigError(f'parameter {name}: must be > 0 Hz, got {values[name]}')


def namespace_camera_id(node) -> str:
    return node.get_namespace().strip('/').split('/')[-1] or 'cam0'


def publish_state(state, frame_id: str, state_pub, joint_pub) -> None:
    state_pub.publish(state_to_msg(state, frame_id))
    # JointState cannot say "unknown": it waits until both angles have been read
    if math.isfinite(state.pan) and math.isfinite(state.tilt):
        joint_pub.publish(joint_state_to_msg(state, frame_id))


REFUSED_WARN_HOLD = 10.0   # s /diagnostics stays WARN after a refused command


@dataclass
class Refusals:
    """Commands a driver refused (bad input): how many, the latest reason and when."""
    count: int = 0
    last: str = ''
    at: float = -math.inf     # time.monotonic() of the latest

    def add(self, reason: str, now: float) -> None:
        self.count += 1
        self.last, self.at = reason, now

    def recent(self, now: float) -> str:
        """The latest reason while it is under REFUSED_WARN_HOLD s old, else ''."""
        return self.last if now - self.at <= REFUSED_WARN_HOLD else ''


def diagnostic_status(name: str, hardware_id: str, state, values: dict,
                      refusals: Refusals | None = None, now: float = 0.0) -> DiagnosticStatus:
    """The head's status level and message (OK, STALE -> WARN, FAULT -> ERROR); at least WARN,
    with the reason, after a recently refused command; ``refused_commands`` counts them all."""
    s = DiagnosticStatus()
    s.name = name
    s.hardware_id = hardware_id
    s.level = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR)[state.status]
    s.message = state.status_message or 'ok'
    if refusals is not None:
        values = dict(values, refused_commands=refusals.count, last_refused=refusals.last or 'none')
        recent = refusals.recent(now)
        if recent:
            s.level = max(s.level, DiagnosticStatus.WARN)
            s.message += f'; {refusals.count} commands refused, last: {recent}'
    s.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(values.items())]
    return s


def log_on_shutdown(node, text: str) -> None:
    if node.context.ok():
        node.get_logger().info(text)
    else:   # after Ctrl-C the context is gone and rosout with it
        print(f'[{node.get_name()}] {text}', file=sys.stderr)


class OneShotDone(Exception):
    """A node that did its one job at construction (``stop_and_exit``) and exits ``rc``."""

    def __init__(self, rc: int):
        super().__init__(rc)
        self.rc = rc


def run(node_class, name: str, args=None) -> None:
    """The jazzy main() idiom, with a ConfigError reported in one line and exit status 2."""
    # Not rclpy.init / rclpy.spin: their signal handling races the main thread at shutdown
    # (ptz_common.ros.spin explains).
    init_for_clean_shutdown(args=args)
    try:
        node = node_class()
    except ConfigError as err:
        print(f'{name}: {err}', file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(2)
    except OneShotDone as done:
        rclpy.try_shutdown()
        sys.exit(done.rc)
    try:
        spin_node(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
