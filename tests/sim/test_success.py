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
    # 2 s apart: frames of a 1 Hz camera (two per advance), which needs 10x fewer frames than
    # 10 Hz for the same correlation over the advance.
    for dt, rho, rate in ((0.1, math.exp(-0.1), 10.0), (2.0, math.exp(-2.0), 1.0)):
        w = World(one_camera([person(0, 60.0, 0.0)], frame_rate=rate), seed=3,
                  params=ConfidenceParams(noise_correlation_time=1.0))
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


def _held(rule=SuccessRule(), sigma=0.0, **kw):
    """A camera that starts zoomed in on a person it scores ~0.97 (noise-free with sigma 0)."""
    target = person(0, 100.0, 0.0, difficulty=0.0)
    probe = World(one_camera([target]), seed=0)
    pan, tilt = probe.pan_tilt_towards(0, probe.target_center(0))
    w = World(one_camera([target], pan=pan, tilt=tilt, zoom=15.0, **kw), seed=0,
              params=ConfidenceParams(noise_sigma=sigma), rule=rule)
    return w, pan, tilt


def test_enhanced_after_confirm_frames_consecutive_frames_of_one_camera():
    w, _, _ = _held()
    assert w.success_rule == SuccessRule() and not w.enhanced()[0]
    assert w.expected_confidence(0)[0] >= 0.9 and w.streaks()[0, 0] == 1   # frame 0
    w.advance(0.1)
    assert w.streaks()[0, 0] == 2 and not w.enhanced()[0] and w.metrics().vera == 0.0
    w.advance(0.05)                      # between frames: nothing new
    assert w.streaks()[0, 0] == 2 and not w.enhanced()[0]
    w.advance(0.05)                      # frame 2, at 0.2 s: the third frame
    assert w.enhanced()[0] and w.enhanced_noise_free()[0] and w.enhanced_at()[0] == pytest.approx(0.2)
    m = w.metrics()
    assert (m.num_enhanced, m.vera, m.num_enhanced_noise_free, m.vera_noise_free) == (1, 1.0, 1, 1.0)
    t = w.truth().targets[0]
    assert t.enhanced and t.enhanced_noise_free
    w.advance(0.0)                       # the same instant again is not a new frame
    assert w.streaks()[0, 0] == 3


@pytest.mark.parametrize('step', [0.001, 0.1, 0.07, 2.0])
def test_a_held_view_is_confirmed_at_the_same_simulated_time_whatever_the_steps(step):
    """The issue's check: 1 ms steps, 100 ms steps, odd steps and one 2 s call all confirm a
    held target at frame 2 (0.2 s at 10 Hz), never earlier, with the same frames taken."""
    w, _, _ = _held(sigma=0.3)
    t = 0.0
    while t < 2.0 - 1e-12:
        w.advance(min(step, 2.0 - t))
        t += step
        if w.enhanced()[0]:
            assert w.time >= 0.2 - 1e-9          # not before the third frame
    assert w.enhanced_at()[0] == pytest.approx(0.2, abs=1e-9)
    assert w.frames_taken == 21 and w.frame_index(0) == 20


def test_a_camera_frame_rate_sets_the_clock():
    w, _, _ = _held(frame_rate=25.0)
    w.advance(1.0)
    assert w.frames_taken == 26 and w.enhanced_at()[0] == pytest.approx(2 / 25)
    assert w.frame_time(0) == pytest.approx(1.0) and w.next_frame_time(0) == pytest.approx(1.04)


def test_a_missed_frame_breaks_the_streak_and_the_rule_is_configurable():
    w, pan, tilt = _held(SuccessRule(confirm_frames=5))
    w.advance(0.35)                                    # frames 0-3 qualify: 4 of 5
    assert w.streaks()[0, 0] == 4 and not w.enhanced()[0]
    w.set_head_pose(0, pan + 1.0, tilt, 15.0)          # look away: out of view, observed 0
    assert w.streaks()[0, 0] == 4                      # a pose set by hand is not a frame
    w.advance(0.1)                                     # frame 4 misses it
    assert w.streaks()[0, 0] == 0 and w.observed_confidence()[0, 0] == 0.0
    w.set_head_pose(0, pan, tilt, 15.0)
    w.advance(0.4)                                     # frames 5-8
    assert w.streaks()[0, 0] == 4 and not w.enhanced()[0]
    w.advance(0.1)
    assert w.enhanced()[0] and w.enhanced_at()[0] == pytest.approx(0.9)
    with pytest.raises(TypeError, match='rule'):
        World(one_camera([person()]), rule=0.9)


def test_observed_rule_and_noise_free_rule_can_disagree():
    # A noisy detector near the threshold: the observed rule and the noise-free one differ,
    # and the world reports both.
    w = _zoomed(SuccessRule(success_threshold=0.95), sigma=1.0)
    w.advance(10.0)
    for _ in range(50):
        w.advance(0.5)
    exp = w.expected_confidence(0)[0]
    assert (exp >= 0.95) == bool(w.enhanced_noise_free()[0])
    obs = w.observed_confidence()
    assert obs.shape == (1, 1) and 0 <= obs[0, 0] <= 1
