"""The brain of one Pelco-D head, without I/O: turns HeadCommands into frames, keeps the head
inside its configured limits, runs the deadman and builds HeadState from position replies.

Time is passed in (``now``, monotonic seconds) and frames come back as ``Outgoing`` items for
the bus, so every rule here is testable without a port:

* velocity: rates are clamped to the limits' and the speed table's maximum and mapped to speed
  bytes. Velocity needs a position reading first: an axis whose predicted position (last
  reading plus the achieved rate times the time since, plus ``limit_lookahead`` of travel) would
  cross a limit is stopped, on the command and again on every ``tick``.
* deadman: a velocity move stops when its duration elapses, or when no command at all arrived
  for ``command_timeout`` while it runs, so a commander that dies leaves the head stopped.
  A velocity move whose position readings go stale is stopped too (it could not be guarded).
* absolute / relative: targets are clamped to the limits and sent as Pelco-D 0x4B/0x4D/0x4F.
  Those frames carry no speed, so rate caps cannot be honoured; the result says so.
* a reconnected link gets a stop first: a head keeps executing its last frame while unplugged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ptz_common.command import (MODE_ABSOLUTE, MODE_PRESET_CLEAR, MODE_PRESET_SET, MODE_RELATIVE,
                                MODE_STOP, MODE_VELOCITY, HeadCommand, command_problem)
from ptz_common.head import HeadLimits, Mount
from ptz_common.optics import Optics

from . import pelco_d as pd
from .head_controller import HeadController, Motion
from .pelco_calibration import PelcoCalibration


@dataclass(frozen=True)
class ControllerConfig:
    address: int = 1                    # Pelco-D address of this head on the bus, 1..255
    command_timeout: float = 0.5        # s without any command while a velocity move runs -> stop
    stale_timeout: float = 1.0          # s without a fresh reading -> STALE (and moves stop)
    limit_lookahead: float = 0.15       # s of predicted travel kept clear of the limits
    limit_approach_time: float = 0.5    # s: near a limit, pan/tilt slow so that it is this far ahead
    resend_interval: float = 1.0        # s, an unchanged motion frame is repeated this often
    zoom_speed_control: bool = True     # send Pelco "set zoom speed" from |zoom_rate|
    settle_tolerance: float = math.radians(0.2)   # rad: an absolute target counts as reached
    moving_rate: float = math.radians(0.2)        # rad/s: measured rates above this are motion

    def __post_init__(self):
        pd.frame(self.address, 0, 0, 0, 0)   # the codec's address check and message
        for name in ('command_timeout', 'stale_timeout', 'resend_interval'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0 s, got {getattr(self, name)}')
        for name in ('limit_lookahead', 'limit_approach_time'):
            if not getattr(self, name) >= 0:
                raise ValueError(f'{name} must be >= 0 s, got {getattr(self, name)}')


@dataclass(frozen=True)
class Outgoing:
    frame: bytes
    key: object = None
    cancels: tuple = ()


@dataclass
class CommandResult:
    frames: list = field(default_factory=list)
    error: str | None = None      # the command was refused, and why
    notes: list = field(default_factory=list)   # executed, with these caveats


@dataclass
class _Motion(Motion):
    pan_code: int = 0
    tilt_code: int = 0
    turbo: bool = False
    zoom_dir: int = 0
    zoom_speed: int = pd.ZOOM_SPEED_MAX

    @property
    def any(self) -> bool:
        return bool(self.pan_code or self.tilt_code or self.zoom_dir or self.turbo)

    @property
    def zoom_direction(self) -> int:
        return self.zoom_dir

    def active(self, axis: str):
        return {'pan': self.pan_code or self.turbo, 'tilt': self.tilt_code, 'zoom': self.zoom_dir}[axis]

    def halt(self, axis: str) -> None:
        if axis == 'pan':
            self.pan_code, self.turbo, self.pan_rate = 0, False, 0.0
        elif axis == 'tilt':
            self.tilt_code, self.tilt_rate = 0, 0.0
        else:
            self.zoom_dir, self.zoom_fraction = 0, 0.0

    def signature(self):
        return (self.pan_code, self.tilt_code, self.zoom_dir, self.turbo)


class PelcoController(HeadController):
    reading_name = 'reply'

    def __init__(self, camera_id: str, cfg: ControllerConfig, calibration: PelcoCalibration,
                 limits: HeadLimits, optics: Optics, mount: Mount):
        super().__init__(camera_id, cfg, calibration, limits, optics, mount)
        self.address = cfg.address
        self._zoom_speed_sent: int | None = None

    # ---- keys --------------------------------------------------------------------------
    @property
    def _motion_keys(self) -> tuple:
        a = self.address
        return (('motion', a), ('pan_pos', a), ('tilt_pos', a), ('zoom_pos', a), ('preset', a))

    def _out(self, frame: bytes, kind: str) -> Outgoing:
        key = (kind, self.address)
        cancels = tuple(k for k in self._motion_keys if k != key) if kind == 'motion' else ()
        return Outgoing(frame, key, cancels)

    def _stop_out(self) -> Outgoing:
        return self._out(pd.stop(self.address), 'motion')

    def _motion_out(self, m: _Motion, now: float) -> Outgoing:
        m.last_sent = now
        return self._out(self._move_frame(m), 'motion')

    # ---- readings ----------------------------------------------------------------------
    def on_reading(self, kind: str, wire: int, now: float) -> None:
        if kind == 'pan':
            value = self.cal.pan_from_wire(wire)
        elif kind == 'tilt':
            value = self.cal.tilt_from_wire(wire)
        elif kind == 'zoom':
            value = self.cal.zoom_from_raw(wire)
        else:
            raise ValueError(f'unknown reading kind {kind!r}')
        self._record(kind, value, now, wire)

    # ---- commands ----------------------------------------------------------------------
    def command(self, cmd: HeadCommand, now: float) -> CommandResult:
        # The workspace's one rule set; its preset range 1..255 is Pelco-D's own.
        error = command_problem(cmd)
        if error:
            return CommandResult(error=error)
        if cmd.mode == MODE_VELOCITY:
            return self._velocity(cmd, now)
        if cmd.mode == MODE_STOP:
            return CommandResult(frames=[self._stop()])
        if cmd.mode in (MODE_ABSOLUTE, MODE_RELATIVE):
            return self._position(cmd, now)
        a, n = self.address, cmd.preset
        if cmd.mode == MODE_PRESET_SET:
            return CommandResult(frames=[Outgoing(pd.set_preset(a, n), None)])
        if cmd.mode == MODE_PRESET_CLEAR:
            return CommandResult(frames=[Outgoing(pd.clear_preset(a, n), None)])
        # A stop first: a head that does not know the preset would otherwise keep jogging
        # with no deadman left to stop it.
        frames = [self._stop()] if self._motion is not None else []
        self._targets.clear()
        frames.append(Outgoing(pd.goto_preset(a, n), ('preset', a),
                               (('pan_pos', a), ('tilt_pos', a), ('zoom_pos', a))))
        return CommandResult(frames=frames)

    def _velocity(self, cmd: HeadCommand, now: float) -> CommandResult:
        pan_rate, tilt_rate, zoom_fraction = self._clamped_rates(cmd)
        needed = [k for k, v in (('pan', pan_rate), ('tilt', tilt_rate), ('zoom', zoom_fraction)) if v]
        missing = self._missing(needed, now)
        if missing:
            return CommandResult(error=f'no fresh {"/".join(missing)} reading: velocity moves wait '
                                 'for position replies so that the limits can be enforced')
        result = CommandResult()
        if self._rate_clamped(cmd):
            result.notes.append('rate clamped to the head maximum')
        prev = self._motion
        m = _Motion(deadline=now + cmd.duration, last_command=now)
        m.pan_code, m.turbo, m.pan_rate = self.cal.pan_motion(pan_rate) if pan_rate else (0, False, 0.0)
        m.tilt_code, m.tilt_rate = self.cal.tilt_motion(tilt_rate) if tilt_rate else (0, 0.0)
        m.zoom_dir, zoom_speed = self.cal.zoom_motion(zoom_fraction)
        m.zoom_fraction = zoom_fraction if m.zoom_dir else 0.0
        # Without speed control the head zooms at whatever speed it has: assume the fastest.
        m.zoom_speed = zoom_speed if self.cfg.zoom_speed_control else pd.ZOOM_SPEED_MAX
        slowed, stopped = self._approach(m, now, prev)
        if slowed:
            result.notes.append(f'{", ".join(slowed)} slowed near the configured limit')
        blocked = stopped + self._guard(m, now)
        if blocked:
            result.notes.append(f'{", ".join(blocked)} at the configured limit')
        if self.cfg.zoom_speed_control and m.zoom_dir and zoom_speed != self._zoom_speed_sent:
            result.frames.append(Outgoing(pd.set_zoom_speed(self.address, zoom_speed), None))
            self._zoom_speed_sent = zoom_speed
        self._targets.clear()
        if not m.any:
            result.frames.append(self._stop())
            return result
        frame = self._move_frame(m)
        if prev is None or frame != self._move_frame(prev) or now - prev.last_sent >= self.cfg.resend_interval:
            result.frames.append(self._out(frame, 'motion'))
            m.last_sent = now
        else:
            m.last_sent = prev.last_sent
        self._motion = m
        return result

    def _approach(self, m: _Motion, now: float, running: _Motion | None = None
                  ) -> tuple[list[str], list[str]]:
        # A Pelco-D jog runs until the next frame, so a guard tick that comes late (a starved
        # driver, a busy bus) lets the head run on. Capping the rate so that the limit stays
        # limit_lookahead + limit_approach_time ahead at the speed sent makes the head slow down
        # as it nears a limit, and no tick late by less than that lets it through.
        t = self.cfg.limit_approach_time
        slowed, stopped = [], []
        if t <= 0:
            return slowed, stopped
        running = m if running is None else running
        lim = self.limits
        for axis, lo, hi in (('pan', lim.pan_min, lim.pan_max), ('tilt', lim.tilt_min, lim.tilt_max)):
            rate = getattr(m, f'{axis}_rate')
            r = self._fresh(axis, now)
            if not m.active(axis) or not rate or r is None:
                continue      # no reading: the guard stops it
            # where the head is now, at the rate it has been running since the reading
            v = getattr(running, f'{axis}_rate') if running.active(axis) else self._rates[axis]
            here = r.value + v * max(0.0, now - r.stamp)
            room = hi - here if rate > 0 else here - lo
            cap = max(room, 0.0) / (self.cfg.limit_lookahead + t)
            if abs(rate) <= cap:
                continue
            if axis == 'pan':
                m.pan_code, m.turbo, m.pan_rate = self.cal.pan_motion(math.copysign(cap, rate), at_most=True)
            else:
                m.tilt_code, m.tilt_rate = self.cal.tilt_motion(math.copysign(cap, rate), at_most=True)
            (slowed if getattr(m, f'{axis}_rate') else stopped).append(axis)
        return slowed, stopped

    def _move_frame(self, m: _Motion) -> bytes:
        return pd.move(self.address, m.pan_code, m.tilt_code, m.zoom_dir, m.turbo)

    def _predict_zoom(self, m: _Motion, r, now: float) -> float:
        # In raw units, where the zoom traverse time gives the speed.
        travel = self.cal.zoom_raw_rate(m.zoom_speed) * (max(0.0, now - r.stamp) + self.cfg.limit_lookahead)
        return self.cal.zoom_from_raw(r.wire + m.zoom_dir * travel)

    def _position(self, cmd: HeadCommand, now: float) -> CommandResult:
        result = CommandResult()
        if cmd.mode == MODE_RELATIVE:
            missing = self._missing(['pan', 'tilt'] + (['zoom'] if cmd.zoom else []), now)
            if missing:
                return CommandResult(error=f'no fresh {"/".join(missing)} reading for a relative move')
            pan = self.readings['pan'].value + cmd.pan
            tilt = self.readings['tilt'].value + cmd.tilt
            zoom = self.readings['zoom'].value + cmd.zoom if cmd.zoom else 0.0
        else:
            pan, tilt, zoom = cmd.pan, cmd.tilt, cmd.zoom
        targets, clamped = self._clamp_targets(pan, tilt, zoom)
        if clamped:
            result.notes.append('target clamped to the configured limits')
        if cmd.pan_rate or cmd.tilt_rate:
            result.notes.append('Pelco-D position frames carry no speed: rate caps are not applied')
        if self._motion is not None:
            result.frames.append(self._stop())
        self._aim(targets, now)
        a = self.address
        result.frames.append(Outgoing(pd.set_pan_position(a, self.cal.pan_to_wire(targets['pan'])),
                                      ('pan_pos', a), (('preset', a),)))
        result.frames.append(Outgoing(pd.set_tilt_position(a, self.cal.tilt_to_wire(targets['tilt'])),
                                      ('tilt_pos', a)))
        if 'zoom' in targets:
            result.frames.append(Outgoing(pd.set_zoom_position(a, self.cal.zoom_to_raw(targets['zoom'])),
                                          ('zoom_pos', a)))
        return result

    # ---- link --------------------------------------------------------------------------
    def on_link(self, connected: bool) -> list[Outgoing]:
        # the head may have been power-cycled or swapped while the link was down: resend the zoom speed
        self._zoom_speed_sent = None
        return super().on_link(connected)
