"""sim_node: one process simulating every camera of a scenario, speaking the same topics as the
real drivers and cameras (see the package README for the full interface).

Per camera ``/<prefix><cam>/``: image_raw, camera_info, ptz/state, joint_states, sim/detections
(published), ptz/cmd (subscribed). Global: /sim/truth, /sim/metrics, /diagnostics; services
/sim/load_scenario, /sim/reset, /sim/step, /sim/set_mode. In real-time mode a timer ticks the
world; in lock-step mode nothing advances except by /sim/step, and the node publishes after
every step (and after a load or reset), so tests and evaluation through ROS are deterministic.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import ParameterDescriptor

from diagnostic_msgs.msg import DiagnosticArray, KeyValue
from ptz_interfaces.msg import DetectionArray, PtzCommand, PtzState, SimMetrics, SimTruth
from ptz_interfaces.srv import LoadScenario, ResetSim, SetSimMode, StepSim
from sensor_msgs.msg import CameraInfo, Image, JointState

from ptz_common.command import CommandError, HeadCommand
from ptz_common.input_rates import InputRates
from ptz_common.kinematics import AXIS_VELOCITY
from ptz_common.params import ParameterError, coerce
from ptz_common.ros.ptz import command_from_msg, joint_state_to_msg, state_to_msg
from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from ptz_common.success import CONFIRM_FRAMES, DONE_CONFIDENCE, SuccessRule

from .catalog import resolve
from .render import render
from .ros import convert
from .scenario import Scenario, ScenarioError, load_scenario
from .world import World

REJECT_WARN_HOLD = 10.0   # s /diagnostics stays WARN after a rejected command (as gpa_node's warn_hold)


class ConfigError(ValueError):
    """A sim_node parameter that cannot be used; the message names it."""


@dataclass(frozen=True)
class SimNodeConfig:
    scenario: str = 'demo'          # shipped name (demo, single_camera, ...), YAML path, or suite:<name>:<seed>:<index>
    seed: int = 0                   # noise seed at start
    dt: float = 0.0                 # s of simulated time per tick; 0 = the scenario's dt
    rate_hz: float = 0.0            # ticks per wall-clock second in real-time mode; 0 = 1 / dt (real time)
    lockstep: bool = False          # start in lock-step mode (advance only on /sim/step)
    image_width: int = 0            # px of published images and boxes; 0 = the scenario's image_size
    image_height: int = 0
    publish_images: bool = True     # render and publish image_raw (camera_info is always published)
    image_every: int = 1            # publish images every n-th tick (rendering is the costly part)
    camera_prefix: str = ''         # topic namespace prefix: /<prefix><cam_id>/...
    diagnostics_hz: float = 1.0     # /diagnostics rate (wall clock); 0 = off
    command_timeout: float = 0.5    # s: in real-time mode a velocity move stops when no ptz/cmd came
                                    # for this long, as the hardware drivers' deadman does; 0 = off
    success_threshold: float = DONE_CONFIDENCE   # the success rule (ptz_common.success) behind
    confirm_frames: int = CONFIRM_FRAMES         # /sim/metrics VERA and /sim/truth enhanced

    @property
    def rule(self) -> SuccessRule:
        return SuccessRule(success_threshold=self.success_threshold, confirm_frames=self.confirm_frames)


def validate(cfg: SimNodeConfig) -> SimNodeConfig:
    if cfg.dt < 0 or cfg.dt > 10:
        raise ConfigError(f'dt: must be 0 (scenario dt) or in (0, 10] s (got {cfg.dt})')
    if cfg.rate_hz < 0 or cfg.rate_hz > 1000:
        raise ConfigError(f'rate_hz: must be 0 (real time) or in (0, 1000] (got {cfg.rate_hz})')
    for name in ('image_width', 'image_height'):
        v = getattr(cfg, name)
        if v != 0 and not 16 <= v <= 8192:
            raise ConfigError(f'{name}: must be 0 (scenario size) or 16..8192 px (got {v})')
    if (cfg.image_width == 0) != (cfg.image_height == 0):
        raise ConfigError('image_width/image_height: set both or neither')
    if cfg.image_every < 1:
        raise ConfigError(f'image_every: must be >= 1 (got {cfg.image_every})')
    if cfg.camera_prefix and not all(ch.isalnum() or ch in '_/' for ch in cfg.camera_prefix):
        raise ConfigError(f'camera_prefix: {cfg.camera_prefix!r} must be letters, digits, _ or /')
    if cfg.diagnostics_hz < 0:
        raise ConfigError(f'diagnostics_hz: must be >= 0 (got {cfg.diagnostics_hz})')
    if cfg.seed < 0:
        raise ConfigError(f'seed: must be >= 0 (got {cfg.seed})')
    if cfg.command_timeout < 0:
        raise ConfigError(f'command_timeout: must be >= 0 s, 0 = off (got {cfg.command_timeout})')
    try:
        _ = cfg.rule     # the success rule checks its own two values
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    return cfg


def read_config(node: Node) -> SimNodeConfig:
    """Declare every SimNodeConfig field as a parameter; wrong types get a ConfigError naming
    the parameter (ints are accepted for float parameters)."""
    default = SimNodeConfig()
    values = {}
    for name in SimNodeConfig.__dataclass_fields__:
        want = getattr(default, name)
        v = node.declare_parameter(name, want, ParameterDescriptor(dynamic_typing=True)).value
        try:
            v = coerce(name, v, want)
        except ParameterError as exc:
            raise ConfigError(str(exc)) from None
        values[name] = v
    return SimNodeConfig(**values)


class SimNode(Node):
    def __init__(self, **node_options):
        # node_options (context, parameter_overrides, ...) go to rclpy's Node: tests build the
        # node in-process with them.
        super().__init__('sim_node', **node_options)
        self.cfg = validate(read_config(self))
        self.lockstep = self.cfg.lockstep
        self.reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
        # Truth, metrics and the modelled detections are what tests and recorders check frame by
        # frame: 10 s of history lets reliable delivery repair a sample lost to a subscriber the
        # CPU starved (with 10, a 2-core machine under load lost runs of frames for good).
        self.evaluation = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                     history=HistoryPolicy.KEEP_LAST)
        self.image_qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
        self.cam_pubs: list[dict] = []
        self.cmd_subs = []
        self.truth_pub = self.create_publisher(SimTruth, '/sim/truth', self.evaluation)
        self.metrics_pub = self.create_publisher(SimMetrics, '/sim/metrics', self.evaluation)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', self.reliable)
        self.rejected = 0
        self.rates = InputRates()            # ptz/cmd per camera, for /diagnostics
        self.last_rejected = (-math.inf, '')   # (monotonic time, reason) of the latest
        self.world: World | None = None
        self._install(resolve(self.cfg.scenario), self.cfg.seed)
        self.create_service(LoadScenario, '/sim/load_scenario', self._on_load)
        self.create_service(ResetSim, '/sim/reset', self._on_reset)
        self.create_service(StepSim, '/sim/step', self._on_step)
        self.create_service(SetSimMode, '/sim/set_mode', self._on_mode)
        self.timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)
        if self.cfg.diagnostics_hz > 0:
            self.create_timer(1.0 / self.cfg.diagnostics_hz, self._publish_diagnostics)
        self.get_logger().info(
            f'simulating {self.world.scenario.name}: {self.world.num_cameras} cameras, '
            f'{self.world.num_targets} targets, dt {self.dt:g} s, '
            f'{"lock-step" if self.lockstep else f"real-time at {self.rate_hz:g} Hz"}')

    # ------------------------------------------------------------------ setup

    @property
    def dt(self) -> float:
        return self.cfg.dt or self.world.scenario.dt

    @property
    def rate_hz(self) -> float:
        return self.cfg.rate_hz or 1.0 / (self.cfg.dt or (self.world.scenario.dt if self.world else 0.1))

    def _install(self, scenario: Scenario, seed: int) -> None:
        """Build the world and the per-camera topics (rebuilt when the camera set changes)."""
        old = self.world.camera_ids if self.world else None
        self.world = World(scenario, seed=seed, rule=self.cfg.rule)
        self.last_cmd_time = [0.0] * self.world.num_cameras  # world time of each head's last ptz/cmd
        if old != self.world.camera_ids:
            for pubs in self.cam_pubs:
                for pub in pubs.values():
                    self.destroy_publisher(pub)
            for sub in self.cmd_subs:
                self.destroy_subscription(sub)
            self.cam_pubs, self.cmd_subs = [], []
            for c, cid in enumerate(self.world.camera_ids):
                ns = f'/{self.cfg.camera_prefix}{cid}'
                self.cam_pubs.append({
                    'image': self.create_publisher(Image, f'{ns}/image_raw', self.image_qos),
                    'info': self.create_publisher(CameraInfo, f'{ns}/camera_info', self.reliable),
                    'state': self.create_publisher(PtzState, f'{ns}/ptz/state', self.reliable),
                    'joints': self.create_publisher(JointState, f'{ns}/joint_states', self.reliable),
                    'dets': self.create_publisher(DetectionArray, f'{ns}/sim/detections', self.evaluation),
                })
                self.cmd_subs.append(self.create_subscription(
                    PtzCommand, f'{ns}/ptz/cmd', lambda msg, c=c: self._on_cmd(c, msg), self.reliable))
        self.ticks = 0
        self._published_frames = [-1] * self.world.num_cameras
        period = 1.0 / float(self.world.frame_rates.max())
        if self.dt > period + 1e-9:
            self.get_logger().warning(
                f'dt {self.dt:g} s is longer than the fastest camera frame period {period:g} s: '
                f'only the last frame of each tick is published (World still counts every frame)')
        self._publish()

    def _image_size(self, c: int) -> tuple[int, int]:
        if self.cfg.image_width:
            return self.cfg.image_width, self.cfg.image_height
        return self.world.image_sizes[c]

    # ------------------------------------------------------------------ callbacks

    def _on_cmd(self, c: int, msg: PtzCommand) -> None:
        cid = self.world.camera_ids[c]
        self.rates.heard(f'{cid}/ptz/cmd', time.monotonic())
        try:
            self.world.command(c, command_from_msg(msg))
            self.last_cmd_time[c] = self.world.time
        except CommandError as exc:
            self.rejected += 1
            self.last_rejected = (time.monotonic(), f'{cid}: {exc}')
            # at most once a second: a commander gone wrong at 10 Hz would flood the log
            self.get_logger().error(f'{cid}/ptz/cmd rejected, head unchanged: {exc}',
                                    throttle_duration_sec=1.0)

    def _on_timer(self) -> None:
        if self.lockstep:
            return
        self._deadman()
        self._tick()

    def _deadman(self) -> None:
        """Stop a velocity move whose commander went quiet, exactly as the drivers do; only in
        real-time mode, since in lock-step nobody can re-send between the ticks of one call."""
        timeout = self.cfg.command_timeout
        if timeout <= 0:
            return
        for c in range(self.world.num_cameras):
            # A move whose duration has run out is only braking (finite acceleration): it is
            # stopping by itself, so the deadman has nothing to stop.
            h = self.world.head
            jogging = bool(((h.mode[c] == AXIS_VELOCITY) & (h.remaining[c] > 0)).any())
            if jogging and self.world.time - self.last_cmd_time[c] >= timeout:
                self.world.command(c, HeadCommand.stop())
                self.get_logger().warning(
                    f'{self.world.camera_ids[c]}: deadman, no ptz/cmd for {timeout:g} s while moving; stopped')

    def _tick(self) -> None:
        self.world.advance(self.dt)
        self.ticks += 1
        self._publish()

    def _publish(self) -> None:
        """PtzState, truth and metrics every tick; a camera's detections and image when it took
        a new frame (the world's frame clock) since the last tick."""
        w = self.world
        stamp = self.get_clock().now().to_msg()
        images = self.cfg.publish_images and self.ticks % self.cfg.image_every == 0
        fresh = [w.frame_index(c) != self._published_frames[c] for c in range(w.num_cameras)]
        self._published_frames = [w.frame_index(c) for c in range(w.num_cameras)]
        for c, pubs in enumerate(self.cam_pubs):
            iw, ih = self._image_size(c)
            head = w.head_state(c)
            # Stamped with the node clock like every other topic (and like a driver's PtzState);
            # head.stamp is simulated time.
            state = state_to_msg(head)
            state.header.stamp = stamp
            pubs['state'].publish(state)
            # Joint states and intrinsics are pure functions of the head's state, built only for
            # a listener (volatile topics: nobody could receive them later anyway); with 16
            # cameras they were a few percent of a core.
            if pubs['joints'].get_subscription_count() > 0:
                joints = joint_state_to_msg(head)
                joints.header.stamp = stamp
                pubs['joints'].publish(joints)
            if pubs['info'].get_subscription_count() > 0:
                pubs['info'].publish(convert.camera_info_to_msg(w, c, iw, ih, stamp))
            if fresh[c]:
                pubs['dets'].publish(convert.detection_array(w, c, iw, ih, stamp, head))
        self.truth_pub.publish(convert.truth_to_msg(w.truth(), stamp))
        self.metrics_pub.publish(convert.metrics_to_msg(w.metrics(), stamp))
        # Images last: a 640x360 frame travels as a burst of ~11 fragments, and small samples
        # sent behind such bursts were lost to best-effort readers (1-3 % of a camera's
        # sim/detections at 10 Hz with 3 cameras, none without images). Rendering reads the
        # world only, so the order changes nothing else.
        if images:
            for c, pubs in enumerate(self.cam_pubs):
                if fresh[c] and pubs['image'].get_subscription_count() > 0:
                    iw, ih = self._image_size(c)
                    pubs['image'].publish(convert.image_to_msg(
                        render(w, c, iw, ih), f'{w.camera_ids[c]}_optical_frame', stamp))

    def _publish_diagnostics(self) -> None:
        w = self.world
        at, reason = self.last_rejected
        recent = reason if time.monotonic() - at <= REJECT_WARN_HOLD else ''
        sim = convert.simulator_status(w, self.lockstep, self.rejected, recent)
        # Commands come only while something drives a head: their rates, listed once heard,
        # and no "stale" (a head at rest hears nothing, rightly).
        sim.values += [KeyValue(key=k, value=v) for k, v in self.rates.values(time.monotonic())
                       if k != 'stale_inputs']
        arr = DiagnosticArray(header=convert.header(self.get_clock().now().to_msg(), ''),
                              status=[sim] + [convert.camera_status(w.head_state(c))
                                              for c in range(w.num_cameras)])
        self.diag_pub.publish(arr)

    def _on_load(self, req, resp):
        try:
            if req.path and req.yaml_text:
                raise ScenarioError('request: give path or yaml_text, not both')
            if req.path:
                scenario = resolve(req.path)
            elif req.yaml_text:
                scenario = load_scenario(req.yaml_text)
            else:
                raise ScenarioError('request: path or yaml_text required')
        except ScenarioError as exc:
            resp.success, resp.message = False, str(exc)
            self.get_logger().error(f'load_scenario failed: {exc}')
            return resp
        self._install(scenario, int(req.seed))
        resp.success = True
        resp.message = f'loaded {scenario.name}'
        resp.camera_ids = list(self.world.camera_ids)
        resp.num_targets = self.world.num_targets
        self.get_logger().info(resp.message)
        return resp

    def _on_reset(self, req, resp):
        self.world.reset(int(req.seed))
        self.last_cmd_time = [0.0] * self.world.num_cameras
        self.ticks = 0
        self._published_frames = [-1] * self.world.num_cameras
        self._publish()
        resp.success, resp.message = True, f'reset {self.world.scenario.name} with seed {req.seed}'
        return resp

    def _on_step(self, req, resp):
        if not self.lockstep:
            resp.success, resp.message = False, 'not in lock-step mode (call /sim/set_mode first)'
        elif req.steps < 1:
            resp.success, resp.message = False, f'steps: must be >= 1 (got {req.steps})'
        else:
            for _ in range(req.steps):
                self._tick()
            resp.success, resp.message = True, f'advanced {req.steps} x {self.dt:g} s'
        resp.step, resp.sim_time = self.world.step_count, self.world.time
        return resp

    def _on_mode(self, req, resp):
        if req.mode not in (SetSimMode.Request.MODE_REALTIME, SetSimMode.Request.MODE_LOCKSTEP):
            resp.success, resp.message = False, f'mode: {req.mode} is not MODE_REALTIME (0) or MODE_LOCKSTEP (1)'
            return resp
        self.lockstep = req.mode == SetSimMode.Request.MODE_LOCKSTEP
        resp.success, resp.message = True, 'lock-step' if self.lockstep else 'real-time'
        return resp


def main(args=None):
    # Not rclpy.init / rclpy.spin: their signal handling races the main thread at shutdown
    # (ptz_common.ros.spin explains).
    init_for_clean_shutdown(args=args)
    node = None
    try:
        node = SimNode()
        spin_node(node)
    except (ConfigError, ScenarioError) as exc:
        print(f'sim_node: error: {exc}', file=sys.stderr)
        if node is None:
            rclpy.try_shutdown()
            sys.exit(2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
