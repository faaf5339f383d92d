"""The one success rule in the world: AR(1) frame noise, streaks per camera-target pair on the
observed score, enhanced/VERA from them, the noise-free variant beside it."""
import math

import numpy as np
import pytest

from ptz_common.command import HeadCommand
from ptz_common.success import SuccessRule
from ptz_sim_node.confidence import ConfidenceParams, ar1_noise
from ptz_sim_node.world import World
from simtools import one_camera, person


def test_ar1_noise_is_stationary_with_the_asked_correlation():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(200_000)
    y = ar1_noise(x, rng.standard_normal(x.size), 0.5, 1.0)
    assert np.std(y) == pytest.approx(1.0, abs=0.01)
    assert np.corrcoef(x, y)[0, 1] == pytest.approx(math.exp(-0.5), abs=0.01)
    assert np.array_equal(ar1_noise(x, y, 0.5, 0.0), y)       # tau 0: independent frames


def test_world_frame_noise_is_correlated_over_the_frame_interval():
    w = World(one_camera([person(0, 60.0, 0.0)]), seed=3,
              params=ConfidenceParams(noise_correlation_time=1.0))
    for dt, rho in ((0.1, math.exp(-0.1)), (2.0, math.exp(-2.0))):
        prev, pairs = w._noise[0, 0, 0], []
        for _ in range(4000):
            w.advance(dt)
            pairs.append((prev, w._noise[0, 0, 0]))
            prev = w._noise[0, 0, 0]
        a = np.asarray(pairs)
        assert np.corrcoef(a[:, 0], a[:, 1])[0, 1] == pytest.approx(rho, abs=0.05)


def _zoomed(rule=SuccessRule(), sigma=0.0):
    w = World(one_camera([person(0, 100.0, 0.0, difficulty=0.0)]), seed=0,
              params=ConfidenceParams(noise_sigma=sigma), rule=rule)
    pan, tilt = w.pan_tilt_towards(0, w.target_center(0))
    w.command(0, HeadCommand.absolute(pan, tilt, 15.0))
    return w


def test_enhanced_after_confirm_frames_consecutive_frames_of_one_camera():
    w = _zoomed()
    assert w.success_rule == SuccessRule() and not w.enhanced()[0]
    w.advance(10.0)                      # zoomed in and still: frame 1 >= 0.9
    assert w.expected_confidence(0)[0] >= 0.9 and w.streaks()[0, 0] == 1
    w.advance(0.1)
    assert not w.enhanced()[0] and w.metrics().vera == 0.0
    w.advance(0.1)                       # third frame
    assert w.enhanced()[0] and w.enhanced_noise_free()[0]
    m = w.metrics()
    assert (m.num_enhanced, m.vera, m.num_enhanced_noise_free, m.vera_noise_free) == (1, 1.0, 1, 1.0)
    t = w.truth().targets[0]
    assert t.enhanced and t.enhanced_noise_free
    w.advance(0.0)                       # the same instant again is not a new frame
    assert w.streaks()[0, 0] == 3


def test_a_missed_frame_breaks_the_streak_and_the_rule_is_configurable():
    w = _zoomed(SuccessRule(confirm_frames=5))
    w.advance(10.0)
    w.advance(0.1)
    w.command(0, HeadCommand.absolute(1.0, 0.0, 15.0))   # look away: out of view, observed 0
    w.advance(10.0)
    assert w.streaks()[0, 0] == 0 and not w.enhanced()[0]
    with pytest.raises(TypeError, match='rule'):
        World(one_camera([person()]), rule=0.9)


def test_observed_rule_and_noise_free_rule_can_disagree():
    # A noisy detector near the threshold: the observed rule and the noise-free one differ,
    # and the world reports both.
    w = _zoomed(SuccessRule(threshold=0.95), sigma=1.0)
    w.advance(10.0)
    for _ in range(50):
        w.advance(0.5)
    exp = w.expected_confidence(0)[0]
    assert (exp >= 0.95) == bool(w.enhanced_noise_free()[0])
    obs = w.observed_confidence()
    assert obs.shape == (1, 1) and 0 <= obs[0, 0] <= 1
