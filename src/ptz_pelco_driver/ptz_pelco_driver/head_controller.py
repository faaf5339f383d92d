"""What every hardware head controller does the same way, whatever it speaks on the wire:
limits clipped to the calibration, readings and their rates, the deadman, the limit guard,
link/shutdown stops and the HeadState computation. Subclasses (Pelco-D frames, ONVIF
operations) supply the protocol: how a stop and a motion are expressed, what their motion
record holds, and how zoom travel is predicted.

Time is passed in (``now``, monotonic seconds), so every rule is testable without I/O.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ptz_common.command import HeadCommand
from ptz_common.head import STATUS_FAULT, STATUS_OK, STATUS_STALE, HeadLimits, HeadState, Mount
from ptz_common.optics import Optics


@dataclass
class Reading:
    value: float
    stamp: float
    wire: int | None = None     # the raw value as the head sent it, where zoom travel is predicted in it


@dataclass
class Motion:
    """A running velocity move. ``*_rate`` are the achieved REP 103 rates, ``zoom_fraction``
    the signed share of full zoom speed; subclasses add what their wire format needs."""
    pan_rate: float = 0.0
    tilt_rate: float = 0.0
    zoom_fraction: float = 0.0
    deadline: float = 0.0
    last_command: float = 0.0
    last_sent: float = 0.0

    @property
    def any(self) -> bool:
        return bool(self.pan_rate or self.tilt_rate or self.zoom_fraction)

    @property
    def zoom_direction(self) -> float:
        """Its sign is the zoom direction."""
        return self.zoom_fraction

    def active(self, axis: str):
        return getattr(self, f'{axis}_rate' if axis != 'zoom' else 'zoom_fraction')

    def halt(self, axis: str) -> None:
        setattr(self, f'{axis}_rate' if axis != 'zoom' else 'zoom_fraction', 0.0)

    def signature(self):
        """Changes whenever the guard changes what the head must be told."""
        return (self.pan_rate, self.tilt_rate, self.zoom_fraction)


def clip_limits(limits: HeadLimits, calibration) -> HeadLimits:
    """The configured limits narrowed to what the calibrated head can do."""
    zlo, zhi = calibration.zoom_range
    zoom_min, zoom_max = max(limits.zoom_min, zlo), min(limits.zoom_max, zhi)
    if not zoom_min < zoom_max:
        raise ValueError(f'zoom limits {limits.zoom_min}..{limits.zoom_max} do not overlap '
                         f'the calibrated zoom range {zlo}..{zhi}')
    return replace(limits, zoom_min=zoom_min, zoom_max=zoom_max,
                   max_pan_rate=min(limits.max_pan_rate, calibration.max_pan_rate),
                   max_tilt_rate=min(limits.max_tilt_rate, calibration.max_tilt_rate))


class HeadController:
    # what a position answer is called in the STALE message
    reading_name = 'reading'

    def __init__(self, camera_id: str, cfg, calibration, limits: HeadLimits, optics: Optics,
                 mount: Mount):
        self.camera_id = camera_id
        self.cfg = cfg
        self.cal = calibration
        self.optics = optics
        self.mount = mount
        self.limits = clip_limits(limits, calibration)
        self.readings: dict[str, Reading] = {}
        self._rates: dict[str, float] = {'pan': 0.0, 'tilt': 0.0, 'zoom': 0.0}
        # the head's own "moving" flag where its protocol has one (ONVIF MoveStatus)
        self._device_moving: bool | None = None
        self._motion: Motion | None = None
        self._targets: dict[str, float] = {}
        self._targets_since = 0.0
        self.last_event = ''           # why the last automatic stop happened, for logs

    # ---- protocol hooks ---------------------------------------------------------------------
    def _stop_out(self):
        """The protocol's stop, as one outgoing item."""
        raise NotImplementedError

    def _motion_out(self, m: Motion, now: float):
        """The protocol's (re)statement of motion ``m``; records ``m.last_sent``."""
        raise NotImplementedError

    def _predict_zoom(self, m: Motion, r: Reading, now: float) -> float:
        """Zoom factor ``limit_lookahead`` from now, from the fresh zoom reading ``r``."""
        raise NotImplementedError

    # ---- readings ---------------------------------------------------------------------------
    def _record(self, kind: str, value: float, now: float, wire: int | None = None) -> None:
        prev = self.readings.get(kind)
        if prev is not None and now - prev.stamp > 0.02:
            self._rates[kind] = (value - prev.value) / (now - prev.stamp)
        self.readings[kind] = Reading(value, now, wire)
        target = self._targets.get(kind)
        if target is not None:
            tol = self.cfg.settle_tolerance if kind != 'zoom' else 0.05
            # Reached, or the head stopped short of it (its own stops are narrower than ours).
            stalled = prev is not None and abs(value - prev.value) < 1e-9 and now - self._targets_since > 1.0
            if abs(value - target) <= tol or stalled:
                del self._targets[kind]

    def _fresh(self, kind: str, now: float) -> Reading | None:
        r = self.readings.get(kind)
        return r if r is not None and now - r.stamp <= self.cfg.stale_timeout else None

    # ---- motion bookkeeping -----------------------------------------------------------------
    def _forget_motion(self) -> None:
        self._motion = None
        self._targets.clear()

    def _stop(self):
        self._forget_motion()
        return self._stop_out()

    def _clamped_rates(self, cmd: HeadCommand) -> tuple[float, float, float]:
        lim = self.limits
        return (min(max(cmd.pan_rate, -lim.max_pan_rate), lim.max_pan_rate),
                min(max(cmd.tilt_rate, -lim.max_tilt_rate), lim.max_tilt_rate),
                min(max(cmd.zoom_rate, -1.0), 1.0))

    def _rate_clamped(self, cmd: HeadCommand) -> bool:
        return abs(cmd.pan_rate) > self.limits.max_pan_rate or abs(cmd.tilt_rate) > self.limits.max_tilt_rate

    def _missing(self, kinds, now: float) -> list[str]:
        return [k for k in kinds if self._fresh(k, now) is None]

    def _clamp_targets(self, pan: float, tilt: float, zoom: float) -> tuple[dict, bool]:
        """Position targets inside the limits (zoom only when asked), and whether any moved."""
        lim = self.limits
        targets = {'pan': lim.clamp_pan(pan), 'tilt': lim.clamp_tilt(tilt)}
        if zoom:
            targets['zoom'] = lim.clamp_zoom(zoom)
        clamped = targets['pan'] != pan or targets['tilt'] != tilt or \
            ('zoom' in targets and targets['zoom'] != zoom)
        return targets, clamped

    def _aim(self, targets: dict, now: float) -> None:
        self._targets = dict(targets)
        self._targets_since = now

    # ---- limit guard ------------------------------------------------------------------------
    def _predict(self, kind: str, rate: float, now: float) -> float | None:
        """Where the axis may be ``limit_lookahead`` from now. The head is assumed to have moved
        at ``rate`` ever since the reading, even if we asked only later: a stop just queued may
        not have reached it, and one that did was late by the transport latency."""
        r = self._fresh(kind, now)
        if r is None:
            return None
        return r.value + rate * (max(0.0, now - r.stamp) + self.cfg.limit_lookahead)

    def _approach(self, m: Motion, now: float, running: Motion | None = None
                  ) -> tuple[list[str], list[str]]:
        """Slow the axes of ``m`` that near a limit (the head runs ``running`` until told
        otherwise, default ``m``); returns the names of those slowed and of those stopped.
        Nothing here: a protocol whose moves end by themselves (ONVIF's Timeout) caps their
        duration instead."""
        return [], []

    def _guard(self, m: Motion, now: float) -> list[str]:
        """Zero the axes of ``m`` whose predicted travel reaches a limit; returns their names."""
        lim = self.limits
        blocked = []
        for axis, lo, hi in (('pan', lim.pan_min, lim.pan_max), ('tilt', lim.tilt_min, lim.tilt_max)):
            if not m.active(axis):
                continue
            rate = getattr(m, f'{axis}_rate')
            p = self._predict(axis, rate, now)
            if p is None or (rate > 0 and p >= hi) or (rate < 0 and p <= lo):
                m.halt(axis)
                blocked.append(axis)
        if m.active('zoom'):
            r = self._fresh('zoom', now)
            z = self._predict_zoom(m, r, now) if r is not None else None
            d = m.zoom_direction
            if z is None or (d > 0 and z >= lim.zoom_max) or (d < 0 and z <= lim.zoom_min):
                m.halt('zoom')
                blocked.append('zoom')
        return blocked

    # ---- periodic ---------------------------------------------------------------------------
    def tick(self, now: float) -> list:
        """Deadman and limit guard of a running velocity move, plus its periodic refresh."""
        m = self._motion
        if m is None:
            return []
        if now >= m.deadline:
            self.last_event = 'velocity duration elapsed'
            return [self._stop()]
        if now - m.last_command >= self.cfg.command_timeout:
            self.last_event = f'deadman: no command for {self.cfg.command_timeout:.2f} s while moving'
            return [self._stop()]
        before = m.signature()
        blocked = self._approach(m, now)[1] + self._guard(m, now)
        if blocked:
            self.last_event = f'{", ".join(blocked)} stopped at the configured limit'
        if not m.any:
            return [self._stop()]
        if m.signature() != before or now - m.last_sent >= self.cfg.resend_interval:
            return [self._motion_out(m, now)]
        return []

    def on_link(self, connected: bool) -> list:
        """A link that comes back gets a stop (a head keeps executing its last order while cut
        off); a link that goes drops all motion state."""
        if connected:
            self.last_event = 'link up: stop sent'
            return [self._stop()]
        self._forget_motion()
        return []

    def shutdown(self) -> list:
        return [self._stop()]

    @property
    def velocity_active(self) -> bool:
        return self._motion is not None

    # ---- state ------------------------------------------------------------------------------
    def _stale_message(self, missing: list[str]) -> str:
        return f'no {"/".join(missing)} {self.reading_name} within {self.cfg.stale_timeout:.2f} s'

    def state(self, now: float, clock_offset: float, link_ok: bool, link_message: str) -> HeadState:
        """HeadState from the newest readings; ``clock_offset`` turns monotonic reading times
        into the node clock (node_now - monotonic_now)."""
        lim = self.limits
        r = self.readings
        missing = self._missing(('pan', 'tilt', 'zoom'), now)
        if not link_ok:
            status, message = STATUS_FAULT, link_message
        elif missing:
            status, message = STATUS_STALE, self._stale_message(missing)
        else:
            status, message = STATUS_OK, ''
        m = self._motion
        if m is not None:
            rates = (m.pan_rate, m.tilt_rate, m.zoom_fraction)
        else:
            rates = tuple(self._rates[k] if self._fresh(k, now) else 0.0 for k in ('pan', 'tilt')) + (0.0,)
        moving = (m is not None and m.any) or bool(self._targets) or bool(self._device_moving) or \
            any(abs(self._rates[k]) > self.cfg.moving_rate for k in ('pan', 'tilt') if self._fresh(k, now))
        zoom = r['zoom'].value if 'zoom' in r else lim.zoom_min
        stamps = [r[k].stamp for k in ('pan', 'tilt') if k in r]
        return HeadState.of(
            lim, self.mount, camera_id=self.camera_id,
            stamp=(max(stamps) if stamps else now) + clock_offset,
            pan=r['pan'].value if 'pan' in r else math.nan,
            tilt=r['tilt'].value if 'tilt' in r else math.nan,
            zoom=zoom, pan_rate=rates[0], tilt_rate=rates[1], zoom_rate=rates[2],
            hfov=self.optics.hfov(zoom), vfov=self.optics.vfov(zoom), moving=moving,
            status=status, status_message=message)
