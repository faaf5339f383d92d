"""ptz_common: the head integrator shared by the simulator and the emulators."""
import math

import numpy as np
import pytest

from ptz_common.command import CommandError, HeadCommand
from ptz_common.kinematics import AXIS_GOTO, AXIS_IDLE, Axis, HeadArrays, advance, apply_command

LO = np.array([[-3.0, -0.6, 0.0]])
HI = np.array([[3.0, 0.6, math.log(30.0)]])
MX = np.array([[0.2, 0.2, math.log(30.0) / 3.5]])


def head():
    return HeadArrays.at([[0.0, 0.0, 0.0]])


def test_velocity_runs_for_its_duration_exactly():
    a, b = head(), head()
    apply_command(a, 0, HeadCommand.velocity(0.1, -0.05, 0.5, duration=1.0), LO, HI, MX, {})
    apply_command(b, 0, HeadCommand.velocity(0.1, -0.05, 0.5, duration=1.0), LO, HI, MX, {})
    advance(a, LO, HI, 2.0)
    for _ in range(20):
        advance(b, LO, HI, 0.1)
    assert np.allclose(a.pos, b.pos)
    assert a.pos[0] == pytest.approx([0.1, -0.05, 0.5 * MX[0, 2]])
    assert np.all(a.mode == AXIS_IDLE)


def test_rates_and_targets_are_clamped_to_the_limits():
    h = head()
    apply_command(h, 0, HeadCommand.velocity(5.0, 0, 0, duration=100.0), LO, HI, MX, {})
    assert h.rate[0, 0] == pytest.approx(0.2)
    advance(h, LO, HI, 100.0)
    assert h.pos[0, 0] == pytest.approx(3.0) and h.mode[0, 0] == AXIS_IDLE  # stalls at the stop
    apply_command(h, 0, HeadCommand.absolute(0.0, 2.0, 100.0), LO, HI, MX, {})
    assert h.target[0, 1] == pytest.approx(0.6) and h.target[0, 2] == pytest.approx(math.log(30))


def test_goto_reaches_target_at_capped_speed_and_presets():
    h, presets = head(), {}
    apply_command(h, 0, HeadCommand.absolute(1.0, 0.0, 0.0, pan_rate=0.1), LO, HI, MX, presets)
    advance(h, LO, HI, 5.0)
    assert h.pos[0, 0] == pytest.approx(0.5) and h.mode[0, 0] == AXIS_GOTO
    advance(h, LO, HI, 5.0)
    assert h.pos[0, 0] == pytest.approx(1.0) and h.mode[0, 0] == AXIS_IDLE
    apply_command(h, 0, HeadCommand.preset_set(3), LO, HI, MX, presets)
    apply_command(h, 0, HeadCommand.absolute(0.0, 0.0), LO, HI, MX, presets)
    advance(h, LO, HI, 20.0)
    apply_command(h, 0, HeadCommand.preset_goto(3), LO, HI, MX, presets)
    advance(h, LO, HI, 20.0)
    assert h.pos[0, 0] == pytest.approx(1.0)
    with pytest.raises(CommandError, match='preset: 4 is not set'):
        apply_command(h, 0, HeadCommand.preset_goto(4), LO, HI, MX, presets)


def test_invalid_command_leaves_head_unchanged():
    h = head()
    apply_command(h, 0, HeadCommand.velocity(0.1, 0, 0, 1.0), LO, HI, MX, {})
    before = h.copy()
    with pytest.raises(CommandError):
        apply_command(h, 0, HeadCommand.velocity(math.nan, 0, 0, 1.0), LO, HI, MX, {})
    assert np.array_equal(before.rate, h.rate) and np.array_equal(before.mode, h.mode)


def test_axis_jog_slew_stop_and_limits():
    ax = Axis(-10.0, 10.0, position=20.0)
    assert ax.position == 10.0                      # clamped into the limits
    ax.jog(-4.0)
    ax.step(1.0)
    assert ax.position == pytest.approx(6.0) and ax.moving and ax.velocity == -4.0
    ax.step(10.0)
    assert ax.position == -10.0 and not ax.moving   # stops at the mechanical limit
    ax.slew(5.0, 3.0)
    assert ax.target == 5.0
    ax.step(2.0)
    assert ax.position == pytest.approx(-4.0)
    ax.step(10.0)
    assert ax.position == 5.0 and ax.target is None and not ax.moving
    ax.jog(1.0, duration=0.5)
    ax.step(2.0)
    assert ax.position == pytest.approx(5.5) and not ax.moving
    ax.jog(1.0)
    ax.stop()
    ax.step(1.0)
    assert ax.position == pytest.approx(5.5)
    assert ax.travelled == pytest.approx(4.0 + 16.0 + 6.0 + 9.0 + 0.5)
    with pytest.raises(ValueError, match='slew speed'):
        ax.slew(0.0, 0.0)
    with pytest.raises(ValueError, match='lo < hi'):
        Axis(1.0, 1.0)


# ---------------------------------------------------------------------------------------------
# Finite acceleration (the simulator's heads): exact piecewise-quadratic integration.

from ptz_common import kinematics as K  # noqa: E402

ACC = np.array([[0.5, 0.5, 5.0]])        # rad/s^2, rad/s^2, ln-zoom/s^2


def test_velocity_move_ramps_runs_and_brakes_after_its_duration():
    h = head()
    apply_command(h, 0, HeadCommand.velocity(0.2, 0, 0, duration=2.0), LO, HI, MX, {})
    advance(h, LO, HI, 0.2, ACC)                          # ramping: x = a t^2 / 2, v = a t
    assert h.pos[0, 0] == pytest.approx(0.5 * 0.5 * 0.2 ** 2) and h.current[0, 0] == pytest.approx(0.1)
    advance(h, LO, HI, 1.8, ACC)                          # the duration is over: still at speed
    assert h.current[0, 0] == pytest.approx(0.2)
    advance(h, LO, HI, 0.2, ACC)                          # braking, as a head told to stop
    assert h.current[0, 0] == pytest.approx(0.1) and h.mode[0, 0] != AXIS_IDLE
    advance(h, LO, HI, 5.0, ACC)
    # Ramp-up loss equals braking overrun: the distance is rate x duration.
    assert h.pos[0, 0] == pytest.approx(0.2 * 2.0, abs=1e-12) and h.current[0, 0] == 0.0
    assert h.mode[0, 0] == AXIS_IDLE and h.still[0, 0] == pytest.approx(5.0 - 0.2)


@pytest.mark.parametrize('distance, t_expected', [
    (1.0, 1.0 / 0.2 + 0.2 / 0.5),                         # trapezoid: D / v + v / a
    (0.05, 2 * math.sqrt(0.05 / 0.5)),                   # triangle: 2 sqrt(D / a)
])
def test_goto_is_trapezoidal_with_the_speed_cap(distance, t_expected):
    h = head()
    apply_command(h, 0, HeadCommand.absolute(distance, 0.0, 0.0), LO, HI, MX, {})
    dt, t, pos, vmax = 0.001, 0.0, [0.0], 0.0
    while h.mode[0, 0] != AXIS_IDLE and t < 20:
        advance(h, LO, HI, dt, ACC)
        t += dt
        pos.append(h.pos[0, 0])
        vmax = max(vmax, abs(h.current[0, 0]))
    assert t == pytest.approx(t_expected, abs=2e-3) and h.pos[0, 0] == h.target[0, 0] == pytest.approx(distance)
    assert vmax <= 0.2 + 1e-12
    acc = np.diff(pos, 2) / dt ** 2
    assert np.max(np.abs(acc)) <= 0.5 * 1.0001 + 1e-6


def _random_heads(rng, n):
    h = HeadArrays.at(np.zeros((n, 3)))
    h.pos = rng.uniform(LO, HI, (n, 3))
    h.current = rng.uniform(-0.3, 0.3, (n, 3)) * (rng.random((n, 3)) < 0.6)
    lo, hi, mx = np.repeat(LO, n, 0), np.repeat(HI, n, 0), np.repeat(MX, n, 0)
    for c in range(n):
        k = rng.integers(4)
        if k == 0:
            cmd = HeadCommand.velocity(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-1, 1), duration=rng.uniform(0.05, 3))
        elif k == 1:
            cmd = HeadCommand.absolute(rng.uniform(-3, 3), rng.uniform(-0.6, 0.6), rng.uniform(1, 30),
                                       pan_rate=rng.uniform(0, 0.2))
        elif k == 2:
            cmd = HeadCommand.stop()
        else:
            cmd = HeadCommand.relative(rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.2), rng.uniform(-3, 3))
        apply_command(h, c, cmd, lo, hi, mx, {}, np.repeat(ACC, n, 0))
    return h, lo, hi, np.repeat(ACC, n, 0)


def test_one_long_advance_equals_many_short_ones_and_scalar_equals_vector():
    rng = np.random.default_rng(1)
    h, lo, hi, acc = _random_heads(rng, 40)             # 120 axes: the vectorised path
    long_, short = h.copy(), h.copy()
    advance(long_, lo, hi, 2.0, acc)
    for _ in range(20):
        advance(short, lo, hi, 0.1, acc)
    np.testing.assert_allclose(long_.pos, short.pos, atol=1e-9)
    np.testing.assert_allclose(long_.current, short.current, atol=1e-9)
    assert np.array_equal(long_.mode, short.mode)
    np.testing.assert_allclose(long_.still, short.still, atol=1e-9)
    assert np.all(long_.pos >= lo - 1e-12) and np.all(long_.pos <= hi + 1e-12)
    for c in range(40):                                 # one head at a time: the scalar path
        one = HeadArrays(**{f: getattr(h, f)[c:c + 1].copy() for f in
                            ('pos', 'mode', 'rate', 'remaining', 'target', 'current', 'still')})
        advance(one, lo[c:c + 1], hi[c:c + 1], 2.0, acc[c:c + 1])
        np.testing.assert_allclose(one.pos[0], long_.pos[c], atol=1e-9)
        np.testing.assert_allclose(one.current[0], long_.current[c], atol=1e-9)
        assert np.array_equal(one.mode[0], long_.mode[c])
        np.testing.assert_allclose(one.still[0], long_.still[c], atol=1e-9)


def test_infinite_acceleration_is_the_linear_integrator():
    rng = np.random.default_rng(2)
    for n in (3, 40):
        h, lo, hi, _ = _random_heads(rng, n)
        h.current[...] = 0.0
        a, b = h.copy(), h.copy()
        advance(a, lo, hi, 1.3)
        advance(b, lo, hi, 1.3, np.full(lo.shape, math.inf))
        np.testing.assert_allclose(a.pos, b.pos, atol=1e-12)
        np.testing.assert_allclose(a.current, b.current, atol=1e-12)
        assert np.array_equal(a.mode, b.mode)


def test_velocity_into_a_limit_stalls_there_with_acceleration():
    h = head()
    apply_command(h, 0, HeadCommand.velocity(0.2, 0, 0, duration=100.0), LO, HI, MX, {})
    advance(h, LO, HI, 100.0, ACC)
    assert h.pos[0, 0] == 3.0 and h.current[0, 0] == 0.0 and h.mode[0, 0] == AXIS_IDLE


def test_stop_brakes_with_finite_acceleration_and_axis_accel():
    h = head()
    apply_command(h, 0, HeadCommand.velocity(0.2, 0, 0, duration=5.0), LO, HI, MX, {})
    advance(h, LO, HI, 1.0, ACC)
    apply_command(h, 0, HeadCommand.stop(), LO, HI, MX, {}, ACC)
    assert h.current[0, 0] == pytest.approx(0.2)         # still turning: it brakes
    x = h.pos[0, 0]
    advance(h, LO, HI, 1.0, ACC)
    assert h.pos[0, 0] == pytest.approx(x + 0.2 ** 2 / (2 * 0.5)) and h.current[0, 0] == 0.0
    ax = Axis(-10.0, 10.0, accel=2.0)
    ax.jog(4.0)
    ax.step(1.0)
    assert ax.position == pytest.approx(1.0) and ax.moving
    ax.stop()
    ax.step(0.5)
    assert ax.moving
    ax.step(5.0)
    assert not ax.moving and ax.position == pytest.approx(1.0 + 2.0 ** 2 / (2 * 2.0))   # brakes from 2/s
    with pytest.raises(ValueError, match='accel'):
        Axis(0.0, 1.0, accel=0.0)


def test_vector_and_scalar_agree_on_stalls_and_reversals_near_the_limits():
    rng = np.random.default_rng(7)
    n = 60
    h = HeadArrays.at(np.zeros((n, 3)))
    lo, hi, mx, acc = np.repeat(LO, n, 0), np.repeat(HI, n, 0), np.repeat(MX, n, 0), np.repeat(ACC, n, 0)
    near_hi = rng.random((n, 3)) < 0.5
    h.pos = np.where(near_hi, hi - rng.uniform(0, 0.05, (n, 3)), lo + rng.uniform(0, 0.05, (n, 3)))
    h.pos[:5] = np.where(near_hi[:5], hi[:5], lo[:5])                  # some exactly at a stop
    h.current = rng.uniform(-0.3, 0.3, (n, 3))                          # reversals and overshoots
    for c in range(n):
        apply_command(h, c, HeadCommand.velocity(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-1, 1),
                                                 duration=rng.uniform(0.05, 2)), lo, hi, mx, {}, acc)
    for dt in (0.05, 0.4, 3.0):
        vec = h.copy()
        advance(vec, lo, hi, dt, acc)
        assert np.all(vec.pos >= lo) and np.all(vec.pos <= hi)
        for c in range(n):
            one = HeadArrays(**{f: getattr(h, f)[c:c + 1].copy() for f in
                                ('pos', 'mode', 'rate', 'remaining', 'target', 'current', 'still')})
            advance(one, lo[c:c + 1], hi[c:c + 1], dt, acc[c:c + 1])
            np.testing.assert_allclose(one.pos[0], vec.pos[c], atol=1e-9)
            np.testing.assert_allclose(one.current[0], vec.current[c], atol=1e-9)
            assert np.array_equal(one.mode[0], vec.mode[c])
            np.testing.assert_allclose(one.still[0], vec.still[c], atol=1e-9)
