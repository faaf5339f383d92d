"""Appearance features are deterministic, tell differently coloured/laid-out targets apart,
survive changes of scale; the comparator finds the assigned target by appearance and position."""

import cv2
import numpy as np
import pytest

from ptz_lea_node.comparator import ComparatorConfig, FeatureComparator, TargetQuery
from ptz_common.detection import Detection
from ptz_lea_node.features import FeatureConfig, FeatureError, FeatureExtractor, similarity


def figure(top, bottom, h=120, w=50, bg=(90, 140, 90)):
    """A two-colour standing figure (shirt over trousers) on a background."""
    img = np.full((h + 20, w + 20, 3), bg, np.uint8)
    cv2.rectangle(img, (10, 10), (10 + w, 10 + h // 2), top, -1)
    cv2.rectangle(img, (10, 10 + h // 2), (10 + w, 10 + h), bottom, -1)
    return img, (10, 10, 10 + w, 10 + h)


RED, BLUE, WHITE = (40, 40, 220), (220, 60, 40), (235, 235, 235)


def test_deterministic_and_normalised():
    fx = FeatureExtractor(FeatureConfig(dim=64))
    img, box = figure(RED, BLUE)
    a, b = fx.extract(img, box), FeatureExtractor(FeatureConfig(dim=64)).extract(img.copy(), box)
    assert a.shape == (64,) and a.dtype == np.float32
    assert np.array_equal(a, b)
    assert np.linalg.norm(a) == pytest.approx(1.0, abs=1e-5)
    assert FeatureExtractor(FeatureConfig(dim=0)).dim == FeatureConfig().native_dim()


@pytest.mark.parametrize('dim', [0, 32, 256])
def test_discriminates_colour_and_layout(dim):
    fx = FeatureExtractor(FeatureConfig(dim=dim))
    a = fx.extract(*figure(RED, BLUE))
    same_small = fx.extract(*figure(RED, BLUE, h=40, w=16))    # same target, 3x further away
    swapped = fx.extract(*figure(BLUE, RED))                    # same colours, other layout
    other = fx.extract(*figure(WHITE, WHITE))
    s_same, s_swap, s_other = similarity(a, same_small), similarity(a, swapped), similarity(a, other)
    assert s_same > 0.95
    assert s_same > s_swap + 0.1, (s_same, s_swap)
    assert s_same > s_other + 0.3, (s_same, s_other)


def test_annotate_scales_boxes_to_the_image():
    fx = FeatureExtractor()
    img, (x1, y1, x2, y2) = figure(RED, BLUE)
    big = cv2.resize(img, (img.shape[1] * 3, img.shape[0] * 3), interpolation=cv2.INTER_NEAREST)
    # The detection refers to the 3x image, the features come from the 1x picture.
    det = Detection('person', 0.5, cx=(x1 + x2) * 1.5, cy=(y1 + y2) * 1.5, width=(x2 - x1) * 3,
                    height=(y2 - y1) * 3, image_width=big.shape[1], image_height=big.shape[0])
    out = fx.annotate(img, [det])
    assert similarity(out[0].feature, fx.extract(img, (x1, y1, x2, y2))) > 0.999
    assert fx.extract(img, (500, 500, 600, 600)) is None   # box outside the image


def test_bad_config_and_input():
    with pytest.raises(FeatureError, match='dim'):
        FeatureExtractor(FeatureConfig(dim=3))
    with pytest.raises(FeatureError, match='hue_bins'):
        FeatureExtractor(FeatureConfig(hue_bins=0))
    with pytest.raises(FeatureError, match='uint8'):
        FeatureExtractor().extract(np.zeros((10, 10, 3), np.float32), (0, 0, 5, 5))
    assert similarity(None, np.ones(3)) == 0.0
    assert similarity(np.ones(3), np.ones(4)) == 0.0


def det_at(bearing, elevation, feature=None, cls='person', conf=0.5, truth=-1, track=-1):
    return Detection(cls, conf, cx=100, cy=100, width=10, height=30, image_width=640,
                     image_height=360, feature=feature, bearing=bearing, elevation=elevation,
                     truth_id=truth, track_id=track)


def test_comparator_uses_appearance_and_position():
    fx = FeatureExtractor()
    f_red = fx.extract(*figure(RED, BLUE))
    f_white = fx.extract(*figure(WHITE, WHITE))
    comp = FeatureComparator()
    dets = [det_at(0.50, -0.05, f_white, truth=1), det_at(0.52, -0.05, f_red, truth=2),
            det_at(0.20, -0.05, f_red, truth=3)]
    # Appearance and position together pick the red figure near the bearing.
    m = comp.find(TargetQuery(feature=f_red, bearing=0.5, elevation=-0.05), dets)
    assert m.detection.truth_id == 2
    # Position alone picks the nearest.
    m = comp.find(TargetQuery(bearing=0.5, elevation=-0.05), dets)
    assert m.detection.truth_id == 1
    # Appearance alone cannot tell the two red ones apart but rejects the white one.
    m = comp.find(TargetQuery(feature=f_white), dets)
    assert m.detection.truth_id == 1
    # Far from every detection: not in view.
    assert comp.find(TargetQuery(bearing=-1.0, elevation=0.0), dets) is None
    # Class must match.
    assert comp.find(TargetQuery(bearing=0.5, elevation=-0.05, class_name='vehicle'), dets) is None


def test_comparator_track_continuity_breaks_ties():
    comp = FeatureComparator(ComparatorConfig(track_bonus=0.2))
    dets = [det_at(0.50, 0.0, track=4, truth=4), det_at(0.51, 0.0, track=7, truth=7)]
    q = TargetQuery(bearing=0.505, elevation=0.0, track_id=7)
    assert comp.find(q, dets).detection.truth_id == 7
    with pytest.raises(ValueError, match='appearance_weight'):
        FeatureComparator(ComparatorConfig(appearance_weight=2.0))


def test_tracker_follows_a_target_that_crosses_the_view():
    """A target crossing at 0.1 rad/s, seen every 0.5 s and then missed for 1.5 s: the tracker's
    motion estimate carries the expected direction on, so it is found again where it went, while
    a query that stays where the target was last seen would have lost it."""
    from ptz_common.head import HeadState
    from ptz_lea_node.task import TaskSpec
    from ptz_lea_node.tracker import TargetTracker
    tr = TargetTracker(FeatureComparator())
    head = lambda t: HeadState(zoom=4.0, hfov=0.26, stamp=t)
    tr.start(TaskSpec(target_id=1, bearing=0.0, elevation=-0.05, class_name='person'), head(0.0))
    for k in range(5):
        t = 0.5 * k
        assert tr.find([det_at(0.1 * t, -0.05)], head(t)) is not None
    assert tr.apparent_rate()[0] == pytest.approx(0.1, rel=0.05)
    # Missed for 1.5 s: the prediction has moved on with it ...
    assert tr.find([], head(3.5)) is None
    assert tr.predict(4.0).bearing == pytest.approx(0.4, abs=0.01)
    assert tr.predict(4.0).age == pytest.approx(2.0)
    m = tr.find([det_at(0.40, -0.05, truth=1), det_at(0.20, -0.05, truth=2)], head(4.0))
    assert m is not None and m.detection.truth_id == 1
    # ... and a look-alike where it was last seen is not taken for it.
    tr2 = TargetTracker(FeatureComparator())
    tr2.start(TaskSpec(target_id=1, bearing=0.0, elevation=-0.05, class_name='person'), head(0.0))
    for k in range(5):
        tr2.find([det_at(0.05 * k, -0.05)], head(0.5 * k))
    assert tr2.find([det_at(0.20, -0.05)], head(4.0)) is None
    # Once lost (widened) it no longer drives the head: no feed-forward on a guess.
    tr.widen()
    assert tr.apparent_rate() == (0.0, 0.0)


def test_feed_forward_keeps_pace_within_the_head_limits():
    from ptz_common.head import HeadState
    from ptz_lea_node.action import VelocityRequest
    h = HeadState(max_pan_rate=0.5, max_tilt_rate=0.3)
    stay = VelocityRequest(0.0, 0.0, 0.0, 0.5)
    assert stay.rates(h, (0.1, -0.02)) == pytest.approx((0.1, -0.02, 0.0))
    assert VelocityRequest(1.0, -1.0, 0.5, 0.5).rates(h, (0.1, -0.1)) == pytest.approx((0.5, -0.3, 0.5))


def test_tracker_predicts_an_unseen_target_from_the_assignments_velocity():
    """Before the first sighting, the assigned position moves on at the assignment's velocity
    from the decision's stamp (at most MAX_LEAD s), the gate's age counts from that stamp, and
    ``lead`` aims where the target will be when a slew there ends."""
    import dataclasses
    import math
    from ptz_common.angles import bearing_to_point
    from ptz_common.head import HeadState
    from ptz_lea_node.task import TaskSpec
    from ptz_lea_node.tracker import MAX_LEAD, TargetTracker
    head = lambda t, pan=0.0: HeadState(pan=pan, tilt=-0.064, zoom=1.0, hfov=1.0, stamp=t,
                                        mount_z=6.0)
    origin = (0.0, 0.0, 6.0)
    b0, e0 = bearing_to_point(origin, (80.0, 0.0, 0.85))     # a car's box centre 80 m east
    spec = TaskSpec(target_id=3, bearing=b0, elevation=e0, distance=80.0, class_name='vehicle',
                    velocity=(0.0, 10.0), stamp=2.0)          # driving north at 10 m/s
    tr = TargetTracker(FeatureComparator())
    tr.start(spec, head(2.0))
    assert tr.moving_unseen
    q = tr.predict(5.0)
    assert (q.bearing, q.elevation) == pytest.approx(bearing_to_point(origin, (80.0, 30.0, 0.85)))
    assert q.distance == pytest.approx(math.hypot(80.0, 30.0)) and q.age == pytest.approx(3.0)
    far = tr.predict(2.0 + MAX_LEAD + 5.0)                    # the guess stops at MAX_LEAD
    assert far.bearing == pytest.approx(math.atan2(10.0 * MAX_LEAD, 80.0))
    # From pan -1 rad at the head's 10 deg/s: the slew ends where the car has got to by then.
    h = head(2.0, pan=-1.0)
    lead = tr.lead(h)
    t = (lead.bearing + 1.0) / h.max_pan_rate
    assert h.max_pan_rate == pytest.approx(math.radians(10.0))
    assert lead.bearing == pytest.approx(math.atan2(10.0 * t, 80.0), abs=0.01)
    assert lead.bearing > tr.predict(2.0).bearing + 0.3
    # The car, seen where the prediction says, is found; where the assignment said, not.
    at = lambda b: det_at(b, q.elevation, cls='vehicle')
    assert tr.find([at(q.bearing)], head(5.0)) is not None
    tr.start(spec, head(2.0))
    assert tr.find([at(b0)], head(5.0)) is None
    # Without a stamp nothing is predicted: the assignment's bearing, age 0.
    tr.start(dataclasses.replace(spec, stamp=math.nan), head(2.0))
    assert not tr.moving_unseen and tr.predict(5.0).bearing == b0 and tr.predict(5.0).age == 0.0
