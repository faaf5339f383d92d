"""stream_record: the ROS graph's episode, read off its topics, as the metrics read it; checked on
hand-built message streams (SimpleNamespace messages carry the fields rclpy's would)."""
import random
from types import SimpleNamespace as NS

import numpy as np
import pytest

from ptz_lab.metrics import summarise
from ptz_lab.stream_record import StreamEpisode

T0 = 1000.0   # wall-clock stamp of sim time 0
DT = 0.1


def header(t):
    sec = int(t)
    return NS(stamp=NS(sec=sec, nanosec=int(round((t - sec) * 1e9))))


def visible(k):
    """Cameras whose view holds targets 7 and 9 at frame k (where the streams detect them)."""
    return (['cam0'] if k >= 2 else []), (['cam1'] if 5 <= k < 30 else [])


def truth(k, enhanced):
    return NS(header=header(T0 + k * DT), sim_time=k * DT, camera_ids=['cam0', 'cam1'],
              targets=[NS(id=tid, enhanced=e, visible_in=v)
                       for tid, e, v in zip((7, 9), enhanced, visible(k))])


def sim_dets(k, cam, scores):
    return NS(header=header(T0 + k * DT), camera_id=cam,
              detections=[NS(truth_id=tid, confidence=c) for tid, c in scores.items()])


def decision(step, k, extra=0.01):
    return NS(header=header(T0 + k * DT + extra), decision_step=step)


def episode_stream(enhance_9_at=None):
    """Frames 0..40; target 7 seen from frame 2 (0.5, rising), enhanced from frame 12;
    target 9 seen on frames 5-29 only (0.4), enhanced from frame ``enhance_9_at`` if given;
    decisions at frames 3, 10, 20 (re-sent at 15), 25."""
    msgs = []
    for k in range(41):
        msgs.append(('/sim/truth', truth(k, (k >= 12, enhance_9_at is not None and k >= enhance_9_at))))
        a = {7: min(0.5 + 0.05 * (k - 2), 0.95)} if k >= 2 else {}
        b = {9: 0.4} if 5 <= k < 30 else {}
        msgs.append(('/cam0/sim/detections', sim_dets(k, 'cam0', a)))
        msgs.append(('/cam1/sim/detections', sim_dets(k, 'cam1', b)))
    for step, k in ((1, 3), (2, 10), (2, 15), (3, 20), (4, 25)):
        msgs.append(('/gpa/assignments', decision(step, k)))
    return msgs


def fed(msgs, **kw):
    ep = StreamEpisode(**kw)
    for topic, m in msgs:
        assert ep.add(topic, m)
    return ep


def test_acr_time_averages_every_frame_of_the_episode():
    rec = fed(episode_stream()).record()
    first, last = 3, round(rec.step_times[-1] / DT)        # decision 1's frame .. the last step end
    want = np.mean([np.mean([bool(v) for v in visible(k)]) for k in range(first, last + 1)])
    assert rec.frame_coverage == pytest.approx(want) and 0 < want < 1


def test_record_follows_the_decisions_and_the_recorder_rules():
    rec = fed(episode_stream()).record()
    # Starts at decision 1 (frame 3); steps end at decisions 2-4 (frames 10, 20, 25), then the
    # stream runs out at frame 40, before the 30 s limit: a last step ends there.
    assert rec.start_time == pytest.approx(0.3)
    assert rec.step_times == pytest.approx([1.0, 2.0, 2.5, 4.0])
    assert rec.covered.tolist() == [[True, True], [True, True], [True, True], [True, False]]
    assert rec.enhanced.tolist() == [[False, False], [True, False], [True, False], [True, False]]
    # First detection after the start: frame 3 for 7 (0.55), frame 5 for 9 (0.4).
    assert rec.initial_confidence == pytest.approx((0.55, 0.4))
    # 7 enhanced: its best score; 9 not: what the last frame gives it (0, out of view).
    assert rec.final_confidence == pytest.approx((0.95, 0.0))


def test_arrival_order_does_not_matter():
    msgs = episode_stream()
    want = summarise([fed(msgs).record()])
    shuffled = list(msgs)
    random.Random(3).shuffle(shuffled)
    assert summarise([fed(shuffled).record()]) == want


def test_episode_ends_like_the_evaluation():
    msgs = episode_stream()
    # Both enhanced from frame 22: ends at the first step end with all enhanced (frame 25).
    ep = fed(episode_stream(enhance_9_at=22))
    assert ep.end_reason() == 'all_enhanced'
    assert ep.record().step_times == pytest.approx([1.0, 2.0, 2.5])
    # A step limit of 2.
    assert fed(msgs, max_steps=2).end_reason() == 'max_steps'
    assert fed(msgs, max_steps=2).record().step_times == pytest.approx([1.0, 2.0])
    # 1.5 s after the start (0.3 s): the first frame at or past 1.8 s ends the last step.
    ep = fed(msgs, max_episode_time=1.5)
    assert ep.end_reason() == 'max_episode_time'
    assert ep.record().step_times == pytest.approx([1.0, 1.8])
    assert fed(msgs).end_reason() == 'open'


def test_a_lost_camera_frame_counts_as_no_detection():
    msgs = [(t, m) for t, m in episode_stream()
            if not (t == '/cam1/sim/detections' and m.header.stamp == header(T0 + 20 * DT).stamp)]
    ep = fed(msgs)
    assert ep.record().covered[1].tolist() == [True, False]
    # The frame is known to be incomplete (a live monitor waits a while for it).
    assert ep.incomplete_frames() == 1
    assert fed(episode_stream()).incomplete_frames() == 0


def test_streams_without_an_episode_are_refused():
    with pytest.raises(ValueError, match='no /sim/truth'):
        StreamEpisode().record()
    ep = fed([(t, m) for t, m in episode_stream() if t != '/gpa/assignments'])
    with pytest.raises(ValueError, match='no planner decision'):
        ep.record()
    assert ep.end_reason() is None
    assert not StreamEpisode().add('/cam0/detections', None)
    with pytest.raises(ValueError, match='max_steps'):
        StreamEpisode(max_steps=0)
    with pytest.raises(ValueError, match='max_episode_time'):
        StreamEpisode(max_episode_time=0)


def test_scores_match_the_world_recorder_on_the_same_frames():
    """Same frames through record.EpisodeRecorder's rules: the metrics of a hand-computed case."""
    s = summarise([fed(episode_stream()).record()])
    assert s['ACR'] == pytest.approx(np.mean([1, 1, 1, 0.5]))
    assert s['VERA'] == 0.5
    assert s['AS'] == 4
    assert s['EAC_mean'] == pytest.approx((0.95 + 0.0) / 2)
