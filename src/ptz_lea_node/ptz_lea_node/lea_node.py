"""lea_node: one camera's Local Executor Agent on ROS 2.

Subscribes (relative names, so ``__ns:=/cam0`` puts it on camera 0):
  image_raw         sensor_msgs/Image (sensor-data QoS): features, and the image detectors' input
  sim/detections    ptz_interfaces/DetectionArray (detector_backend sim): the sim's detections
  ptz/state         ptz_interfaces/PtzState: head pose, fovs, limits, mount pose
  /gpa/assignments  ptz_interfaces/AssignmentArray (reliable): this camera's row is its task
Publishes:
  detections        DetectionArray with appearance features and world rays (reliable)
  ptz/cmd           PtzCommand, velocity-with-duration or absolute (reliable)
  lea/status        LeaStatus on every decision and at status_rate
  /diagnostics      diagnostic_msgs/DiagnosticArray at 1 Hz

The node only converts messages and keeps time; ``LocalExecutor`` decides. A decision is taken
on a frame whose stamp is after the previous command's end (duration + settle_time for velocity
commands, the head reporting still for absolute ones), so the policy sees the same kind of
settled frame it was trained on. With no AssignmentArray heard for standalone_timeout seconds
it enhances the lowest-confidence target in view by itself (``standalone``).
"""
from __future__ import annotations

import collections
import dataclasses
import math
import time
from dataclasses import MISSING, dataclass, field, fields

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rcl_interfaces.msg import ParameterDescriptor
from ptz_interfaces.msg import AssignmentArray, DetectionArray, LeaStatus, PtzCommand, PtzState
from sensor_msgs.msg import Image

from . import msg_convert as mc
from .action import ActionConfig, ActionSpace
from .comparator import ComparatorConfig
from .detection import DetectorError
from .detector import BACKENDS, DetectorConfig, Frame, make_detector
from .executor import MODE_ABSOLUTE, MODE_VELOCITY, ExecutorConfig, HeadRequest, LocalExecutor
from .features import FeatureConfig, FeatureExtractor
from .policy import HeadModel, NoopPolicy, RulePolicy
from .standalone import StandaloneConfig, StandalonePicker
from .task import TERMINAL, TaskConfig, TaskState
from .view_geometry import annotate_rays

POLICIES = ('trained', 'rule', 'noop')


@dataclass(frozen=True)
class LeaNodeConfig:
    camera_id: str = ''                # '' = the namespace's last element (e.g. cam0)
    detector_backend: str = 'sim'      # sim | onnx | hog
    score_threshold: float = 0.25      # detections below this are dropped
    onnx_weights: str = ''             # .onnx file (onnx backend)
    onnx_format: str = 'yolov8'        # yolov8 | yolox | yolox_raw
    onnx_input_size: list = field(default_factory=lambda: [640, 640])  # [height, width]
    nms_iou: float = 0.45              # onnx NMS IoU
    hog_hit_threshold: float = 0.0     # hog SVM margin
    policy: str = 'trained'            # trained | rule | noop
    policy_weights: str = ''           # '' = the weights shipped in the package
    durations: list = field(default_factory=lambda: [0.2, 0.5, 1.0, 2.0])  # s, action grid
    done_confidence: float = 0.9       # task DONE at this confidence (the paper's VERA threshold)
    max_steps: int = 40                # actions per task before FAILED
    search_steps: int = 8              # search moves before LOST
    lost_after: int = 3                # missed frames while enhancing before searching again
    position_gate: float = 0.06        # rad, acquisition gate around the assigned bearing
    appearance_weight: float = 0.6     # comparator: appearance vs position
    min_appearance: float = 0.35       # comparator: cosine to the assigned feature below this rejects
    feature_dim: int = 128             # appearance feature length (0 = native)
    settle_time: float = 0.2           # s after a velocity command's end before deciding again
    keepalive_period: float = 0.15     # s between re-sends of a running velocity move (the
                                       # receivers' deadman stops it after 0.5 s of silence); 0 = off
    slew_timeout: float = 45.0         # s an absolute move may take
    sync_timeout: float = 0.3          # s to wait for the image of a sim detection frame
    standalone: bool = True            # enhance by itself when no GPA is heard
    standalone_timeout: float = 5.0    # s without assignments before standalone mode
    standalone_hold: float = 2.0       # s to keep an enhanced view in standalone mode
    status_rate: float = 2.0           # Hz of LeaStatus heartbeats
    rule_zoom_time: float = 3.5        # s, zoom_min -> zoom_max (rule policy's head model)


def _coerce(name: str, value, default):
    """The parameter value in the default's type; ints are fine where floats are expected."""
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, str):
        ok = isinstance(value, str)
    else:  # lists of numbers
        try:
            items = list(value)
        except TypeError:
            items = None
        ok = items is not None and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                       for v in items)
        if ok:
            kind = type(default[0]) if default else float
            ok = kind is float or all(isinstance(v, int) for v in items)
            value = [kind(v) for v in items]
    if not ok:
        raise ValueError(f'parameter {name}: expected {type(default).__name__} like {default!r}, '
                         f'got {value!r}')
    return value


def declare_config(node: Node) -> LeaNodeConfig:
    """Declare every LeaNodeConfig field as a parameter (config/lea_node.yaml documents them)."""
    values = {}
    for f in fields(LeaNodeConfig):
        default = f.default_factory() if f.default is MISSING else f.default
        value = node.declare_parameter(
            f.name, default, ParameterDescriptor(dynamic_typing=True)).value
        values[f.name] = _coerce(f.name, value, default)
    cfg = LeaNodeConfig(**values)
    problems = []
    if cfg.detector_backend not in BACKENDS:
        problems.append(f'detector_backend {cfg.detector_backend!r} is not one of {BACKENDS}')
    if cfg.policy not in POLICIES:
        problems.append(f'policy {cfg.policy!r} is not one of {POLICIES}')
    if len(cfg.onnx_input_size) != 2:
        problems.append(f'onnx_input_size must be [height, width], got {list(cfg.onnx_input_size)}')
    for name in ('settle_time', 'sync_timeout', 'standalone_hold', 'keepalive_period'):
        if getattr(cfg, name) < 0:
            problems.append(f'{name} must be >= 0, got {getattr(cfg, name)}')
    for name in ('slew_timeout', 'standalone_timeout', 'status_rate'):
        if not getattr(cfg, name) > 0:
            problems.append(f'{name} must be > 0, got {getattr(cfg, name)}')
    if problems:
        raise ValueError('lea_node parameters: ' + '; '.join(problems))
    return cfg


def stamp_seconds(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


class LeaNode(Node):
    def __init__(self):
        super().__init__('lea_node')
        self.cfg = cfg = declare_config(self)
        self.camera_id = cfg.camera_id or self.get_namespace().strip('/').split('/')[-1] or 'cam0'
        self.space = ActionSpace(ActionConfig(durations=tuple(float(d) for d in cfg.durations)))
        self.policy = self._make_policy()
        self.executor_cfg = ExecutorConfig(
            task=TaskConfig(done_confidence=cfg.done_confidence, max_steps=cfg.max_steps,
                            search_steps=cfg.search_steps, lost_after=cfg.lost_after),
            comparator=ComparatorConfig(position_gate=cfg.position_gate,
                                        appearance_weight=cfg.appearance_weight,
                                        min_appearance=cfg.min_appearance))
        self.lea = LocalExecutor(self.policy, self.space, self.executor_cfg)
        self.detector = make_detector(DetectorConfig(
            backend=cfg.detector_backend, score_threshold=cfg.score_threshold,
            onnx_weights=cfg.onnx_weights, onnx_format=cfg.onnx_format,
            onnx_input_size=tuple(int(v) for v in cfg.onnx_input_size), nms_iou=cfg.nms_iou,
            hog_hit_threshold=cfg.hog_hit_threshold))
        self.features = FeatureExtractor(FeatureConfig(dim=cfg.feature_dim))
        self.standalone = StandalonePicker(StandaloneConfig(
            timeout=cfg.standalone_timeout, hold=cfg.standalone_hold,
            done_confidence=cfg.done_confidence))

        self.head = None                  # latest HeadView
        self.head_stamp = -math.inf
        self.images = collections.deque(maxlen=8)   # (stamp, BGR image)
        self.pending_sim = None           # (received monotonic time, DetectionArray)
        self.last_image_processed = -math.inf
        self.last_dets = []
        self.wait = None                  # what the previous command waits for
        self.keepalive = None             # (velocity request, monotonic send time, last re-send)
        self.assignment = None            # (TaskSpec | None, decision_step) not yet applied
        self.current_step = None          # decision_step of the task being run
        self.last_assignment_time = None  # monotonic
        self.started = time.monotonic()
        self.mode = 'gpa'
        self.home = None                  # standalone home request
        self.terminal_since = None
        self.frames = 0
        self.errors = 0
        self.last_error = ''
        self.last_frame_wall = None

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        sensor = qos_profile_sensor_data
        self.create_subscription(Image, 'image_raw', self.on_image, sensor)
        self.create_subscription(PtzState, 'ptz/state', self.on_state, sensor)
        self.create_subscription(AssignmentArray, '/gpa/assignments', self.on_assignments, reliable)
        if cfg.detector_backend == 'sim':
            self.create_subscription(DetectionArray, 'sim/detections', self.on_sim_detections, sensor)
        self.pub_dets = self.create_publisher(DetectionArray, 'detections', reliable)
        self.pub_cmd = self.create_publisher(PtzCommand, 'ptz/cmd', reliable)
        self.pub_status = self.create_publisher(LeaStatus, 'lea/status', reliable)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(0.02, self.on_tick)
        self.create_timer(1.0 / cfg.status_rate, self.publish_status)
        self.create_timer(1.0, self.publish_diagnostics)
        self.get_logger().info(
            f'lea_node for {self.camera_id}: detector {cfg.detector_backend}, policy '
            f'{self.policy.name}, done at {cfg.done_confidence}, {cfg.max_steps} steps per task')

    def _make_policy(self):
        cfg = self.cfg
        if cfg.policy == 'rule':
            return RulePolicy(self.space, HeadModel(zoom_time=cfg.rule_zoom_time))
        if cfg.policy == 'noop':
            return NoopPolicy()
        from .qnet import DEFAULT_WEIGHTS, QPolicy
        return QPolicy.from_file(cfg.policy_weights or DEFAULT_WEIGHTS, self.space)

    # ---- inputs ------------------------------------------------------------------------
    def _error(self, text: str) -> None:
        self.errors += 1
        if text != self.last_error:
            self.get_logger().error(text)
        self.last_error = text

    def on_state(self, msg: PtzState) -> None:
        try:
            self.head = mc.head_from_msg(msg)
        except mc.MessageError as exc:
            self._error(f'ignoring ptz/state: {exc}')
            return
        self.head_stamp = stamp_seconds(msg.header)

    def on_image(self, msg: Image) -> None:
        try:
            img = mc.image_from_msg(msg)
        except mc.MessageError as exc:
            self._error(f'ignoring image_raw: {exc}')
            return
        self.images.append((stamp_seconds(msg.header), img, msg.header))

    def on_sim_detections(self, msg: DetectionArray) -> None:
        self.pending_sim = (time.monotonic(), msg)

    def on_assignments(self, msg: AssignmentArray) -> None:
        self.last_assignment_time = time.monotonic()
        rows = [a for a in msg.assignments if a.camera_id == self.camera_id]
        if len(rows) > 1:
            self._error(f'/gpa/assignments step {msg.decision_step} has {len(rows)} rows for '
                        f'{self.camera_id}; using the first')
        try:
            spec = mc.spec_from_assignment(rows[0], msg.decision_step, self.head) if rows else None
        except mc.MessageError as exc:
            self._error(f'ignoring assignment: {exc}')
            return
        if self.mode == 'standalone':
            self.get_logger().info('GPA heard: leaving standalone mode')
            self.mode = 'gpa'
            self.current_step = None
        self.assignment = (spec, int(msg.decision_step))

    # ---- frames ------------------------------------------------------------------------
    def _image_at(self, stamp: float, tol: float = 1e-3):
        best = None
        for s, img, _ in self.images:
            if abs(s - stamp) <= tol and (best is None or abs(s - stamp) < abs(best[0] - stamp)):
                best = (s, img)
        return None if best is None else best[1]

    def on_tick(self) -> None:
        self._keep_alive()
        frame = None
        try:
            if self.cfg.detector_backend == 'sim':
                if self.pending_sim is not None:
                    recv, msg = self.pending_sim
                    stamp = stamp_seconds(msg.header)
                    img = self._image_at(stamp)
                    if img is not None or time.monotonic() - recv > self.cfg.sync_timeout:
                        self.pending_sim = None
                        dets = self.detector.detect(Frame(
                            width=msg.image_width, height=msg.image_height,
                            sim_detections=mc.detections_from_msg(msg), image=img, stamp=stamp))
                        frame = (stamp, dets, img, msg.header, msg.image_width, msg.image_height)
            elif self.images and self.images[-1][0] > self.last_image_processed:
                stamp, img, header = self.images[-1]
                self.last_image_processed = stamp
                h, w = img.shape[:2]
                dets = self.detector.detect(Frame(width=w, height=h, image=img, stamp=stamp))
                frame = (stamp, dets, img, header, w, h)
        except (DetectorError, mc.MessageError) as exc:
            self._error(f'detector: {exc}')
            return
        if frame is not None:
            self.on_frame(*frame)

    def on_frame(self, stamp, dets, img, header, width, height) -> None:
        if self.head is None:
            return  # no pose yet: rays, commands and limits are unknown
        self.frames += 1
        self.last_frame_wall = time.monotonic()
        dets = annotate_rays(self.head, dets)
        if img is not None:
            dets = self.features.annotate(img, dets)
        self.last_dets = dets
        header.frame_id = header.frame_id or f'{self.camera_id}_optical_frame'
        self.pub_dets.publish(mc.detections_to_msg(dets, self.camera_id, width, height, header))
        self._apply_assignment(dets)
        self._standalone(dets, stamp)
        if not self._ready(stamp):
            return
        before = self.lea.state
        cmd, status = self.lea.step(dets, self.head)
        if cmd is not None:
            self._send(cmd, stamp)
        if status.state != before:
            self.get_logger().info(
                f'target {status.target_id}: {before.name} -> {status.state.name} after '
                f'{status.steps} steps, confidence {status.confidence:.3f} '
                f'(start {status.start_confidence:.3f}): {status.message}')
        self.publish_status()

    def _apply_assignment(self, dets) -> None:
        if self.assignment is None:
            return
        spec, step = self.assignment
        self.assignment = None
        cur = self.lea.spec
        if spec is None:
            if cur is not None:
                self.get_logger().info(f'assignment step {step}: no target, going idle')
                self.lea.assign(None, dets, self.head)
                self._stop()
            return
        same = cur is not None and cur.target_id == spec.target_id
        if same and (spec.locked or self.lea.state not in TERMINAL or step == self.current_step):
            return  # the GPA repeats the running task (paper figure 4: it keeps its target)
        self.current_step = step
        self.wait = None
        st = self.lea.assign(spec, dets, self.head)
        self.get_logger().info(f'assignment step {step}: target {spec.target_id} -> {st.state.name}')
        self.publish_status()

    def _standalone(self, dets, stamp) -> None:
        cfg = self.cfg
        if not cfg.standalone:
            return
        now = time.monotonic()
        heard = self.last_assignment_time
        if self.mode == 'gpa':
            if (now - (heard if heard is not None else self.started)) < cfg.standalone_timeout:
                return
            self.mode = 'standalone'
            h = self.head
            self.home = HeadRequest(mode=MODE_ABSOLUTE, pan=h.pan, tilt=h.tilt, zoom=h.zoom_limits[0])
            self.get_logger().info(f'no assignment for {cfg.standalone_timeout} s: standalone mode')
        state = self.lea.state
        if state in TERMINAL:
            if self.terminal_since is None:
                self.terminal_since = now
                # Remembered as first seen from the home view, which is where it is seen again.
                spec, q = self.lea.spec, self.lea.query
                if spec is not None and spec.has_bearing:
                    self.standalone.remember(spec.bearing, spec.elevation, spec.feature)
                elif q is not None:
                    self.standalone.remember(q.bearing, q.elevation, q.feature)
            if now - self.terminal_since >= cfg.standalone_hold and self._ready(stamp):
                self.lea.assign(None, dets, self.head)
                self.terminal_since = None
                self._send(self.home, stamp)   # back to the wide home view
            return
        self.terminal_since = None
        if state == TaskState.IDLE and self._ready(stamp):
            det = self.standalone.pick(dets)
            if det is not None:
                st = self.lea.assign(self.standalone.spec_for(det), dets, self.head)
                self.get_logger().info(f'standalone: enhancing the {det.class_name} at confidence '
                                       f'{det.confidence:.2f} -> {st.state.name}')

    # ---- commands ----------------------------------------------------------------------
    def _publish_cmd(self, req: HeadRequest) -> None:
        msg = mc.request_to_msg(req)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_cmd.publish(msg)

    def _send(self, req: HeadRequest, frame_stamp: float) -> None:
        self._publish_cmd(req)
        self.keepalive = None
        if req.mode == MODE_VELOCITY:
            self.wait = ('velocity', frame_stamp + req.duration + self.cfg.settle_time)
            moving = any((req.pan_rate, req.tilt_rate, req.zoom_rate))
            if moving and self.cfg.keepalive_period > 0:
                now = time.monotonic()
                self.keepalive = (req, now, now)
        else:
            self.wait = ('absolute', frame_stamp)

    def _keep_alive(self) -> None:
        """Re-send a running velocity move with its remaining duration (PtzCommand's deadman
        convention), so that a move longer than the receivers' command_timeout is not cut."""
        if self.keepalive is None:
            return
        req, sent, last = self.keepalive
        now = time.monotonic()
        if now - last < self.cfg.keepalive_period:
            return
        remaining = req.duration - (now - sent)
        if remaining < 0.05:
            self.keepalive = None
            return
        self._publish_cmd(dataclasses.replace(req, duration=remaining))
        self.keepalive = (req, sent, now)

    def _stop(self) -> None:
        self.keepalive = None
        self.pub_cmd.publish(PtzCommand(mode=PtzCommand.MODE_STOP))
        self.wait = None

    def _ready(self, stamp: float) -> bool:
        """Has the previous command finished, as seen in frame ``stamp`` and the head state?"""
        if self.wait is None:
            return True
        kind, t = self.wait
        if kind == 'velocity':
            ok = stamp >= t and self.head_stamp >= t and not self.head.moving
        else:
            # Still, in a state and a frame taken after the move had time to start.
            started = t + self.cfg.settle_time
            ok = (self.head_stamp >= started and not self.head.moving and stamp >= self.head_stamp
                  ) or stamp >= t + self.cfg.slew_timeout
        if ok:
            self.wait = None
        return ok

    # ---- outputs -----------------------------------------------------------------------
    def publish_status(self) -> None:
        msg = mc.status_to_msg(self.lea.status(), self.camera_id)
        msg.header.stamp = self.get_clock().now().to_msg()
        if self.mode == 'standalone':
            msg.message = '[standalone] ' + msg.message
        self.pub_status.publish(msg)

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        st = DiagnosticStatus(name=f'{self.get_name()}: {self.camera_id}',
                              hardware_id=self.camera_id)
        level, text = DiagnosticStatus.OK, f'{self.lea.state.name.lower()} ({self.mode})'
        if self.head is None:
            level, text = DiagnosticStatus.WARN, 'no ptz/state received'
        elif self.last_frame_wall is None or now - self.last_frame_wall > 2.0:
            level, text = DiagnosticStatus.WARN, 'no detection frames for 2 s'
        if self.last_error and self.errors:
            level = max(level, DiagnosticStatus.WARN)
            text += f'; last error: {self.last_error}'
        st.level, st.message = level, text
        s = self.lea.status()
        st.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('state', s.state.name), ('mode', self.mode), ('detector', self.cfg.detector_backend),
            ('policy', self.policy.name), ('target', s.target_id), ('confidence', f'{s.confidence:.3f}'),
            ('steps', s.steps), ('frames', self.frames), ('errors', self.errors))]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(arr)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = LeaNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError) as exc:
        # Bad parameters or weights: one clear line, no traceback.
        print(f'lea_node: error: {exc}', flush=True)
        raise SystemExit(2)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
