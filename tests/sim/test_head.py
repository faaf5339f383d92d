"""Head kinematics: speed limits, mechanical limits, deadman durations, log-space zoom, presets,
and rejection of invalid commands."""
import math

import numpy as np
import pytest

from ptz_common.command import CommandError, HeadCommand
from ptz_sim_node.world import World
from simtools import DEG, one_camera, person

MAX = 10 * DEG


IDEAL = dict(max_pan_accel=math.inf, max_tilt_accel=math.inf, max_zoom_accel=math.inf, focus_time=0.0)


def world(**cam):
    """A head with instant speed changes: these tests pin speeds, limits, durations and log
    zoom exactly; test_dynamics.py covers the default finite acceleration and focus time."""
    return World(one_camera([person()], **{**IDEAL, **cam}), seed=0)


def test_velocity_runs_for_its_duration_then_stops():
    w = world()
    w.command(0, HeadCommand.velocity(pan_rate=0.1, duration=2.0))
    w.advance(1.0)
    st = w.head_state(0)
    assert st.pan == pytest.approx(0.1) and st.moving and st.pan_rate == pytest.approx(0.1)
    w.advance(5.0)
    st = w.head_state(0)
    assert st.pan == pytest.approx(0.2) and not st.moving and st.pan_rate == 0.0


def test_rates_are_capped_at_the_head_maximum():
    w = world()
    w.command(0, HeadCommand.velocity(pan_rate=5.0, tilt_rate=-5.0, duration=1.0))
    w.advance(1.0)
    st = w.head_state(0)
    assert st.pan == pytest.approx(MAX) and st.tilt == pytest.approx(-MAX)
    w.command(0, HeadCommand.absolute(pan=1.0, tilt=0.0, pan_rate=100.0))
    w.advance(1.0)
    assert w.head_state(0).pan == pytest.approx(2 * MAX)


def test_velocity_past_a_limit_stops_at_the_limit():
    w = world(tilt=30 * DEG)
    w.command(0, HeadCommand.velocity(tilt_rate=MAX, duration=10.0))
    w.advance(10.0)
    st = w.head_state(0)
    assert st.tilt == pytest.approx(35 * DEG) and not st.moving
    w = world(pan=170 * DEG)
    w.command(0, HeadCommand.velocity(pan_rate=MAX, duration=60.0))
    for _ in range(20):
        w.advance(0.5)
        assert w.head_state(0).pan <= 175 * DEG + 1e-12
    assert w.head_state(0).pan == pytest.approx(175 * DEG) and not w.head_state(0).moving


def test_absolute_targets_are_clamped_and_reached_at_max_speed():
    w = world()
    w.command(0, HeadCommand.absolute(pan=-3.5, tilt=-1.0, zoom=99.0))
    w.advance(4.0)
    st = w.head_state(0)
    # -3.5 rad wraps to +2.78 rad (inside the +-175 deg range), so the head turns the + way.
    assert st.pan == pytest.approx(4 * MAX) and st.moving          # slewing at 10 deg/s
    w.advance(100.0)
    st = w.head_state(0)
    # Tilt and zoom clamp to their limits.
    assert st.pan == pytest.approx(math.remainder(-3.5, 2 * math.pi))
    assert st.tilt == pytest.approx(-35 * DEG) and st.zoom == pytest.approx(30.0) and not st.moving


def test_zoom_moves_in_log_space_over_the_traverse_time():
    w = world()
    zoom_time = w.scenario.cameras[0].zoom_time
    w.command(0, HeadCommand.velocity(zoom_rate=1.0, duration=zoom_time / 2))
    w.advance(zoom_time / 2)
    assert w.head_state(0).zoom == pytest.approx(math.sqrt(30.0))     # halfway in log space
    w.command(0, HeadCommand.velocity(zoom_rate=1.0, duration=10 * zoom_time))
    w.advance(10 * zoom_time)
    assert w.head_state(0).zoom == pytest.approx(30.0)
    w.command(0, HeadCommand.velocity(zoom_rate=-0.5, duration=zoom_time))
    w.advance(zoom_time)
    assert w.head_state(0).zoom == pytest.approx(math.sqrt(30.0))


def test_one_long_advance_equals_many_short_ones():
    a, b = world(), world()
    for w in (a, b):
        w.command(0, HeadCommand.velocity(pan_rate=0.13, tilt_rate=-0.07, zoom_rate=0.6, duration=2.35))
    a.advance(3.0)
    for _ in range(30):
        b.advance(0.1)
    np.testing.assert_allclose(a.head.pos, b.head.pos, atol=1e-12)


def test_relative_stop_and_presets():
    w = world()
    w.command(0, HeadCommand.relative(pan=0.2, tilt=-0.1, zoom=4.0))
    w.advance(30.0)
    st = w.head_state(0)
    assert (st.pan, st.tilt, st.zoom) == (pytest.approx(0.2), pytest.approx(-0.1), pytest.approx(5.0))
    w.command(0, HeadCommand(mode=HeadCommand.PRESET_SET, preset=7))
    w.command(0, HeadCommand.velocity(pan_rate=0.1, duration=5.0))
    w.advance(1.0)
    w.command(0, HeadCommand.stop())
    w.advance(1.0)
    assert w.head_state(0).pan == pytest.approx(0.3) and not w.head_state(0).moving
    w.command(0, HeadCommand(mode=HeadCommand.PRESET_GOTO, preset=7))
    w.advance(30.0)
    assert w.head_state(0).pan == pytest.approx(0.2) and w.head_state(0).zoom == pytest.approx(5.0)
    w.command(0, HeadCommand(mode=HeadCommand.PRESET_CLEAR, preset=7))
    with pytest.raises(CommandError, match='preset: 7 is not set'):
        w.command(0, HeadCommand(mode=HeadCommand.PRESET_GOTO, preset=7))


@pytest.mark.parametrize('cmd, field', [
    (HeadCommand(mode=9), 'mode'),
    (HeadCommand.velocity(pan_rate=float('nan')), 'pan_rate'),
    (HeadCommand.velocity(pan_rate=0.1, duration=0.0), 'duration'),
    (HeadCommand.absolute(pan=0.1, tilt=float('inf')), 'tilt'),
    (HeadCommand.absolute(pan=0.1, tilt=0.0, zoom=-2.0), 'zoom'),
    (HeadCommand.absolute(pan=0.1, tilt=0.0, pan_rate=-1.0), 'pan_rate'),
    (HeadCommand(mode=HeadCommand.PRESET_SET, preset=0), 'preset'),
])
def test_invalid_commands_are_rejected_naming_the_field_and_leave_the_head_unchanged(cmd, field):
    w = world()
    w.command(0, HeadCommand.velocity(pan_rate=0.05, duration=10.0))
    w.advance(1.0)
    before = w.head.copy()
    with pytest.raises(CommandError, match=f'^{field}:'):
        w.command(0, cmd)
    for name in ('pos', 'mode', 'rate', 'remaining', 'target'):
        np.testing.assert_array_equal(getattr(w.head, name), getattr(before, name))
    w.advance(1.0)
    assert w.head_state(0).pan == pytest.approx(0.1)      # the earlier command carries on


def test_velocity_fast_path_equals_the_command():
    a, b = world(), world()
    a.command(0, HeadCommand.velocity(pan_rate=0.5, tilt_rate=-0.05, zoom_rate=3.0, duration=1.3))
    b.velocity(0, 0.5, -0.05, 3.0, 1.3)
    for name in ('mode', 'rate', 'remaining'):
        np.testing.assert_array_equal(getattr(a.head, name), getattr(b.head, name))
    with pytest.raises(CommandError, match='^velocity: .*duration > 0'):
        b.velocity(0, 0.1, 0.0, 0.0, 0.0)
