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

from . import pelco_d as pd
from . import ptz_types as pt
from .head_model import Limits, Mount, Optics
from .pelco_calibration import PelcoCalibration


@dataclass(frozen=True)
class ControllerConfig:
    address: int = 1                    # Pelco-D address of this head on the bus, 1..255
    command_timeout: float = 0.5        # s without any command while a velocity move runs -> stop
    stale_timeout: float = 1.0          # s without a fresh reading -> STALE (and moves stop)
    limit_lookahead: float = 0.15       # s of predicted travel kept clear of the limits
    resend_interval: float = 1.0        # s, an unchanged motion frame is repeated this often
    zoom_speed_control: bool = True     # send Pelco "set zoom speed" from |zoom_rate|
    settle_tolerance: float = math.radians(0.2)   # rad: an absolute target counts as reached
    moving_rate: float = math.radians(0.2)        # rad/s: measured rates above this are motion

    def __post_init__(self):
        pd.frame(self.address, 0, 0, 0, 0)   # the codec's address check and message
        for name in ('command_timeout', 'stale_timeout', 'resend_interval'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0 s, got {getattr(self, name)}')
        if self.limit_lookahead < 0:
            raise ValueError(f'limit_lookahead must be >= 0 s, got {self.limit_lookahead}')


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
class _Reading:
    value: float
    stamp: float
    wire: int


@dataclass
class _Motion:
    pan_code: int = 0
    tilt_code: int = 0
    turbo: bool = False
    zoom_dir: int = 0
    pan_rate: float = 0.0      # achieved REP 103 rates
    tilt_rate: float = 0.0
    zoom_fraction: float = 0.0
    zoom_speed: int = pd.ZOOM_SPEED_MAX
    deadline: float = 0.0
    last_command: float = 0.0
    last_sent: float = 0.0

    @property
    def any(self) -> bool:
        return bool(self.pan_code or self.tilt_code or self.zoom_dir or self.turbo)


class PelcoController:
    def __init__(self, camera_id: str, cfg: ControllerConfig, calibration: PelcoCalibration,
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
                             zoom_min, zoom_max,
                             min(limits.max_pan_rate, calibration.max_pan_rate),
                             min(limits.max_tilt_rate, calibration.max_tilt_rate))
        self.address = cfg.address
        self.readings: dict[str, _Reading] = {}
        self._rates: dict[str, float] = {'pan': 0.0, 'tilt': 0.0, 'zoom': 0.0}
        self._motion: _Motion | None = None
        self._targets: dict[str, float] = {}
        self._targets_since = 0.0
        self._zoom_speed_sent: int | None = None
        self.last_event = ''           # why the last automatic stop happened, for logs

    # ---- keys --------------------------------------------------------------------------
    @property
    def _motion_keys(self) -> tuple:
        a = self.address
        return (('motion', a), ('pan_pos', a), ('tilt_pos', a), ('zoom_pos', a), ('preset', a))

    def _out(self, frame: bytes, kind: str) -> Outgoing:
        key = (kind, self.address)
        cancels = tuple(k for k in self._motion_keys if k != key) if kind == 'motion' else ()
        return Outgoing(frame, key, cancels)

    def _stop(self) -> Outgoing:
        self._motion = None
        self._targets.clear()
        return self._out(pd.stop(self.address), 'motion')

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
        prev = self.readings.get(kind)
        if prev is not None and now - prev.stamp > 0.02:
            self._rates[kind] = (value - prev.value) / (now - prev.stamp)
        self.readings[kind] = _Reading(value, now, wire)
        target = self._targets.get(kind)
        if target is not None:
            tol = self.cfg.settle_tolerance if kind != 'zoom' else 0.05
            # Reached, or the head stopped short of it (its own stops are narrower than ours).
            stalled = prev is not None and abs(value - prev.value) < 1e-9 and now - self._targets_since > 1.0
            if abs(value - target) <= tol or stalled:
                del self._targets[kind]

    def _fresh(self, kind: str, now: float) -> _Reading | None:
        r = self.readings.get(kind)
        return r if r is not None and now - r.stamp <= self.cfg.stale_timeout else None

    # ---- commands ----------------------------------------------------------------------
    def command(self, cmd: pt.HeadCommand, now: float) -> CommandResult:
        error = pt.validate_command(cmd)
        if error:
            return CommandResult(error=error)
        if cmd.mode in pt.PRESET_MODES and cmd.preset > 255:
            return CommandResult(error=f'Pelco-D presets are 1..255, got {cmd.preset}')
        if cmd.mode == pt.MODE_VELOCITY:
            return self._velocity(cmd, now)
        if cmd.mode == pt.MODE_STOP:
            return CommandResult(frames=[self._stop()])
        if cmd.mode in (pt.MODE_ABSOLUTE, pt.MODE_RELATIVE):
            return self._position(cmd, now)
        a, n = self.address, cmd.preset
        if cmd.mode == pt.MODE_PRESET_SET:
            return CommandResult(frames=[Outgoing(pd.set_preset(a, n), None)])
        if cmd.mode == pt.MODE_PRESET_CLEAR:
            return CommandResult(frames=[Outgoing(pd.clear_preset(a, n), None)])
        # A stop first: a head that does not know the preset would otherwise keep jogging
        # with no deadman left to stop it.
        frames = [self._stop()] if self._motion is not None else []
        self._targets.clear()
        frames.append(Outgoing(pd.goto_preset(a, n), ('preset', a),
                               (('pan_pos', a), ('tilt_pos', a), ('zoom_pos', a))))
        return CommandResult(frames=frames)

    def _velocity(self, cmd: pt.HeadCommand, now: float) -> CommandResult:
        lim = self.limits
        pan_rate = min(max(cmd.pan_rate, -lim.max_pan_rate), lim.max_pan_rate)
        tilt_rate = min(max(cmd.tilt_rate, -lim.max_tilt_rate), lim.max_tilt_rate)
        zoom_fraction = min(max(cmd.zoom_rate, -1.0), 1.0)
        needed = [k for k, v in (('pan', pan_rate), ('tilt', tilt_rate), ('zoom', zoom_fraction)) if v]
        missing = [k for k in needed if self._fresh(k, now) is None]
        if missing:
            return CommandResult(error=f'no fresh {"/".join(missing)} reading: velocity moves wait '
                                 'for position replies so that the limits can be enforced')
        result = CommandResult()
        if abs(cmd.pan_rate) > lim.max_pan_rate or abs(cmd.tilt_rate) > lim.max_tilt_rate:
            result.notes.append('rate clamped to the head maximum')
        prev = self._motion
        m = _Motion(deadline=now + cmd.duration, last_command=now)
        m.pan_code, m.turbo, m.pan_rate = self.cal.pan_motion(pan_rate) if pan_rate else (0, False, 0.0)
        m.tilt_code, m.tilt_rate = self.cal.tilt_motion(tilt_rate) if tilt_rate else (0, 0.0)
        m.zoom_dir, zoom_speed = self.cal.zoom_motion(zoom_fraction)
        m.zoom_fraction = zoom_fraction if m.zoom_dir else 0.0
        # Without speed control the head zooms at whatever speed it has: assume the fastest.
        m.zoom_speed = zoom_speed if self.cfg.zoom_speed_control else pd.ZOOM_SPEED_MAX
        blocked = self._guard(m, now)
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

    def _move_frame(self, m: _Motion) -> bytes:
        return pd.move(self.address, m.pan_code, m.tilt_code, m.zoom_dir, m.turbo)

    def _predict(self, kind: str, rate: float, now: float) -> float | None:
        """Where the axis may be ``limit_lookahead`` from now. The head is assumed to have moved
        at ``rate`` ever since the reading, even if we asked only later: a stop just queued may
        not have reached it, and one that did was late by the bus latency."""
        r = self._fresh(kind, now)
        if r is None:
            return None
        return r.value + rate * (max(0.0, now - r.stamp) + self.cfg.limit_lookahead)

    def _guard(self, m: _Motion, now: float) -> list[str]:
        """Zero the axes of ``m`` whose predicted travel reaches a limit; returns their names."""
        lim = self.limits
        blocked = []
        if m.pan_code or m.turbo:
            p = self._predict('pan', m.pan_rate, now)
            if p is None or (m.pan_rate > 0 and p >= lim.pan_max) or (m.pan_rate < 0 and p <= lim.pan_min):
                m.pan_code, m.turbo, m.pan_rate = 0, False, 0.0
                blocked.append('pan')
        if m.tilt_code:
            p = self._predict('tilt', m.tilt_rate, now)
            if p is None or (m.tilt_rate > 0 and p >= lim.tilt_max) or (m.tilt_rate < 0 and p <= lim.tilt_min):
                m.tilt_code, m.tilt_rate = 0, 0.0
                blocked.append('tilt')
        if m.zoom_dir:
            # In raw units, where the zoom traverse time gives the speed.
            r = self._fresh('zoom', now)
            if r is not None:
                travel = self.cal.zoom_raw_rate(m.zoom_speed) * (
                    max(0.0, now - r.stamp) + self.cfg.limit_lookahead)
                z = self.cal.zoom_from_raw(r.wire + m.zoom_dir * travel)
            if r is None or (m.zoom_dir > 0 and z >= lim.zoom_max) or (m.zoom_dir < 0 and z <= lim.zoom_min):
                m.zoom_dir, m.zoom_fraction = 0, 0.0
                blocked.append('zoom')
        return blocked

    def _position(self, cmd: pt.HeadCommand, now: float) -> CommandResult:
        lim = self.limits
        result = CommandResult()
        if cmd.mode == pt.MODE_RELATIVE:
            need = ['pan', 'tilt'] + (['zoom'] if cmd.zoom else [])
            missing = [k for k in need if self._fresh(k, now) is None]
            if missing:
                return CommandResult(error=f'no fresh {"/".join(missing)} reading for a relative move')
            pan = self.readings['pan'].value + cmd.pan
            tilt = self.readings['tilt'].value + cmd.tilt
            zoom = self.readings['zoom'].value + cmd.zoom if cmd.zoom else 0.0
        else:
            pan, tilt, zoom = cmd.pan, cmd.tilt, cmd.zoom
        targets = {'pan': lim.clamp_pan(pan), 'tilt': lim.clamp_tilt(tilt)}
        if zoom:
            targets['zoom'] = lim.clamp_zoom(zoom)
        if targets['pan'] != pan or targets['tilt'] != tilt or ('zoom' in targets and targets['zoom'] != zoom):
            result.notes.append('target clamped to the configured limits')
        if cmd.pan_rate or cmd.tilt_rate:
            result.notes.append('Pelco-D position frames carry no speed: rate caps are not applied')
        if self._motion is not None:
            result.frames.append(self._stop())
        self._targets = dict(targets)
        self._targets_since = now
        a = self.address
        result.frames.append(Outgoing(pd.set_pan_position(a, self.cal.pan_to_wire(targets['pan'])),
                                      ('pan_pos', a), (('preset', a),)))
        result.frames.append(Outgoing(pd.set_tilt_position(a, self.cal.tilt_to_wire(targets['tilt'])),
                                      ('tilt_pos', a)))
        if 'zoom' in targets:
            result.frames.append(Outgoing(pd.set_zoom_position(a, self.cal.zoom_to_raw(targets['zoom'])),
                                          ('zoom_pos', a)))
        return result

    # ---- periodic ----------------------------------------------------------------------
    def tick(self, now: float) -> list[Outgoing]:
        m = self._motion
        if m is None:
            return []
        if now >= m.deadline:
            self.last_event = 'velocity duration elapsed'
            return [self._stop()]
        if now - m.last_command >= self.cfg.command_timeout:
            self.last_event = f'deadman: no command for {self.cfg.command_timeout:.2f} s while moving'
            return [self._stop()]
        before = self._move_frame(m)
        blocked = self._guard(m, now)
        if blocked:
            self.last_event = f'{", ".join(blocked)} stopped at the configured limit'
            if not m.any:
                return [self._stop()]
        frame = self._move_frame(m)
        if frame != before or now - m.last_sent >= self.cfg.resend_interval:
            m.last_sent = now
            return [self._out(frame, 'motion')]
        return []

    def on_link(self, connected: bool) -> list[Outgoing]:
        """A link that comes back gets a stop; a link that goes drops all motion state."""
        self._zoom_speed_sent = None
        if connected:
            self.last_event = 'link up: stop sent'
            return [self._stop()]
        self._motion = None
        self._targets.clear()
        return []

    def shutdown(self) -> list[Outgoing]:
        return [self._stop()]

    @property
    def velocity_active(self) -> bool:
        return self._motion is not None

    # ---- state -------------------------------------------------------------------------
    def state(self, now: float, clock_offset: float, link_ok: bool, link_message: str) -> pt.HeadState:
        """HeadState from the newest readings; ``clock_offset`` turns monotonic reading times
        into the node clock (node_now - monotonic_now)."""
        lim = self.limits
        r = self.readings
        fresh = all(self._fresh(k, now) is not None for k in ('pan', 'tilt', 'zoom'))
        if not link_ok:
            status, message = pt.STATUS_FAULT, link_message
        elif not fresh:
            missing = [k for k in ('pan', 'tilt', 'zoom') if self._fresh(k, now) is None]
            status = pt.STATUS_STALE
            message = f'no {"/".join(missing)} reply within {self.cfg.stale_timeout:.2f} s'
        else:
            status, message = pt.STATUS_OK, ''
        m = self._motion
        if m is not None:
            rates = (m.pan_rate, m.tilt_rate, m.zoom_fraction)
        else:
            rates = tuple(self._rates[k] if self._fresh(k, now) else 0.0 for k in ('pan', 'tilt')) + (0.0,)
        moving = (m is not None and m.any) or bool(self._targets) or \
            any(abs(self._rates[k]) > self.cfg.moving_rate for k in ('pan', 'tilt') if self._fresh(k, now))
        zoom = r['zoom'].value if 'zoom' in r else lim.zoom_min
        stamps = [r[k].stamp for k in ('pan', 'tilt') if k in r]
        stamp = (max(stamps) if stamps else now) + clock_offset
        return pt.HeadState(
            camera_id=self.camera_id, stamp=stamp,
            pan=r['pan'].value if 'pan' in r else math.nan,
            tilt=r['tilt'].value if 'tilt' in r else math.nan,
            zoom=zoom, pan_rate=rates[0], tilt_rate=rates[1], zoom_rate=rates[2],
            hfov=self.optics.hfov(zoom), vfov=self.optics.vfov(zoom), moving=moving,
            pan_min=lim.pan_min, pan_max=lim.pan_max, tilt_min=lim.tilt_min, tilt_max=lim.tilt_max,
            zoom_min=lim.zoom_min, zoom_max=lim.zoom_max, max_pan_rate=lim.max_pan_rate,
            max_tilt_rate=lim.max_tilt_rate, mount_x=self.mount.x, mount_y=self.mount.y,
            mount_z=self.mount.z, mount_yaw=self.mount.yaw, status=status, status_message=message)
