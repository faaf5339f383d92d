"""The PtzCommand mirror and its single validation.

``HeadCommand`` mirrors ``ptz_interfaces/msg/PtzCommand`` field for field, with the same units
and semantics (REP 103: rad, rad/s; zoom = optical magnification; ``zoom_rate`` a signed
fraction of the head's zoom speed). The simulator, the drivers and the LEA all speak it;
``ptz_common.ros.ptz`` converts it to and from the message.

``validate_command`` is the one rule set every receiver applies before it moves a head. It
checks what no head could execute (unknown mode, non-finite numbers, a velocity move without a
duration, a negative speed cap, a negative absolute zoom, a preset outside 1..255). Targets and
rates beyond a head's limits are *clamped* by the receiver, not refused: the limits belong to
the head, the command does not know them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

MODE_VELOCITY = 0       # move at pan_rate/tilt_rate/zoom_rate for `duration` s, then stop
MODE_ABSOLUTE = 1       # go to (pan, tilt, zoom); rates cap the slew (0 = head maximum)
MODE_RELATIVE = 2       # move by (pan, tilt) rad and by `zoom` magnification (0 = unchanged)
MODE_STOP = 3           # stop all axes now
MODE_PRESET_GOTO = 4    # recall preset `preset`
MODE_PRESET_SET = 5     # store the current position as preset `preset`
MODE_PRESET_CLEAR = 6   # forget preset `preset`

MODE_NAMES = {MODE_VELOCITY: 'VELOCITY', MODE_ABSOLUTE: 'ABSOLUTE', MODE_RELATIVE: 'RELATIVE',
              MODE_STOP: 'STOP', MODE_PRESET_GOTO: 'PRESET_GOTO', MODE_PRESET_SET: 'PRESET_SET',
              MODE_PRESET_CLEAR: 'PRESET_CLEAR'}
PRESET_MODES = (MODE_PRESET_GOTO, MODE_PRESET_SET, MODE_PRESET_CLEAR)
PRESET_RANGE = (1, 255)   # Pelco-D's preset numbers; ONVIF tokens map onto the same range
NUMBER_FIELDS = ('pan', 'tilt', 'zoom', 'pan_rate', 'tilt_rate', 'zoom_rate', 'duration')


class CommandError(ValueError):
    """A head command that cannot be executed; the message names the bad field."""


@dataclass(frozen=True)
class HeadCommand:
    """One PtzCommand (see ptz_interfaces/msg/PtzCommand.msg for the exact semantics)."""
    VELOCITY = MODE_VELOCITY
    ABSOLUTE = MODE_ABSOLUTE
    RELATIVE = MODE_RELATIVE
    STOP = MODE_STOP
    PRESET_GOTO = MODE_PRESET_GOTO
    PRESET_SET = MODE_PRESET_SET
    PRESET_CLEAR = MODE_PRESET_CLEAR

    mode: int = MODE_STOP
    pan: float = 0.0         # rad: absolute target, or delta in RELATIVE
    tilt: float = 0.0        # rad
    zoom: float = 0.0        # magnification: absolute target (0 = keep), or delta
    pan_rate: float = 0.0    # rad/s, signed in VELOCITY; speed cap otherwise (0 = max)
    tilt_rate: float = 0.0   # rad/s
    zoom_rate: float = 0.0   # fraction of the zoom speed, -1 (wide) .. +1 (tele)
    duration: float = 0.0    # s, VELOCITY only, > 0
    preset: int = 0          # 1..255 for the PRESET_* modes
    stamp: float = 0.0       # s, when it was issued (header stamp); 0 = unknown

    @staticmethod
    def velocity(pan_rate=0.0, tilt_rate=0.0, zoom_rate=0.0, duration=1.0, stamp=0.0) -> 'HeadCommand':
        return HeadCommand(mode=MODE_VELOCITY, pan_rate=pan_rate, tilt_rate=tilt_rate,
                           zoom_rate=zoom_rate, duration=duration, stamp=stamp)

    @staticmethod
    def absolute(pan, tilt, zoom=0.0, pan_rate=0.0, tilt_rate=0.0, zoom_rate=0.0,
                 stamp=0.0) -> 'HeadCommand':
        return HeadCommand(mode=MODE_ABSOLUTE, pan=pan, tilt=tilt, zoom=zoom, pan_rate=pan_rate,
                           tilt_rate=tilt_rate, zoom_rate=zoom_rate, stamp=stamp)

    @staticmethod
    def relative(pan=0.0, tilt=0.0, zoom=0.0, stamp=0.0) -> 'HeadCommand':
        return HeadCommand(mode=MODE_RELATIVE, pan=pan, tilt=tilt, zoom=zoom, stamp=stamp)

    @staticmethod
    def stop(stamp=0.0) -> 'HeadCommand':
        return HeadCommand(mode=MODE_STOP, stamp=stamp)

    @staticmethod
    def preset_goto(preset: int, stamp=0.0) -> 'HeadCommand':
        return HeadCommand(mode=MODE_PRESET_GOTO, preset=preset, stamp=stamp)

    @staticmethod
    def preset_set(preset: int, stamp=0.0) -> 'HeadCommand':
        return HeadCommand(mode=MODE_PRESET_SET, preset=preset, stamp=stamp)

    @staticmethod
    def preset_clear(preset: int, stamp=0.0) -> 'HeadCommand':
        return HeadCommand(mode=MODE_PRESET_CLEAR, preset=preset, stamp=stamp)

    @property
    def mode_name(self) -> str:
        return MODE_NAMES.get(self.mode, f'unknown({self.mode!r})')

    @property
    def moves(self) -> bool:
        """Whether a VELOCITY command asks any axis to move."""
        return bool(self.pan_rate or self.tilt_rate or self.zoom_rate)


def _finite_number(v) -> bool:
    if isinstance(v, bool):
        return False
    try:
        return math.isfinite(v)
    except TypeError:
        return False


def validate_command(cmd: HeadCommand) -> None:
    """Raise CommandError unless ``cmd`` is executable; the message names the field."""
    m = cmd.mode
    if isinstance(m, bool) or m not in MODE_NAMES:
        raise CommandError(f'mode: {m!r} is not a PtzCommand mode (0..6)')
    for name in NUMBER_FIELDS:
        v = getattr(cmd, name)
        if not _finite_number(v):
            raise CommandError(f'{name}: must be a finite number (got {v!r})')
    if m == MODE_VELOCITY and not cmd.duration > 0:
        raise CommandError(f'duration: must be > 0 s in MODE_VELOCITY (got {cmd.duration:g})')
    if m in (MODE_ABSOLUTE, MODE_RELATIVE):
        for name in ('pan_rate', 'tilt_rate', 'zoom_rate'):
            if getattr(cmd, name) < 0:
                raise CommandError(f'{name}: a speed cap must be >= 0 in MODE_{MODE_NAMES[m]} '
                                   f'(got {getattr(cmd, name):g})')
    if m == MODE_ABSOLUTE and cmd.zoom < 0:
        raise CommandError(f'zoom: absolute magnification must be > 0, or 0 to keep '
                           f'(got {cmd.zoom:g})')
    if m in PRESET_MODES:
        p = cmd.preset
        if isinstance(p, bool) or not isinstance(p, int) or not PRESET_RANGE[0] <= p <= PRESET_RANGE[1]:
            raise CommandError(f'preset: must be an integer {PRESET_RANGE[0]}..{PRESET_RANGE[1]} '
                               f'in MODE_{MODE_NAMES[m]} (got {p!r})')


def command_problem(cmd: HeadCommand) -> str | None:
    """Why ``cmd`` cannot be executed, or None: ``validate_command`` for callers that report
    the reason instead of raising it (the drivers' diagnostics)."""
    try:
        validate_command(cmd)
    except CommandError as exc:
        return str(exc)
    return None
