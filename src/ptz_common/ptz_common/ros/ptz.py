"""PtzCommand, PtzState and JointState <-> HeadCommand and HeadState; stamps <-> seconds."""
from __future__ import annotations

import math
from dataclasses import replace

from builtin_interfaces.msg import Time
from ptz_interfaces.msg import PtzCommand, PtzState
from sensor_msgs.msg import JointState

from ..command import HeadCommand
from ..head import HeadState
from . import MessageError

STATE_FLOATS = ('pan', 'tilt', 'zoom', 'pan_rate', 'tilt_rate', 'zoom_rate', 'hfov', 'vfov',
                'pan_min', 'pan_max', 'tilt_min', 'tilt_max', 'zoom_min', 'zoom_max',
                'max_pan_rate', 'max_tilt_rate', 'mount_yaw')


def stamp_to_sec(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_stamp(seconds: float) -> Time:
    """A builtin_interfaces/Time; negative or non-finite seconds give 0 (unknown)."""
    if not math.isfinite(seconds) or seconds < 0:
        seconds = 0.0
    sec = int(seconds)
    nanosec = min(int(round((seconds - sec) * 1e9)), 999_999_999)
    return Time(sec=sec, nanosec=nanosec)


def command_from_msg(msg: PtzCommand) -> HeadCommand:
    return HeadCommand(mode=int(msg.mode), pan=float(msg.pan), tilt=float(msg.tilt),
                       zoom=float(msg.zoom), pan_rate=float(msg.pan_rate),
                       tilt_rate=float(msg.tilt_rate), zoom_rate=float(msg.zoom_rate),
                       duration=float(msg.duration), preset=int(msg.preset),
                       stamp=stamp_to_sec(msg.header.stamp))


def command_to_msg(cmd: HeadCommand, frame_id: str = '') -> PtzCommand:
    msg = PtzCommand(mode=int(cmd.mode), pan=float(cmd.pan), tilt=float(cmd.tilt),
                     zoom=float(cmd.zoom), pan_rate=float(cmd.pan_rate),
                     tilt_rate=float(cmd.tilt_rate), zoom_rate=float(cmd.zoom_rate),
                     duration=float(cmd.duration), preset=int(cmd.preset))
    msg.header.stamp = sec_to_stamp(cmd.stamp)
    msg.header.frame_id = frame_id
    return msg


def state_to_msg(state: HeadState, frame_id: str = '') -> PtzState:
    """PtzState of a HeadState; ``frame_id`` defaults to ``<camera_id>_base``."""
    msg = PtzState()
    msg.header.stamp = sec_to_stamp(state.stamp)
    msg.header.frame_id = frame_id or (f'{state.camera_id}_base' if state.camera_id else '')
    msg.camera_id = state.camera_id
    for name in STATE_FLOATS:
        setattr(msg, name, float(getattr(state, name)))
    msg.moving = bool(state.moving)
    msg.mount_position.x = float(state.mount_x)
    msg.mount_position.y = float(state.mount_y)
    msg.mount_position.z = float(state.mount_z)
    msg.status = int(state.status)
    msg.status_message = state.status_message
    return msg


def state_from_msg(msg: PtzState) -> HeadState:
    """A field copy; call ``HeadState.validate()`` before aiming with it."""
    p = msg.mount_position
    return HeadState(camera_id=msg.camera_id, stamp=stamp_to_sec(msg.header.stamp),
                     moving=bool(msg.moving), mount_x=float(p.x), mount_y=float(p.y),
                     mount_z=float(p.z), status=int(msg.status),
                     status_message=msg.status_message,
                     **{name: float(getattr(msg, name)) for name in STATE_FLOATS})


def joint_state_to_msg(state: HeadState, frame_id: str = '') -> JointState:
    """``camN_pan`` / ``camN_tilt`` joints, for robot_state_publisher-style consumers."""
    msg = JointState()
    msg.header.stamp = sec_to_stamp(state.stamp)
    msg.header.frame_id = frame_id or (f'{state.camera_id}_base' if state.camera_id else '')
    msg.name = [f'{state.camera_id}_pan', f'{state.camera_id}_tilt']
    msg.position = [float(state.pan), float(state.tilt)]
    msg.velocity = [float(state.pan_rate), float(state.tilt_rate)]
    return msg


def joint_state_from_msg(msg: JointState, base: HeadState = HeadState()) -> HeadState:
    """``base`` with pan and tilt (and their rates) from a camN_pan / camN_tilt JointState."""
    names = list(msg.name)
    pan = [n for n in names if n.endswith('_pan')]
    tilt = [n for n in names if n.endswith('_tilt')]
    if len(pan) != 1 or len(tilt) != 1 or len(msg.position) != len(names):
        raise MessageError(f'JointState: expected one *_pan and one *_tilt joint with positions, '
                           f'got names {names} and {len(msg.position)} positions')
    ip, it = names.index(pan[0]), names.index(tilt[0])
    vel = list(msg.velocity) if len(msg.velocity) == len(names) else [0.0] * len(names)
    return replace(base, camera_id=pan[0][:-4], stamp=stamp_to_sec(msg.header.stamp),
                   pan=float(msg.position[ip]), tilt=float(msg.position[it]),
                   pan_rate=float(vel[ip]), tilt_rate=float(vel[it]))
