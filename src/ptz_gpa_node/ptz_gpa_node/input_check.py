"""The planner's input checked before the tracker touches its state: every problem is one
``TrackerInputError`` (a ``ValueError``) that names the camera, the detection and the field,
so gpa_node can count and report bad messages instead of dying in numpy.

A whole ``PlannerInput`` is checked before any track changes, so a rejected input leaves the
tracker exactly as it was.
"""
from __future__ import annotations

import math

import numpy as np
from ptz_common.detection import Detection

from .observation import CameraObservation, PlannerInput


class TrackerInputError(ValueError):
    """A planner input the tracker cannot use; the message says which field of what."""


def _finite(v) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) \
        and math.isfinite(v)


def check_input(inp: PlannerInput, last_stamp: float | None, last_frames: dict[str, float],
                feature_dim: int | None) -> int | None:
    """Raise TrackerInputError unless ``inp`` can follow an input at ``last_stamp`` whose
    cameras' processed frames were stamped ``last_frames``; returns the feature length of the
    episode (``feature_dim`` or the one this input sets, None while no feature was seen)."""
    if not isinstance(inp, PlannerInput):
        raise TrackerInputError(f'planner input must be a PlannerInput, got {type(inp).__name__}')
    if not _finite(inp.stamp):
        raise TrackerInputError(f'planner input stamp is not finite: {inp.stamp!r}')
    if last_stamp is not None and inp.stamp < last_stamp:
        raise TrackerInputError(f'planner input stamp went backwards: {inp.stamp} after {last_stamp}')
    seen: set[str] = set()
    for cam in inp.cameras:
        if not isinstance(cam, CameraObservation):
            raise TrackerInputError(f'planner input cameras must be CameraObservation, got '
                                    f'{type(cam).__name__}')
        if cam.camera_id in seen:
            raise TrackerInputError(f'camera {cam.camera_id!r} appears twice in one planner input')
        seen.add(cam.camera_id)
        feature_dim = _check_camera(cam, inp.stamp, last_frames.get(cam.camera_id), feature_dim)
    return feature_dim


def _check_camera(cam: CameraObservation, stamp: float, last_frame: float | None,
                  feature_dim: int | None) -> int | None:
    where = f'camera {cam.camera_id!r}'
    head = cam.head
    for name in ('mount_x', 'mount_y', 'mount_z', 'mount_yaw'):
        if not _finite(getattr(head, name)):
            raise TrackerInputError(f'{where}: head {name} is not finite: {getattr(head, name)!r}')
    lea = cam.lea
    for name in ('confidence', 'best_confidence', 'stamp'):
        if not _finite(getattr(lea, name)):
            raise TrackerInputError(f'{where}: lea {name} is not finite: {getattr(lea, name)!r}')
    if not cam.detections:
        return feature_dim          # no frame to associate: its stamp is not used
    if not _finite(cam.detections_stamp):
        raise TrackerInputError(f'{where}: detections stamp is not finite: {cam.detections_stamp!r}')
    if cam.detections_stamp > stamp:
        raise TrackerInputError(f'{where}: detections stamp {cam.detections_stamp} is after the '
                                f'planner input stamp {stamp}')
    if last_frame is not None and cam.detections_stamp < last_frame:
        raise TrackerInputError(f'{where}: detections stamp went backwards: '
                                f'{cam.detections_stamp} after {last_frame}')
    for k, det in enumerate(cam.detections):
        feature_dim = _check_detection(det, f'{where} detection {k}', feature_dim)
    return feature_dim


def _check_detection(det: Detection, where: str, feature_dim: int | None) -> int | None:
    if not isinstance(det, Detection):
        raise TrackerInputError(f'{where}: must be a Detection, got {type(det).__name__}')
    if not isinstance(det.class_name, str) or not det.class_name:
        raise TrackerInputError(f'{where}: class_name must be a non-empty string, got {det.class_name!r}')
    if not _finite(det.confidence) or not 0.0 <= det.confidence <= 1.0:
        raise TrackerInputError(f'{where}: confidence must be a finite number in [0, 1], '
                                f'got {det.confidence!r}')
    for name in ('cx', 'cy', 'width', 'height', 'bearing', 'elevation'):
        if not _finite(getattr(det, name)):
            raise TrackerInputError(f'{where}: {name} is not finite: {getattr(det, name)!r}'
                                    + (' (detections need world rays: annotate_rays)'
                                       if name in ('bearing', 'elevation') else ''))
    if det.image_width <= 0 or det.image_height <= 0:
        raise TrackerInputError(f'{where}: image size must be positive, got '
                                f'{det.image_width}x{det.image_height}')
    if det.ground is not None:
        g = det.ground
        if len(g) < 2 or not all(_finite(v) for v in g):
            raise TrackerInputError(f'{where}: ground point must be finite (x, y[, z]) or None, got {g!r}')
    if det.feature is not None:
        f = np.asarray(det.feature)
        if f.ndim != 1 or f.size == 0 or not np.issubdtype(f.dtype, np.number):
            raise TrackerInputError(f'{where}: feature must be a non-empty 1-D numeric array, '
                                    f'got shape {f.shape} dtype {f.dtype}')
        if feature_dim is not None and f.size != feature_dim:
            raise TrackerInputError(f'{where}: feature length {f.size} does not match the '
                                    f'episode\'s feature length {feature_dim}')
        if not np.all(np.isfinite(f)):
            raise TrackerInputError(f'{where}: feature has non-finite values')
        if float(np.linalg.norm(f)) < 1e-9:
            raise TrackerInputError(f'{where}: feature has zero length (norm 0)')
        feature_dim = int(f.size)
    return feature_dim
