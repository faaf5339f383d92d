"""onvif_driver_node: PtzCommand in, PtzState + JointState out, for one ONVIF PTZ camera, with
the same topics, units and deadman rules as pelco_driver_node and the simulator.

Credentials come from ``credentials_file`` or the environment variable named by
``credentials_env`` and are never logged. Parameters are documented in
config/onvif_driver_node.yaml."""
from __future__ import annotations

import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from ptz_common.input_rates import InputRates
from ptz_common.ros.ptz import command_from_msg
from ptz_interfaces.msg import PtzCommand, PtzState
from rclpy.node import Node
from sensor_msgs.msg import JointState

from .credentials import CredentialsError, load_credentials
from .onvif_calibration import OnvifCalibration
from .onvif_client import OnvifClient, OnvifFault, OnvifLinkError
from .onvif_controller import OnvifController, OnvifControllerConfig
from .onvif_session import OnvifSession
from .ros.driver_plumbing import (OneShotDone, Refusals, diagnostic_status, log_on_shutdown,
                                  namespace_camera_id, publish_state, require_positive_rates, run)
from .ros.head_params import MODEL_SPECS, build_model
from .ros.params import ConfigError, Spec, declare_all

# The parameters' defaults are the core classes' own: one copy of each (the calibration's are
# the paper's camera, from ptz_common.defaults).
CAL = OnvifCalibration()
CTL = OnvifControllerConfig()

CONNECTION_SPECS = [
    Spec('host', '127.0.0.1', 'camera address (IP or name)'),
    Spec('port', 80, 'camera HTTP port of the ONVIF device service'),
    Spec('credentials_file', '', 'file with "username:password" (or username:/password: lines), mode 600'),
    Spec('credentials_env', 'PTZ_ONVIF_CREDENTIALS', 'environment variable with "username:password" (used when no file)'),
    Spec('password_digest', True, 'WS-Security PasswordDigest (false: PasswordText, for cameras that need it)'),
    Spec('wsdl_dir', '', "onvif-zeep WSDL directory; '' = the one installed with onvif-zeep"),
    Spec('profile_token', '', "media profile to drive; '' = the first profile with a PTZ configuration"),
    Spec('request_timeout', 2.0, 's, HTTP timeout of every SOAP call'),
    Spec('reconnect_min', 0.5, 's, first reconnect delay'),
    Spec('reconnect_max', 10.0, 's, cap of the exponential reconnect backoff'),
]
NODE_SPECS = [
    Spec('poll_rate', 5.0, 'Hz: GetStatus polling and ptz/state publication'),
    Spec('tick_rate', 20.0, 'Hz: deadman, limit-guard and ContinuousMove refresh checks'),
    Spec('diagnostics_rate', 1.0, 'Hz: /diagnostics (0 = off)'),
    Spec('stop_and_exit', False, 'connect, send one Stop and exit (0: sent, 1: not): what the LCU '
                                 'launcher runs after the driver died, for cameras that ignore '
                                 'the ContinuousMove Timeout'),
]
HEAD_SPECS = [
    Spec('camera_id', '', "PtzState.camera_id; '' = the namespace name"),
    Spec('frame_id', '', "PtzState header frame; '' = <camera_id>_base"),
    Spec('command_timeout', CTL.command_timeout, 's: a velocity move stops when no command arrived for this long'),
    Spec('stale_timeout', CTL.stale_timeout, 's without a GetStatus reading -> STATUS_STALE (velocity moves stop)'),
    Spec('limit_lookahead', CTL.limit_lookahead, 's of predicted travel kept clear of the limits'),
    Spec('device_timeout', CTL.device_timeout, 's, cap of the ContinuousMove Timeout (the camera\'s own deadman)'),
    Spec('resend_interval', CTL.resend_interval, 's: ContinuousMove refresh period while moving (< device_timeout)'),
    Spec('pan_at_x_minus1', CAL.pan_at_x_minus1, 'rad: REP 103 pan at generic pan x = -1'),
    Spec('pan_at_x_plus1', CAL.pan_at_x_plus1, 'rad: REP 103 pan at generic pan x = +1'),
    Spec('tilt_at_y_minus1', CAL.tilt_at_y_minus1, 'rad: REP 103 tilt at generic tilt y = -1'),
    Spec('tilt_at_y_plus1', CAL.tilt_at_y_plus1, 'rad: REP 103 tilt at generic tilt y = +1'),
    Spec('pan_speed_at_1', CAL.pan_speed_at_1, 'rad/s at generic pan velocity 1'),
    Spec('tilt_speed_at_1', CAL.tilt_speed_at_1, 'rad/s at generic tilt velocity 1'),
    Spec('zoom_norm_points', CAL.zoom_norm_points, 'generic zoom positions of the zoom table'),
    Spec('zoom_factor_points', CAL.zoom_factor_points, 'magnification at each zoom_norm_points entry'),
    Spec('zoom_traverse_s', CAL.zoom_traverse_s, 's from wide to tele at zoom velocity 1'),
] + MODEL_SPECS
CALIBRATION_FIELDS = ('pan_at_x_minus1', 'pan_at_x_plus1', 'tilt_at_y_minus1', 'tilt_at_y_plus1',
                      'pan_speed_at_1', 'tilt_speed_at_1', 'zoom_norm_points', 'zoom_factor_points',
                      'zoom_traverse_s')
CONTROLLER_FIELDS = ('command_timeout', 'stale_timeout', 'limit_lookahead', 'device_timeout',
                     'resend_interval')


class OnvifDriverNode(Node):
    def __init__(self, **node_options):
        # node_options (context, parameter_overrides, ...) go to rclpy's Node: tests build the
        # node in-process with them.
        super().__init__('onvif_driver_node', **node_options)
        self._lock = threading.RLock()
        self._lenient_logged = False
        conn = declare_all(self, CONNECTION_SPECS)
        rates = declare_all(self, NODE_SPECS)
        v = declare_all(self, HEAD_SPECS)
        require_positive_rates(rates, ('poll_rate', 'tick_rate'))
        if not conn['request_timeout'] > 0 or not 0 < conn['reconnect_min'] <= conn['reconnect_max']:
            raise ConfigError('parameters request_timeout > 0 and 0 < reconnect_min <= reconnect_max are required')
        if not 0 < conn['port'] < 65536:
            raise ConfigError(f'parameter port: must be 1..65535, got {conn["port"]}')
        try:
            credentials, warnings = load_credentials(conn['credentials_file'], conn['credentials_env'])
        except CredentialsError as err:
            raise ConfigError(str(err)) from None
        for w in warnings:
            self.get_logger().warning(w)
        if rates['stop_and_exit']:
            raise OneShotDone(self._stop_once(conn, credentials))
        limits, optics, mount = build_model(v, 'parameter error: ')
        camera_id = v['camera_id'] or namespace_camera_id(self)
        try:
            self.controller = OnvifController(
                camera_id, OnvifControllerConfig(**{k: v[k] for k in CONTROLLER_FIELDS}),
                OnvifCalibration(**{k: v[k] for k in CALIBRATION_FIELDS}), limits, optics, mount)
        except ValueError as err:
            raise ConfigError(f'parameter error: {err}') from None
        self.frame_id = v['frame_id'] or f'{camera_id}_base'
        self._last_error = ('', 0.0)
        self.refused = Refusals()      # commands refused, for /diagnostics
        self.cmd_rates = InputRates()  # ptz/cmd arrivals, for /diagnostics
        self._last_event = ''

        def make_client():
            return OnvifClient(conn['host'], conn['port'], credentials, conn['wsdl_dir'],
                               conn['request_timeout'], conn['profile_token'], conn['password_digest'])
        self.session = OnvifSession(make_client, 1.0 / rates['poll_rate'], on_link=self._on_link,
                                    on_status=self._on_status, on_fault=self._on_fault,
                                    reconnect_min=conn['reconnect_min'], reconnect_max=conn['reconnect_max'])
        self.state_pub = self.create_publisher(PtzState, 'ptz/state', 10)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(PtzCommand, 'ptz/cmd', self._on_command, 10)
        self.create_timer(1.0 / rates['poll_rate'], self._publish)
        self.create_timer(1.0 / rates['tick_rate'], self._tick)
        if rates['diagnostics_rate'] > 0:
            self.create_timer(1.0 / rates['diagnostics_rate'], self._diagnostics)
        self.endpoint = f'{conn["host"]}:{conn["port"]}'
        self.get_logger().info(f'ONVIF camera {self.endpoint} as {camera_id}, credentials: {credentials}')
        self.session.start()

    def _stop_once(self, conn: dict, credentials) -> int:
        """stop_and_exit: one Stop, from outside the process that started the move (it died)."""
        endpoint = f'{conn["host"]}:{conn["port"]}'
        client = OnvifClient(conn['host'], conn['port'], credentials, conn['wsdl_dir'],
                             conn['request_timeout'], conn['profile_token'], conn['password_digest'])
        t0 = time.monotonic()
        try:
            client.connect()
            client.stop()
        except (OnvifLinkError, OnvifFault) as err:
            self.get_logger().error(f'stop_and_exit: no Stop reached {endpoint}: {err}')
            return 1
        self.get_logger().info(f'stop_and_exit: Stop sent to {endpoint} in {time.monotonic() - t0:.2f} s')
        return 0

    # ---- session side (worker thread) -----------------------------------------------------------
    def _on_link(self, connected: bool, message: str) -> None:
        if connected:
            self.get_logger().info(message)
        else:
            self.get_logger().error(message)
        with self._lock:
            self.session.submit(self.controller.on_link(connected))
        client = self.session.client
        if connected and client is not None and 'AbsoluteMove' in client.unsupported:
            self._seek_positions('the camera lists no absolute pan/tilt space')
        self._check_lenient()

    def _check_lenient(self) -> None:
        """Once per camera: its replies needed the lenient reading (onvif_xml)."""
        client = self.session.client
        if self._lenient_logged or client is None or not client.lenient:
            return
        self._lenient_logged = True
        self.get_logger().warning(
            f'the camera\'s replies use namespace prefixes they do not declare '
            f'({", ".join(sorted(client.lenient))}): read through a lenient fallback (onvif_xml)')

    def _seek_positions(self, why: str) -> None:
        with self._lock:
            if self.controller.seek_positions:
                return
            self.controller.seek_positions = True
        self.get_logger().warning(f'{why}: absolute and relative commands run as continuous moves '
                                  'with a timed stop (onvif_controller.Seek)')

    def _on_status(self, st, stamp: float) -> None:
        with self._lock:
            self.controller.on_status(st.x, st.y, st.z, st.moving, stamp)
        self._check_lenient()

    def _on_fault(self, op: str, kind: str, message: str) -> None:
        if op == 'AbsoluteMove' and kind == 'unsupported':
            self._seek_positions('the camera answered AbsoluteMove with "not supported"')
        if op == 'GetStatus' and kind == 'unsupported':
            with self._lock:
                self.controller.status_note = 'the camera does not implement GetStatus: position unknown'
        elif op == 'GetStatus':    # shown while STALE, cleared by the next good reading
            with self._lock:
                self.controller.status_note = f'GetStatus failed ({kind}): {message}'
        self._complain(f'{op} failed ({kind}): {message}')

    def _complain(self, text: str) -> None:
        now = time.monotonic()
        last, when = self._last_error
        # the same complaint at most once every 2 s: a 10 Hz commander would flood the log
        if text != last or now - when > 2.0:
            self.get_logger().error(text)
            self._last_error = (text, now)

    # ---- node side ---------------------------------------------------------------------------
    def _on_command(self, msg: PtzCommand) -> None:
        self.cmd_rates.heard('ptz/cmd', time.monotonic())
        with self._lock:
            result = self.controller.command(command_from_msg(msg), time.monotonic())
            self.session.submit(result.ops)
        if result.error:
            self.refused.add(result.error, time.monotonic())
            self._complain(f'command refused: {result.error}')
        for note in result.notes:
            self.get_logger().info(note, throttle_duration_sec=5.0)

    def _tick(self) -> None:
        with self._lock:
            self.session.submit(self.controller.tick(time.monotonic()))
            event = self.controller.last_event
        if event and event != self._last_event:
            self.get_logger().info(event)
        self._last_event = event

    def _publish(self) -> None:
        now = time.monotonic()
        offset = self.get_clock().now().nanoseconds * 1e-9 - now
        with self._lock:
            state = self.controller.state(now, offset, self.session.connected, self.session.link_message)
        publish_state(state, self.frame_id, self.state_pub, self.joint_pub)

    def _diagnostics(self) -> None:
        now = time.monotonic()
        with self._lock:
            st = self.controller.state(now, 0.0, self.session.connected, self.session.link_message)
        client = self.session.client
        values = dict(self.session.counts, **{'rate_ptz/cmd': f'{self.cmd_rates.rate("ptz/cmd", now):.1f}'})
        if client is not None:
            values.update(unsupported=','.join(sorted(client.unsupported)), spaces=client.use_spaces)
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status.append(diagnostic_status(f'{self.get_name()}: {st.camera_id}',
                                            f'onvif {self.endpoint}', st, values, self.refused, now))
        self.diag_pub.publish(arr)

    def destroy_node(self):
        """Stop the camera before the session ends."""
        with self._lock:
            finals = self.controller.shutdown()
        sent = self.session.connected
        self.session.close(final_ops=finals, timeout=3.0)
        if sent:
            log_on_shutdown(self, 'Stop sent on shutdown')
        super().destroy_node()


def main(args=None):
    run(OnvifDriverNode, 'onvif_driver_node', args)


if __name__ == '__main__':
    main()
