"""The GPA's joint state (paper section 3.3.2): one heterogeneous camera/target graph per decision.

``build_graph(inp, targets, cfg)`` turns a ``PlannerInput`` and the tracker's ``GlobalTarget``
list into a ``PlannerGraph`` (a ``torch_geometric.data.Data``). Nodes 0..C-1 are the cameras in
``inp.cameras`` order, nodes C..C+T-1 the targets in list order. Cameras and targets keep
separate raw feature matrices (``cam_x`` [C, len(CAMERA_FEATURES)], ``tgt_x``
[T, len(target_features(cfg))]); the network encodes each with its own encoder. Edges, both
directions, one row of ``edge_attr`` [E, len(EDGE_FEATURES)] each, ``edge_type`` [E]:

- INTRA, targets seen by a common camera: weight 1 / max(d, min_distance), d the ground distance
  in m; when either position is unknown, d = (smallest angle between the two sightings in a
  common camera) * fallback_range.
- CAM_TARGET, every (camera, target) pair that is feasible (see below; with cam_target_k only
  the k nearest in angle and the sighted ones): weight = the relative angle (rad, great circle)
  between the camera's current optical axis and the direction to the target (the target's
  ground point, or the camera's own sighting ray when the position is unknown).
- CAM_CAM, neighbouring mounts: the k nearest mounts of each camera plus every mount within
  neighbour_radius, symmetrised; weight cam_cam_weight.
- CROSS, each target with a known position to the nearest other known-position target that is
  seen by a camera not seeing it (for a coasting target: by any camera); weight as INTRA.

Feasibility [C, T] (``feasible``, flat row-major; ``PlannerGraph.mask_matrix()`` for one graph):
the target's bearing from the mount, relative to mount_yaw, lies within [pan_min, pan_max], its
elevation (the ground point seen from mount_z: a depression) within [tilt_min, tilt_max], and its
ground distance is at most max_range. A target with unknown position is feasible only for the
cameras sighting it (pan/tilt checked on the sighting ray; no range check: the range is unknown)
- no one else can aim at it. A faulted head (status FAULT) has no feasible target.
With ``mask_enhanced`` (default), the choice mask that ``feasible`` holds also leaves out, for
each camera, the targets already enhanced (an LEA reported DONE on them) as long as it has a
feasible target still to do: an enhanced target needs no more work, and without the rule the
paper's reward (eq. 9 pays a camera for the confidence it sees, not for confidence gained) makes
re-assigning finished targets pay. The CAM_TARGET edges keep every geometrically feasible pair.

Batching: ``torch_geometric.data.Batch.from_data_list`` concatenates graphs of any size; the
index fields below are incremented per graph by ``PlannerGraph.__inc__`` so they stay global.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch_geometric.data import Data

from ptz_common.angles import wrap_array
from ptz_common.head import STATUS_FAULT

from .observation import GlobalTarget, PlannerInput
from .pairs import pair_features

INTRA, CAM_TARGET, CAM_CAM, CROSS = range(4)
EDGE_TYPES = ('intra', 'cam_target', 'cam_cam', 'cross')

# Raw feature layouts; the column order is the contract with the network's encoders.
CAMERA_FEATURES = (
    'axis_yaw_sin', 'axis_yaw_cos',     # world yaw of the optical axis (mount_yaw + pan)
    'pan', 'tilt',                      # within the head's limits, mapped to [-1, 1]
    'zoom',                             # log(zoom / zoom_min) / log(zoom_max / zoom_min), 0..1
    'hfov',                             # rad
    'mount_x', 'mount_y',               # relative to the centroid of the mounts, / scene_scale
    'mount_z',                          # / height_scale
    'mount_yaw_sin', 'mount_yaw_cos',
    'moving',                           # the head reports motion
    'lea_idle', 'lea_slewing', 'lea_searching', 'lea_enhancing', 'lea_done', 'lea_lost',
    'lea_failed',                       # LeaReport.state one-hot
    'lea_busy',                         # the LEA keeps its task whatever the planner says
    'lea_confidence', 'lea_best_confidence',
    'n_sightings',                      # targets this camera sees now, / count_scale
)
EDGE_FEATURES = (
    'type_intra', 'type_cam_target', 'type_cam_cam', 'type_cross',   # one-hot
    'weight',                           # the paper's edge weight (see the module docstring)
    'dx', 'dy',                         # destination minus source on the ground, / scene_scale
    'dist',                             # ground distance (or INTRA's fallback), / scene_scale
    'rel_bearing',                      # CAM_TARGET: wrap(target bearing - axis yaw) / pi;
                                        # CAM_CAM: wrap(axis yaw dst - axis yaw src) / pi
    'rel_elevation',                    # CAM_TARGET: (target elevation - tilt) / (pi / 2)
    'in_fov',                           # CAM_TARGET: |rel_bearing| <= hfov / 2 (now in view)
    'sighted',                          # CAM_TARGET: the camera detects the target now
)
_E = {name: k for k, name in enumerate(EDGE_FEATURES)}
E_WEIGHT, E_DX, E_DY, E_DIST = _E['weight'], _E['dx'], _E['dy'], _E['dist']
E_REL_BEARING, E_REL_ELEVATION, E_IN_FOV, E_SIGHTED = (
    _E['rel_bearing'], _E['rel_elevation'], _E['in_fov'], _E['sighted'])
DXY = slice(E_DX, E_DY + 1)


def target_features(cfg: 'GraphConfig') -> tuple[str, ...]:
    """Target column names; the class one-hot follows cfg.classes, plus one 'other' slot."""
    return ('position_known',
            'x', 'y',                       # relative to the centroid of the mounts, / scene_scale
            'vx', 'vy',                     # / speed_scale
            *(f'class_{c}' for c in cfg.classes), 'class_other',
            'best_confidence', 'enhanced',
            'n_observers',                  # cameras sighting it now, / count_scale
            'max_confidence',               # best sighting confidence now (0 when coasting)
            'max_size',                     # sqrt of the largest sighting area ratio: linear size
            'x_offset', 'y_offset',         # of the best sighting (paper's target feature)
            'n_assigned',                   # busy LEAs working on it, / count_scale
            'age')                          # (stamp - last_seen) / age_scale, clipped to 1


@dataclass(frozen=True)
class GraphConfig:
    scene_scale: float = 200.0        # m; positions and distances are divided by it
    height_scale: float = 10.0        # m; mount heights are divided by it
    speed_scale: float = 10.0         # m/s; velocities are divided by it (vehicles reach ~15)
    count_scale: float = 4.0          # counts (observers, sightings, assigned) are divided by it
    age_scale: float = 10.0           # s; coasting time saturates at 1 after this
    max_range: float = 350.0          # m; beyond this ground distance a target is infeasible
    min_distance: float = 1.0         # m; inverse-distance weights saturate at 1 / min_distance
    fallback_range: float = 100.0     # m; turns a sighting angle into a distance (unknown pos.)
    neighbours_k: int = 2             # each camera links to its k nearest mounts ...
    neighbour_radius: float = 0.0     # ... and to every mount within this (m; 0 = none)
    cam_cam_weight: float = 1.0       # the fixed weight of camera-camera edges
    cam_target_k: int = 0             # > 0: a camera's CAM_TARGET edges go only to its k feasible
                                      # targets of smallest relative angle plus those it sees
                                      # (message-passing cost; Q still covers every feasible
                                      # pair); 0 = every feasible pair
    classes: tuple[str, ...] = ('person', 'vehicle')   # class one-hot order (+ 'other')
    mask_enhanced: bool = True        # enhanced targets are chosen only by cameras that have
                                      # nothing else feasible to do (module docstring)

    def __post_init__(self):
        for name in ('scene_scale', 'height_scale', 'speed_scale', 'count_scale', 'age_scale',
                     'max_range', 'min_distance', 'fallback_range'):
            if not getattr(self, name) > 0:
                raise ValueError(f'GraphConfig.{name} must be > 0, got {getattr(self, name)}')
        if self.neighbours_k < 0 or self.neighbour_radius < 0 or self.cam_target_k < 0:
            raise ValueError('GraphConfig.neighbours_k, neighbour_radius and cam_target_k must '
                             'be >= 0')


class PlannerGraph(Data):
    """One decision's graph. Besides edge_index / edge_attr / edge_type:

    - cam_x [C, Fc], tgt_x [T, Ft]: raw features; node_type [N] (0 camera, 1 target)
    - cam_node [C], tgt_node [T]: node indices of the cameras / targets (global in a batch)
    - cam_graph [C], tgt_graph [T]: graph index of each camera / target (0 for one graph)
    - pair_cam [C*T], pair_tgt [C*T]: camera / target index (global in a batch) of each
      camera x target pair, row-major per graph; feasible [C*T] bool
    - cam_ntgt [C]: T of the camera's graph (row length in the flat pair layout)
    - pair_x [C*T, len(pairs.PAIR_FEATURES)]: each pair's features (``pairs.pair_features``)
    - num_cams [1], num_tgts [1] (-> [B] in a batch); target_ids [T] long; camera_ids tuple
    """

    def __inc__(self, key, value, *args, **kwargs):
        if key in ('cam_node', 'tgt_node'):
            return self.num_nodes
        if key == 'pair_cam':
            return int(self.num_cams)
        if key == 'pair_tgt':
            return int(self.num_tgts)
        if key in ('cam_graph', 'tgt_graph'):
            return 1
        return super().__inc__(key, value, *args, **kwargs)

    def mask_matrix(self) -> torch.Tensor:
        """Feasibility [C, T] of a single (unbatched) graph."""
        return self.feasible.view(int(self.num_cams), int(self.num_tgts))


def _direction(bearing, elevation):
    ce = np.cos(elevation)
    return np.stack([ce * np.cos(bearing), ce * np.sin(bearing), np.sin(elevation)], -1)


def _angle(d1, d2):
    # atan2(|a x b|, a.b): exact for small angles, where acos(a.b) loses digits.
    return np.arctan2(np.linalg.norm(np.cross(d1, d2), axis=-1), np.sum(d1 * d2, axis=-1))


def _neighbours(mxy: np.ndarray, cfg: GraphConfig) -> np.ndarray:
    """Symmetric [C, C] neighbour matrix of the mounts (no self links)."""
    c = len(mxy)
    dist = np.linalg.norm(mxy[:, None] - mxy[None], axis=-1)
    np.fill_diagonal(dist, np.inf)
    nb = np.zeros((c, c), dtype=bool)
    k = min(cfg.neighbours_k, c - 1)
    if k > 0:
        # stable sort: of equidistant mounts the earlier camera wins the last slot.
        nearest = np.argsort(dist, axis=1, kind='stable')[:, :k]
        nb[np.repeat(np.arange(c), k), nearest.ravel()] = True
    if cfg.neighbour_radius > 0:
        nb |= dist <= cfg.neighbour_radius
    return nb | nb.T


def build_graph(inp: PlannerInput, targets: list[GlobalTarget],
                cfg: GraphConfig = GraphConfig()) -> PlannerGraph:
    heads = [cam.head for cam in inp.cameras]
    C, T = len(heads), len(targets)
    if C == 0:
        raise ValueError('build_graph: a planner input needs at least one camera')
    cam_index = {cam.camera_id: i for i, cam in enumerate(inp.cameras)}
    f64 = np.float64

    # Per camera, in world terms.
    hv = np.array([[h.mount_x, h.mount_y, h.mount_z, h.mount_yaw, h.pan, h.tilt, h.zoom, h.hfov,
                    h.pan_min, h.pan_max, h.tilt_min, h.tilt_max, h.zoom_min, h.zoom_max,
                    float(h.moving), float(h.status == STATUS_FAULT)] for h in heads],
                  dtype=f64)
    mx, my, mz, myaw, pan, tilt, zoom, hfov = hv[:, :8].T
    pan_min, pan_max, tilt_min, tilt_max, zoom_min, zoom_max, moving, faulted = hv[:, 8:].T
    axis_yaw = myaw + pan
    centre = np.array([mx.mean(), my.mean()])
    mxy = np.stack([mx, my], -1)

    # Per target; sightings into [C, T] matrices (NaN where camera c does not see target t).
    known = np.array([t.position_known for t in targets], dtype=bool)
    pos = np.array([t.position for t in targets], dtype=f64).reshape(T, 2)
    vel = np.array([t.velocity for t in targets], dtype=f64).reshape(T, 2)
    s_conf = np.full((C, T), np.nan)
    s_bear, s_elev, s_area = s_conf.copy(), s_conf.copy(), s_conf.copy()
    s_xo, s_yo = s_conf.copy(), s_conf.copy()
    for j, tgt in enumerate(targets):
        for s in tgt.sightings:
            i = cam_index.get(s.camera_id)
            if i is None or s.confidence <= s_conf[i, j]:   # NaN compares False: first one kept
                continue        # a camera not in this input, or a weaker duplicate sighting
            s_conf[i, j], s_bear[i, j], s_elev[i, j] = s.confidence, s.bearing, s.elevation
            s_area[i, j], s_xo[i, j], s_yo[i, j] = s.area_ratio, s.x_offset, s.y_offset
    seen = ~np.isnan(s_conf)                                    # [C, T]

    # Camera -> target geometry: from the ground point when known, else the camera's sighting.
    dxy = pos[None] - mxy[:, None]                              # [C, T, 2]
    ground = np.linalg.norm(dxy, axis=-1)
    bearing = np.where(known[None], np.arctan2(dxy[..., 1], dxy[..., 0]), s_bear)
    elevation = np.where(known[None], np.arctan2(-mz[:, None], ground), s_elev)
    dxy = np.where(known[None, :, None], dxy, 0.0)
    ground = np.where(known[None], ground, 0.0)
    rel_pan = wrap_array(bearing - myaw[:, None])
    with np.errstate(invalid='ignore'):     # NaN rays (unknown position, not seen) compare False
        feasible = ((rel_pan >= pan_min[:, None]) & (rel_pan <= pan_max[:, None])
                    & (elevation >= tilt_min[:, None]) & (elevation <= tilt_max[:, None])
                    & (ground <= cfg.max_range) & (known[None] | seen) & (faulted[:, None] == 0))
    rel_angle = _angle(_direction(axis_yaw, tilt)[:, None], _direction(bearing, elevation))
    rel_bearing = wrap_array(bearing - axis_yaw[:, None])

    # Target-target geometry.
    tdiff = pos[None] - pos[:, None]                            # [T, T, 2], column minus row
    tdist = np.linalg.norm(tdiff, axis=-1)
    both = known[:, None] & known[None]
    seen_f = seen.astype(np.float32)
    common = (seen_f.T @ seen_f) > 0                            # share an observing camera
    np.fill_diagonal(common, False)
    tdiff = np.where(both[..., None], tdiff, 0.0)
    tdist = np.where(both, tdist, np.nan)
    # INTRA fallback for unknown positions: smallest angle between sightings in a common camera.
    fb = np.argwhere(np.triu(common & ~both))
    if len(fb):
        d = _direction(s_bear, s_elev)                          # [C, T, 3], NaN where not seen
        ang = _angle(d[:, fb[:, 0]], d[:, fb[:, 1]])            # [C, P]
        fd = np.nanmin(ang, axis=0) * cfg.fallback_range
        tdist[fb[:, 0], fb[:, 1]] = fd
        tdist[fb[:, 1], fb[:, 0]] = fd
    # CROSS: nearest known target seen by a camera that does not see the row target.
    other = ((1.0 - seen_f).T @ seen_f) > 0                     # [t, u]
    cand = np.where(other & both & ~np.eye(T, dtype=bool), tdist, np.inf)
    cross = np.zeros((T, T), dtype=bool)
    if T:
        nearest = np.argmin(cand, axis=1)
        has = np.isfinite(cand[np.arange(T), nearest])
        cross[np.arange(T)[has], nearest[has]] = True
    cross |= cross.T

    # Edges: each block gives (src, dst) node indices; both directions are listed explicitly.
    ne = len(EDGE_FEATURES)
    blocks = []

    def target_block(etype, adj):
        s, d = np.nonzero(adj)          # adj is symmetric: (u, t) is listed with (t, u)
        a = np.zeros((len(s), ne))
        a[:, etype] = 1.0
        a[:, E_WEIGHT] = 1.0 / np.maximum(tdist[s, d], cfg.min_distance)
        a[:, DXY] = tdiff[s, d] / cfg.scene_scale
        a[:, E_DIST] = tdist[s, d] / cfg.scene_scale
        blocks.append((s + C, d + C, a, etype))

    target_block(INTRA, common)
    target_block(CROSS, cross)
    linked = feasible
    if 0 < cfg.cam_target_k < T:
        order = np.argsort(np.where(feasible, rel_angle, np.inf), axis=1, kind='stable')
        rank = np.empty_like(order)
        np.put_along_axis(rank, order, np.arange(T)[None].repeat(C, 0), axis=1)
        linked = feasible & ((rank < cfg.cam_target_k) | seen)
    choosable = feasible
    if cfg.mask_enhanced and T:
        done = np.array([t.enhanced for t in targets], dtype=bool)
        todo = feasible & ~done[None]
        choosable = np.where(todo.any(axis=1, keepdims=True), todo, feasible)
    ci, tj = np.nonzero(linked)
    a = np.zeros((len(ci), ne))
    a[:, CAM_TARGET] = 1.0
    a[:, E_WEIGHT] = rel_angle[ci, tj]
    a[:, DXY] = dxy[ci, tj] / cfg.scene_scale
    a[:, E_DIST] = ground[ci, tj] / cfg.scene_scale
    a[:, E_REL_BEARING] = rel_bearing[ci, tj] / math.pi
    a[:, E_REL_ELEVATION] = (elevation[ci, tj] - tilt[ci]) / (math.pi / 2)
    a[:, E_IN_FOV] = np.abs(rel_bearing[ci, tj]) <= hfov[ci] / 2
    a[:, E_SIGHTED] = seen[ci, tj]
    back = a.copy()
    back[:, DXY] *= -1.0
    blocks.append((ci, tj + C, a, CAM_TARGET))
    blocks.append((tj + C, ci, back, CAM_TARGET))
    s, d = np.nonzero(_neighbours(mxy, cfg))
    a = np.zeros((len(s), ne))
    a[:, CAM_CAM] = 1.0
    a[:, E_WEIGHT] = cfg.cam_cam_weight
    a[:, DXY] = (mxy[d] - mxy[s]) / cfg.scene_scale
    a[:, E_DIST] = np.linalg.norm(mxy[d] - mxy[s], axis=-1) / cfg.scene_scale
    a[:, E_REL_BEARING] = wrap_array(axis_yaw[d] - axis_yaw[s]) / math.pi
    blocks.append((s, d, a, CAM_CAM))
    src = np.concatenate([b[0] for b in blocks]).astype(np.int64)
    dst = np.concatenate([b[1] for b in blocks]).astype(np.int64)
    edge_attr = np.concatenate([b[2] for b in blocks])
    edge_type = np.concatenate([np.full(len(b[0]), b[3]) for b in blocks]).astype(np.int64)

    # Camera features.
    lea_state = np.array([cam.lea.state for cam in inp.cameras], dtype=np.int64)
    col = {name: k for k, name in enumerate(CAMERA_FEATURES)}
    cam_x = np.zeros((C, len(CAMERA_FEATURES)))
    cam_x[:, col['axis_yaw_sin']] = np.sin(axis_yaw)
    cam_x[:, col['axis_yaw_cos']] = np.cos(axis_yaw)
    cam_x[:, col['pan']] = 2.0 * (pan - pan_min) / (pan_max - pan_min) - 1.0
    cam_x[:, col['tilt']] = 2.0 * (tilt - tilt_min) / (tilt_max - tilt_min) - 1.0
    cam_x[:, col['zoom']] = np.log(zoom / zoom_min) / np.log(zoom_max / zoom_min)
    cam_x[:, col['hfov']] = hfov
    cam_x[:, col['mount_x']:col['mount_y'] + 1] = (mxy - centre) / cfg.scene_scale
    cam_x[:, col['mount_z']] = mz / cfg.height_scale
    cam_x[:, col['mount_yaw_sin']], cam_x[:, col['mount_yaw_cos']] = np.sin(myaw), np.cos(myaw)
    cam_x[:, col['moving']] = moving
    cam_x[np.arange(C), col['lea_idle'] + np.clip(lea_state, 0, 6)] = 1.0
    cam_x[:, col['lea_busy']] = [cam.lea.busy for cam in inp.cameras]
    cam_x[:, col['lea_confidence']] = [cam.lea.confidence for cam in inp.cameras]
    cam_x[:, col['lea_best_confidence']] = [cam.lea.best_confidence for cam in inp.cameras]
    cam_x[:, col['n_sightings']] = seen.sum(1) / cfg.count_scale

    # Target features.
    col = {name: k for k, name in enumerate(target_features(cfg))}
    tgt_x = np.zeros((T, len(col)))
    cls = {c: k for k, c in enumerate(cfg.classes)}
    tgt_x[:, col['position_known']] = known
    tgt_x[:, col['x']:col['y'] + 1] = np.where(known[:, None], (pos - centre) / cfg.scene_scale,
                                               0.0)
    tgt_x[:, col['vx']:col['vy'] + 1] = np.where(known[:, None], vel / cfg.speed_scale, 0.0)
    cls_of = np.array([cls.get(t.class_name, len(cls)) for t in targets], dtype=np.int64)
    tgt_x[np.arange(T), col[f'class_{cfg.classes[0]}'] + cls_of] = 1.0
    tgt_x[:, col['best_confidence']] = [t.best_confidence for t in targets]
    tgt_x[:, col['enhanced']] = [t.enhanced for t in targets]
    tgt_x[:, col['n_observers']] = seen.sum(0) / cfg.count_scale
    best = np.argmax(np.where(seen, s_conf, -1.0), axis=0)     # the best sighting's camera
    any_seen, cols = seen.any(0), np.arange(T)
    tgt_x[:, col['max_confidence']] = np.where(any_seen, s_conf[best, cols], 0.0)
    tgt_x[:, col['max_size']] = np.sqrt(np.max(np.where(seen, s_area, 0.0), axis=0))
    tgt_x[:, col['x_offset']] = np.where(any_seen, s_xo[best, cols], 0.0)
    tgt_x[:, col['y_offset']] = np.where(any_seen, s_yo[best, cols], 0.0)
    ids = np.array([t.id for t in targets], dtype=np.int64)
    busy_on = np.array([cam.lea.target_id for cam in inp.cameras if cam.lea.busy],
                       dtype=np.int64)
    tgt_x[:, col['n_assigned']] = (ids[:, None] == busy_on[None]).sum(1) / cfg.count_scale
    tgt_x[:, col['age']] = np.clip([(inp.stamp - t.last_seen) / cfg.age_scale for t in targets],
                                   0.0, 1.0)

    as_f = lambda v: torch.from_numpy(np.ascontiguousarray(v, dtype=np.float32))   # noqa: E731
    as_l = lambda v: torch.from_numpy(np.ascontiguousarray(v, dtype=np.int64))     # noqa: E731
    n = C + T
    return PlannerGraph(
        num_nodes=n,
        cam_x=as_f(cam_x), tgt_x=as_f(tgt_x),
        node_type=as_l(np.r_[np.zeros(C), np.ones(T)]),
        edge_index=as_l(np.stack([src, dst])), edge_attr=as_f(edge_attr),
        edge_type=as_l(edge_type),
        cam_node=as_l(np.arange(C)), tgt_node=as_l(np.arange(C, n)),
        cam_graph=as_l(np.zeros(C)), tgt_graph=as_l(np.zeros(T)),
        pair_cam=as_l(np.repeat(np.arange(C), T)), pair_tgt=as_l(np.tile(np.arange(T), C)),
        feasible=torch.from_numpy(np.ascontiguousarray(choosable.reshape(-1))),
        cam_ntgt=as_l(np.full(C, T)),
        pair_x=torch.from_numpy(pair_features(inp, targets, cfg)),
        num_cams=torch.tensor([C]), num_tgts=torch.tensor([T]),
        target_ids=as_l(ids), camera_ids=inp.camera_ids)
