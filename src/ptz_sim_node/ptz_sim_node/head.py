"""Pan-tilt-zoom head kinematics: commands, limits, slew and zoom speeds.

A head has three axes - pan, tilt (rad) and ln(zoom) - each either idle, running at a velocity
for a remaining time (MODE_VELOCITY's deadman), or slewing to a target at a capped speed.
Zoom moves in log space, so the field of view shrinks by the same factor per second across
the range, and ``zoom_rate`` 1 traverses zoom_min..zoom_max in ``zoom_time``. Motion is
integrated exactly (piecewise linear), so ``advance(1.0)`` equals ten ``advance(0.1)``; a
velocity that runs into a mechanical limit stops there.

``HeadCommand`` mirrors ``ptz_interfaces/msg/PtzCommand`` field for field with the same units
and semantics; ``apply_command`` turns one into axis motion for a single head and rejects
invalid ones with ``CommandError`` (naming the field) without touching the head.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .geometry import wrap_angle

AXIS_IDLE, AXIS_VELOCITY, AXIS_GOTO = 0, 1, 2
PRESET_RANGE = (1, 255)  # Pelco-D's preset numbers; ONVIF tokens map onto the same range


class CommandError(ValueError):
    """A head command that cannot be executed; the message names the bad field."""


@dataclass(frozen=True)
class HeadCommand:
    """One PtzCommand (see ptz_interfaces/msg/PtzCommand.msg for the exact semantics)."""
    VELOCITY = 0        # move at pan_rate/tilt_rate/zoom_rate for `duration` s, then stop
    ABSOLUTE = 1        # go to (pan, tilt, zoom); rates cap the slew (0 = head maximum)
    RELATIVE = 2        # move by (pan, tilt) rad and by `zoom` magnification (0 = unchanged)
    STOP = 3            # stop all axes now
    PRESET_GOTO = 4     # recall preset `preset`
    PRESET_SET = 5      # store the current position as preset `preset`
    PRESET_CLEAR = 6    # forget preset `preset`

    mode: int = 3
    pan: float = 0.0         # rad: absolute target, or delta in RELATIVE
    tilt: float = 0.0        # rad
    zoom: float = 0.0        # magnification: absolute target (0 = keep), or delta
    pan_rate: float = 0.0    # rad/s, signed in VELOCITY; speed cap otherwise (0 = max)
    tilt_rate: float = 0.0   # rad/s
    zoom_rate: float = 0.0   # fraction of the zoom speed, -1 (wide) .. +1 (tele)
    duration: float = 0.0    # s, VELOCITY only, > 0
    preset: int = 0          # 1..255 for the PRESET_* modes

    @staticmethod
    def velocity(pan_rate=0.0, tilt_rate=0.0, zoom_rate=0.0, duration=1.0) -> 'HeadCommand':
        return HeadCommand(mode=HeadCommand.VELOCITY, pan_rate=pan_rate, tilt_rate=tilt_rate,
                           zoom_rate=zoom_rate, duration=duration)

    @staticmethod
    def absolute(pan, tilt, zoom=0.0, pan_rate=0.0, tilt_rate=0.0, zoom_rate=0.0) -> 'HeadCommand':
        return HeadCommand(mode=HeadCommand.ABSOLUTE, pan=pan, tilt=tilt, zoom=zoom,
                           pan_rate=pan_rate, tilt_rate=tilt_rate, zoom_rate=zoom_rate)

    @staticmethod
    def relative(pan=0.0, tilt=0.0, zoom=0.0) -> 'HeadCommand':
        return HeadCommand(mode=HeadCommand.RELATIVE, pan=pan, tilt=tilt, zoom=zoom)

    @staticmethod
    def stop() -> 'HeadCommand':
        return HeadCommand(mode=HeadCommand.STOP)


MODE_NAMES = {0: 'VELOCITY', 1: 'ABSOLUTE', 2: 'RELATIVE', 3: 'STOP', 4: 'PRESET_GOTO',
              5: 'PRESET_SET', 6: 'PRESET_CLEAR'}


@dataclass
class HeadArrays:
    """Motion state of heads, arrays of shape (..., C, 3) over the axes [pan, tilt, ln zoom]."""
    pos: np.ndarray
    mode: np.ndarray        # AXIS_* per axis
    rate: np.ndarray        # signed velocity (AXIS_VELOCITY) or speed cap >= 0 (AXIS_GOTO)
    remaining: np.ndarray   # s of velocity left
    target: np.ndarray      # goto target
    current: np.ndarray     # signed axis speed at the end of the last advance

    @staticmethod
    def at(pos: np.ndarray) -> 'HeadArrays':
        pos = np.array(pos, dtype=np.float64)
        z = np.zeros_like(pos)
        return HeadArrays(pos=pos, mode=np.zeros(pos.shape, dtype=np.int8), rate=z.copy(),
                          remaining=z.copy(), target=pos.copy(), current=z.copy())

    def copy(self) -> 'HeadArrays':
        return HeadArrays(**{f.name: getattr(self, f.name).copy() for f in fields(self)})


_clip = getattr(np, '_core', np).umath.clip


def advance(h: HeadArrays, lo: np.ndarray, hi: np.ndarray, dt) -> None:
    """Integrate all axes by ``dt`` seconds in place (``dt`` scalar or broadcastable to (..., 1, 1)).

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


def validate_command(cmd: HeadCommand) -> None:
    """Raise CommandError unless ``cmd`` is executable (finite numbers, known mode, sane values)."""
    if cmd.mode not in MODE_NAMES:
        raise CommandError(f'mode: {cmd.mode!r} is not a PtzCommand mode (0..6)')
    for name in ('pan', 'tilt', 'zoom', 'pan_rate', 'tilt_rate', 'zoom_rate', 'duration'):
        v = getattr(cmd, name)
        try:
            ok = math.isfinite(v) and v is not True and v is not False
        except TypeError:
            ok = False
        if not ok:
            raise CommandError(f'{name}: must be a finite number (got {v!r})')
    m = cmd.mode
    if m == HeadCommand.VELOCITY and not cmd.duration > 0:
        raise CommandError(f'duration: must be > 0 s in MODE_VELOCITY (got {cmd.duration:g})')
    if m in (HeadCommand.ABSOLUTE, HeadCommand.RELATIVE):
        for name in ('pan_rate', 'tilt_rate', 'zoom_rate'):
            if getattr(cmd, name) < 0:
                raise CommandError(f'{name}: a speed cap must be >= 0 in MODE_{MODE_NAMES[m]} '
                                   f'(got {getattr(cmd, name):g})')
    if m == HeadCommand.ABSOLUTE and cmd.zoom < 0:
        raise CommandError(f'zoom: absolute magnification must be > 0, or 0 to keep (got {cmd.zoom:g})')
    if m in (HeadCommand.PRESET_GOTO, HeadCommand.PRESET_SET, HeadCommand.PRESET_CLEAR):
        if isinstance(cmd.preset, bool) or not isinstance(cmd.preset, int) or \
                not PRESET_RANGE[0] <= cmd.preset <= PRESET_RANGE[1]:
            raise CommandError(f'preset: must be an integer {PRESET_RANGE[0]}..{PRESET_RANGE[1]} (got {cmd.preset!r})')


def apply_command(h: HeadArrays, c: int, cmd: HeadCommand, lo: np.ndarray, hi: np.ndarray,
                  max_rate: np.ndarray, presets: dict) -> None:
    """Start ``cmd`` on head ``c`` (arrays of shape (C, 3)); every axis's previous motion is
    replaced. Targets and rates are clamped to the head's limits; invalid commands raise
    CommandError and leave the head unchanged. ``presets`` maps preset number -> position (3,)."""
    validate_command(cmd)
    m = cmd.mode
    pos, lo_c, hi_c, mx = h.pos[c], lo[c], hi[c], max_rate[c]
    if m == HeadCommand.PRESET_GOTO and cmd.preset not in presets:
        raise CommandError(f'preset: {cmd.preset} is not set on this head')
    if m == HeadCommand.VELOCITY:
        rates = [min(max(float(r), -float(x)), float(x))
                 for r, x in zip((cmd.pan_rate, cmd.tilt_rate, cmd.zoom_rate * mx[2]), mx)]
        h.mode[c] = [AXIS_VELOCITY if r != 0 else AXIS_IDLE for r in rates]
        h.rate[c] = rates
        h.remaining[c] = [float(cmd.duration) if r != 0 else 0.0 for r in rates]
        return
    if m == HeadCommand.STOP:
        h.mode[c] = AXIS_IDLE
        h.remaining[c] = 0.0
        h.current[c] = 0.0
        return
    if m == HeadCommand.PRESET_SET:
        presets[cmd.preset] = pos.copy()
        return
    if m == HeadCommand.PRESET_CLEAR:
        presets.pop(cmd.preset, None)
        return
    if m == HeadCommand.PRESET_GOTO:
        target, caps = presets[cmd.preset].copy(), mx.copy()
        move = np.ones(3, dtype=bool)
    else:
        if m == HeadCommand.ABSOLUTE:
            target = np.array([float(wrap_angle(cmd.pan)), cmd.tilt,
                               math.log(cmd.zoom) if cmd.zoom > 0 else pos[2]])
            move = np.array([True, True, cmd.zoom > 0])
        else:  # RELATIVE
            zoom_now = math.exp(pos[2])
            z = zoom_now + cmd.zoom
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
