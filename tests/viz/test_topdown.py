"""The top-down map by its pixels (cameras, targets coloured by enhanced, wedges along the
optical axis, assignment lines), and the clear errors of bad recordings."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ptz_viz.map_layers import ASSIGNMENT, CAMERA, ENHANCED, NOT_ENHANCED, extent, layers
from ptz_viz.topdown import BACKGROUND, MapTransform, topdown

BAG = Path(__file__).resolve().parents[1] / 'graph' / 'data' / 'replay' / 'bag'
SIZE = (500, 500)


def frame_with_both_flags(episode):
    """A frame with an enhanced and a not-enhanced target, or the last frame."""
    for f in episode.frames:
        if len({t.enhanced for t in f.targets}) == 2:
            return f
    return episode.frames[-1]


def test_topdown_pixels(bag_episode):
    frame = frame_with_both_flags(bag_episode)
    area = extent(bag_episode.frames)
    img = topdown(frame, area, SIZE, bag_episode.scenario)
    assert img.shape == (SIZE[1], SIZE[0], 3)
    tf = MapTransform(area, SIZE)
    for c in frame.cameras:
        x, y = tf.px(c.mount[0], c.mount[1])
        assert tuple(img[y, x]) == CAMERA, c.camera_id
        # The wedge is tinted along the optical axis, 60 m out, and not beside it (90 deg off).
        on = tf.px(c.mount[0] + 60 * math.cos(c.bearing), c.mount[1] + 60 * math.sin(c.bearing))
        off = tf.px(c.mount[0] + 60 * math.cos(c.bearing + math.pi / 2), c.mount[1] + 60 * math.sin(c.bearing + math.pi / 2))
        bg = np.array(BACKGROUND)
        assert np.abs(img[on[1], on[0]].astype(int) - bg).max() > 10, f'{c.camera_id}: no wedge on the axis'
        if 0 <= off[0] < SIZE[0] and 0 <= off[1] < SIZE[1]:
            assert np.abs(img[off[1], off[0]].astype(int) - bg).max() <= 20, f'{c.camera_id}: wedge beside the axis'
    for t in frame.targets:
        x, y = tf.px(t.x, t.y)
        assert tuple(img[y, x]) == (ENHANCED if t.enhanced else NOT_ENHANCED), t
    lines = layers(frame).lines
    assert lines, 'the replay episode assigns every camera'
    for ln in lines:   # the assignment line, a third of the way from the mount
        x, y = tf.px(ln.start[0] + (ln.end[0] - ln.start[0]) / 3, ln.start[1] + (ln.end[1] - ln.start[1]) / 3)
        assert any(tuple(p) == ASSIGNMENT for p in img[y - 1:y + 2, x - 1:x + 2].reshape(-1, 3)), ln


def test_layers_wedge_geometry(bag_episode):
    frame = bag_episode.frames[-1]
    for c, w in zip(frame.cameras, layers(frame, range_m=100.0).wedges):
        assert w.points[0] == (c.mount[0], c.mount[1])
        ends = [math.atan2(p[1] - c.mount[1], p[0] - c.mount[0]) for p in (w.points[1], w.points[-1])]
        span = (ends[1] - ends[0]) % (2 * math.pi)
        assert span == pytest.approx(c.hfov, abs=1e-9)
        assert all(math.hypot(p[0] - c.mount[0], p[1] - c.mount[1]) == pytest.approx(100.0) for p in w.points[1:])


def copy_bag(dst: Path, keep) -> Path:
    """The replay bag with only the topics ``keep`` accepts (raw CDR copied)."""
    from ptz_bag.bag_io import BagReader, BagWriter
    with BagReader(BAG) as r, BagWriter(dst) as w:
        topics = {t: i for t, i in r.topics.items() if keep(t)}
        for t, i in topics.items():
            w.add_topic(t, i.msgtype, i.qos)
        for m in r.messages(list(topics)):
            w.write(m.topic, m.timestamp_ns, m.data)
    return dst


def test_bag_errors(tmp_path):
    from ptz_viz.topic_frames import EpisodeError, from_bag, resolve_scenario
    with pytest.raises(EpisodeError, match='no bag at'):
        from_bag(tmp_path / 'nothing')
    no_truth = copy_bag(tmp_path / 'no_truth', lambda t: t != '/sim/truth')
    with pytest.raises(EpisodeError, match='no /sim/truth topic'):
        from_bag(no_truth)
    no_state = copy_bag(tmp_path / 'no_state', lambda t: t != '/cam2/ptz/state')
    with pytest.raises(EpisodeError, match='/cam2/ptz/state'):
        from_bag(no_state)
    with pytest.raises(EpisodeError, match="is 'base-s0-001', but the recording is of 'base-s0-000'"):
        from_bag(BAG, scenario='suite:base:0:1')
    with pytest.raises(EpisodeError, match='no-such-scenario'):
        resolve_scenario('no-such-scenario')


def test_bag_without_lea_detections_uses_the_simulators(tmp_path):
    from ptz_viz.topic_frames import from_bag
    bag = copy_bag(tmp_path / 'sim_only', lambda t: not (t.endswith('/detections') and '/sim/' not in t))
    ep = from_bag(bag)
    assert any("with the simulator's" in n for n in ep.notes), ep.notes
    assert {c.box_source for f in ep.frames for c in f.cameras} == {'sim'}
    assert sum(len(c.boxes or ()) for f in ep.frames for c in f.cameras) > 100
