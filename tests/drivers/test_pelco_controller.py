"""PelcoController in a closed loop with the emulator core, on simulated time (no port, no
threads): limits hold, the deadman stops, positions come back in REP 103 units."""
import math

import pytest

from ptz_common import command as pt
from ptz_common import defaults
from ptz_common.head import STATUS_FAULT, STATUS_OK, STATUS_STALE, HeadLimits, Mount
from ptz_common.optics import Optics
from ptz_pelco_driver import pelco_d as pd
from ptz_pelco_driver.pelco_calibration import PelcoCalibration
from ptz_pelco_driver.pelco_controller import ControllerConfig, PelcoController
from ptz_pelco_driver.pelco_emulator import EmulatorConfig, HeadConfig, PelcoEmulator

D = math.radians
LIMITS = HeadLimits(pan_min=D(-20), pan_max=D(20), tilt_min=D(-10), tilt_max=D(15), zoom_min=1.0,
                    zoom_max=10.0)


class Loop:
    """Controller -> frames -> emulator -> replies -> controller, stepping simulated time."""

    def __init__(self, cfg=ControllerConfig(), limits=LIMITS, head=HeadConfig(), poll=0.1):
        self.ctl = PelcoController('cam0', cfg, PelcoCalibration(), limits, Optics(), Mount())
        self.emu = PelcoEmulator(EmulatorConfig(heads=(head,), baudrate=9600))
        self.head = self.emu.heads[head.address]
        self.decoder = pd.Decoder()
        self.t = 0.0
        self.poll = poll
        self.next_poll = 0.0
        self.max_pan = -math.inf
        self.min_pan = math.inf
        self.max_tilt = -math.inf

    @property
    def pan(self):      # REP 103 pan of the emulated head (the default calibration inverts)
        return -math.radians(self.head.pan.position)

    @property
    def tilt(self):
        return math.radians(self.head.tilt.position)

    def send(self, outs):
        for o in outs:
            self.emu.receive(o.frame, self.t)

    def command(self, **kw):
        res = self.ctl.command(pt.HeadCommand(**kw), self.t)
        self.send(res.frames)
        return res

    def _poll(self):
        for kind in ('pan', 'tilt', 'zoom'):
            self.emu.receive(pd.query(self.ctl.address, kind), self.t)
            out = self.emu.output(self.t + 1.0)
            for r in self.decoder.feed(out):
                self.ctl.on_reading(r.kind, r.value, self.t)

    def run(self, seconds, dt=0.02, every=None, each=None, tick_every=None):
        """``tick_every``: the driver's guard runs only this often (a starved driver)."""
        end = self.t + seconds
        next_each = next_tick = self.t
        while self.t < end - 1e-9:
            if each is not None and self.t >= next_each - 1e-9:
                each()
                next_each += every
            if self.t >= self.next_poll - 1e-9:
                self._poll()
                self.next_poll += self.poll
            if tick_every is None or self.t >= next_tick - 1e-9:
                self.send(self.ctl.tick(self.t))
                next_tick += tick_every or 0.0
            self.t += dt
            self.emu.step(self.t)
            self.max_pan = max(self.max_pan, self.pan)
            self.min_pan = min(self.min_pan, self.pan)
            self.max_tilt = max(self.max_tilt, self.tilt)

    def state(self):
        return self.ctl.state(self.t, 0.0, True, '')


def test_velocity_needs_a_position_reading_first():
    loop = Loop()
    res = loop.command(mode=pt.MODE_VELOCITY, pan_rate=0.1, duration=1.0)
    assert res.error and 'no fresh pan reading' in res.error and not res.frames


def test_velocity_moves_and_state_reports_rep103():
    loop = Loop()
    loop.run(0.2)
    keep = lambda: loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(5), tilt_rate=D(-2), duration=0.3)
    loop.run(1.0, every=0.1, each=keep)
    assert loop.pan == pytest.approx(D(5), abs=D(0.6))       # counter-clockwise = head "left"
    assert loop.tilt == pytest.approx(D(-2), abs=D(0.3))
    st = loop.state()
    assert st.pan == pytest.approx(loop.pan, abs=D(0.6)) and st.moving
    assert st.pan_rate == pytest.approx(D(5), rel=0.03) and st.status == STATUS_OK
    assert st.pan_max == LIMITS.pan_max and st.hfov == pytest.approx(defaults.HFOV_WIDE, rel=1e-3)


@pytest.mark.parametrize('rate', [D(10), D(-10)])
def test_limits_hold_under_sustained_velocity(rate):
    loop = Loop()
    loop.run(0.2)
    keep = lambda: loop.command(mode=pt.MODE_VELOCITY, pan_rate=rate, tilt_rate=D(10), duration=0.5)
    loop.run(5.0, every=0.1, each=keep)
    assert loop.max_pan <= LIMITS.pan_max and loop.min_pan >= LIMITS.pan_min
    assert loop.max_tilt <= LIMITS.tilt_max
    assert abs(loop.pan) > D(18.0)          # it did drive up to the limit
    assert loop.tilt > D(13.0)
    assert not loop.head.pan.moving and not loop.head.tilt.moving


@pytest.mark.parametrize('approach', [0.5, 0.0])
def test_a_starved_guard_cannot_let_a_jog_through_when_the_head_slows_near_limits(approach):
    """Commands and guard ticks come only every 0.44 s (limit_lookahead 0.15 s): at full speed
    up to the limit a jog overshoots; slowed near it (limit_approach_time 0.5 s) it cannot."""
    loop = Loop(cfg=ControllerConfig(limit_approach_time=approach, command_timeout=1.0))
    loop.run(0.2)
    keep = lambda: loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(-10), tilt_rate=D(10), duration=1.0)
    loop.run(6.0, every=0.44, each=keep, tick_every=0.44)
    if approach:
        assert loop.max_tilt <= LIMITS.tilt_max and loop.min_pan >= LIMITS.pan_min
        assert loop.tilt > D(14.0) and loop.pan < D(-19.0)    # and it did get close
    else:
        assert loop.max_tilt > LIMITS.tilt_max + D(1.0)


def test_near_a_limit_the_jog_is_slowed_and_said_so():
    loop = Loop(head=HeadConfig(tilt_deg=12.0))
    loop.run(0.2)
    res = loop.command(mode=pt.MODE_VELOCITY, tilt_rate=D(10), duration=1.0)
    assert res.notes == ['tilt slowed near the configured limit']
    # 3 deg of room over limit_lookahead + limit_approach_time (0.65 s): at most 4.6 deg/s
    assert 0 < loop.ctl._motion.tilt_rate <= D(3.0) / 0.65
    far = loop.command(mode=pt.MODE_VELOCITY, tilt_rate=D(-10), duration=1.0)
    assert far.notes == [] and loop.ctl._motion.tilt_rate == pytest.approx(D(-10))


def test_at_the_limit_only_the_blocked_direction_is_refused():
    loop = Loop(head=HeadConfig(pan_deg=-19.9))          # REP 103 pan 19.9 deg
    loop.run(0.2)
    res = loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(5), duration=1.0)
    assert 'pan at the configured limit' in res.notes[0]
    assert res.frames and res.frames[-1].frame == pd.stop(1)
    loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(-5), duration=1.0)
    loop.run(0.5)
    assert loop.pan < D(19.0)


def test_deadman_stops_when_commands_stop_coming():
    loop = Loop(ControllerConfig(command_timeout=0.5))
    loop.run(0.2)
    t0 = loop.t
    loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(-5), duration=30.0)
    loop.run(1.0)
    assert not loop.head.moving
    assert 'deadman' in loop.ctl.last_event
    # travelled for the timeout only (5 deg/s x 0.5 s), not for the 30 s duration
    assert abs(loop.pan) == pytest.approx(D(2.5), abs=D(0.2))
    assert loop.t - t0 > 0.5


def test_duration_elapses():
    loop = Loop(ControllerConfig(command_timeout=2.0))
    loop.run(0.2)
    loop.command(mode=pt.MODE_VELOCITY, tilt_rate=D(10), duration=0.3)
    loop.run(1.0)
    assert loop.tilt == pytest.approx(D(3.0), abs=D(0.25))
    assert loop.ctl.last_event == 'velocity duration elapsed'


def test_stale_readings_stop_a_velocity_move():
    loop = Loop(ControllerConfig(command_timeout=5.0, stale_timeout=0.3), poll=100.0)
    loop.run(0.05)
    loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(5), duration=10.0)
    loop.run(1.0)
    assert not loop.head.pan.moving
    assert loop.state().status == STATUS_STALE
    assert 'reply within 0.30 s' in loop.state().status_message


def test_absolute_is_clamped_and_reaches_the_target():
    loop = Loop()
    res = loop.command(mode=pt.MODE_ABSOLUTE, pan=D(90), tilt=D(-5), zoom=50.0)
    assert 'target clamped to the configured limits' in res.notes
    loop.run(5.0)
    assert loop.pan == pytest.approx(D(20), abs=D(0.01))
    assert loop.tilt == pytest.approx(D(-5), abs=D(0.01))
    st = loop.state()
    assert st.zoom == pytest.approx(10.0, abs=0.01)
    assert not st.moving
    # ptz_common's default lens is ideal: tan(hfov/2) shrinks as 1/zoom, 6.61 deg at 10x. The
    # driver's old table (60 and 2.2 deg, focal length linear in zoom) gave 6.59 deg here.
    assert math.tan(st.hfov / 2) == pytest.approx(math.tan(defaults.HFOV_WIDE / 2) / 10.0, rel=2e-3)


def test_rate_caps_in_absolute_mode_are_reported_not_silently_dropped():
    res = Loop().command(mode=pt.MODE_ABSOLUTE, pan=0.1, tilt=0.0, pan_rate=0.05)
    assert any('carry no speed' in n for n in res.notes)


def test_relative_move_adds_to_the_reading():
    loop = Loop(head=HeadConfig(pan_deg=-5.0, tilt_deg=2.0))
    loop.run(0.2)
    loop.command(mode=pt.MODE_RELATIVE, pan=D(3), tilt=D(-1), zoom=2.0)
    loop.run(3.0)
    assert loop.pan == pytest.approx(D(8), abs=D(0.01))
    assert loop.tilt == pytest.approx(D(1), abs=D(0.01))
    assert loop.state().zoom == pytest.approx(3.0, abs=0.01)


def test_presets_round_trip_through_the_head():
    loop = Loop()
    loop.command(mode=pt.MODE_ABSOLUTE, pan=D(10), tilt=D(5))
    loop.run(2.0)
    loop.command(mode=pt.MODE_PRESET_SET, preset=7)
    loop.command(mode=pt.MODE_ABSOLUTE, pan=D(-10), tilt=D(0))
    loop.run(3.0)
    loop.command(mode=pt.MODE_PRESET_GOTO, preset=7)
    loop.run(3.0)
    assert loop.pan == pytest.approx(D(10), abs=D(0.01))
    loop.command(mode=pt.MODE_PRESET_CLEAR, preset=7)
    assert loop.head.presets == {}
    assert 'preset: must be an integer 1..255' in loop.ctl.command(pt.HeadCommand(mode=pt.MODE_PRESET_GOTO, preset=300), 0).error


# ptz_common.command.validate_command is the one rule set (the simulator's): its messages name
# the field first. Stricter than the driver's old rules: presets above 255 and negative zoom_rate
# caps in ABSOLUTE/RELATIVE are refused too.
@pytest.mark.parametrize('kw,needle', [
    (dict(mode=pt.MODE_VELOCITY, pan_rate=math.nan, duration=1.0), 'pan_rate: must be a finite number'),
    (dict(mode=pt.MODE_VELOCITY, pan_rate=0.1, duration=0.0), 'duration: must be > 0 s in MODE_VELOCITY'),
    (dict(mode=pt.MODE_ABSOLUTE, pan=math.inf), 'pan: must be a finite number'),
    (dict(mode=9), 'mode: 9 is not a PtzCommand mode'),
    (dict(mode=pt.MODE_PRESET_SET, preset=0), 'preset: must be an integer 1..255 in MODE_PRESET_SET (got 0)'),
    (dict(mode=pt.MODE_PRESET_SET, preset=256), 'preset: must be an integer 1..255 in MODE_PRESET_SET (got 256)'),
    (dict(mode=pt.MODE_PRESET_GOTO, preset=256), 'preset: must be an integer 1..255 in MODE_PRESET_GOTO (got 256)'),
    (dict(mode=pt.MODE_PRESET_CLEAR, preset=-1), 'preset: must be an integer 1..255'),
    (dict(mode=pt.MODE_ABSOLUTE, zoom=-2.0), 'zoom: absolute magnification must be > 0'),
    (dict(mode=pt.MODE_ABSOLUTE, zoom=2.0, zoom_rate=-0.5), 'zoom_rate: a speed cap must be >= 0 in MODE_ABSOLUTE'),
    (dict(mode=pt.MODE_RELATIVE, zoom=1.0, zoom_rate=-0.5), 'zoom_rate: a speed cap must be >= 0 in MODE_RELATIVE'),
    (dict(mode=pt.MODE_RELATIVE, pan=0.1, tilt_rate=-0.1), 'tilt_rate: a speed cap must be >= 0 in MODE_RELATIVE'),
])
def test_bad_commands_are_refused_with_a_reason_and_nothing_is_sent(kw, needle):
    loop = Loop()
    loop.run(0.2)                         # position replies in: only the rule can refuse it
    polled = loop.emu.frames
    res = loop.command(**kw)
    assert res.error and needle in res.error and not res.frames
    assert loop.emu.frames == polled      # nothing reached the wire


def test_a_refused_preset_leaves_a_running_move_alone():
    # Refusal comes before any stop: a bad preset does not stop (or start) anything.
    loop = Loop()
    loop.run(0.2)
    loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(5), duration=5.0)
    res = loop.command(mode=pt.MODE_PRESET_GOTO, preset=256)
    assert res.error and not res.frames and loop.ctl.velocity_active and loop.head.pan.moving


def test_stop_cancels_everything_queued_for_the_head():
    ctl = Loop().ctl
    res = ctl.command(pt.HeadCommand(mode=pt.MODE_STOP), 0.0)
    (out,) = res.frames
    assert out.frame == pd.stop(1) and out.key == ('motion', 1)
    assert set(out.cancels) == {('pan_pos', 1), ('tilt_pos', 1), ('zoom_pos', 1), ('preset', 1)}


def test_zoom_velocity_stops_at_the_zoom_limit():
    loop = Loop()
    loop.run(0.2)
    keep = lambda: loop.command(mode=pt.MODE_VELOCITY, zoom_rate=1.0, duration=0.5)
    loop.run(4.0, every=0.1, each=keep)
    zoom = PelcoCalibration().zoom_from_raw(int(loop.head.zoom.position))
    # stops one lookahead (0.15 s at 29x per 4 s) short of the limit, never past it
    assert 10.0 - 1.3 < zoom <= 10.0
    assert not loop.head.zoom.moving


def test_link_states_and_reconnect_stop():
    loop = Loop()
    loop.run(0.3)
    st = loop.ctl.state(loop.t, 0.0, False, '/dev/x: link lost')
    assert st.status == STATUS_FAULT and st.status_message == '/dev/x: link lost'
    loop.command(mode=pt.MODE_VELOCITY, pan_rate=D(5), duration=5.0)
    assert loop.ctl.on_link(False) == [] and not loop.ctl.velocity_active
    assert [o.frame for o in loop.ctl.on_link(True)] == [pd.stop(1)]


def test_zoom_limits_must_overlap_the_calibration():
    with pytest.raises(ValueError, match='do not overlap the calibrated zoom range'):
        PelcoController('c', ControllerConfig(), PelcoCalibration(zoom_factor_points=(1, 4)),
                        HeadLimits(zoom_min=5, zoom_max=30), Optics(), Mount())
