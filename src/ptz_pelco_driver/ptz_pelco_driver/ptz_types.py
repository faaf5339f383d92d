"""ROS-free mirrors of PtzCommand and PtzState, so the driver cores never touch messages.

Field meanings and units are those of ptz_interfaces/msg/PtzCommand.msg and PtzState.msg
(REP 103: rad, rad/s, pan + counter-clockwise from above, tilt + up; zoom = magnification).
The Node files convert at the boundary (``ros/messages.py``)."""
from __future__ import annotations

import math
from dataclasses import dataclass

MODE_VELOCITY = 0
MODE_ABSOLUTE = 1
MODE_RELATIVE = 2
MODE_STOP = 3
MODE_PRESET_GOTO = 4
MODE_PRESET_SET = 5
MODE_PRESET_CLEAR = 6
MODE_NAMES = {MODE_VELOCITY: 'velocity', MODE_ABSOLUTE: 'absolute', MODE_RELATIVE: 'relative',
              MODE_STOP: 'stop', MODE_PRESET_GOTO: 'preset_goto', MODE_PRESET_SET: 'preset_set',
              MODE_PRESET_CLEAR: 'preset_clear'}
PRESET_MODES = (MODE_PRESET_GOTO, MODE_PRESET_SET, MODE_PRESET_CLEAR)

STATUS_OK = 0
STATUS_STALE = 1
STATUS_FAULT = 2


@dataclass(frozen=True)
class HeadCommand:
    mode: int
    pan: float = 0.0
    tilt: float = 0.0
    zoom: float = 0.0
    pan_rate: float = 0.0
    tilt_rate: float = 0.0
    zoom_rate: float = 0.0
    duration: float = 0.0
    preset: int = 0
    stamp: float = 0.0        # s, when it was issued (header stamp), 0 if unknown


def validate_command(cmd: HeadCommand) -> str | None:
    """Why ``cmd`` cannot be executed, or None. Limits are not checked here: out-of-range
    targets and rates are clamped by the driver, not refused."""
    if cmd.mode not in MODE_NAMES:
        return f'unknown mode {cmd.mode} (expected one of {sorted(MODE_NAMES)})'
    for name in ('pan', 'tilt', 'zoom', 'pan_rate', 'tilt_rate', 'zoom_rate', 'duration'):
        value = getattr(cmd, name)
        if not math.isfinite(value):
            return f'{name} is {value}; every number must be finite'
    name = MODE_NAMES[cmd.mode]
    if cmd.mode == MODE_VELOCITY and cmd.duration <= 0:
        return f'velocity command needs duration > 0 s, got {cmd.duration}'
    if cmd.mode == MODE_ABSOLUTE and cmd.zoom < 0:
        return f'absolute zoom must be a magnification >= 1 (or 0 to keep), got {cmd.zoom}'
    if cmd.mode in PRESET_MODES and cmd.preset < 1:
        return f'{name} needs a preset number >= 1, got {cmd.preset}'
    if cmd.mode != MODE_VELOCITY and cmd.mode != MODE_STOP and cmd.mode not in PRESET_MODES:
        for rate in ('pan_rate', 'tilt_rate'):
            if getattr(cmd, rate) < 0:
                return f'{rate} is a speed cap in {name} mode and must be >= 0, got {getattr(cmd, rate)}'
    return None


@dataclass(frozen=True)
class HeadState:
    camera_id: str
    stamp: float              # s on the node's clock: when the reading was taken
    pan: float
    tilt: float
    zoom: float
    pan_rate: float
    tilt_rate: float
    zoom_rate: float
    hfov: float
    vfov: float
    moving: bool
    pan_min: float
    pan_max: float
    tilt_min: float
    tilt_max: float
    zoom_min: float
    zoom_max: float
    max_pan_rate: float
    max_tilt_rate: float
    mount_x: float
    mount_y: float
    mount_z: float
    mount_yaw: float
    status: int
    status_message: str
