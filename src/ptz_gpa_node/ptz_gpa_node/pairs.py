"""Camera x target pair features: what sending camera c to target t costs, from detections and
head states only (issue 22's pair head). ROS-free.

The GNN's CAM_TARGET edges carry the geometry of a pair as the paper has it (relative angle,
distance); a hand-made scheduler also needs the *time* a pair costs and whether the lens can do
it at all. Those come from the head model here, one row per pair in ``build_graph``'s flat
row-major layout (``PlannerGraph.pair_x``):

    slew_s       max(|pan travel| / max_pan_rate, |tilt travel| / max_tilt_rate) / SLEW_SCALE
                 (pan travel in the head's pan coordinate: it cannot wrap through its stops)
    zoom_s       |ln(z_need / zoom)| / ln(zoom_max / zoom_min): the share of the zoom range to
                 travel, z_need = clip(distance / metres_per_zoom, zoom_min, zoom_max)
    range        ground distance / max_range (fallback_range for a position-unknown target)
    reach        ln(distance / (metres_per_zoom * zoom_max)) / ln(10): > 0 where the target
                 would need more zoom than the lens has (a short lens sent far away)
    zoom_max     ln(zoom_max) / ln(30)
    rel_angle    great-circle angle between the optical axis and the target / pi
    in_fov       the target's bearing lies within the current horizontal FOV
    sighted, sight_conf, sight_size
                 this camera detects the target now, with that score and sqrt(area ratio)
    known        the target's ground position is known
    speed        |v| / speed_scale; radial: away from the mount (+) / speed_scale
    angular_rate the target's bearing rate seen from the mount (|v_tangential| / distance),
                 rad/s: how hard it is to hold in a zoomed view
    age          time since last seen / age_scale, clipped to 1
    enhanced, best_confidence
    mine         this camera's LEA works on this target now
    others       other busy LEAs on this target / count_scale

``geometry`` is also the Hungarian baseline's (``ptz_lab.baselines``): both see the same pairs,
and ``HungarianCost``, the baseline's hand-made cost, lives here because the residual planner's
prior (``pair_net``) is that cost in these features' units.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ptz_common.angles import wrap_array
from ptz_common.defaults import ZOOM_TIME

from .observation import GlobalTarget, PlannerInput

PAIR_FEATURES = ('slew_s', 'zoom_s', 'range', 'reach', 'zoom_max', 'rel_angle', 'in_fov',
                 'sighted', 'sight_conf', 'sight_size', 'known', 'speed', 'radial',
                 'angular_rate', 'age', 'enhanced', 'best_confidence', 'mine', 'others')
SLEW_SCALE = 10.0            # s; slew times are divided by it
METRES_PER_ZOOM = 10.0       # m per unit of magnification a task wants


@dataclass(frozen=True)
class HungarianCost:
    """The hand-made cost of sending camera c to target t, in seconds of work (lower is
    better); weights chosen by reasoning about the task, not tuned on the evaluation:

        cost = max(pan travel / max_pan_rate, tilt travel / max_tilt_rate)   (slew time, s)
             + zoom_time * |log(z_need / zoom)| / log(zoom_max / zoom_min)    (zoom travel, s)
             + range_weight * distance / max_range      (far = small in the image, lower
                                                         confidence at any zoom)
             + confidence_weight * best_confidence      (low best confidence = more to gain)
             + enhanced_penalty * enhanced              (done targets only when nothing else)
             + busy_penalty * busy LEAs already on it   (one camera per target first)

    Pan travel is measured in the head's pan coordinate (it cannot wrap through its stops);
    z_need = clip(distance / metres_per_zoom, zoom_min, zoom_max) is the zoom that keeps a
    target's image size about constant with distance. Infeasible pairs cost ``infeasible`` and
    are never chosen."""
    zoom_time: float = ZOOM_TIME        # s, zoom_min -> zoom_max
    metres_per_zoom: float = METRES_PER_ZOOM   # m per unit of magnification that the task wants
    range_weight: float = 3.0           # s-equivalent of a target at max_range
    confidence_weight: float = 5.0      # s-equivalent of best confidence 1 vs 0
    # Larger than the longest slew (a 350 deg pan at 10 deg/s is 35 s) plus the zoom, range,
    # confidence and one busy_penalty, so a not-yet-enhanced feasible target is preferred to an
    # enhanced one unless two or more busy LEAs already work on it.
    enhanced_penalty: float = 60.0
    busy_penalty: float = 10.0          # s-equivalent per busy LEA already working on it
    infeasible: float = 1e9


def geometry(inp: PlannerInput, targets: list[GlobalTarget], fallback_range: float,
             positions: np.ndarray | None = None):
    """(pan needed [C, T] in each head's pan coordinate, elevation [C, T], ground distance
    [C, T]) from each mount to each target: to its fused ground point when known (or, per pair,
    to ``positions`` [C, T, 2]), else along the camera's own sighting ray (NaN where the camera
    does not see it; such pairs are infeasible anyway) at ``fallback_range``."""
    C, T = len(inp.cameras), len(targets)
    heads = [cam.head for cam in inp.cameras]
    m = np.array([[h.mount_x, h.mount_y, h.mount_z, h.mount_yaw] for h in heads]).reshape(C, 4)
    known = np.array([t.position_known for t in targets], dtype=bool)
    pos = np.array([t.position for t in targets], dtype=np.float64).reshape(T, 2)
    pos = np.broadcast_to(pos[None], (C, T, 2)) if positions is None else positions
    s_bear = np.full((C, T), np.nan)
    s_elev = np.full((C, T), np.nan)
    col = {cam.camera_id: i for i, cam in enumerate(inp.cameras)}
    for j, t in enumerate(targets):
        for s in t.sightings:
            i = col.get(s.camera_id)
            if i is not None:
                s_bear[i, j], s_elev[i, j] = s.bearing, s.elevation
    dx = pos[:, :, 0] - m[:, None, 0]
    dy = pos[:, :, 1] - m[:, None, 1]
    ground = np.hypot(dx, dy)
    bearing = np.where(known[None], np.arctan2(dy, dx), s_bear)
    elevation = np.where(known[None], np.arctan2(-m[:, 2:3], ground), s_elev)
    ground = np.where(known[None], ground, fallback_range)
    return wrap_array(bearing - m[:, 3:4]), elevation, ground


def slew_seconds(inp: PlannerInput, need_pan: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """[C, T] s to slew each head from its pose to each target at its maximum rates."""
    hv = np.array([[c.head.pan, c.head.tilt, c.head.max_pan_rate, c.head.max_tilt_rate]
                   for c in inp.cameras], dtype=np.float64).reshape(len(inp.cameras), 4)
    pan, tilt, pan_rate, tilt_rate = (v[:, None] for v in hv.T)
    with np.errstate(invalid='ignore'):     # NaN rays of unsighted position-unknown pairs
        return np.maximum(np.abs(need_pan - pan) / pan_rate, np.abs(elevation - tilt) / tilt_rate)


def zoom_share(inp: PlannerInput, ground: np.ndarray,
               metres_per_zoom: float = METRES_PER_ZOOM) -> np.ndarray:
    """[C, T] share of each lens's zoom range (in ln zoom) between its zoom now and the zoom a
    target at ``ground`` m wants."""
    hv = np.array([[c.head.zoom, c.head.zoom_min, c.head.zoom_max] for c in inp.cameras],
                  dtype=np.float64).reshape(len(inp.cameras), 3)
    zoom, zmin, zmax = (v[:, None] for v in hv.T)
    with np.errstate(invalid='ignore'):
        z_need = np.clip(ground / metres_per_zoom, zmin, zmax)
        return np.abs(np.log(z_need / zoom)) / np.log(zmax / zmin)


def pair_features(inp: PlannerInput, targets: list[GlobalTarget], cfg) -> np.ndarray:
    """[C * T, len(PAIR_FEATURES)] float32, row-major (camera, target); ``cfg`` a GraphConfig
    (its scales and ranges). Finite everywhere: unknown quantities are 0."""
    C, T = len(inp.cameras), len(targets)
    out = np.zeros((C, T, len(PAIR_FEATURES)))
    if T == 0:
        return out.reshape(0, len(PAIR_FEATURES)).astype(np.float32)
    f = {name: k for k, name in enumerate(PAIR_FEATURES)}
    heads = [cam.head for cam in inp.cameras]
    need_pan, elevation, ground = geometry(inp, targets, cfg.fallback_range)
    hv = np.array([[h.mount_x, h.mount_y, h.mount_yaw, h.pan, h.tilt, h.hfov, h.zoom_max]
                   for h in heads], dtype=np.float64)
    mx, my, myaw, pan, tilt, hfov, zmax = (v[:, None] for v in hv.T)
    known = np.array([t.position_known for t in targets], dtype=bool)[None]
    out[..., f['slew_s']] = slew_seconds(inp, need_pan, elevation) / SLEW_SCALE
    out[..., f['zoom_s']] = zoom_share(inp, ground)
    out[..., f['range']] = ground / cfg.max_range
    out[..., f['reach']] = np.log(np.maximum(ground, 1.0) / (METRES_PER_ZOOM * zmax)) / math.log(10.0)
    out[..., f['zoom_max']] = np.log(zmax) / math.log(30.0)
    # Angle between the optical axis and the ray to the target, from their pan/tilt offsets.
    d_pan = wrap_array(need_pan - pan)
    with np.errstate(invalid='ignore'):
        cos = (np.cos(tilt) * np.cos(elevation) * np.cos(d_pan) + np.sin(tilt) * np.sin(elevation))
        out[..., f['rel_angle']] = np.arccos(np.clip(cos, -1.0, 1.0)) / math.pi
        out[..., f['in_fov']] = np.abs(d_pan) <= hfov / 2
    col = {cam.camera_id: i for i, cam in enumerate(inp.cameras)}
    for j, t in enumerate(targets):
        for s in t.sightings:
            i = col.get(s.camera_id)
            if i is not None and s.confidence >= out[i, j, f['sight_conf']]:
                out[i, j, f['sighted']] = 1.0
                out[i, j, f['sight_conf']] = s.confidence
                out[i, j, f['sight_size']] = math.sqrt(max(s.area_ratio, 0.0))
    out[..., f['known']] = known
    pos = np.array([t.position for t in targets], dtype=np.float64)
    vel = np.array([t.velocity for t in targets], dtype=np.float64)
    rx, ry = pos[None, :, 0] - mx, pos[None, :, 1] - my
    dist = np.maximum(np.hypot(rx, ry), 1.0)
    radial = (rx * vel[None, :, 0] + ry * vel[None, :, 1]) / dist
    tangential = (rx * vel[None, :, 1] - ry * vel[None, :, 0]) / dist
    out[..., f['speed']] = np.where(known, np.hypot(vel[:, 0], vel[:, 1])[None], 0.0) / cfg.speed_scale
    out[..., f['radial']] = np.where(known, radial, 0.0) / cfg.speed_scale
    out[..., f['angular_rate']] = np.where(known, np.abs(tangential) / dist, 0.0)
    out[..., f['age']] = np.clip([(inp.stamp - t.last_seen) / cfg.age_scale for t in targets], 0, 1)[None]
    out[..., f['enhanced']] = np.array([t.enhanced for t in targets], dtype=np.float64)[None]
    out[..., f['best_confidence']] = np.array([t.best_confidence for t in targets])[None]
    ids = np.array([t.id for t in targets], dtype=np.int64)
    task = np.array([cam.lea.target_id if cam.lea.busy else -2 for cam in inp.cameras], np.int64)
    mine = task[:, None] == ids[None]
    out[..., f['mine']] = mine
    out[..., f['others']] = (mine.sum(0, keepdims=True) - mine) / cfg.count_scale
    return np.nan_to_num(out, nan=0.0, posinf=0.0, neginf=0.0).reshape(C * T, -1).astype(np.float32)
