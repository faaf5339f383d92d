"""One episode of the ROS graph as the metrics read it (``metrics.EpisodeRecord``), ROS-free.

``record.EpisodeRecorder`` watches a ``World`` in-process; this module reads the same quantities
off the graph's topics, live or from a bag, so that an episode through ROS is scored by the very
metrics and episode rule the fast evaluation (``evaluate``) uses:

- ``/sim/truth`` (SimTruth): per simulator frame its stamp, simulated time, target ids and the
  success rule's ``enhanced`` flags (cumulative, as ``World.enhanced()``);
- ``/<cam>/sim/detections`` (DetectionArray): the simulator's own detections of that frame, one
  message per camera, with ``truth_id`` and the observed (noisy) score;
- ``/gpa/assignments`` (AssignmentArray): the planner's decisions; re-sends repeat a
  ``decision_step`` and are ignored.

All of it is simulator truth, for metrics only: no planner, executor or policy reads it.

Messages are duck-typed (rclpy's and rosbags' messages have the same fields) and keyed by their
header stamps, never by arrival order, so the record of a live run and of its bag, played back or
read, is the same whenever the same messages got through. Frames are grouped by stamp: sim_node
stamps every topic of one tick alike.

**The episode** starts at the planner's first decision (before it the graph is still starting:
nodes join at different times) and has a step per decision, as ``option_env`` has a step per
planner step: step k ends at decision k + 1, on the newest frame at or before that decision's
stamp. It ends as the evaluation's episodes end (``EvalConfig``): at the first step end with
every target enhanced, after ``max_steps`` steps, or ``max_episode_time`` simulated seconds after
the start, where a last step ends on the frame that crosses it. Per step end it keeps the
coverage flags (some camera detects j in that frame, eq. 8), the enhanced flags and the
simulated time; initial and final confidences follow ``record.EpisodeRecorder`` exactly (first
detection's best score; at the end the best score for an enhanced target, else the last frame's).
A camera whose detections of a frame never arrived counts as not detecting anything in it.
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np

from .metrics import EpisodeRecord, summarise

# What stands in for a missing frame time: a step's end must find a frame at or before it.
_STAMP_SLACK = 1e-6


def stamp_seconds(header) -> float:
    """A std_msgs/Header's stamp in seconds (rclpy's ``sec``/``nanosec`` and rosbags' alike)."""
    return header.stamp.sec + header.stamp.nanosec * 1e-9


@dataclass
class _Frame:
    sim_time: float
    target_ids: tuple[int, ...]
    enhanced: tuple[bool, ...]
    camera_ids: tuple[str, ...] = ()
    visible: tuple[bool, ...] = ()   # per target: inside some camera's view, detectably (truth)
    scores: dict = field(default_factory=dict)   # camera id -> {truth id: best observed score}


class StreamEpisode:
    """Collects the three streams (in any arrival order) and builds the episode's record."""

    def __init__(self, max_steps: int = 10, max_episode_time: float = 30.0):
        if max_steps < 1:
            raise ValueError(f'max_steps must be >= 1, got {max_steps}')
        if not max_episode_time > 0:
            raise ValueError(f'max_episode_time must be > 0, got {max_episode_time}')
        self.max_steps = int(max_steps)
        self.max_episode_time = float(max_episode_time)
        self._frames: dict[float, _Frame] = {}
        self._early_scores: dict[float, dict] = {}  # detections that came before their truth
        self._decisions: dict[int, float] = {}     # decision step -> stamp of its first sending

    # ---- inputs ------------------------------------------------------------------------
    def add_truth(self, msg) -> None:
        stamp = stamp_seconds(msg.header)
        ids = tuple(int(t.id) for t in msg.targets)
        frame = _Frame(float(msg.sim_time), ids, tuple(bool(t.enhanced) for t in msg.targets),
                       tuple(msg.camera_ids), tuple(len(t.visible_in) > 0 for t in msg.targets),
                       scores=self._early_scores.pop(stamp, {}))
        self._frames[stamp] = frame

    def add_sim_detections(self, msg) -> None:
        stamp = stamp_seconds(msg.header)
        scores: dict[int, float] = {}
        for d in msg.detections:
            if d.truth_id >= 0:
                scores[int(d.truth_id)] = max(scores.get(int(d.truth_id), 0.0), float(d.confidence))
        frame = self._frames.get(stamp)
        (frame.scores if frame else self._early_scores.setdefault(stamp, {}))[msg.camera_id] = scores

    def add_assignments(self, msg) -> None:
        self._decisions.setdefault(int(msg.decision_step), stamp_seconds(msg.header))

    def add(self, topic: str, msg) -> bool:
        """Route a message by its topic; False for topics this record does not read."""
        if topic == '/sim/truth':
            self.add_truth(msg)
        elif topic.endswith('/sim/detections'):
            self.add_sim_detections(msg)
        elif topic == '/gpa/assignments':
            self.add_assignments(msg)
        else:
            return False
        return True

    @property
    def decisions(self) -> int:
        return len(self._decisions)

    def contents(self) -> dict:
        """What got through, for comparing two records of one run (a live one and its bag):
        decision steps with their stamps, frame stamps, and per frame the cameras heard."""
        return {'decisions': dict(sorted(self._decisions.items())),
                'frames': {t: tuple(sorted(f.scores)) for t, f in sorted(self._frames.items())}}

    # ---- the record --------------------------------------------------------------------
    def _frame_at(self, stamps: list[float], t: float) -> int | None:
        i = bisect.bisect_right(stamps, t + _STAMP_SLACK) - 1
        return i if i >= 0 else None

    def step_frames(self) -> tuple[list[float], list[int], str]:
        """(frame stamps in order, index of the frame each step ends on, why the episode ended:
        'all_enhanced', 'max_steps', 'max_episode_time', or 'open' when the streams stop first);
        ValueError when they hold no episode yet (no frame, or no decision at or after one)."""
        stamps = sorted(self._frames)
        if not stamps:
            raise ValueError('stream episode: no /sim/truth frame')
        decisions = [self._decisions[k] for k in sorted(self._decisions)]
        if not decisions:
            raise ValueError('stream episode: no planner decision on /gpa/assignments')
        start = self._frame_at(stamps, decisions[0])
        if start is None:
            raise ValueError('stream episode: the first decision precedes every frame')
        limit = self._frames[stamps[start]].sim_time + self.max_episode_time
        ends: list[int] = []
        for d in decisions[1:]:
            i = self._frame_at(stamps, d)
            if i == (ends[-1] if ends else start):
                continue  # two decisions on one frame: one step end
            if self._frames[stamps[i]].sim_time >= limit:
                break
            ends.append(i)
            if all(self._frames[stamps[i]].enhanced):
                return stamps, ends, 'all_enhanced'
            if len(ends) >= self.max_steps:
                return stamps, ends, 'max_steps'
        # Time runs out (or the streams end) before the step limit: a last step ends on the
        # first frame past the limit, or on the last frame there is.
        after = ends[-1] if ends else start
        cut = next((k for k in range(after + 1, len(stamps))
                    if self._frames[stamps[k]].sim_time >= limit), None)
        if cut is not None:
            return stamps, ends + [cut], 'max_episode_time'
        if not ends or ends[-1] != len(stamps) - 1:
            ends.append(len(stamps) - 1)
        return stamps, ends, 'open'

    def incomplete_frames(self) -> int:
        """Frames of the episode so far that still miss some camera's detections: a subscriber
        that lags has them on the way (one that lost them never will)."""
        try:
            stamps, ends, _ = self.step_frames()
        except ValueError:
            return 0
        start = self._frame_at(stamps, self._decisions[min(self._decisions)])
        return sum(1 for k in range(start, ends[-1] + 1)
                   if set(self._frames[stamps[k]].camera_ids) - set(self._frames[stamps[k]].scores))

    def end_reason(self) -> str | None:
        """Why the episode ended ('open': not yet), None before it started."""
        try:
            return self.step_frames()[2]
        except ValueError:
            return None

    def record(self) -> EpisodeRecord:
        stamps, ends, _ = self.step_frames()
        start = self._frame_at(stamps, self._decisions[min(self._decisions)])
        ids = self._frames[stamps[start]].target_ids
        if not ids:
            raise ValueError('stream episode: the scenario has no targets')
        col = {tid: j for j, tid in enumerate(ids)}
        m = len(ids)
        first: list[float | None] = [None] * m
        best = np.zeros(m)

        def current(frame: _Frame) -> np.ndarray:
            out = np.zeros(m)
            for scores in frame.scores.values():
                for tid, s in scores.items():
                    if tid in col:
                        out[col[tid]] = max(out[col[tid]], s)
            return out

        covered, enhanced, times, frame_cov = [], [], [], []
        end_set = set(ends)
        for k in range(start, ends[-1] + 1):
            frame = self._frames[stamps[k]]
            if frame.target_ids != ids:
                raise ValueError(f'stream episode: the targets changed at sim time '
                                 f'{frame.sim_time:.3f} s ({list(ids)} -> {list(frame.target_ids)})')
            now = current(frame)
            for j in np.flatnonzero(now > 0):
                if first[j] is None:
                    first[j] = float(now[j])
            best = np.maximum(best, now)
            frame_cov.append(float(np.mean(frame.visible)) if frame.visible else 0.0)
            if k in end_set:
                covered.append(now > 0)
                enhanced.append(np.array(frame.enhanced, dtype=bool))
                times.append(frame.sim_time)
        last = self._frames[stamps[ends[-1]]]
        now, enh = current(last), np.array(last.enhanced, dtype=bool)
        final = tuple(None if f is None else float(best[j] if enh[j] else now[j])
                      for j, f in enumerate(first))
        return EpisodeRecord(covered=np.array(covered), enhanced=np.array(enhanced),
                             initial_confidence=tuple(first), final_confidence=final,
                             step_times=np.array(times),
                             start_time=self._frames[stamps[start]].sim_time,
                             frame_coverage=float(np.mean(frame_cov)))


def summarise_streams(episodes: list[StreamEpisode], censor_at: float | None = None) -> dict:
    """``metrics.summarise`` over the records of several stream episodes."""
    return summarise([e.record() for e in episodes], censor_at)


def episode_from_bag(path, max_steps: int = 10, max_episode_time: float = 30.0) -> StreamEpisode:
    """The stream episode of a bag recorded from the graph (``ptz_bag``'s ``record``)."""
    from ptz_bag.bag_io import BagReader  # the bag layer only where a bag is read

    ep = StreamEpisode(max_steps, max_episode_time)
    with BagReader(path) as reader:
        topics = [t for t in reader.topics if t == '/sim/truth' or t == '/gpa/assignments'
                  or t.endswith('/sim/detections')]
        for m in reader.messages(topics, deserialize=True):
            ep.add(m.topic, m.data)
    return ep
