"""Conversions between the simulator core's dataclasses and ptz_interfaces / sensor_msgs messages.

Pure functions on message objects (no rclpy): sim_node calls them at its boundary, tests call
them directly. Commands convert both ways (``command_from_msg`` / ``command_to_msg``); states
and detections also have ``*_from_msg`` for tests and clients; the rest is published only.
"""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from ptz_interfaces.msg import (Detection, DetectionArray, PtzCommand, PtzState, SimMetrics,
                                SimTruth, TruthTarget)
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header

from .head import HeadCommand
from .world import HeadState, Metrics, SimDetection, Truth, World


def header(stamp: Time, frame_id: str) -> Header:
    return Header(stamp=stamp, frame_id=frame_id)


def command_from_msg(msg: PtzCommand) -> HeadCommand:
    return HeadCommand(mode=int(msg.mode), pan=float(msg.pan), tilt=float(msg.tilt), zoom=float(msg.zoom),
                       pan_rate=float(msg.pan_rate), tilt_rate=float(msg.tilt_rate),
                       zoom_rate=float(msg.zoom_rate), duration=float(msg.duration), preset=int(msg.preset))


def command_to_msg(cmd: HeadCommand, stamp: Time | None = None) -> PtzCommand:
    return PtzCommand(header=header(stamp or Time(), ''), mode=cmd.mode, pan=float(cmd.pan),
                      tilt=float(cmd.tilt), zoom=float(cmd.zoom), pan_rate=float(cmd.pan_rate),
                      tilt_rate=float(cmd.tilt_rate), zoom_rate=float(cmd.zoom_rate),
                      duration=float(cmd.duration), preset=int(cmd.preset))


def state_to_msg(world: World, c: int, stamp: Time) -> PtzState:
    s = world.head_state(c)
    spec = world.scenario.cameras[c]
    return PtzState(
        header=header(stamp, f'{spec.id}_base'), camera_id=spec.id,
        pan=s.pan, tilt=s.tilt, zoom=s.zoom, pan_rate=s.pan_rate, tilt_rate=s.tilt_rate,
        zoom_rate=s.zoom_rate, hfov=s.hfov, vfov=s.vfov, moving=s.moving,
        pan_min=spec.pan_limits[0], pan_max=spec.pan_limits[1],
        tilt_min=spec.tilt_limits[0], tilt_max=spec.tilt_limits[1],
        zoom_min=spec.zoom_limits[0], zoom_max=spec.zoom_limits[1],
        max_pan_rate=spec.max_pan_rate, max_tilt_rate=spec.max_tilt_rate,
        mount_position=Point(x=spec.position[0], y=spec.position[1], z=spec.height),
        mount_yaw=spec.mount_yaw, status=PtzState.STATUS_OK, status_message='simulated')


def state_from_msg(msg: PtzState) -> HeadState:
    """The head part of a PtzState (limits and mount stay in the message)."""
    return HeadState(pan=float(msg.pan), tilt=float(msg.tilt), zoom=float(msg.zoom),
                     pan_rate=float(msg.pan_rate), tilt_rate=float(msg.tilt_rate),
                     zoom_rate=float(msg.zoom_rate), hfov=float(msg.hfov), vfov=float(msg.vfov),
                     moving=bool(msg.moving))


def joint_state_to_msg(world: World, c: int, stamp: Time) -> JointState:
    s = world.head_state(c)
    cid = world.camera_ids[c]
    return JointState(header=header(stamp, f'{cid}_base'), name=[f'{cid}_pan', f'{cid}_tilt'],
                      position=[s.pan, s.tilt], velocity=[s.pan_rate, s.tilt_rate], effort=[])


def camera_info_to_msg(world: World, c: int, width: int, height: int, stamp: Time) -> CameraInfo:
    """Pinhole intrinsics of the current zoom for a ``width`` x ``height`` image: K scales with zoom."""
    _, fx, fy, _, _ = world.optics(c, (width, height))
    cx, cy = width / 2.0, height / 2.0
    return CameraInfo(header=header(stamp, f'{world.camera_ids[c]}_optical_frame'), width=width, height=height,
                      distortion_model='plumb_bob', d=[0.0] * 5,
                      k=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                      r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                      p=[fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0])


def image_to_msg(img: np.ndarray, frame_id: str, stamp: Time) -> Image:
    h, w = img.shape[:2]
    msg = Image(header=header(stamp, frame_id), height=h, width=w, encoding='rgb8', is_bigendian=0, step=w * 3)
    msg.data = img.tobytes()
    return msg


def detections_to_msg(world: World, c: int, dets: list[SimDetection], stamp: Time,
                      image_size: tuple[int, int] | None = None) -> DetectionArray:
    """The modelled detections of camera ``c``, with bearing/elevation of the box-centre ray and
    the ground point under the box's bottom centre (the target's foot), none when the box is cut
    by the bottom border. ``image_size`` rescales boxes (default: the camera's image size)."""
    cid = world.camera_ids[c]
    iw, ih = world.image_sizes[c]
    ow, oh = image_size or (iw, ih)
    sx, sy = ow / iw, oh / ih
    out = []
    for d in dets:
        cx, cy, bw, bh = d.cx * sx, d.cy * sy, d.width * sx, d.height * sy
        b, e, _, _ = world.pixel_ray(c, cx, cy, (ow, oh))
        bottom = cy + bh / 2
        _, _, ground, hits = world.pixel_ray(c, cx, bottom, (ow, oh))
        has_ground = bool(hits) and bottom < oh - 0.5
        out.append(Detection(
            track_id=Detection.NO_ID, truth_id=int(d.truth_id), class_name=d.class_name,
            confidence=float(d.confidence), cx=float(cx), cy=float(cy), width=float(bw), height=float(bh),
            truncated=bool(d.truncated), x_offset=float(d.x_offset), y_offset=float(d.y_offset),
            area_ratio=float(d.area_ratio), bearing=float(b), elevation=float(e),
            has_ground_position=has_ground,
            ground_position=Point(x=float(ground[0]), y=float(ground[1]), z=0.0) if has_ground else Point()))
    return DetectionArray(header=header(stamp, f'{cid}_optical_frame'), camera_id=cid,
                          image_width=ow, image_height=oh, detections=out)


def detection_from_msg(d: Detection, image_width: int, image_height: int) -> SimDetection:
    """A Detection message back into the core's SimDetection (noise-free fields left at 0)."""
    return SimDetection(truth_id=int(d.truth_id), class_name=d.class_name, confidence=float(d.confidence),
                        cx=float(d.cx), cy=float(d.cy), width=float(d.width), height=float(d.height),
                        truncated=bool(d.truncated), image_width=int(image_width),
                        image_height=int(image_height), x_offset=float(d.x_offset),
                        y_offset=float(d.y_offset), area_ratio=float(d.area_ratio),
                        expected_confidence=0.0, occluded=0.0)


def truth_to_msg(truth: Truth, stamp: Time) -> SimTruth:
    targets = [TruthTarget(id=t.id, class_name=t.class_name,
                           position=Point(x=t.position[0], y=t.position[1], z=0.0),
                           heading=t.heading, speed=t.speed, length=t.size[0], width=t.size[1],
                           height=t.size[2], difficulty=t.difficulty, visible_in=list(t.visible_in),
                           confidence=[float(x) for x in t.confidence],
                           best_confidence=float(t.best_confidence), enhanced=t.enhanced)
               for t in truth.targets]
    return SimTruth(header=header(stamp, 'world'), step=truth.step, sim_time=truth.time,
                    scenario=truth.scenario, camera_ids=list(truth.camera_ids), targets=targets)


def metrics_to_msg(m: Metrics, stamp: Time) -> SimMetrics:
    return SimMetrics(header=header(stamp, 'world'), step=m.step, num_targets=m.num_targets,
                      num_covered=m.num_covered, num_enhanced=m.num_enhanced, coverage=m.coverage,
                      acr=m.acr, vera=m.vera, mean_confidence=m.mean_confidence)


def camera_status(world: World, c: int) -> DiagnosticStatus:
    s = world.head_state(c)
    cid = world.camera_ids[c]
    kv = [KeyValue(key='pan_deg', value=f'{math.degrees(s.pan):.2f}'),
          KeyValue(key='tilt_deg', value=f'{math.degrees(s.tilt):.2f}'),
          KeyValue(key='zoom', value=f'{s.zoom:.2f}'),
          KeyValue(key='moving', value=str(s.moving))]
    return DiagnosticStatus(level=DiagnosticStatus.OK, name=f'sim_node: {cid} head',
                            message='simulated head', hardware_id=cid, values=kv)
