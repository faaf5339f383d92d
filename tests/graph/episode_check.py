"""The checks of a simulated episode run through the ROS graph, shared by the graph tests
(test_launch_sim.py in the test process, test_netns.py in episode_observer.py inside the test
network): ``EpisodeStreams`` subscribes to what the checks need, ``check`` then says whether
every target the simulator counted as enhanced met the success rule on the detections it
published (``success_rule_check``) and whether the planner was in the loop."""
from __future__ import annotations

from ptz_interfaces.msg import AssignmentArray, DetectionArray, LeaStatus, SimMetrics, SimTruth
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ptz_common.success import DEFAULT_RULE

# Deep enough that the test process never drops a frame of the 10 Hz streams it checks.
DEEP = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def stamp_key(header):
    return header.stamp.sec, header.stamp.nanosec


def success_rule_check(truths, metrics, dets_by_cam, rule=DEFAULT_RULE, max_missing=0.1):
    """Checks /sim/metrics and /sim/truth against the success rule, recomputed from the observed
    confidences the simulator published on /<cam>/sim/detections (with truth ids).

    A target must be flagged enhanced at the frame that completes a run of ``confirm_frames``
    frames of one camera at >= the threshold, and not before: the frames of that window must
    all be at the threshold, and no fully observed run may complete on a tick whose truth does
    not flag the target. A message this subscriber did not receive (at most ``max_missing`` of
    the ticks, per topic) cannot count against the simulator: a missing frame may be any score,
    and a flag first seen after missing truth ticks may have been raised on any of them.
    Returns {target id: (camera, step the run completed)} for every target counted as enhanced;
    raises AssertionError where the simulator and the rule disagree."""
    # float32 on the wire: a score within its rounding of the threshold counts either way.
    thr, thr_strict = rule.success_threshold - 1e-6, rule.success_threshold + 1e-6
    n = rule.confirm_frames
    step_of = {stamp_key(t.header): t.step for t in truths}
    truth_at = {t.step: t for t in truths}
    received = sorted(truth_at)
    ticks = range(received[0], received[-1] + 1)
    assert len(ticks) - len(received) <= max_missing * len(ticks), \
        f'{len(ticks) - len(received)} of {len(ticks)} ticks of /sim/truth not received'
    # Each tick publishes one detection frame per camera and then truth and metrics, all with
    # the same stamp: frames[cam][step] = {truth id: observed confidence}.
    frames = {cam: {} for cam in dets_by_cam}
    for cam, msgs in dets_by_cam.items():
        for m in msgs:
            step = step_of.get(stamp_key(m.header))
            if step is not None:
                frames[cam][step] = {d.truth_id: d.confidence for d in m.detections}
    for cam, by_step in frames.items():
        missing = sum(s not in by_step for s in ticks)
        assert missing <= 2 * max_missing * len(ticks), \
            f'{cam}: {missing} of {len(ticks)} frames not received'
    # /sim/metrics counts what /sim/truth flags, tick by tick.
    for m in metrics:
        step = step_of.get(stamp_key(m.header))
        if step is not None:
            flagged = sum(t.enhanced for t in truth_at[step].targets)
            assert m.num_enhanced == flagged, (step, m.num_enhanced, flagged)

    def flagged(step, tid):
        return next(t for t in truth_at[step].targets if t.id == tid).enhanced

    def conf(cam, step, tid):
        frame = frames[cam].get(step)
        return None if frame is None else frame.get(tid, 0.0)

    def show(tid, at):
        return '; '.join(f'{cam}: ' + ' '.join(
            f'{s}:' + ('-' if conf(cam, s, tid) is None else f'{conf(cam, s, tid):.3f}')
            for s in range(max(ticks[0], at - 8), at + 1)) for cam in frames)

    confirmed = {}
    for tid in [t.id for t in truths[-1].targets]:
        flags = [s for s in received if flagged(s, tid)]
        if flags:   # once enhanced, always enhanced
            assert all(flagged(s, tid) for s in received if s >= flags[0]), tid
        # Every fully observed run of n frames at the threshold is flagged on its tick.
        for cam in frames:
            streak = 0
            for step in ticks:
                c = conf(cam, step, tid)
                streak = streak + 1 if c is not None and c >= thr_strict else 0
                if rule.confirmed(streak) and step in truth_at:
                    assert flagged(step, tid), (
                        f'target {tid}: {cam} ran {n} frames at >= {rule.success_threshold} up to step '
                        f'{step}, but /sim/truth does not flag it then: {show(tid, step)}')
        if not flags:
            continue
        at = flags[0]
        before = [s for s in received if s < at]
        # The flag went up on a tick in (last unflagged tick received, at].
        for end in range(before[-1] + 1 if before else at, at + 1):
            for cam in frames:
                vals = [conf(cam, s, tid) for s in range(end - n + 1, end + 1)]
                if any(v is not None for v in vals) and all(v is None or v >= thr for v in vals):
                    confirmed[tid] = (cam, end)
                    break
            if tid in confirmed:
                break
        assert tid in confirmed, (
            f'target {tid} is enhanced in /sim/truth from step {at}, but no camera published '
            f'{n} consecutive frames with it at >= {rule.success_threshold} up to then: {show(tid, at)}')
    return confirmed


class EpisodeStreams:
    """What the episode checks read, collected through a ``harness.RosHelper``: /sim/truth,
    /sim/metrics, every camera's /<cam>/sim/detections and /<cam>/lea/status, and
    /gpa/assignments. Subscribe before the graph starts; the lists fill while the helper spins."""

    def __init__(self, ros, cams):
        self.cams = tuple(cams)
        self.truths = ros.collect(SimTruth, '/sim/truth', DEEP)
        self.metrics = ros.collect(SimMetrics, '/sim/metrics', DEEP)
        self.dets = {c: ros.collect(DetectionArray, f'/{c}/sim/detections', DEEP) for c in self.cams}
        self.status = {c: ros.collect(LeaStatus, f'/{c}/lea/status', DEEP) for c in self.cams}
        # Transient local, as gpa_node offers it: a decision published before this reader had
        # matched the planner's writer (across hosts, discovery can take longer than the first
        # decision: an LEA once reported decision 1, which this had missed) still arrives.
        self.assigns = ros.collect(AssignmentArray, '/gpa/assignments', LATCHED)

    def done(self) -> bool:
        """The simulator counts every target as enhanced: the episode is over."""
        m = self.metrics
        return bool(m) and m[-1].num_targets > 0 and m[-1].num_enhanced == m[-1].num_targets

    def last_tick(self):
        """Stamp of the latest /sim/metrics received (None before the first): the episode's end
        once ``done``."""
        return stamp_key(self.metrics[-1].header) if self.metrics else None

    def caught_up(self, end) -> bool:
        """Every camera's frame of tick ``end`` has arrived. Each topic is its own DDS stream, so
        the frames of the last ticks may arrive after the metrics that counted them."""
        return end is not None and all(
            any(stamp_key(m.header) >= end for m in self.dets[c]) for c in self.cams)

    def check(self, end, every_camera_works: bool = True):
        """The episode up to tick ``end``, with gpa_node planning and LEAs whose standalone mode
        is off: every target the simulator counts as enhanced met the success rule, every target
        was enhanced, and the LEAs only ever worked on the planner's assignments (and, with
        ``every_camera_works``, each of them had a task before the end). Raises
        AssertionError otherwise; returns (success_rule_check's {target: (camera, step)}, the
        /sim/truth messages of the checked window)."""
        # Checked from the planner's first decision on (no head moves before it; the processes
        # starting up meanwhile can starve the subscriber): nothing is enhanced then yet.
        assert self.assigns, 'no /gpa/assignments'
        begin = stamp_key(self.assigns[0].header)
        window = [t for t in self.truths if begin <= stamp_key(t.header) <= end]
        assert window and not any(t.enhanced for t in window[0].targets), window[:1]
        confirmed = success_rule_check(
            window, [m for m in self.metrics if begin <= stamp_key(m.header) <= end], self.dets)
        assert sorted(confirmed) == sorted(t.id for t in self.truths[-1].targets)

        # The planner was in the loop: it planned for every camera (a camera it finds stale for a
        # while, as on a loaded machine, is left out of the decisions made meanwhile), LEAs only
        # ever worked on its assignments (standalone off), and each target a camera finished had
        # been assigned to it. Statuses up to the episode's end only: an LEA publishes a status
        # after the decision it names, so every decision those name was published by then.
        assert {a.camera_id for m in self.assigns for a in m.assignments} == set(self.cams)
        assigned = {(a.camera_id, a.global_target_id, m.decision_step)
                    for m in self.assigns for a in m.assignments}
        tasks = [s for c in self.cams for s in self.status[c]
                 if s.state != LeaStatus.STATE_IDLE and stamp_key(s.header) <= end]
        assert tasks, 'no LEA ever had a task'
        for s in tasks:
            assert s.global_target_id >= 0 and not s.message.startswith('[standalone]'), s
            assert (s.camera_id, s.global_target_id, s.decision_step) in assigned, s
        if every_camera_works:
            assert {s.camera_id for s in tasks} == set(self.cams), 'a camera never had a task'
        return confirmed, window

    def frames_received(self, window) -> dict:
        """{camera: how many of the window's ticks its detection frames were received for}."""
        ticks = {stamp_key(t.header) for t in window}
        return {c: len({stamp_key(m.header) for m in self.dets[c]} & ticks) for c in self.cams}
