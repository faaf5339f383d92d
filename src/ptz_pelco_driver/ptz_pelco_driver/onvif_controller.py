"""The brain of one ONVIF PTZ camera, without I/O: HeadCommands become ONVIF operations (``Op``)
for the client, inside the configured limits, with the same deadman rules as the Pelco-D
controller and HeadState built from GetStatus.

* velocity -> ContinuousMove in the generic velocity space. Its ONVIF Timeout (the camera's own
  deadman) is min(duration left, ``device_timeout``), refreshed every ``resend_interval`` while
  the move lasts, so a driver that dies still leaves the camera stopped. Our own deadman stops
  the move when the duration ends or no command arrived for ``command_timeout``; the limit guard
  zeroes an axis whose predicted position (last reading + rate x (age + ``limit_lookahead``))
  reaches a limit. Velocity waits for a first GetStatus reading.
* absolute -> AbsoluteMove (rate caps become the generic Speed), relative -> RelativeMove with
  an AbsoluteMove fallback computed from the last reading for cameras that do not implement it.
* presets n -> presets named "n" on the camera.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import ptz_types as pt
from .head_model import Limits, Mount, Optics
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


@dataclass
class _Motion:
    pan_rate: float = 0.0
    tilt_rate: float = 0.0
    zoom_fraction: float = 0.0
    deadline: float = 0.0
    last_command: float = 0.0
    last_sent: float = 0.0

    @property
    def any(self) -> bool:
        return bool(self.pan_rate or self.tilt_rate or self.zoom_fraction)


class OnvifController:
    def __init__(self, camera_id: str, cfg: OnvifControllerConfig, calibration: OnvifCalibration,
                 limits: Limits, optics: Optics, mount: Mount):
        self.camera_id = camera_id
        self.cfg = cfg
        self.cal = calibration
        self.optics = optics
        self.mount = mount
        zlo, zhi = calibration.zoom_range
        zoom_min, zoom_max = max(limits.zoom_min, zlo), min(limits.zoom_max, zhi)
        if not zoom_min < zoom_max:
            raise ValueError(f'zoom limits {limits.zoom_min}..{limits.zoom_max} do not overlap '
                             f'the calibrated zoom range {zlo}..{zhi}')
        self.limits = Limits(limits.pan_min, limits.pan_max, limits.tilt_min, limits.tilt_max,
                             zoom_min, zoom_max, min(limits.max_pan_rate, calibration.max_pan_rate),
                             min(limits.max_tilt_rate, calibration.max_tilt_rate))
        self.readings: dict[str, tuple[float, float]] = {}   # kind -> (value, stamp)
        self._rates = {'pan': 0.0, 'tilt': 0.0, 'zoom': 0.0}
        self._device_moving: bool | None = None
        self._motion: _Motion | None = None
        self._targets: dict[str, float] = {}
        self._targets_since = 0.0
        self.last_event = ''
        self.status_note = ''          # e.g. "GetStatus not implemented", shown while STALE

    # ---- readings ----------------------------------------------------------------------------
    def on_status(self, x, y, z, moving, now: float) -> None:
        for kind, raw, conv in (('pan', x, self.cal.pan_from_x), ('tilt', y, self.cal.tilt_from_y),
                                ('zoom', z, self.cal.zoom_from_norm)):
            if raw is None or not math.isfinite(raw):
                continue
            value = conv(raw)
            prev = self.readings.get(kind)
            if prev is not None and now - prev[1] > 0.02:
                self._rates[kind] = (value - prev[0]) / (now - prev[1])
            self.readings[kind] = (value, now)
            target = self._targets.get(kind)
            if target is not None:
                tol = self.cfg.settle_tolerance if kind != 'zoom' else 0.05
                stalled = prev is not None and abs(value - prev[0]) < 1e-9 and now - self._targets_since > 1.0
                if abs(value - target) <= tol or stalled:
                    del self._targets[kind]
        self._device_moving = moving
        self.status_note = ''

    def _fresh(self, kind: str, now: float):
        r = self.readings.get(kind)
        return r if r is not None and now - r[1] <= self.cfg.stale_timeout else None

    # ---- commands ------------------------------------------------------------------------------
    def command(self, cmd: pt.HeadCommand, now: float) -> Result:
        error = pt.validate_command(cmd)
        if error:
            return Result(error=error)
        if cmd.mode == pt.MODE_VELOCITY:
            return self._velocity(cmd, now)
        if cmd.mode == pt.MODE_STOP:
            return Result(ops=[self._stop()])
        if cmd.mode in (pt.MODE_ABSOLUTE, pt.MODE_RELATIVE):
            return self._position(cmd, now)
        name = {pt.MODE_PRESET_GOTO: 'goto_preset', pt.MODE_PRESET_SET: 'set_preset',
                pt.MODE_PRESET_CLEAR: 'clear_preset'}[cmd.mode]
        if name == 'goto_preset':
            self._motion = None
            self._targets.clear()
        return Result(ops=[Op(name, {'n': cmd.preset})])

    def _stop(self) -> Op:
        self._motion = None
        self._targets.clear()
        return Op('stop')

    def _continuous(self, m: _Motion, now: float) -> Op:
        m.last_sent = now
        timeout = max(0.05, min(m.deadline - now, self.cfg.device_timeout))
        return Op('continuous', {'vx': self.cal.pan_velocity(m.pan_rate),
                                 'vy': self.cal.tilt_velocity(m.tilt_rate),
                                 'vz': m.zoom_fraction, 'timeout': timeout})

    def _velocity(self, cmd: pt.HeadCommand, now: float) -> Result:
        lim = self.limits
        m = _Motion(pan_rate=min(max(cmd.pan_rate, -lim.max_pan_rate), lim.max_pan_rate),
                    tilt_rate=min(max(cmd.tilt_rate, -lim.max_tilt_rate), lim.max_tilt_rate),
                    zoom_fraction=min(max(cmd.zoom_rate, -1.0), 1.0),
                    deadline=now + cmd.duration, last_command=now)
        needed = [k for k, v in (('pan', m.pan_rate), ('tilt', m.tilt_rate), ('zoom', m.zoom_fraction)) if v]
        missing = [k for k in needed if self._fresh(k, now) is None]
        if missing:
            return Result(error=f'no fresh {"/".join(missing)} reading: velocity moves wait for '
                          'GetStatus so that the limits can be enforced'
                          + (f' ({self.status_note})' if self.status_note else ''))
        res = Result()
        if abs(cmd.pan_rate) > lim.max_pan_rate or abs(cmd.tilt_rate) > lim.max_tilt_rate:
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

    def _guard(self, m: _Motion, now: float) -> list[str]:
        lim = self.limits
        blocked = []
        for axis, lo, hi in (('pan', lim.pan_min, lim.pan_max), ('tilt', lim.tilt_min, lim.tilt_max)):
            rate = getattr(m, f'{axis}_rate')
            if not rate:
                continue
            r = self._fresh(axis, now)
            if r is not None:
                # moving at ``rate`` since the reading, whatever we asked in between
                p = r[0] + rate * (max(0.0, now - r[1]) + self.cfg.limit_lookahead)
            if r is None or (rate > 0 and p >= hi) or (rate < 0 and p <= lo):
                setattr(m, f'{axis}_rate', 0.0)
                blocked.append(axis)
        if m.zoom_fraction:
            r = self._fresh('zoom', now)
            if r is not None:
                norm = self.cal.zoom_to_norm(r[0]) + m.zoom_fraction / self.cal.zoom_traverse_s * (
                    max(0.0, now - r[1]) + self.cfg.limit_lookahead)
                z = self.cal.zoom_from_norm(min(max(norm, 0.0), 1.0))
            if r is None or (m.zoom_fraction > 0 and z >= lim.zoom_max) or \
                    (m.zoom_fraction < 0 and z <= lim.zoom_min):
                m.zoom_fraction = 0.0
                blocked.append('zoom')
        return blocked

    def _position(self, cmd: pt.HeadCommand, now: float) -> Result:
        lim = self.limits
        res = Result()
        rel = cmd.mode == pt.MODE_RELATIVE
        fresh = {k: self._fresh(k, now) for k in ('pan', 'tilt', 'zoom')}
        if rel:
            if fresh['pan'] is None or fresh['tilt'] is None or (cmd.zoom and fresh['zoom'] is None):
                # Without a reading the target cannot be clamped: a relative move could leave the limits.
                return Result(error='no fresh GetStatus reading for a relative move'
                              + (f' ({self.status_note})' if self.status_note else ''))
            pan, tilt = fresh['pan'][0] + cmd.pan, fresh['tilt'][0] + cmd.tilt
            zoom = fresh['zoom'][0] + cmd.zoom if cmd.zoom else 0.0
        else:
            pan, tilt, zoom = cmd.pan, cmd.tilt, cmd.zoom
        targets = {'pan': lim.clamp_pan(pan), 'tilt': lim.clamp_tilt(tilt)}
        if zoom:
            targets['zoom'] = lim.clamp_zoom(zoom)
        if targets['pan'] != pan or targets['tilt'] != tilt or ('zoom' in targets and targets['zoom'] != zoom):
            res.notes.append('target clamped to the configured limits')
        self._motion = None
        self._targets = dict(targets)
        self._targets_since = now
        absolute = Op('absolute', {
            'x': self.cal.pan_to_x(targets['pan']), 'y': self.cal.tilt_to_y(targets['tilt']),
            'z': self.cal.zoom_to_norm(targets['zoom']) if 'zoom' in targets else None,
            'speed_x': self.cal.pan_speed(cmd.pan_rate), 'speed_y': self.cal.tilt_speed(cmd.tilt_rate)})
        if not rel:
            res.ops.append(absolute)
            return res
        # The translation that reaches the clamped target, in the generic translation space.
        res.ops.append(Op('relative', {
            'dx': self.cal.pan_translation(targets['pan'] - fresh['pan'][0]),
            'dy': self.cal.tilt_translation(targets['tilt'] - fresh['tilt'][0]),
            'dz': (self.cal.zoom_to_norm(targets['zoom']) - self.cal.zoom_to_norm(fresh['zoom'][0]))
            if 'zoom' in targets else None}, fallback=absolute))
        return res

    # ---- periodic ------------------------------------------------------------------------------
    def tick(self, now: float) -> list[Op]:
        m = self._motion
        if m is None:
            return []
        if now >= m.deadline:
            self.last_event = 'velocity duration elapsed'
            return [self._stop()]
        if now - m.last_command >= self.cfg.command_timeout:
            self.last_event = f'deadman: no command for {self.cfg.command_timeout:.2f} s while moving'
            return [self._stop()]
        blocked = self._guard(m, now)
        if blocked:
            self.last_event = f'{", ".join(blocked)} stopped at the configured limit'
            if not m.any:
                return [self._stop()]
            return [self._continuous(m, now)]
        if now - m.last_sent >= self.cfg.resend_interval:
            return [self._continuous(m, now)]
        return []

    def on_link(self, connected: bool) -> list[Op]:
        if connected:
            self.last_event = 'link up: stop sent'
            return [self._stop()]
        self._motion = None
        self._targets.clear()
        return []

    def shutdown(self) -> list[Op]:
        return [self._stop()]

    @property
    def velocity_active(self) -> bool:
        return self._motion is not None

    # ---- state -----------------------------------------------------------------------------
    def state(self, now: float, clock_offset: float, link_ok: bool, link_message: str) -> pt.HeadState:
        lim = self.limits
        r = self.readings
        missing = [k for k in ('pan', 'tilt', 'zoom') if self._fresh(k, now) is None]
        if not link_ok:
            status, message = pt.STATUS_FAULT, link_message
        elif missing:
            status = pt.STATUS_STALE
            message = self.status_note or f'no {"/".join(missing)} reading within {self.cfg.stale_timeout:.2f} s'
        else:
            status, message = pt.STATUS_OK, ''
        m = self._motion
        if m is not None:
            rates = (m.pan_rate, m.tilt_rate, m.zoom_fraction)
        else:
            rates = tuple(self._rates[k] if self._fresh(k, now) else 0.0 for k in ('pan', 'tilt')) + (0.0,)
        moving = (m is not None and m.any) or bool(self._targets) or bool(self._device_moving) or \
            any(abs(self._rates[k]) > self.cfg.moving_rate for k in ('pan', 'tilt') if self._fresh(k, now))
        zoom = r['zoom'][0] if 'zoom' in r else lim.zoom_min
        stamps = [r[k][1] for k in ('pan', 'tilt') if k in r]
        return pt.HeadState(
            camera_id=self.camera_id, stamp=(max(stamps) if stamps else now) + clock_offset,
            pan=r['pan'][0] if 'pan' in r else math.nan, tilt=r['tilt'][0] if 'tilt' in r else math.nan,
            zoom=zoom, pan_rate=rates[0], tilt_rate=rates[1], zoom_rate=rates[2],
            hfov=self.optics.hfov(zoom), vfov=self.optics.vfov(zoom), moving=moving,
            pan_min=lim.pan_min, pan_max=lim.pan_max, tilt_min=lim.tilt_min, tilt_max=lim.tilt_max,
            zoom_min=lim.zoom_min, zoom_max=lim.zoom_max, max_pan_rate=lim.max_pan_rate,
            max_tilt_rate=lim.max_tilt_rate, mount_x=self.mount.x, mount_y=self.mount.y,
            mount_z=self.mount.z, mount_yaw=self.mount.yaw, status=status, status_message=message)
