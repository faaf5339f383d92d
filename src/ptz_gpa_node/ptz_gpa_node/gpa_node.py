"""gpa_node: the Global Planner Agent on ROS 2 (DESIGN.md sections 3 and 6).

Subscribes, for every camera N of the ``camera_ids`` parameter:
  /camN/ptz/state    ptz_interfaces/PtzState (sensor-data QoS): head pose, limits, mount pose
  /camN/detections   ptz_interfaces/DetectionArray (reliable): boxes, rays, foot points, features
  /camN/lea/status   ptz_interfaces/LeaStatus (reliable): what the camera's LEA does
Publishes:
  /gpa/assignments   ptz_interfaces/AssignmentArray (reliable, transient local): a task per
                     camera at each decision, re-sent every republish_period
  /gpa/targets       ptz_interfaces/GlobalTargetArray (reliable): the fused targets of each
                     decision, with their observing and assigned cameras
  /diagnostics       diagnostic_msgs/DiagnosticArray at 1 Hz: WARN after bad input or while a
                     camera is stale, with the bad-input counts per kind
Serves:
  ~/clear_targets    std_srvs/Trigger: the scene changed wholesale (a simulator reset, an
                     operator starting over): forget every target (ids count on) and decide
                     afresh once every live camera sent a newer frame

With ``state_file`` set, every decision is checkpointed there and a restarted node resumes from
it (``resume``), so the targets keep their ids across a restart.

The node converts messages (``ptz_common.ros``, ``ros.convert``) and keeps the clock; every rule
(bad input, staleness, when to decide, re-sending) is ``node_runtime.GpaRuntime``'s, and the
decision itself is ``planner.GpaPlanner``'s, the planner the DQN trains.
"""
from __future__ import annotations

import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from ptz_common.input_rates import InputRates
from ptz_common.ros import MessageError
from ptz_common.ros.assignment import assignments_to_msg
from ptz_common.ros.ptz import stamp_to_sec, state_from_msg
from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from ptz_interfaces.msg import AssignmentArray, DetectionArray, GlobalTargetArray, LeaStatus, PtzState
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from std_srvs.srv import Trigger

from . import resume
from .node_config import GpaNodeConfig, load_node_planner
from .node_runtime import BAD_KINDS, GpaRuntime
from .ros.convert import global_targets_to_msg, lea_report_from_msg, planner_detections_from_msg


def declare_config(node: Node) -> GpaNodeConfig:
    """Declare every GpaNodeConfig field as a parameter (config/gpa.yaml documents them)."""
    descriptor = ParameterDescriptor(dynamic_typing=True)
    values = {}
    for name, default in GpaNodeConfig.defaults().items():
        value = node.declare_parameter(name, default, descriptor).value
        # rclpy cannot type an empty list (camera_ids:=[]) and leaves the parameter unset.
        values[name] = [] if value is None and isinstance(default, list) else value
    return GpaNodeConfig.from_values(values)


class GpaNode(Node):
    def __init__(self, **node_options):
        # node_options (context, parameter_overrides, ...) go to rclpy's Node: tests build the
        # node in-process with them.
        super().__init__('gpa_node', **node_options)
        self.cfg = cfg = declare_config(self)
        planner = load_node_planner(cfg)
        self.runtime = GpaRuntime(cfg, planner, self.now())
        self.decisions = 0
        self.last_targets = 0
        self.resumed = self._resume()
        self.save_error = ''
        self.rates = InputRates(expected=[f'{c}/{t}' for c in cfg.camera_ids
                                          for t in ('ptz/state', 'detections', 'lea/status')],
                                stale_after=cfg.stale_timeout)

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # Transient local: a late-joining recorder or viewer gets the decisions so far. The
        # depth is what keeps reliable delivery reliable: with a history of 1, a decision that
        # a starved reader had not yet acknowledged when the next one went out was dropped for
        # it (a bag recorded on a loaded CI machine lacked one and scored differently).
        # Volatile readers (the LEAs) get no history and are unaffected.
        latched = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for cid in cfg.camera_ids:
            self.create_subscription(PtzState, f'/{cid}/ptz/state',
                                     lambda m, c=cid: self.on_state(c, m), qos_profile_sensor_data)
            self.create_subscription(DetectionArray, f'/{cid}/detections',
                                     lambda m, c=cid: self.on_detections(c, m), reliable)
            self.create_subscription(LeaStatus, f'/{cid}/lea/status',
                                     lambda m, c=cid: self.on_lea(c, m), reliable)
        self.pub_assign = self.create_publisher(AssignmentArray, '/gpa/assignments', latched)
        self.pub_targets = self.create_publisher(GlobalTargetArray, '/gpa/targets', reliable)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_service(Trigger, '~/clear_targets', self.on_clear_targets)
        self.create_timer(1.0 / cfg.check_rate, self.on_tick)
        self.create_timer(1.0, self.publish_diagnostics)
        self.get_logger().info(
            f'gpa_node for {list(cfg.camera_ids)}: weights {cfg.weights_path}, deciding when '
            f'{cfg.decide_on_finished} working LEA(s) finished, at the latest every '
            f'{cfg.max_decision_period} s')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # ---- restart (resume.py) -------------------------------------------------------------
    def _resume(self) -> str:
        if not self.cfg.state_file:
            return 'off'
        path = Path(self.cfg.state_file).expanduser()
        got = resume.load(path, self.runtime, self.now(), self.cfg.resume_max_age)
        if isinstance(got, str):
            if got.startswith('no checkpoint'):      # the first start: nothing to say more
                self.get_logger().info(f'not resumed: {got}; starting fresh')
            else:
                self.get_logger().warning(f'not resumed: {got}; starting fresh')
            return f'no: {got}'
        self.get_logger().info(f'resumed from {path}: {got.describe()}')
        return f'step {got.step}, {len(got.track_ids)} targets, {got.age:.1f} s old'

    def _checkpoint(self) -> None:
        try:
            resume.save(Path(self.cfg.state_file).expanduser(), self.runtime, self.now())
            self.save_error = ''
        except OSError as exc:
            if not self.save_error:    # once per run of failures, not at every decision
                self.get_logger().error(f'cannot write state_file: {exc}')
            self.save_error = str(exc)

    # ---- inputs ------------------------------------------------------------------------
    def on_state(self, camera: str, msg: PtzState) -> None:
        self.rates.heard(f'{camera}/ptz/state', time.monotonic())
        now = self.now()
        try:
            head = state_from_msg(msg)
        except (MessageError, ValueError) as exc:
            self.runtime.reject('invalid_value', f'{camera} PtzState: {exc}', now)
        else:
            self.runtime.on_state(camera, head, now)
        self._log_events()

    def on_detections(self, camera: str, msg: DetectionArray) -> None:
        self.rates.heard(f'{camera}/detections', time.monotonic())
        now = self.now()
        dets, errors = planner_detections_from_msg(msg)
        self.runtime.on_detections(camera, msg.camera_id, stamp_to_sec(msg.header.stamp), dets,
                                   errors, now)
        self._log_events()

    def on_lea(self, camera: str, msg: LeaStatus) -> None:
        self.rates.heard(f'{camera}/lea/status', time.monotonic())
        now = self.now()
        try:
            report = lea_report_from_msg(msg)
        except MessageError as exc:
            self.runtime.reject('invalid_value', f'{camera} LeaStatus: {exc}', now)
        else:
            self.runtime.on_lea(camera, msg.camera_id, report, now)
        self._log_events()

    def on_clear_targets(self, _request, response):
        n = self.runtime.clear_targets(self.now())
        response.success, response.message = True, f'forgot {n} targets; deciding on the next frames'
        self.get_logger().info(f'clear_targets: {response.message}')
        return response

    # ---- decisions ---------------------------------------------------------------------
    def on_tick(self) -> None:
        t0 = time.perf_counter()
        out = self.runtime.tick(self.now())
        if out.decision is not None:
            d = out.decision
            self.runtime.decision_seconds = time.perf_counter() - t0
            # Checkpoint first: killed between the two, a node that had already published
            # decision N but saved N - 1 would come back and send a second, different N,
            # which the LEAs holding N ignore.
            if self.cfg.state_file:
                self._checkpoint()
            self.pub_assign.publish(assignments_to_msg(d.assignments))
            self.pub_targets.publish(global_targets_to_msg(d.targets, d.assignments,
                                                           d.assignments.stamp))
            self.decisions += 1
            self.last_targets = len(d.targets)
            rows = ', '.join(f'{a.camera_id}->{a.target_id}{" (locked)" if a.locked else ""}'
                             for a in d.assignments.assignments)
            self.get_logger().info(f'decision {d.assignments.decision_step} ({out.reason}): '
                                   f'{len(d.targets)} targets; {rows or "no live camera"}')
        elif out.republish is not None:
            self.pub_assign.publish(assignments_to_msg(out.republish))
        self._log_events()

    def _log_events(self) -> None:
        # One call site per severity: rclpy refuses a call site whose severity changes.
        for level, text in self.runtime.take_events():
            if level == 'warn':
                self.get_logger().warning(text)
            else:
                self.get_logger().info(text)

    # ---- diagnostics -------------------------------------------------------------------
    def publish_diagnostics(self) -> None:
        now = self.now()
        rt, cfg = self.runtime, self.cfg
        live = rt.live(now)
        stale = [c for c in cfg.camera_ids if c not in live]
        st = DiagnosticStatus(name=f'{self.get_name()}: planner', hardware_id='gpa')
        level = DiagnosticStatus.OK
        parts = [f'{len(live)}/{len(cfg.camera_ids)} cameras live, {self.decisions} decisions']
        if stale:
            level = DiagnosticStatus.WARN
            parts.append(f'stale: ' + ', '.join(
                f'{c} ({" ".join(rt.cameras[c].missing(now, cfg.stale_timeout))})' for c in stale))
        if rt.warning(now):
            level = DiagnosticStatus.WARN
            kind, text, _ = rt.bad.latest()
            parts.append(f'bad input ({kind}): {text}')
        if self.save_error:
            level = DiagnosticStatus.WARN
            parts.append(f'state_file not written: {self.save_error}')
        st.level, st.message = level, '; '.join(parts)
        values = [('decision_step', rt.step), ('last_reason', rt.last_reason),
                  ('targets', self.last_targets), ('live_cameras', ' '.join(live)),
                  ('stale_cameras', ' '.join(stale)),
                  ('decision_ms', f'{rt.decision_seconds * 1e3:.1f}'),
                  ('bad_inputs', rt.bad.total), ('resumed', self.resumed),
                  *((f'bad_{k}', rt.bad.counts.get(k, 0)) for k in BAD_KINDS),
                  *self.rates.values(time.monotonic())]
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(arr)


def main(args=None) -> None:
    # Not rclpy.init / rclpy.spin: their signal handling races the main thread at shutdown
    # (ptz_common.ros.spin explains).
    init_for_clean_shutdown(args=args)
    node = None
    try:
        node = GpaNode()
        spin_node(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError) as exc:
        # Bad parameters or weights: one clear line, no traceback.
        print(f'gpa_node: error: {exc}', flush=True)
        raise SystemExit(2)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
