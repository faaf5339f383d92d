"""pelco_driver_node: PtzCommand in, PtzState + JointState out, for Pelco-D heads on one RS-485
bus. Speaks the same topics as the simulator, so the graph cannot tell them apart.

One head (the usual case): the node runs in the camera's namespace and uses ``ptz/cmd``,
``ptz/state`` and ``joint_states`` there. Several heads on one bus (one process must own the
port): list their camera ids in ``heads``; each gets ``<id>/ptz/cmd`` etc. and may override any
per-head parameter as ``<id>.<name>`` (``cam1.address: 2``). Parameters are documented in
config/pelco_driver_node.yaml."""
from __future__ import annotations

import threading
import time
import math
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticArray
from ptz_common.input_rates import InputRates
from ptz_common.ros.ptz import command_from_msg
from ptz_interfaces.msg import PtzCommand, PtzState
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from .pelco_calibration import PelcoCalibration
from .pelco_controller import ControllerConfig, PelcoController
from . import pelco_d as pd
from .ros.driver_plumbing import (OneShotDone, Refusals, diagnostic_status, log_on_shutdown,
                                  namespace_camera_id, publish_state, require_positive_rates, run)
from .ros.head_params import MODEL_SPECS, build_model
from .ros.params import ConfigError, Spec, declare_all
from .serial_bus import BusConfig, PelcoBus, open_serial

# The parameters' defaults are the core classes' own: one copy of each (the calibration's are
# the paper's camera, from ptz_common.defaults).
CAL = PelcoCalibration()
CTL = ControllerConfig()

BUS_SPECS = [
    Spec('port', '/dev/ttyUSB0', 'serial device or pyserial URL of the RS-485 adapter'),
    Spec('baudrate', 2400, 'line speed; Pelco-D default 2400, 4800/9600 common'),
    Spec('rs485', 'auto', 'kernel RS-485 mode: auto (when the port has it), on, off'),
    Spec('reply_timeout', 0.15, 's to wait for a position reply'),
    Spec('general_replies', True, 'decode the 4-byte general response some heads send'),
    Spec('reconnect_min', 0.2, 's, first reopen delay after the port went away'),
    Spec('reconnect_max', 5.0, 's, cap of the exponential reopen backoff'),
]
NODE_SPECS = [
    Spec('poll_rate', 4.0, 'Hz: position queries (3 per head) and ptz/state publication'),
    Spec('tick_rate', 50.0, 'Hz: deadman and limit-guard checks'),
    Spec('diagnostics_rate', 1.0, 'Hz: /diagnostics publication (0 = off)'),
    Spec('stop_and_exit', False, 'open the port, send every head a Stop and exit (0: sent, 1: not): '
         'what the LCU launcher runs after the driver died mid-move (Pelco-D heads have no deadman)'),
]
HEAD_SPECS = [
    Spec('address', CTL.address, 'Pelco-D address of the head, 1..255 (DIP switches / OSD menu)'),
    Spec('camera_id', '', 'camera id in PtzState; default: the namespace (single head) or the heads entry'),
    Spec('frame_id', '', 'header frame of PtzState; default <camera_id>_base'),
    Spec('command_timeout', CTL.command_timeout, 's: a velocity move stops when no command arrived for this long'),
    Spec('stale_timeout', CTL.stale_timeout, 's without a position reply -> STATUS_STALE (and velocity moves stop)'),
    Spec('limit_lookahead', CTL.limit_lookahead, 's of predicted travel kept clear of the limits'),
    Spec('limit_approach_time', CTL.limit_approach_time,
         's: near a limit pan/tilt slow so that it stays this far ahead (0 = full speed up to it)'),
    Spec('resend_interval', CTL.resend_interval, 's: an unchanged motion frame is repeated this often'),
    Spec('zoom_speed_control', CTL.zoom_speed_control, 'send "set zoom speed" (0..3) from |zoom_rate|'),
    Spec('pan_offset', CAL.pan_offset, 'rad: REP 103 pan when the head reports pan 0'),
    Spec('tilt_offset', CAL.tilt_offset, 'rad: REP 103 tilt when the head reports tilt 0'),
    Spec('pan_inverted', CAL.pan_inverted, 'head pan grows clockwise seen from above (upright head)'),
    Spec('tilt_inverted', CAL.tilt_inverted, 'head tilt grows downwards (true) or upwards (false, 36000-x below)'),
    Spec('speed_index_points', CAL.speed_index_points, 'speed bytes of the speed tables (1..63)'),
    Spec('pan_speed_points', CAL.pan_speed_points, 'rad/s at each speed_index_points entry, pan'),
    Spec('tilt_speed_points', CAL.tilt_speed_points, 'rad/s at each speed_index_points entry, tilt'),
    Spec('turbo_pan_speed', CAL.turbo_pan_speed, 'rad/s of pan turbo (speed 0xFF); 0 = never use turbo'),
    Spec('zoom_raw_points', CAL.zoom_raw_points, 'raw zoom positions of the zoom table'),
    Spec('zoom_factor_points', CAL.zoom_factor_points, 'magnification at each zoom_raw_points entry'),
    Spec('zoom_traverse_s', CAL.zoom_traverse_s, 's from wide to tele at zoom speed 3'),
] + MODEL_SPECS
CALIBRATION_FIELDS = ('pan_offset', 'tilt_offset', 'pan_inverted', 'tilt_inverted',
                      'speed_index_points', 'pan_speed_points', 'tilt_speed_points',
                      'turbo_pan_speed', 'zoom_raw_points', 'zoom_factor_points', 'zoom_traverse_s')
CONTROLLER_FIELDS = ('address', 'command_timeout', 'stale_timeout', 'limit_lookahead',
                     'limit_approach_time',
                     'resend_interval', 'zoom_speed_control')


@dataclass(frozen=True)
class DriverConfig:
    bus: BusConfig
    poll_rate: float          # Hz
    tick_rate: float          # Hz
    diagnostics_rate: float   # Hz, 0 = off
    stop_and_exit: bool = False


@dataclass
class Head:
    controller: PelcoController
    frame_id: str
    state_pub: object
    joint_pub: object
    refused: Refusals = field(default_factory=Refusals)
    last_logged: float = -math.inf      # monotonic time the last refusal was logged
    last_event: str = ''


def build_head(camera_id: str, v: dict, where: str) -> tuple[PelcoController, str]:
    limits, optics, mount = build_model(v, where)
    try:
        controller = PelcoController(
            v['camera_id'] or camera_id,
            ControllerConfig(**{k: v[k] for k in CONTROLLER_FIELDS}),
            PelcoCalibration(**{k: v[k] for k in CALIBRATION_FIELDS}), limits, optics, mount)
    except ValueError as err:
        raise ConfigError(f'{where}{err}') from None
    return controller, v['frame_id'] or f'{controller.camera_id}_base'


class PelcoDriverNode(Node):
    def __init__(self, **node_options):
        # node_options (context, parameter_overrides, ...) go to rclpy's Node: tests build the
        # node in-process with them.
        super().__init__('pelco_driver_node', **node_options)
        self._lock = threading.RLock()
        bus_v = declare_all(self, BUS_SPECS)
        node_v = declare_all(self, NODE_SPECS)
        try:
            bus_cfg = BusConfig(**bus_v)
        except ValueError as err:
            raise ConfigError(str(err)) from None
        require_positive_rates(node_v, ('poll_rate', 'tick_rate'))
        self.cfg = DriverConfig(bus=bus_cfg, **node_v)
        top = declare_all(self, HEAD_SPECS)
        heads_param = self.declare_parameter('heads', Parameter.Type.STRING_ARRAY).value
        self.cmd_rates = InputRates()   # ptz/cmd arrivals per camera, for /diagnostics
        self.heads: dict[int, Head] = {}
        if not heads_param:
            self._add_head(namespace_camera_id(self), top, '', 'parameter error: ')
        else:
            for cam in heads_param:
                if not cam or '/' in cam or '.' in cam:
                    raise ConfigError(f'parameter heads: {cam!r} is not a camera id')
                v = declare_all(self, HEAD_SPECS, prefix=f'{cam}.', defaults=top)
                v['camera_id'] = v['camera_id'] if v['camera_id'] != top['camera_id'] else cam
                self._add_head(cam, v, f'{cam}/', f'head {cam}: ')
        if self.cfg.stop_and_exit:
            raise OneShotDone(self._stop_once())
        self._last_link: tuple[bool, str] | None = None
        self.bus = PelcoBus(self.cfg.bus, on_link=self._on_link)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.bus.start()
        self.create_timer(1.0 / self.cfg.poll_rate, self._poll)
        self.create_timer(1.0 / self.cfg.tick_rate, self._tick)
        if self.cfg.diagnostics_rate > 0:
            self.create_timer(1.0 / self.cfg.diagnostics_rate, self._diagnostics)
        addresses = ', '.join(f'{h.controller.camera_id}@{a}' for a, h in self.heads.items())
        self.get_logger().info(f'Pelco-D on {self.cfg.bus.port} at {self.cfg.bus.baudrate} baud, '
                               f'heads {addresses}')

    def _stop_once(self) -> int:
        """stop_and_exit: a Stop to every head, from outside the process that started the move
        (it died, and a Pelco-D head goes on with its last command for ever)."""
        port = self.cfg.bus.port
        frames = [pd.stop(address) for address in self.heads]
        t0 = time.monotonic()
        try:
            ser, _ = open_serial(self.cfg.bus)
            try:
                for frame in frames * 2:      # twice: a frame lost on a noisy line has a second
                    ser.write(frame)
                ser.flush()
            finally:
                ser.close()
        except (OSError, ValueError) as err:      # pyserial's SerialException is an OSError
            self.get_logger().error(f'stop_and_exit: no Stop reached {port}: {err}')
            return 1
        self.get_logger().info(f'stop_and_exit: Stop sent to address(es) {sorted(self.heads)} on {port} '
                               f'in {time.monotonic() - t0:.2f} s')
        return 0

    def _add_head(self, camera_id: str, v: dict, topic_prefix: str, where: str) -> None:
        controller, frame_id = build_head(camera_id, v, where)
        if controller.address in self.heads:
            raise ConfigError(f'{where}address {controller.address} is used by two heads')
        head = Head(controller, frame_id,
                    self.create_publisher(PtzState, f'{topic_prefix}ptz/state', 10),
                    self.create_publisher(JointState, f'{topic_prefix}joint_states', 10))
        self.heads[controller.address] = head
        self.create_subscription(PtzCommand, f'{topic_prefix}ptz/cmd',
                                 lambda msg, h=head: self._on_command(h, msg), 10)

    # ---- bus side (worker thread) --------------------------------------------------------
    def _on_link(self, connected: bool, message: str) -> None:
        with self._lock:
            if (connected, message) != self._last_link:
                # two call sites: rclpy loggers refuse a severity change at one call site
                if connected:
                    self.get_logger().info(message)
                else:
                    self.get_logger().error(message)
            self._last_link = (connected, message)
            for head in self.heads.values():
                self._send(head.controller.on_link(connected))

    def _on_reply(self, head: Head, kind: str, ticket) -> None:
        if ticket.outcome == 'answered':
            with self._lock:
                head.controller.on_reading(kind, ticket.value, time.monotonic())

    # ---- node side -------------------------------------------------------------------------
    def _send(self, outgoing) -> None:
        for o in outgoing:
            self.bus.send(o.frame, key=o.key, cancels=o.cancels)

    def _on_command(self, head: Head, msg: PtzCommand) -> None:
        self.cmd_rates.heard(head.controller.camera_id, time.monotonic())
        with self._lock:
            result = head.controller.command(command_from_msg(msg), time.monotonic())
            self._send(result.frames)
        cam = head.controller.camera_id
        if result.error:
            now = time.monotonic()
            # the same complaint at most once a second: a commander at 10 Hz would flood the log
            if result.error != head.refused.last or now - head.last_logged > 1.0:
                self.get_logger().error(f'{cam}: command refused: {result.error}')
                head.last_logged = now
            head.refused.add(result.error, now)
        for note in result.notes:
            self.get_logger().info(f'{cam}: {note}', throttle_duration_sec=5.0)

    def _tick(self) -> None:
        with self._lock:
            now = time.monotonic()
            for head in self.heads.values():
                self._send(head.controller.tick(now))
                event = head.controller.last_event
                if event and event != head.last_event:
                    self.get_logger().info(f'{head.controller.camera_id}: {event}')
                head.last_event = event

    def _poll(self) -> None:
        now_mono = time.monotonic()
        offset = self.get_clock().now().nanoseconds * 1e-9 - now_mono
        with self._lock:
            link_ok, link_msg = self.bus.connected, self.bus.link_message
            for address, head in self.heads.items():
                state = head.controller.state(now_mono, offset, link_ok, link_msg)
                publish_state(state, head.frame_id, head.state_pub, head.joint_pub)
        if not link_ok:
            return
        for address, head in self.heads.items():
            for kind in ('pan', 'tilt', 'zoom'):
                self.bus.query(address, kind,
                               callback=lambda t, h=head, k=kind: self._on_reply(h, k, t))

    def _diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        stats = self.bus.snapshot()
        now = time.monotonic()
        for address, head in self.heads.items():
            st = head.controller.state(now, 0.0, self.bus.connected, self.bus.link_message)
            # with the refused commands' count and the last reason, so an operator sees why a
            # head ignored one
            values = dict(stats, **{'rate_ptz/cmd': f'{self.cmd_rates.rate(head.controller.camera_id, now):.1f}'})
            arr.status.append(diagnostic_status(f'{self.get_name()}: {head.controller.camera_id}',
                                                f'pelco-d {self.cfg.bus.port} address {address}', st,
                                                values, head.refused, now))
        self.diag_pub.publish(arr)

    def destroy_node(self):
        """Stop every head before the port closes: no head keeps moving after the driver."""
        with self._lock:
            finals = [o.frame for head in self.heads.values() for o in head.controller.shutdown()]
        self.bus.close(final_frames=finals, timeout=1.0)
        if finals:
            log_on_shutdown(self, f'stop sent to {len(finals)} head(s) on shutdown')
        super().destroy_node()


def main(args=None):
    run(PelcoDriverNode, 'pelco_driver_node', args)


if __name__ == '__main__':
    main()
