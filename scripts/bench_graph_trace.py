"""What scripts/bench_graph.py observes of a running graph, and the loop latencies, rates and
drops computed from it.

``Probe`` is an rclpy node in the benchmark's own process. It records, per message, the header
stamp and the two times the middleware gives with it (``MessageInfo``): ``pub``, the source
timestamp the publisher's DDS writer put on the sample, and ``recv``, when this process's
reader received it. Both are CLOCK_REALTIME on this one machine, as header stamps are, so times
taken in different processes compare directly. Images are taken serialized (``raw``) and only
their stamp is read, so watching them costs a copy, not a conversion.

The analysis functions take the plain records and know nothing of ROS, so tests can feed them
made-up traces. Every time here is in seconds.
"""
from __future__ import annotations

import bisect
import statistics
import struct
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Msg:
    stamp: float           # header stamp
    pub: float             # DDS source timestamp (publication)
    recv: float            # DDS reception in the probe
    step: int = -1         # decision step (AssignmentArray, LeaStatus)
    rows: tuple = ()       # AssignmentArray: ((camera, target, locked), ...)
    state: int = -1        # LeaStatus.state
    target: int = -1       # LeaStatus.global_target_id
    count: int = 0         # DetectionArray: detections in it
    featured: bool = True  # DetectionArray: no detection, or features computed (from the image)


@dataclass
class Trace:
    cameras: list[str]
    images: dict = field(default_factory=dict)       # cam -> [Msg]
    detections: dict = field(default_factory=dict)   # cam -> [Msg]
    statuses: dict = field(default_factory=dict)     # cam -> [Msg]
    commands: dict = field(default_factory=dict)     # cam -> [Msg]
    assignments: list = field(default_factory=list)  # [Msg]
    ticks: list = field(default_factory=list)        # [Msg] of /sim/truth (one per sim tick)

    def __post_init__(self):
        for d in (self.images, self.detections, self.statuses, self.commands):
            for c in self.cameras:
                d.setdefault(c, [])


# ---- the probe (rclpy) ------------------------------------------------------------------------

def _sec(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _times(info) -> tuple[float, float]:
    return info['source_timestamp'] * 1e-9, info['received_timestamp'] * 1e-9


def _image_stamp(raw: bytes) -> float:
    # CDR: 4 bytes of encapsulation header, then std_msgs/Header's stamp (int32 sec, uint32 nsec).
    sec, nsec = struct.unpack_from('<iI', raw, 4)
    return sec + nsec * 1e-9


class Probe:
    """Subscribes what a ``Trace`` holds for ``cameras``: images (``images=True``), detections,
    LEA statuses and PTZ commands per camera, the assignments, and /sim/truth (one per tick).
    Reliable, deep queues: the probe itself must not drop what it counts. (An image publisher
    keeps only 2 samples for its readers, so a probe starved of CPU may still miss an image;
    frames are counted on /sim/truth, depth 100, and a loop without its image is incomplete.)"""

    def __init__(self, node, cameras: list[str], images: bool):
        from ptz_interfaces.msg import AssignmentArray, DetectionArray, LeaStatus, PtzCommand, SimTruth
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image

        self.node = node
        self.trace = Trace(list(cameras))
        t = self.trace
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.subs = []

        def sub(msg_type, topic, cb, raw=False):
            self.subs.append(node.create_subscription(msg_type, topic, cb, deep, raw=raw))

        for cam in cameras:
            if images:
                sub(Image, f'/{cam}/image_raw',
                    lambda raw, info, c=cam: t.images[c].append(Msg(_image_stamp(raw), *_times(info))),
                    raw=True)
            sub(DetectionArray, f'/{cam}/detections',
                lambda m, info, c=cam: t.detections[c].append(Msg(
                    _sec(m.header.stamp), *_times(info), count=len(m.detections),
                    featured=not m.detections or any(len(d.feature) for d in m.detections))))
            sub(LeaStatus, f'/{cam}/lea/status',
                lambda m, info, c=cam: t.statuses[c].append(Msg(
                    _sec(m.header.stamp), *_times(info), step=int(m.decision_step),
                    state=int(m.state), target=int(m.global_target_id))))
            sub(PtzCommand, f'/{cam}/ptz/cmd',
                lambda m, info, c=cam: t.commands[c].append(Msg(_sec(m.header.stamp), *_times(info))))
        sub(AssignmentArray, '/gpa/assignments',
            lambda m, info: t.assignments.append(Msg(
                _sec(m.header.stamp), *_times(info), step=int(m.decision_step),
                rows=tuple((a.camera_id, int(a.global_target_id), bool(a.locked))
                           for a in m.assignments))))
        sub(SimTruth, '/sim/truth',
            lambda m, info: t.ticks.append(Msg(_sec(m.header.stamp), *_times(info), step=int(m.step))))

    def close(self) -> None:
        for s in self.subs:
            self.node.destroy_subscription(s)
        self.subs = []


# ---- analysis -----------------------------------------------------------------------------------

def _ms(values) -> dict:
    """Median, p90 and count of a list of seconds, in ms (None when empty)."""
    v = [1e3 * x for x in values]
    if not v:
        return {'median_ms': None, 'p90_ms': None, 'n': 0}
    return {'median_ms': round(statistics.median(v), 3),
            'p90_ms': round(float(np.percentile(v, 90)), 3), 'n': len(v)}


def in_window(msgs, t0: float, t1: float, key: str = 'pub') -> list[Msg]:
    return [m for m in msgs if t0 <= getattr(m, key) < t1]


@dataclass(frozen=True)
class Chain:
    """One image -> detections -> decision -> command loop of one camera."""
    camera: str
    step: int
    image_pub: float        # the image whose detections the decision used
    det_pub: float          # those detections
    decided: float          # the decision's header stamp: the planner's clock when it decided
    assign_pub: float
    act_image_pub: float    # the image of the frame on which the LEA sent the command
    cmd_pub: float
    cmd_recv: float

    @property
    def hops(self) -> dict:
        return {'image_to_detections': self.det_pub - self.image_pub,
                'detections_to_assignment': self.assign_pub - self.det_pub,
                'assignment_to_command': self.cmd_pub - self.assign_pub,
                'command_delivery': self.cmd_recv - self.cmd_pub}

    @property
    def waits(self) -> dict:
        """The two parts of the hops that wait for a clock rather than work: detections ->
        the moment the planner decided (its check timer, and how old the camera's newest
        detections were then), and assignment -> the image of the frame the LEA acted on."""
        return {'wait_for_decision': self.decided - self.det_pub,
                'wait_for_frame': self.act_image_pub - self.assign_pub}

    @property
    def total(self) -> float:
        return self.cmd_recv - self.image_pub

    @property
    def working(self) -> float:
        """``total`` without the two waits: image -> detections, the decision itself, the acting
        frame's image -> command, and the command's delivery."""
        return self.total - sum(self.waits.values())


def chains(trace: Trace, t0: float, t1: float) -> tuple[list[Chain], dict]:
    """The loops of every decision published in [t0, t1), per camera that took a task from it,
    and the counts of decisions and tasks that did not make a complete loop.

    For decision k (an AssignmentArray, its header stamp the planner's clock when it decided)
    and camera c: the detections it used are c's newest DetectionArray this probe received
    before that stamp (the planner received the same sample at the same moment); the image is
    the one with the detections' stamp; the command is the last PtzCommand c published before
    its first LeaStatus naming decision step k (lea_node publishes a frame's detections, its
    commands, then the status saying it took the task, from one callback), and after the
    assignment; the acting frame is c's last detections published before that command."""
    counts = {'decisions': 0, 'tasks_taken': 0, 'incomplete': 0}
    out = []
    img_by_stamp = {c: {m.stamp: m for m in trace.images[c]} for c in trace.cameras}
    det_recv = {c: sorted(trace.detections[c], key=lambda m: m.recv) for c in trace.cameras}
    recv_keys = {c: [m.recv for m in det_recv[c]] for c in trace.cameras}
    det_pub = {c: sorted(trace.detections[c], key=lambda m: m.pub) for c in trace.cameras}
    pub_keys = {c: [m.pub for m in det_pub[c]] for c in trace.cameras}
    first = {}
    for a in sorted(trace.assignments, key=lambda m: m.pub):
        first.setdefault(a.step, a)     # re-sends repeat the step; the first one is the decision
    for a in first.values():
        if not t0 <= a.pub < t1:
            continue
        counts['decisions'] += 1
        for c in trace.cameras:
            took = [s for s in trace.statuses[c] if s.step == a.step and s.pub >= a.pub]
            if not took:
                continue
            counts['tasks_taken'] += 1
            status = min(took, key=lambda s: s.pub)
            cmds = [m for m in trace.commands[c] if a.pub <= m.pub <= status.pub]
            i = bisect.bisect_left(recv_keys[c], a.stamp) - 1
            det = det_recv[c][i] if i >= 0 else None
            img = img_by_stamp[c].get(det.stamp) if det is not None else None
            cmd = max(cmds, key=lambda m: m.pub) if cmds else None
            j = bisect.bisect_right(pub_keys[c], cmd.pub) - 1 if cmd is not None else -1
            act = img_by_stamp[c].get(det_pub[c][j].stamp) if j >= 0 else None
            if img is None or act is None:
                counts['incomplete'] += 1
                continue
            out.append(Chain(c, a.step, img.pub, det.pub, a.stamp, a.pub, act.pub, cmd.pub,
                             cmd.recv))
    return out, counts


def loop_summary(found: list[Chain]) -> dict:
    """Per-hop latencies, their sum of medians, the median of the whole loops, and the waits."""
    hops = {k: _ms([ch.hops[k] for ch in found]) for k in
            ('image_to_detections', 'detections_to_assignment', 'assignment_to_command',
             'command_delivery')}
    meds = [h['median_ms'] for h in hops.values()]
    return {'loops': len(found), 'total': _ms([ch.total for ch in found]),
            'sum_of_hop_medians_ms': round(sum(meds), 3) if None not in meds else None,
            'hops': hops,
            'waits': {k: _ms([ch.waits[k] for ch in found])
                      for k in ('wait_for_decision', 'wait_for_frame')},
            'working': _ms([ch.working for ch in found])}


def frames(trace: Trace, t0: float, t1: float) -> dict:
    """Frames published vs processed per camera, over the ticks stamped in [t0, t1): every
    tick on /sim/truth stands for one image per camera with its stamp. A frame is processed
    when the camera's detections carry its stamp. ``without_image`` of those were processed
    without their image (lea_node goes on without it after sync_timeout: detections without
    features); ``rate`` is the frames processed with their image per second of the window."""
    span = t1 - t0
    per = {}
    for c in trace.cameras:
        published = {m.stamp for m in in_window(trace.ticks, t0, t1, 'stamp')}
        done = {m.stamp: m for m in trace.detections[c] if m.stamp in published}
        blind = sum(1 for m in done.values() if not m.featured)
        per[c] = {'published': len(published), 'processed': len(done), 'without_image': blind,
                  'dropped': len(published) - len(done),
                  'rate': round((len(done) - blind) / span, 3)}
    return per


def image_hop(trace: Trace, t0: float, t1: float) -> dict:
    """Every processed frame's image -> detections time (publication to publication)."""
    vals = []
    for c in trace.cameras:
        imgs = {m.stamp: m for m in in_window(trace.images[c], t0, t1)}
        vals += [d.pub - imgs[d.stamp].pub for d in trace.detections[c] if d.stamp in imgs]
    return _ms(vals)


def detections_per_frame(trace: Trace, t0: float, t1: float) -> float | None:
    counts = [m.count for c in trace.cameras for m in in_window(trace.detections[c], t0, t1)]
    return round(statistics.mean(counts), 3) if counts else None


def stamp_to_publish(trace: Trace, t0: float, t1: float) -> dict:
    """Header stamp -> publication of the images (the simulator renders after stamping)."""
    return _ms([m.pub - m.stamp for c in trace.cameras for m in in_window(trace.images[c], t0, t1)])


def assignment_losses(trace: Trace, t0: float, t1: float, settle: float = 1.0) -> dict:
    """Tasks a decision in [t0, t1) gave that the camera's LEA did not take within ``settle`` s.

    A row is a new task for its LEA unless it repeats the LEA's running task (same target and
    locked, or the LEA still active on it: lea_node keeps its task then); the LEA's state is its
    last LeaStatus before the decision arrived. Decision steps missing from the sequence the
    probe saw count as lost decisions."""
    active = {1, 2, 3}          # LeaStatus SLEWING, SEARCHING, ENHANCING
    firsts = {}
    for a in sorted(trace.assignments, key=lambda m: m.pub):
        firsts.setdefault(a.step, a)
    steps = sorted(s for s, a in firsts.items() if t0 <= a.pub < t1)
    missing = (steps[-1] - steps[0] + 1 - len(steps)) if steps else 0
    expected = not_taken = 0
    for s in steps:
        a = firsts[s]
        for cam, target, locked in a.rows:
            if target < 0 or cam not in trace.statuses:
                continue
            before = [m for m in trace.statuses[cam] if m.recv < a.recv]
            last = max(before, key=lambda m: m.recv) if before else None
            if last is not None and last.target == target and (locked or last.state in active):
                continue
            expected += 1
            if not any(m.step == s and a.pub <= m.pub <= a.pub + settle for m in trace.statuses[cam]):
                not_taken += 1
    return {'decisions': len(steps), 'decisions_missing': missing, 'new_tasks': expected,
            'tasks_not_taken': not_taken}
