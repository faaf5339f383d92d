"""The brain of one ONVIF PTZ camera, without I/O: HeadCommands become ONVIF operations (``Op``)
for the client, inside the configured limits, with the same deadman rules as the Pelco-D
controller and HeadState built from GetStatus.

* velocity -> ContinuousMove in the generic velocity space. Its ONVIF Timeout (the camera's own
  deadman) is min(duration left, ``device_timeout``), refreshed every ``resend_interval`` while
  the move lasts, so a driver that dies still leaves the camera stopped, and never longer than the
  time the axes need to reach a limit at that rate. Our own deadman stops
  the move when the duration ends or no command arrived for ``command_timeout``; the limit guard
  zeroes an axis whose predicted position (last reading + rate x (age + ``limit_lookahead``))
  reaches a limit. Velocity waits for a first GetStatus reading.
* absolute -> AbsoluteMove (rate caps become the generic Speed), relative -> RelativeMove with
  an AbsoluteMove fallback computed from the last reading for cameras that do not implement it.
* presets n -> presets named "n" on the camera.
* a camera without AbsoluteMove (``seek_positions``: found at connect when its configuration
  options list no absolute or relative pan/tilt space, or learned from an ActionNotSupported
  fault) is positioned by continuous moves: ``Seek`` drives each axis towards its clamped target
  from the readings, at full rate until it is within ``SEEK_TIME_CONSTANT`` s of it and then in
  proportion, and gives every ContinuousMove a Timeout no longer than the time it needs to
  arrive: a timed stop, so the camera stops near the target even if the driver dies. An axis
  within ``settle_tolerance`` (zoom: 0.05) is done; when all are, a Stop ends the move, and
  ``SEEK_MARGIN`` s after an estimate of the travel time the move is given up with a Stop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ptz_common.command import (MODE_ABSOLUTE, MODE_PRESET_CLEAR, MODE_PRESET_GOTO,
                                MODE_PRESET_SET, MODE_RELATIVE, MODE_STOP, MODE_VELOCITY,
                                HeadCommand, command_problem)
from ptz_common.head import HeadLimits, Mount
from ptz_common.optics import Optics

from .head_controller import HeadController, Motion
from .onvif_calibration import OnvifCalibration


@dataclass(frozen=True)
class OnvifControllerConfig:
    command_timeout: float = 0.5     # s without any command while a velocity move runs -> Stop
    stale_timeout: float = 1.5       # s without a GetStatus reading -> STALE (velocity moves stop)
    limit_lookahead: float = 0.25    # s of predicted travel kept clear of the limits
    device_timeout: float = 1.0      # s, cap of the ContinuousMove Timeout sent to the camera
    resend_interval: float = 0.4     # s, ContinuousMove is refreshed this often while moving
    settle_tolerance: float = math.radians(0.3)   # rad: an absolute target counts as reached
    moving_rate: float = math.radians(0.2)        # rad/s: measured rates above this are motion

    def __post_init__(self):
        for name in ('command_timeout', 'stale_timeout', 'device_timeout', 'resend_interval'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0 s, got {getattr(self, name)}')
        if self.limit_lookahead < 0:
            raise ValueError(f'limit_lookahead must be >= 0 s, got {self.limit_lookahead}')
        if self.resend_interval >= self.device_timeout:
            raise ValueError('resend_interval must be shorter than device_timeout, or the camera '
                             'stops between refreshes')


SEEK_TIME_CONSTANT = 0.5    # s: a seeking axis slows down over its last half second of travel
SEEK_MIN_FRACTION = 0.05    # of the axis's maximum rate: slower than this, a camera may not move
SEEK_MARGIN = 3.0           # s past the travel-time estimate before a seek is given up


@dataclass
class Seek(Motion):
    """A position move run as continuous moves: ``targets`` per axis (rad, zoom factor)."""
    targets: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Op:
    name: str                 # continuous, absolute, relative, stop, goto_preset, set_preset, clear_preset
    args: dict = field(default_factory=dict)
    fallback: 'Op | None' = None    # run instead when the camera does not implement ``name``

    @property
    def motion(self) -> bool:
        """Motion ops replace each other in the queue: only the latest one matters."""
        return self.name in ('continuous', 'absolute', 'relative', 'stop', 'goto_preset')


@dataclass
class Result:
    ops: list = field(default_factory=list)
    error: str | None = None
    notes: list = field(default_factory=list)


class OnvifController(HeadController):
    def __init__(self, camera_id: str, cfg: OnvifControllerConfig, calibration: OnvifCalibration,
                 limits: HeadLimits, optics: Optics, mount: Mount):
        super().__init__(camera_id, cfg, calibration, limits, optics, mount)
        self.status_note = ''          # e.g. "GetStatus not implemented", shown while STALE
        self.seek_positions = False    # no AbsoluteMove: position moves as continuous moves

    # ---- readings ----------------------------------------------------------------------------
    def on_status(self, x, y, z, moving, now: float) -> None:
        for kind, raw, conv in (('pan', x, self.cal.pan_from_x), ('tilt', y, self.cal.tilt_from_y),
                                ('zoom', z, self.cal.zoom_from_norm)):
            if raw is None or not math.isfinite(raw):
                continue
            self._record(kind, conv(raw), now)
        self._device_moving = moving
        self.status_note = ''

    def _stale_message(self, missing: list[str]) -> str:
        base = super()._stale_message(missing)
        return f'{base}: {self.status_note}' if self.status_note else base

    def _note(self) -> str:
        return f' ({self.status_note})' if self.status_note else ''

    # ---- commands ------------------------------------------------------------------------------
    def command(self, cmd: HeadCommand, now: float) -> Result:
        error = command_problem(cmd)
        if error:
            return Result(error=error)
        if cmd.mode == MODE_VELOCITY:
            return self._velocity(cmd, now)
        if cmd.mode == MODE_STOP:
            return Result(ops=[self._stop()])
        if cmd.mode in (MODE_ABSOLUTE, MODE_RELATIVE):
            return self._position(cmd, now)
        name = {MODE_PRESET_GOTO: 'goto_preset', MODE_PRESET_SET: 'set_preset',
                MODE_PRESET_CLEAR: 'clear_preset'}[cmd.mode]
        if name == 'goto_preset':
            self._forget_motion()
        return Result(ops=[Op(name, {'n': cmd.preset})])

    def _stop_out(self) -> Op:
        return Op('stop')

    def _motion_out(self, m: Motion, now: float) -> Op:
        return self._continuous(m, now)

    def _time_to_limits(self, m: Motion, now: float) -> float:
        """s until a moving pan or tilt axis reaches its limit at the rate asked (from the
        reading, moved on at that rate since), less the lookahead. The ContinuousMove's Timeout
        is never longer: if our ticks stall (a starved process), the camera stops by itself
        before the limit instead of a whole device_timeout later."""
        lim, out = self.limits, math.inf
        for axis, lo, hi in (('pan', lim.pan_min, lim.pan_max), ('tilt', lim.tilt_min, lim.tilt_max)):
            rate = m.active(axis)
            r = self._fresh(axis, now)
            if not rate or r is None:
                continue
            at = r.value + rate * max(0.0, now - r.stamp)
            room = (hi - at) if rate > 0 else (at - lo)
            out = min(out, max(0.0, room) / abs(rate) - self.cfg.limit_lookahead)
        return out

    def _continuous(self, m: Motion, now: float, arrive: float | None = None) -> Op:
        m.last_sent = now
        timeout = max(0.05, min(m.deadline - now, self.cfg.device_timeout, self._time_to_limits(m, now),
                                arrive if arrive is not None else math.inf))
        return Op('continuous', {'vx': self.cal.pan_velocity(m.pan_rate),
                                 'vy': self.cal.tilt_velocity(m.tilt_rate),
                                 'vz': m.zoom_fraction, 'timeout': timeout})

    def _velocity(self, cmd: HeadCommand, now: float) -> Result:
        pan_rate, tilt_rate, zoom_fraction = self._clamped_rates(cmd)
        m = Motion(pan_rate=pan_rate, tilt_rate=tilt_rate, zoom_fraction=zoom_fraction,
                   deadline=now + cmd.duration, last_command=now)
        missing = self._missing([k for k in ('pan', 'tilt', 'zoom') if m.active(k)], now)
        if missing:
            return Result(error=f'no fresh {"/".join(missing)} reading: velocity moves wait for '
                          'GetStatus so that the limits can be enforced' + self._note())
        res = Result()
        if self._rate_clamped(cmd):
            res.notes.append('rate clamped to the head maximum')
        blocked = self._guard(m, now)
        if blocked:
            res.notes.append(f'{", ".join(blocked)} at the configured limit')
        self._targets.clear()
        if not m.any:
            res.ops.append(self._stop())
            return res
        self._motion = m
        res.ops.append(self._continuous(m, now))
        return res

    def _predict_zoom(self, m: Motion, r, now: float) -> float:
        # In the generic zoom space, where the traverse time gives the speed.
        norm = self.cal.zoom_to_norm(r.value) + m.zoom_fraction / self.cal.zoom_traverse_s * (
            max(0.0, now - r.stamp) + self.cfg.limit_lookahead)
        return self.cal.zoom_from_norm(min(max(norm, 0.0), 1.0))

    def _position(self, cmd: HeadCommand, now: float) -> Result:
        res = Result()
        rel = cmd.mode == MODE_RELATIVE
        fresh = {k: self._fresh(k, now) for k in ('pan', 'tilt', 'zoom')}
        if rel:
            if fresh['pan'] is None or fresh['tilt'] is None or (cmd.zoom and fresh['zoom'] is None):
                # Without a reading the target cannot be clamped: a relative move could leave the limits.
                return Result(error='no fresh GetStatus reading for a relative move' + self._note())
            pan, tilt = fresh['pan'].value + cmd.pan, fresh['tilt'].value + cmd.tilt
            zoom = fresh['zoom'].value + cmd.zoom if cmd.zoom else 0.0
        else:
            pan, tilt, zoom = cmd.pan, cmd.tilt, cmd.zoom
        targets, clamped = self._clamp_targets(pan, tilt, zoom)
        if clamped:
            res.notes.append('target clamped to the configured limits')
        if self.seek_positions:
            return self._start_seek(targets, now, res)
        self._motion = None
        self._aim(targets, now)
        absolute = Op('absolute', {
            'x': self.cal.pan_to_x(targets['pan']), 'y': self.cal.tilt_to_y(targets['tilt']),
            'z': self.cal.zoom_to_norm(targets['zoom']) if 'zoom' in targets else None,
            'speed_x': self.cal.pan_speed(cmd.pan_rate), 'speed_y': self.cal.tilt_speed(cmd.tilt_rate)})
        if not rel:
            res.ops.append(absolute)
            return res
        # The translation that reaches the clamped target, in the generic translation space.
        res.ops.append(Op('relative', {
            'dx': self.cal.pan_translation(targets['pan'] - fresh['pan'].value),
            'dy': self.cal.tilt_translation(targets['tilt'] - fresh['tilt'].value),
            'dz': (self.cal.zoom_to_norm(targets['zoom']) - self.cal.zoom_to_norm(fresh['zoom'].value))
            if 'zoom' in targets else None}, fallback=absolute))
        return res

    # ---- position moves by continuous moves (module docstring) ---------------------------------
    def _start_seek(self, targets: dict, now: float, res: Result) -> Result:
        missing = self._missing(list(targets), now)
        if missing:
            res.error = (f'no fresh {"/".join(missing)} reading: without AbsoluteMove this camera '
                         'is positioned by continuous moves, which need GetStatus' + self._note())
            return res
        lim = self.limits
        travel = [abs(targets[a] - self.readings[a].value) / r
                  for a, r in (('pan', lim.max_pan_rate), ('tilt', lim.max_tilt_rate))]
        if 'zoom' in targets:
            travel.append(abs(self.cal.zoom_to_norm(targets['zoom'])
                              - self.cal.zoom_to_norm(self.readings['zoom'].value)) * self.cal.zoom_traverse_s)
        self._targets.clear()
        # Aimed inside the limits by the tolerance: a seek may overshoot by that much.
        tol = self.cfg.settle_tolerance
        for axis, lo, hi in (('pan', lim.pan_min, lim.pan_max), ('tilt', lim.tilt_min, lim.tilt_max)):
            targets[axis] = min(max(targets[axis], lo + tol), hi - tol)
        m = Seek(targets=dict(targets), last_command=now,
                 deadline=now + max(travel) + 2 * SEEK_TIME_CONSTANT + SEEK_MARGIN)
        self._motion = m
        res.notes.append('position move by continuous moves (no AbsoluteMove)')
        res.ops.extend(self._seek_step(m, now, force=True))
        return res

    def _seek_step(self, m: Seek, now: float, force: bool = False) -> list:
        """Rates towards the targets from the readings; the ops that tell the camera."""
        lim = self.limits
        arrive = []
        before = m.signature()
        for axis, top in (('pan', lim.max_pan_rate), ('tilt', lim.max_tilt_rate)):
            if axis not in m.targets:
                continue
            r = self._fresh(axis, now)
            if r is None:
                m.halt(axis)
                continue
            # From the reading, moved on at the rate asked since (the next reading corrects it).
            err = m.targets[axis] - (r.value + m.active(axis) * max(0.0, now - r.stamp))
            if abs(err) <= self.cfg.settle_tolerance:
                m.halt(axis)
                del m.targets[axis]
                continue
            rate = math.copysign(min(top, max(SEEK_MIN_FRACTION * top, abs(err) / SEEK_TIME_CONSTANT)), err)
            setattr(m, f'{axis}_rate', round(rate, 4))
            arrive.append(abs(err) / abs(rate))
        if 'zoom' in m.targets:
            r = self._fresh('zoom', now)
            if r is None or abs(m.targets['zoom'] - r.value) <= 0.05:
                m.halt('zoom')
                del m.targets['zoom']
            else:
                err = self.cal.zoom_to_norm(m.targets['zoom']) - self.cal.zoom_to_norm(r.value)
                frac = err * self.cal.zoom_traverse_s / SEEK_TIME_CONSTANT
                m.zoom_fraction = round(math.copysign(min(1.0, max(SEEK_MIN_FRACTION, abs(frac))), err), 4)
                arrive.append(abs(err) * self.cal.zoom_traverse_s / abs(m.zoom_fraction))
        blocked = self._guard(m, now)
        for axis in blocked:      # as close as the limit guard lets it: done
            m.targets.pop(axis, None)
        if not m.targets or not m.any:
            self.last_event = 'position reached by continuous moves'
            return [self._stop()]
        if force or m.signature() != before or now - m.last_sent >= self.cfg.resend_interval:
            return [self._continuous(m, now, arrive=max(arrive) if arrive else None)]
        return []

    def tick(self, now: float) -> list:
        m = self._motion
        if not isinstance(m, Seek):
            return super().tick(now)
        if now >= m.deadline:
            self.last_event = 'position move by continuous moves given up: target not reached in time'
            return [self._stop()]
        return self._seek_step(m, now)
