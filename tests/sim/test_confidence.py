"""The detector-confidence model: monotone in the right directions, calibrated as the issue asks
(wide views of typical targets 0.3-0.85, a well-framed zoomed view above 0.9)."""
import math

import numpy as np
import pytest

from ptz_sim_node import confidence as cm
from ptz_common.command import HeadCommand
from ptz_sim_node.suites import suite
from ptz_sim_node.world import World
from simtools import DEG, one_camera, person

P = cm.DEFAULT_PARAMS


def conf(**kw):
    args = dict(h_px=100.0, frac_h=100 / 1080, x_off=0.0, y_off=0.0, inside=1.0, occluded=0.0,
                blur_px=0.0, distance=100.0, visibility_km=math.inf, difficulty=0.3)
    args.update(kw)
    return float(cm.expected_confidence(**args))


def test_bigger_is_never_worse_until_the_box_fills_the_frame():
    h = np.linspace(1, P.close_start * 1080, 400)
    c = cm.expected_confidence(h, h / 1080, 0, 0, 1, 0, 0, 100, math.inf, 0.5)
    assert np.all(np.diff(c) >= 0)
    assert conf(h_px=1000, frac_h=1000 / 1080) < conf(h_px=600, frac_h=600 / 1080)   # too close


def test_centred_unoccluded_still_clear_easy_is_never_worse():
    offs = np.linspace(0, 0.5, 50)
    assert np.all(np.diff(cm.expected_confidence(100, 0.1, offs, offs, 1, 0, 0, 100, math.inf, 0.3)) <= 0)
    assert np.all(np.diff(cm.expected_confidence(100, 0.1, 0, 0, np.linspace(0, 1, 50), 0, 0, 100, math.inf, 0.3)) >= 0)
    assert np.all(np.diff(cm.expected_confidence(100, 0.1, 0, 0, 1, np.linspace(0, 1, 50), 0, 100, math.inf, 0.3)) <= 0)
    assert np.all(np.diff(cm.expected_confidence(100, 0.1, 0, 0, 1, 0, np.linspace(0, 80, 50), 100, math.inf, 0.3)) <= 0)
    assert np.all(np.diff(cm.expected_confidence(100, 0.1, 0, 0, 1, 0, 0, 100, math.inf, np.linspace(0, 1, 50))) <= 0)
    assert np.all(np.diff(cm.expected_confidence(100, 0.1, 0, 0, 1, 0, 0, 100, np.geomspace(0.5, 50, 50), 0.3)) >= 0)
    assert conf(inside=0.0) == 0.0


def test_noise_stays_in_range_and_is_centred_in_logit_space():
    rng = np.random.default_rng(0)
    e = np.full(20000, 0.7)
    noisy = cm.noisy_confidence(e, rng.standard_normal(e.shape))
    assert noisy.min() > 0 and noisy.max() < 1
    assert np.median(noisy) == pytest.approx(0.7, abs=0.01)
    assert cm.noisy_confidence(np.zeros(3), np.ones(3)).tolist() == [0, 0, 0]


def _aim(w, c, tid, frac=None, zoom=None):
    p = w.target_center(tid)
    pan, tilt = w.pan_tilt_towards(c, p)
    if zoom is None:
        i = w.target_ids.index(tid)
        d = float(np.linalg.norm(p - w.cam.position[c]))
        f_wide = 960 / math.tan(30 * DEG)
        zoom = min(30.0, max(1.0, frac * 1080 * d / (w.tgt.size[i, 2] * f_wide)))
    # Put there still (as a finished absolute move leaves it), not slewed there: the slew is
    # the head model's, tested in test_kinematics; this is the confidence at the pose.
    w.set_head_pose(c, pan, tilt, zoom)
    return float(w.expected_confidence(c)[w.target_ids.index(tid)])


def test_world_zooming_in_on_a_centred_target_never_lowers_confidence():
    w = World(one_camera([person(0, 150.0, 20.0, difficulty=0.7)]), seed=0)
    last = 0.0
    for z in np.geomspace(1, 30, 25):
        c = _aim(w, 0, 0, zoom=float(z))
        frac = w.view().full_h[0, 0] / 1080
        if frac > P.close_start:
            break
        assert c >= last - 1e-12
        last = c
    assert last > 0.9


def test_world_closer_target_never_scores_lower():
    scores = []
    for x in (250, 200, 150, 100, 70, 50, 35):
        w = World(one_camera([person(0, float(x), 0.0)], tilt=-math.atan2(5.15, x)), seed=0)
        scores.append(float(w.expected_confidence(0)[0]))
    assert all(b >= a for a, b in zip(scores, scores[1:]))


def test_head_motion_blurs():
    w = World(one_camera([person(0, 100.0, 0.0)], tilt=-math.atan2(5.15, 100), zoom=5.0), seed=0)
    still = float(w.expected_confidence(0)[0])
    w.command(0, HeadCommand.velocity(pan_rate=0.05, duration=5.0))
    w.advance(0.05)
    assert float(w.expected_confidence(0)[0]) < still


@pytest.mark.slow
def test_calibration_wide_views_and_well_framed_zoomed_views():
    """Wide views of the base suite's targets score 0.3-0.85 (5th-95th percentile) and every
    target, centred and zoomed to ~45 % of the image height (or full zoom), exceeds 0.9."""
    wide, framed = [], []
    for s in suite('base', seed=0)[::5]:
        w = World(s, seed=0)
        e = w.view().expected
        wide += list(e.max(axis=0)[w.view().in_view.any(axis=0)])
        for tid in w.target_ids:
            c = int(np.argmax(w.view().expected[:, w.target_ids.index(tid)]))
            framed.append(_aim(w, c, tid, frac=0.45))
    lo, hi = np.quantile(wide, [0.05, 0.95])
    assert 0.3 <= lo and hi <= 0.85
    assert min(framed) > 0.9


def test_haze_raises_the_pixels_needed_and_zoom_beats_it():
    """Meteorological visibility: the same box scores lower in haze, the more so the farther the
    target, but more pixels (zoom) bring it back above 0.9 - haze no longer caps confidence."""
    assert conf(visibility_km=2.0) < conf(visibility_km=20.0) < conf()
    assert conf(visibility_km=2.0, distance=300.0) < conf(visibility_km=2.0, distance=100.0)
    # h50 grows by exp(3.912 d / V): at 200 m in 2 km visibility, x1.48.
    assert cm.size_term(15 * 1.48, 0.0, P, cm.haze_optical_depth(200.0, 2.0)) == pytest.approx(0.5, abs=0.01)
    hazy = one_camera([person(0, 200.0, 0.0, difficulty=1.0)], visibility_km=1.5)
    w = World(hazy, seed=0)
    clear = World(one_camera([person(0, 200.0, 0.0, difficulty=1.0)]), seed=0)
    assert _aim(w, 0, 0, zoom=1.0) < _aim(clear, 0, 0, zoom=1.0)
    assert _aim(w, 0, 0, zoom=30.0) > 0.9
