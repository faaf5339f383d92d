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
