"""lea_node: one camera's Local Executor Agent on ROS 2.

Subscribes (relative names, so ``__ns:=/cam0`` puts it on camera 0):
  image_raw         sensor_msgs/Image (reliable, or sensor-data QoS: parameter image_qos):
                    features, and the image detectors' input
  sim/detections    ptz_interfaces/DetectionArray (detector_backend sim): the sim's detections
  ptz/state         ptz_interfaces/PtzState: head pose, fovs, limits, mount pose
  /gpa/assignments  ptz_interfaces/AssignmentArray (reliable): this camera's row is its task
Publishes:
  detections        DetectionArray with appearance features and world rays (reliable)
  ptz/cmd           PtzCommand, velocity-with-duration or absolute (reliable)
  lea/status        LeaStatus on every decision and at status_rate
  /diagnostics      diagnostic_msgs/DiagnosticArray at 1 Hz; WARN while the detector's input
                    (sim/detections, or image_raw for onnx/hog) has been silent for
                    input_timeout, which is also logged once per silence (input_watch)

The node declares its parameters (``config.LeaNodeConfig``), converts messages
(``ptz_common.ros``, ``ros.messages``), pairs sim detections with their image, runs the
detector, and keeps the clock. Every decision rule (assignments, standalone mode, settle and
readiness, keep-alive) is ``runtime.LeaRuntime``'s, the same object evaluation runs.

When frames are processed: with the sim backend, as soon as a frame's detections and its image
are both in (from whichever callback completes the pair), oldest frame first, so a frame waits
for nothing but its own two messages. Up to PENDING_FRAMES frames' detections wait for their
images: an image that arrives after the next frame's detections (a reliable repair of a lost
fragment) still finds its frame. A frame whose image will not come (a later image arrived, and
images arrive in order) is skipped; one whose image is late by more than sync_timeout is
processed without it. With an image detector, frames are processed on the 50 Hz tick, which
takes the newest image (a slow detector skips the frames that queued meanwhile). The tick also
re-sends running moves. Images are converted to BGR only when their frame is processed.
"""
from __future__ import annotations

import collections
import math
import dataclasses
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from ptz_common.assignment import AssignmentSet
from ptz_common.detection import DetectionError
from ptz_common.input_rates import InputRates
from ptz_common.ros import MessageError
from ptz_common.ros.assignment import assignment_from_msg
from ptz_common.ros.detection import detections_from_msg, detections_to_msg
from ptz_common.ros.ptz import command_to_msg, stamp_to_sec, state_from_msg
from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from ptz_interfaces.msg import AssignmentArray, DetectionArray, LeaStatus, PtzCommand, PtzState
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Image

from .config import IMAGE_QOS, LeaNodeConfig, make_runtime
from .detector import Frame
from .detectors import make_detector
from .features import FeatureExtractor
from .input_watch import InputWatch
from .perception import annotate
from .policies import make_policy
from .ros.messages import check_image, image_from_msg, status_to_msg

TICK_PERIOD = 0.02    # s, on_tick
# sim backend: frames whose detections may wait for their image (0.3 s at 10 Hz, sync_timeout's
# default); also the depth of the sim/detections subscription, so that a node held up for that
# long loses no frame, and one that falls further behind keeps the newest.
PENDING_FRAMES = 3
ERROR_LOG_PERIOD = 1.0   # s, at most one error line per period on the log


def image_qos(name: str) -> QoSProfile:
    """The image_raw subscription profile of ``image_qos`` (config.IMAGE_QOS says why)."""
    if name == 'sensor_data':
        return qos_profile_sensor_data
    if name == 'reliable':
        # The depth of sensor-data QoS; frames are taken off the queue as they come.
        return QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                          history=HistoryPolicy.KEEP_LAST)
    raise ValueError(f'image_qos {name!r} is not one of {IMAGE_QOS}')


def declare_config(node: Node) -> LeaNodeConfig:
    """Declare every LeaNodeConfig field as a parameter (config/lea_node.yaml documents them)."""
    descriptor = ParameterDescriptor(dynamic_typing=True)
    values = {name: node.declare_parameter(name, default, descriptor).value
              for name, default in LeaNodeConfig.defaults().items()}
    return LeaNodeConfig.from_values(values)


class LeaNode(Node):
    """One camera's LEA. ``node_options`` go to rclpy's Node (``namespace``, ``cli_args``,
    ``parameter_overrides``, ``context``, ...), so that ``lea_pool`` can run several cameras'
    LEAs, each in its namespace with its own parameters, in one process. ``tick_timer=False``
    leaves ``on_tick`` to the caller (lea_pool ticks all its LEAs from one timer)."""

    def __init__(self, node_name: str = 'lea_node', tick_timer: bool = True, **node_options):
        super().__init__(node_name, **node_options)
        self.cfg = cfg = declare_config(self)
        self.camera_id = cfg.camera_id or self.get_namespace().strip('/').split('/')[-1] or 'cam0'
        space = cfg.action_space()
        self.policy = make_policy(cfg.policy, space, cfg.policy_weights, cfg.rule_zoom_time)
        self.runtime = make_runtime(cfg, self.camera_id, self.policy, space, time.monotonic())
        self.detector = make_detector(cfg.detector_config())
        self.features = FeatureExtractor(cfg.feature_config())

        self.images = collections.deque(maxlen=8)   # (stamp, Image message, header), unconverted
        # sim backend: (received monotonic time, DetectionArray) waiting for its image, oldest first
        self.pending_sim = collections.deque(maxlen=PENDING_FRAMES)
        self.last_image_processed = float('-inf')
        self.frames = 0
        self.errors = 0
        self.last_error = ''
        self.last_error_logged = -math.inf
        self.last_frame_wall = None

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        sensor = qos_profile_sensor_data
        watched, hint = cfg.detector_input()
        # Input rates and silent inputs for /diagnostics; the planner's topic is not expected
        # (a standalone LEA never hears it) but listed once heard.
        self.rates = InputRates(expected=('ptz/state', watched), stale_after=cfg.input_timeout)
        counted = self._counted
        inputs = {'image_raw': self.create_subscription(Image, 'image_raw', counted('image_raw', self.on_image),
                                                        image_qos(cfg.image_qos))}
        self.create_subscription(PtzState, 'ptz/state', counted('ptz/state', self.on_state), sensor)
        self.create_subscription(AssignmentArray, '/gpa/assignments',
                                 counted('/gpa/assignments', self.on_assignments), reliable)
        if cfg.detector_backend == 'sim':
            # Best effort (sensor data): sim_node's writer keeps 100 samples for its reliable
            # readers, and a reliable reader here waited for the repair of a lost sample, in
            # order, up to ~3 s (its heartbeat period), with the frames behind it.
            pending = QoSProfile(depth=PENDING_FRAMES, reliability=ReliabilityPolicy.BEST_EFFORT,
                                 history=HistoryPolicy.KEEP_LAST)
            inputs['sim/detections'] = self.create_subscription(
                DetectionArray, 'sim/detections', counted('sim/detections', self.on_sim_detections), pending)
        self.input_watch = InputWatch(inputs[watched].topic_name, cfg.input_timeout,
                                      time.monotonic(), hint)
        self.pub_dets = self.create_publisher(DetectionArray, 'detections', reliable)
        self.pub_cmd = self.create_publisher(PtzCommand, 'ptz/cmd', reliable)
        self.pub_status = self.create_publisher(LeaStatus, 'lea/status', reliable)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        if tick_timer:
            self.create_timer(TICK_PERIOD, self.on_tick)
        self.create_timer(1.0 / cfg.status_rate, self.publish_status)
        self.create_timer(1.0, self.publish_diagnostics)
        self.get_logger().info(
            f'lea_node for {self.camera_id}: detector {cfg.detector_backend}, policy '
            f'{self.policy.name}, done at {cfg.success_threshold}, {cfg.max_steps} steps per task')

    # ---- inputs ------------------------------------------------------------------------
    def _error(self, text: str) -> None:
        """Count one refused input or failure; log it unless it repeats the last one, and at
        most one line per ERROR_LOG_PERIOD: a flood of bad messages must not flood the log too
        (the count and the last text are on /diagnostics)."""
        self.errors += 1
        now = time.monotonic()
        if text != self.last_error and now - self.last_error_logged >= ERROR_LOG_PERIOD:
            self.get_logger().error(text + (f' ({self.errors} errors so far)' if self.errors > 1 else ''))
            self.last_error_logged = now
        self.last_error = text

    def _counted(self, name: str, callback):
        def on_message(msg):
            self.rates.heard(name, time.monotonic())
            callback(msg)
        return on_message

    def on_state(self, msg: PtzState) -> None:
        if msg.camera_id and msg.camera_id != self.camera_id:
            # a remap gone wrong: aiming with another camera's head moves this one blindly
            self._error(f'ignoring ptz/state of camera_id {msg.camera_id[:40]!r}: this LEA is '
                        f'{self.camera_id!r}')
            return
        try:
            self.runtime.on_state(state_from_msg(msg))
        except ValueError as exc:   # MessageError, or a state that cannot be aimed with
            self._error(f'ignoring ptz/state: {exc}')

    def on_image(self, msg: Image) -> None:
        try:
            check_image(msg)
        except MessageError as exc:
            self._error(f'ignoring image_raw: {exc}')
            return
        self.images.append((stamp_to_sec(msg.header.stamp), msg, msg.header))
        if self.cfg.detector_backend != 'sim':
            self._input_heard()
        elif self.pending_sim:
            self._process_frames()    # this image may complete a pending frame

    def on_sim_detections(self, msg: DetectionArray) -> None:
        self._input_heard()
        self.pending_sim.append((time.monotonic(), msg))
        self._process_frames()        # its image may be in already

    def _input_heard(self) -> None:
        back = self.input_watch.heard(time.monotonic())
        if back:
            self.get_logger().info(back)

    def on_assignments(self, msg: AssignmentArray) -> None:
        now = time.monotonic()
        # Only this camera's rows are converted: a bad row for another camera must not cost
        # this LEA its task.
        mine = [a for a in msg.assignments if a.camera_id == self.camera_id]
        try:
            decision = AssignmentSet(decision_step=int(msg.decision_step),
                                     target_ids=tuple(int(t) for t in msg.target_ids),
                                     assignments=tuple(assignment_from_msg(a) for a in mine),
                                     stamp=stamp_to_sec(msg.header.stamp))
        except MessageError as exc:
            self.runtime.heard_planner(now)   # a planner that sends a bad row is still there
            self._error(f'ignoring assignment: {exc}')
            return
        self.runtime.on_assignments(decision, now)
        self._log_events()

    # ---- frames ------------------------------------------------------------------------
    def _image_at(self, stamp: float, tol: float = 1e-3):
        """The image message stamped ``stamp`` (within ``tol`` s), or None."""
        best = None
        for s, msg, _ in self.images:
            if abs(s - stamp) <= tol and (best is None or abs(s - stamp) < abs(best[0] - stamp)):
                best = (s, msg)
        return None if best is None else best[1]

    def on_tick(self) -> None:
        now = time.monotonic()
        blind = self.input_watch.check(now)
        if blind:
            self.get_logger().warning(blind)
        self._send(self.runtime.tick(now))
        self._process_frames()

    def _process_frames(self) -> None:
        """Every frame that is complete now, in order."""
        while True:
            try:
                frame = self._next_frame()
            except (DetectionError, MessageError) as exc:   # DetectorError is a DetectionError
                self._error(f'detector: {exc}')
                continue          # that frame is gone; later ones may be fine
            if frame is None:
                return
            self.on_frame(*frame)

    def _next_frame(self):
        """(stamp, detections, image, header, width, height) of a new frame, or None."""
        if self.cfg.detector_backend == 'sim':
            while self.pending_sim:
                recv, msg = self.pending_sim[0]
                stamp = stamp_to_sec(msg.header.stamp)
                image_msg = self._image_at(stamp)
                if image_msg is not None or time.monotonic() - recv > self.cfg.sync_timeout:
                    break
                if self.images and self.images[-1][0] > stamp + 1e-3:
                    self.pending_sim.popleft()   # a later image came first: its own is lost
                    continue
                return None   # its image may still be on the way
            else:
                return None
            self.pending_sim.popleft()
            img = None if image_msg is None else image_from_msg(image_msg)
            dets = self.detector.detect(Frame(width=msg.image_width, height=msg.image_height,
                                              sim_detections=detections_from_msg(msg), image=img,
                                              stamp=stamp))
            return stamp, dets, img, msg.header, msg.image_width, msg.image_height
        if not self.images or self.images[-1][0] <= self.last_image_processed:
            return None
        stamp, image_msg, header = self.images[-1]
        self.last_image_processed = stamp
        img = image_from_msg(image_msg)
        h, w = img.shape[:2]
        dets = self.detector.detect(Frame(width=w, height=h, image=img, stamp=stamp))
        return stamp, dets, img, header, w, h

    def on_frame(self, stamp, dets, img, header, width, height) -> None:
        head = self.runtime.head
        if head is None:
            return  # no pose yet: rays, commands and limits are unknown
        self.frames += 1
        self.last_frame_wall = time.monotonic()
        dets = annotate(head, dets, img, self.features)
        header.frame_id = header.frame_id or f'{self.camera_id}_optical_frame'
        self.pub_dets.publish(detections_to_msg(dets, self.camera_id, width, height, header))
        result = self.runtime.on_frame(stamp, dets, time.monotonic())
        self._send(result.commands)
        self._log_events()
        if result.report:
            self.publish_status()

    # ---- outputs -----------------------------------------------------------------------
    def _send(self, commands) -> None:
        for cmd in commands:
            stamped = dataclasses.replace(cmd, stamp=self.get_clock().now().nanoseconds * 1e-9)
            self.pub_cmd.publish(command_to_msg(stamped))

    def _log_events(self) -> None:
        for level, text in self.runtime.take_events():
            if level == 'error':
                self._error(text)
            else:
                self.get_logger().info(text)

    def publish_status(self) -> None:
        msg = status_to_msg(self.runtime.status(), self.camera_id)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_status.publish(msg)

    def publish_diagnostics(self) -> None:
        arr = DiagnosticArray(status=[self.diagnostic_status(time.monotonic())])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(arr)

    def diagnostic_status(self, now: float) -> DiagnosticStatus:
        rt = self.runtime
        st = DiagnosticStatus(name=f'{self.get_name()}: {self.camera_id}',
                              hardware_id=self.camera_id)
        problems = []
        # A blind detector first: it explains the missing frames, and says where to look.
        if self.input_watch.silent_for(now) is not None:
            problems.append(self.input_watch.describe(now))
        if rt.head_waiting:   # the driver has no pose to give: its own words
            problems.append(f'head not ready: {rt.head_waiting}')
        elif rt.head is None:
            problems.append('no ptz/state received')
        elif not problems and (self.last_frame_wall is None or now - self.last_frame_wall > 2.0):
            problems.append('no detection frames for 2 s')
        if self.last_error and self.errors:
            problems.append(f'last error: {self.last_error}')
        st.level = DiagnosticStatus.WARN if problems else DiagnosticStatus.OK
        st.message = '; '.join([f'{rt.lea.state.name.lower()} ({rt.mode})', *problems])
        s = rt.status()
        st.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('state', s.state.name), ('mode', rt.mode), ('detector', self.cfg.detector_backend),
            ('input', self.input_watch.topic), ('input_messages', self.input_watch.messages),
            ('policy', self.policy.name), ('target', s.target_id), ('confidence', f'{s.confidence:.3f}'),
            ('steps', s.steps), ('frames', self.frames), ('errors', self.errors),
            *self.rates.values(now))]
        return st


def main(args=None) -> None:
    # Not rclpy.init / rclpy.spin: their signal handling races the main thread at shutdown
    # (ptz_common.ros.spin explains).
    init_for_clean_shutdown(args=args)
    node = None
    try:
        node = LeaNode()
        spin_node(node)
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
