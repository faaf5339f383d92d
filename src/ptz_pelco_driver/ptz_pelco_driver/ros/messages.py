"""Symmetric conversions between ptz_interfaces messages and the cores' HeadCommand/HeadState."""
from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from ptz_interfaces.msg import PtzCommand, PtzState
from sensor_msgs.msg import JointState

from .. import ptz_types as pt


def time_to_sec(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_time(seconds: float) -> Time:
    if not math.isfinite(seconds) or seconds < 0:
        seconds = 0.0
    sec = int(seconds)
    nanosec = min(int(round((seconds - sec) * 1e9)), 999_999_999)
    return Time(sec=sec, nanosec=nanosec)


def command_from_msg(msg: PtzCommand) -> pt.HeadCommand:
    return pt.HeadCommand(mode=int(msg.mode), pan=msg.pan, tilt=msg.tilt, zoom=msg.zoom,
                          pan_rate=msg.pan_rate, tilt_rate=msg.tilt_rate, zoom_rate=msg.zoom_rate,
                          duration=msg.duration, preset=int(msg.preset),
                          stamp=time_to_sec(msg.header.stamp))


def command_to_msg(cmd: pt.HeadCommand, frame_id: str = '') -> PtzCommand:
    msg = PtzCommand()
    msg.header.stamp = sec_to_time(cmd.stamp)
    msg.header.frame_id = frame_id
    msg.mode = cmd.mode
    msg.pan, msg.tilt, msg.zoom = float(cmd.pan), float(cmd.tilt), float(cmd.zoom)
    msg.pan_rate, msg.tilt_rate, msg.zoom_rate = float(cmd.pan_rate), float(cmd.tilt_rate), float(cmd.zoom_rate)
    msg.duration = float(cmd.duration)
    msg.preset = int(cmd.preset)
    return msg


_STATE_FLOATS = ('pan', 'tilt', 'zoom', 'pan_rate', 'tilt_rate', 'zoom_rate', 'hfov', 'vfov',
                 'pan_min', 'pan_max', 'tilt_min', 'tilt_max', 'zoom_min', 'zoom_max',
                 'max_pan_rate', 'max_tilt_rate', 'mount_yaw')


def state_to_msg(state: pt.HeadState, frame_id: str) -> PtzState:
    msg = PtzState()
    msg.header.stamp = sec_to_time(state.stamp)
    msg.header.frame_id = frame_id
    msg.camera_id = state.camera_id
    for name in _STATE_FLOATS:
        setattr(msg, name, float(getattr(state, name)))
    msg.moving = bool(state.moving)
    msg.mount_position.x, msg.mount_position.y, msg.mount_position.z = (
        float(state.mount_x), float(state.mount_y), float(state.mount_z))
    msg.status = int(state.status)
    msg.status_message = state.status_message
    return msg


def state_from_msg(msg: PtzState) -> pt.HeadState:
    return pt.HeadState(camera_id=msg.camera_id, stamp=time_to_sec(msg.header.stamp),
                        moving=bool(msg.moving), mount_x=msg.mount_position.x,
                        mount_y=msg.mount_position.y, mount_z=msg.mount_position.z,
                        status=int(msg.status), status_message=msg.status_message,
                        **{name: getattr(msg, name) for name in _STATE_FLOATS})


def joint_state_from_state(state: pt.HeadState, frame_id: str) -> JointState:
    """camN_pan / camN_tilt joints, for robot_state_publisher-style consumers."""
    msg = JointState()
    msg.header.stamp = sec_to_time(state.stamp)
    msg.header.frame_id = frame_id
    msg.name = [f'{state.camera_id}_pan', f'{state.camera_id}_tilt']
    msg.position = [float(state.pan), float(state.tilt)]
    msg.velocity = [float(state.pan_rate), float(state.tilt_rate)]
    return msg
