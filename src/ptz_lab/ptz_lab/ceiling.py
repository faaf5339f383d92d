"""The ceiling of a scenario suite: the share of its targets that some camera can bring to the
success threshold at all - noise-free, with every target frozen where it starts, occluders and
haze included, at any pan, tilt and zoom within the head's limits.

A policy cannot do better than the ceiling, so evaluations report success against it, and the
suites are calibrated so that it is 100 % (base) and >= 95 % (complex): their difficulty comes
from motion, occlusion, look-alikes and time, not from targets no camera could ever enhance.

Search, per (camera, target): aim the optical axis at the target's box centre (clamped to the
pan/tilt limits), sweep a log-spaced zoom grid over the whole range, then refine the zoom around
the best grid point and the aim by small pan/tilt offsets (a clamped aim or a box cut by the
image border can score better slightly off-centre). Every candidate is evaluated with the
simulator's own ``view.compute_view`` on a still, focused head, all candidates of a scenario
in one vectorised call.
"""
from __future__ import annotations

import numpy as np

from ptz_common.angles import bearing_to_point, wrap
from ptz_common.kinematics import HeadArrays
from ptz_common.success import DONE_CONFIDENCE
from ptz_sim_node import confidence as conf_model
from ptz_sim_node.geometry import CameraArrays, TargetArrays
from ptz_sim_node.motion import PathArrays, initial_velocity
from ptz_sim_node.occlusion import OccluderArrays, occluded_fraction
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.view import compute_view, pair_geometry

ZOOM_GRID = 40          # log-spaced zooms over the whole range, first pass
REFINE_GRID = 17        # zooms between the best grid point's neighbours, second pass
AIM_OFFSETS = (-0.3, -0.15, 0.0, 0.15, 0.3)   # fractions of the half field of view, refine pass


def _best(scenario: Scenario, params, pos: np.ndarray, cam, tgt, geo, occluded) -> np.ndarray:
    """Expected confidence (K, C, T) of head poses ``pos`` (K, C, 3) on a still, focused head."""
    head = HeadArrays.at(pos)
    vel = np.zeros((tgt.size.shape[0], 2))
    return compute_view(cam, head, tgt, geo, vel, occluded, scenario.visibility_km, params).expected


def scenario_ceiling(scenario: Scenario,
                     params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS) -> np.ndarray:
    """(T,) best noise-free confidence any camera can reach on each target (targets frozen)."""
    T, C = len(scenario.targets), len(scenario.cameras)
    if T == 0:
        return np.zeros(0)
    cam, tgt = CameraArrays.from_specs(scenario.cameras), TargetArrays.from_specs(scenario.targets)
    xy = np.asarray([t.position for t in scenario.targets], dtype=np.float64)
    # Frozen where they start, facing as they start (a path target faces its first leg).
    _, heading = initial_velocity(xy, np.asarray([t.heading for t in scenario.targets], dtype=np.float64),
                                  tgt.speed, PathArrays.from_specs(scenario.targets))
    occ = occluded_fraction(cam.position, xy, heading, tgt.size,
                            OccluderArrays.from_specs(scenario.occluders))
    # One target at a time (its own geometry only), so memory stays small on large layouts.
    sub = [(TargetArrays(size=tgt.size[t:t + 1], difficulty=tgt.difficulty[t:t + 1],
                         speed=tgt.speed[t:t + 1], is_vehicle=tgt.is_vehicle[t:t + 1]), t)
           for t in range(T)]
    geos = [pair_geometry(cam, tg, xy[t:t + 1], heading[t:t + 1]) for tg, t in sub]
    lo, hi = cam.lo, cam.hi
    # Aim of every camera at every target's box centre: (C, T) pan, tilt.
    aim = np.empty((C, T, 2))
    for c in range(C):
        for t in range(T):
            b, e = bearing_to_point(cam.position[c].tolist(),
                                    (xy[t, 0], xy[t, 1], 0.5 * tgt.size[t, 2]))
            aim[c, t] = (min(max(wrap(b - cam.mount_yaw[c]), lo[c, 0]), hi[c, 0]),
                         min(max(e, lo[c, 1]), hi[c, 1]))
    def evaluate(pan, tilt, lz):
        """pan/tilt/lz (K, C, T) candidate poses per (camera, target) -> scores (K, C, T)."""
        out = np.empty(pan.shape)
        for (tg, t), geo in zip(sub, geos):
            pos = np.stack([pan[..., t], tilt[..., t], lz[..., t]], -1)     # (K, C, 3)
            out[..., t] = _best(scenario, params, pos, cam, tg, geo, occ[:, t:t + 1])[..., 0]
        return out

    zgrid = np.linspace(lo[:, 2], hi[:, 2], ZOOM_GRID)            # (Z, C)
    Z = zgrid.shape[0]
    pan = np.broadcast_to(aim[None, :, :, 0], (Z, C, T))
    tilt = np.broadcast_to(aim[None, :, :, 1], (Z, C, T))
    lz = np.broadcast_to(zgrid[:, :, None], (Z, C, T))
    e = evaluate(pan, tilt, lz)
    k = np.argmax(e, axis=0)                                      # (C, T) best grid index
    step = (hi[:, 2] - lo[:, 2])[:, None] / (ZOOM_GRID - 1)
    z_best = np.take_along_axis(lz, k[None], 0)[0]
    best = e.max(axis=0)
    # Refine: zooms between the neighbours of the best grid point, times small aim offsets.
    fr = np.linspace(-1.0, 1.0, REFINE_GRID)
    offs = np.asarray(AIM_OFFSETS)
    zr = np.clip(z_best[None] + fr[:, None, None] * step[None], lo[None, :, 2, None], hi[None, :, 2, None])
    # Half the horizontal field of view at each refined zoom (the camera's own law).
    th = np.exp(cam.log_tan_wide[None, :, None] + cam.log_tan_slope[None, :, None] * (zr - lo[None, :, 2, None]))
    half = np.arctan(th)
    Zr, O = REFINE_GRID, offs.size
    zr_k = np.broadcast_to(zr[:, None, None], (Zr, O, O, C, T)).reshape(-1, C, T)
    half_k = np.broadcast_to(half[:, None, None], (Zr, O, O, C, T)).reshape(-1, C, T)
    dpan = np.broadcast_to(offs[None, :, None, None, None], (Zr, O, O, C, T)).reshape(-1, C, T)
    dtilt = np.broadcast_to(offs[None, None, :, None, None], (Zr, O, O, C, T)).reshape(-1, C, T)
    pan_k = np.clip(aim[None, :, :, 0] + dpan * half_k, lo[None, :, 0, None], hi[None, :, 0, None])
    tilt_k = np.clip(aim[None, :, :, 1] + dtilt * half_k * 9 / 16, lo[None, :, 1, None], hi[None, :, 1, None])
    e2 = evaluate(pan_k, tilt_k, zr_k)
    best = np.maximum(best, e2.max(axis=0))
    return best.max(axis=0)


def target_ceiling(scenario: Scenario, target_index: int,
                   params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS) -> float:
    """Best noise-free confidence any camera of ``scenario`` can reach on target
    ``target_index`` (scenario order) at any pan/tilt/zoom, the targets frozen at their start."""
    if not 0 <= target_index < len(scenario.targets):
        raise IndexError(f'target_index: {target_index} out of range 0..{len(scenario.targets) - 1}')
    return float(scenario_ceiling(scenario, params)[target_index])


def suite_ceiling(suite: str, seed: int, threshold: float = DONE_CONFIDENCE,
                  indices=None, params: conf_model.ConfidenceParams = conf_model.DEFAULT_PARAMS) -> dict:
    """The ceiling of a suite: ``fraction`` = reachable / total, with reachable = targets whose
    best noise-free confidence is >= ``threshold``; also the per-target bests' quantiles and the
    unreachable targets as (scenario index, target id, best). ``indices``: a subset of scenarios."""
    if suite not in SIZES:
        raise ValueError(f'suite: {suite!r} is not one of {list(SIZES)}')
    idx = list(range(SIZES[suite])) if indices is None else list(indices)
    bests, unreachable = [], []
    for i in idx:
        s = generate(suite, seed, i)
        b = scenario_ceiling(s, params)
        bests += b.tolist()
        unreachable += [(i, s.targets[t].id, round(float(b[t]), 4)) for t in np.flatnonzero(b < threshold)]
    bests = np.asarray(bests)
    total = int(bests.size)
    reachable = int(np.count_nonzero(bests >= threshold))
    return {'suite': suite, 'seed': seed, 'scenarios': len(idx), 'threshold': threshold,
            'total': total, 'reachable': reachable, 'fraction': reachable / total if total else 1.0,
            'best_quantiles_5_50_95': [round(float(q), 4) for q in np.quantile(bests, [0.05, 0.5, 0.95])] if total else [],
            'unreachable': unreachable}
