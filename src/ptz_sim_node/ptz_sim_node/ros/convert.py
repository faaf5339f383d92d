"""Simulator-only messages: the world's truth and live metrics, the camera's intrinsics and
images, each head's diagnostics, and the modelled detections (built from ptz_common's
Detection, ray annotation and converter). Pure functions on message objects (no rclpy); sim_node
calls them at its boundary, tests call them directly."""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from ptz_interfaces.msg import DetectionArray, SimMetrics, SimTruth, TruthTarget
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from ptz_common.detection import annotate_rays
from ptz_common.head import HeadState
from ptz_common.ros.detection import detections_to_msg

from ..world import Metrics, Truth, World


def header(stamp: Time, frame_id: str) -> Header:
    return Header(stamp=stamp, frame_id=frame_id)


def detection_array(world: World, c: int, width: int, height: int, stamp: Time,
                    head: HeadState | None = None) -> DetectionArray:
    """Camera ``c``'s modelled detections of this frame as every detector node publishes them:
    boxes in a ``width`` x ``height`` image, the ray of each box centre and its foot point on
    the ground (``ptz_common.detection.annotate_rays`` on the head's state, ``head`` if given).
    The conversion itself is ``ptz_common.ros.detection``."""
    head = head or world.head_state(c)
    dets = [d.to_detection((width, height)) for d in world.detections(c)]
    cid = world.camera_ids[c]
    return detections_to_msg(annotate_rays(head, dets), cid, width, height,
                             header(stamp, f'{cid}_optical_frame'))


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


def truth_to_msg(truth: Truth, stamp: Time) -> SimTruth:
    targets = [TruthTarget(id=t.id, class_name=t.class_name,
                           position=Point(x=t.position[0], y=t.position[1], z=0.0),
                           heading=t.heading, speed=t.speed, length=t.size[0], width=t.size[1],
                           height=t.size[2], difficulty=t.difficulty, visible_in=list(t.visible_in),
                           confidence=[float(x) for x in t.confidence],
                           best_confidence=float(t.best_confidence), enhanced=t.enhanced,
                           enhanced_noise_free=t.enhanced_noise_free)
               for t in truth.targets]
    return SimTruth(header=header(stamp, 'world'), step=truth.step, sim_time=truth.time,
                    scenario=truth.scenario, camera_ids=list(truth.camera_ids), targets=targets)


def metrics_to_msg(m: Metrics, stamp: Time) -> SimMetrics:
    return SimMetrics(header=header(stamp, 'world'), step=m.step, num_targets=m.num_targets,
                      num_covered=m.num_covered, num_enhanced=m.num_enhanced, coverage=m.coverage,
                      acr=m.acr, vera=m.vera, mean_confidence=m.mean_confidence,
                      num_enhanced_noise_free=m.num_enhanced_noise_free,
                      vera_noise_free=m.vera_noise_free)


def camera_status(state: HeadState) -> DiagnosticStatus:
    """One simulated head's /diagnostics entry."""
    cid = state.camera_id
    kv = [KeyValue(key='pan_deg', value=f'{math.degrees(state.pan):.2f}'),
          KeyValue(key='tilt_deg', value=f'{math.degrees(state.tilt):.2f}'),
          KeyValue(key='zoom', value=f'{state.zoom:.2f}'),
          KeyValue(key='moving', value=str(state.moving))]
    return DiagnosticStatus(level=DiagnosticStatus.OK, name=f'sim_node: {cid} head',
                            message='simulated head', hardware_id=cid, values=kv)


def simulator_status(world: World, lockstep: bool, rejected: int,
                     last_rejected: str = '') -> DiagnosticStatus:
    """sim_node's own /diagnostics entry: scenario, step, sim time, rejected commands; WARN,
    naming the reason, while ``last_rejected`` (the latest refused command's, when recent) is set."""
    mode = 'lock-step' if lockstep else 'real-time'
    return DiagnosticStatus(level=DiagnosticStatus.WARN if last_rejected else DiagnosticStatus.OK,
                            name='sim_node: simulator', hardware_id='sim',
                            message=(f'{mode}; {rejected} commands rejected, last: {last_rejected}'
                                     if last_rejected else mode),
                            values=[KeyValue(key='scenario', value=world.scenario.name),
                                    KeyValue(key='step', value=str(world.step_count)),
                                    KeyValue(key='sim_time', value=f'{world.time:.3f}'),
                                    KeyValue(key='rejected_commands', value=str(rejected))])
