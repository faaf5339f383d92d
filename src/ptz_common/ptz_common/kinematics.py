"""The head kinematics integrator: the one model of how head axes move, used by the simulator
(pan, tilt, ln zoom of many heads at once) and by both device emulators (one ``Axis`` each, in
the emulated device's own units).

Each axis is idle, running at a velocity for a remaining time (MODE_VELOCITY's deadman), or
slewing to a target at a capped speed. Motion is integrated exactly (piecewise linear), so
``advance(1.0)`` equals ten ``advance(0.1)``; a velocity that runs into a limit stops there, as a
motor stalls at its mechanical stop. The simulator's zoom axis is ln(zoom), so the field of view
shrinks by the same factor per second across the range and ``zoom_rate`` 1 traverses
zoom_min..zoom_max in the head's zoom time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .angles import wrap
from .command import (MODE_ABSOLUTE, MODE_PRESET_CLEAR, MODE_PRESET_GOTO, MODE_PRESET_SET,
                      MODE_STOP, MODE_VELOCITY, CommandError, HeadCommand, validate_command)

AXIS_IDLE, AXIS_VELOCITY, AXIS_GOTO = 0, 1, 2

# np.clip's ufunc without its Python wrapper: this runs every simulated step.
_clip = getattr(np, '_core', np).umath.clip


@dataclass
class HeadArrays:
    """Motion state of axes, arrays of any shape; the simulator uses (..., C, 3) over
    [pan, tilt, ln zoom], an ``Axis`` shape (1,)."""
    pos: np.ndarray
    mode: np.ndarray        # AXIS_* per axis
    rate: np.ndarray        # signed velocity (AXIS_VELOCITY) or speed cap >= 0 (AXIS_GOTO)
    remaining: np.ndarray   # s of velocity left (inf = until stopped)
    target: np.ndarray      # goto target
    current: np.ndarray     # signed axis speed at the end of the last advance

    @staticmethod
    def at(pos) -> 'HeadArrays':
        pos = np.array(pos, dtype=np.float64)
        z = np.zeros_like(pos)
        return HeadArrays(pos=pos, mode=np.zeros(pos.shape, dtype=np.int8), rate=z.copy(),
                          remaining=z.copy(), target=pos.copy(), current=z.copy())

    def copy(self) -> 'HeadArrays':
        return HeadArrays(**{f.name: getattr(self, f.name).copy() for f in fields(self)})


def advance(h: HeadArrays, lo, hi, dt) -> None:
    """Integrate all axes by ``dt`` seconds in place (``dt`` scalar or broadcastable).

    Relies on ``remaining`` being 0 on every axis that is not in AXIS_VELOCITY."""
    mode = h.mode
    if not np.count_nonzero(mode):      # count_nonzero: far cheaper than .any() on tiny arrays
        h.current[...] = 0.0
        return
    rate = h.rate
    vel = mode == AXIS_VELOCITY
    t_act = np.minimum(h.remaining, dt)
    p_new = _clip(h.pos + rate * t_act, lo, hi)
    rem = h.remaining - t_act
    vel_on = vel & (rem > 1e-9) & (((rate > 0) & (p_new < hi)) | ((rate < 0) & (p_new > lo)))
    current = np.where(vel_on, rate, 0.0)
    go = mode == AXIS_GOTO
    new_mode = np.where(vel_on, AXIS_VELOCITY, AXIS_IDLE).astype(np.int8)
    if np.count_nonzero(go):
        d = h.target - h.pos
        reach = rate * dt
        p_go = h.pos + _clip(d, -reach, reach)
        go_on = go & (np.abs(h.target - p_go) > 1e-12)
        p_new = np.where(go, p_go, p_new)
        current = np.where(go_on, np.sign(d) * rate, current)
        new_mode[go_on] = AXIS_GOTO
    h.pos, h.current, h.mode = p_new, current, new_mode
    h.remaining = np.where(vel_on, rem, 0.0)


def apply_command(h: HeadArrays, c: int, cmd: HeadCommand, lo: np.ndarray, hi: np.ndarray,
                  max_rate: np.ndarray, presets: dict) -> None:
    """Start ``cmd`` on head ``c`` of arrays (C, 3) over [pan, tilt, ln zoom]; every axis's
    previous motion is replaced. Targets and rates are clamped to the head's limits; invalid
    commands raise CommandError and leave the head unchanged. ``presets`` maps preset
    number -> position (3,). ``max_rate[c, 2]`` is the ln-zoom speed at zoom_rate 1."""
    validate_command(cmd)
    m = cmd.mode
    pos, lo_c, hi_c, mx = h.pos[c], lo[c], hi[c], max_rate[c]
    if m == MODE_PRESET_GOTO and cmd.preset not in presets:
        raise CommandError(f'preset: {cmd.preset} is not set on this head')
    if m == MODE_VELOCITY:
        rates = [min(max(float(r), -float(x)), float(x))
                 for r, x in zip((cmd.pan_rate, cmd.tilt_rate, cmd.zoom_rate * mx[2]), mx)]
        h.mode[c] = [AXIS_VELOCITY if r != 0 else AXIS_IDLE for r in rates]
        h.rate[c] = rates
        h.remaining[c] = [float(cmd.duration) if r != 0 else 0.0 for r in rates]
        return
    if m == MODE_STOP:
        h.mode[c] = AXIS_IDLE
        h.remaining[c] = 0.0
        h.current[c] = 0.0
        return
    if m == MODE_PRESET_SET:
        presets[cmd.preset] = pos.copy()
        return
    if m == MODE_PRESET_CLEAR:
        presets.pop(cmd.preset, None)
        return
    if m == MODE_PRESET_GOTO:
        target, caps = presets[cmd.preset].copy(), mx.copy()
        move = np.ones(3, dtype=bool)
    else:
        if m == MODE_ABSOLUTE:
            target = np.array([wrap(float(cmd.pan)), cmd.tilt,
                               math.log(cmd.zoom) if cmd.zoom > 0 else pos[2]])
            move = np.array([True, True, cmd.zoom > 0])
        else:  # RELATIVE
            z = math.exp(pos[2]) + cmd.zoom
            target = np.array([pos[0] + cmd.pan, pos[1] + cmd.tilt,
                               math.log(max(z, math.exp(lo_c[2]))) if cmd.zoom != 0 else pos[2]])
            move = np.array([cmd.pan != 0, cmd.tilt != 0, cmd.zoom != 0])
        caps = np.array([cmd.pan_rate, cmd.tilt_rate, cmd.zoom_rate * mx[2]])
        caps = np.where(caps > 0, np.minimum(caps, mx), mx)
    target = np.clip(target, lo_c, hi_c)
    h.mode[c] = np.where(move, AXIS_GOTO, AXIS_IDLE)
    h.rate[c] = caps
    h.target[c] = np.where(move, target, pos)
    h.remaining[c] = 0.0


class Axis:
    """One motor axis of an emulated device on the shared integrator: constant-velocity jog
    (until stopped, a limit, or ``duration``) or slew to a target, hard limits ``lo`` < ``hi``.
    The unit is whatever the caller uses consistently (degrees, raw zoom, normalised)."""

    def __init__(self, lo: float, hi: float, position: float = 0.0):
        if not lo < hi:
            raise ValueError(f'axis limits must satisfy lo < hi, got {lo}, {hi}')
        self.lo, self.hi = float(lo), float(hi)
        self._lo, self._hi = np.array([self.lo]), np.array([self.hi])
        self._h = HeadArrays.at([min(max(float(position), self.lo), self.hi)])
        self.travelled = 0.0     # total distance, for tests and logs

    @property
    def position(self) -> float:
        return float(self._h.pos[0])

    @position.setter
    def position(self, value: float) -> None:
        self._h.pos[0] = min(max(float(value), self.lo), self.hi)

    @property
    def velocity(self) -> float:
        """Signed jog velocity, 0 unless jogging."""
        return float(self._h.rate[0]) if self._h.mode[0] == AXIS_VELOCITY else 0.0

    @property
    def target(self) -> float | None:
        return float(self._h.target[0]) if self._h.mode[0] == AXIS_GOTO else None

    @property
    def moving(self) -> bool:
        return bool(self._h.mode[0] != AXIS_IDLE)

    def jog(self, velocity: float, duration: float = math.inf) -> None:
        v = float(velocity)
        h = self._h
        h.mode[0] = AXIS_VELOCITY if v != 0 else AXIS_IDLE
        h.rate[0] = v
        h.remaining[0] = duration if v != 0 else 0.0

    def slew(self, target: float, speed: float) -> None:
        if not speed > 0:
            raise ValueError(f'slew speed must be > 0, got {speed}')
        h = self._h
        h.mode[0] = AXIS_GOTO
        h.rate[0] = float(speed)
        h.target[0] = min(max(float(target), self.lo), self.hi)
        h.remaining[0] = 0.0

    def stop(self) -> None:
        self._h.mode[0] = AXIS_IDLE
        self._h.remaining[0] = 0.0

    def step(self, dt: float) -> None:
        if dt <= 0:
            return
        start = self.position
        advance(self._h, self._lo, self._hi, dt)
        self.travelled += abs(self.position - start)
