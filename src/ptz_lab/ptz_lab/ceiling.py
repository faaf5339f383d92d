"""The ceiling of a scenario suite: the share of its targets that some camera can bring to the
success threshold at all - noise-free, with every target frozen where it starts, occluders and
haze included, at any pan, tilt and zoom within the head's limits.

A policy cannot do better than the ceiling on static targets, so evaluations report success
against it, and the suites are calibrated so that it is 100 % (base) and >= 95 % (complex):
their difficulty comes from motion, occlusion, look-alikes and time, not from targets no camera
could ever enhance. For moving targets it is no bound (a target that walks behind a building
may still count); ``ceiling_motion`` is: the share of targets some camera can bring to the
threshold at some frame of their true paths within the episode budget, from the cameras' start
poses at the heads' rates (``ptz_lab.ceiling_motion``, which searches with ``best_in_boxes``).

Search, per (camera, target) (``best_in_boxes``, for any box of head poses; here the head's
whole range): aim the optical axis at the target's box centre (clamped to the box), sweep a
log-spaced zoom grid over the box's zoom range, then refine the zoom around the best grid point
and the aim by small pan/tilt offsets (a clamped aim or a box cut by the image border can score
better slightly off-centre). Every candidate is evaluated with the simulator's own
``view.compute_view`` on a focused head, all candidates of a target in one vectorised call.
"""
from __future__ import annotations

import numpy as np

from ptz_common.angles import bearing_to_point, wrap
from ptz_common.kinematics import HeadArrays
from ptz_common.success import DONE_CONFIDENCE
from ptz_sim_node import confidence as conf_model
from ptz_sim_node.geometry import CameraArrays, TargetArrays, tan_half_hfov
from ptz_sim_node.motion import PathArrays, initial_velocity
from ptz_sim_node.occlusion import OccluderArrays, occluded_fraction
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.view import PairGeometry, compute_view, pair_geometry

ZOOM_GRID = 40          # log-spaced zooms over the whole range, first pass
REFINE_GRID = 17        # zooms between the best grid point's neighbours, second pass
AIM_OFFSETS = (-0.3, -0.15, 0.0, 0.15, 0.3)   # fractions of the half field of view, refine pass


def best_in_boxes(cam: CameraArrays, tgt: TargetArrays, geo: PairGeometry, vel: np.ndarray,
                  occluded: np.ndarray, visibility_km: float, params: conf_model.ConfidenceParams,
                  lo: np.ndarray, hi: np.ndarray, aim: np.ndarray,
                  pan_rate: np.ndarray | None = None) -> np.ndarray:
    """Best noise-free confidence (N, C) of one target seen by C cameras at N instants, over the
    head poses inside per-(instant, camera) boxes ``lo``..``hi`` (N, C, 3) of [pan, tilt, ln zoom].

    ``tgt`` holds the one target, ``geo`` its ``pair_geometry`` at the N instants (leading axis
    N, T = 1), ``vel`` (N, 1, 2) its velocity, ``occluded`` (N, C, 1); ``aim`` (N, C, 2) the pan
    and tilt the search starts from (the box point nearest the target's box centre).
    ``pan_rate`` (N, C): the head's pan speed while the frame is taken (None: still), which
    only sets the motion blur. The lens is focused. The search is the module's: a zoom grid over
    the box at the aim, then finer zooms around the best one times small aim offsets, all
    clipped to the box, every candidate through ``view.compute_view``."""
    aspect = cam.sensor_h / cam.sensor_w

    def evaluate(pan, tilt, lz):
        """pan/tilt/lz (K, N, C) candidate poses -> scores (K, N, C)."""
        head = HeadArrays.at(np.stack([pan, tilt, lz], -1))
        if pan_rate is not None:
            head.current[..., 0] = pan_rate
        return compute_view(cam, head, tgt, geo, vel, occluded, visibility_km, params).expected[..., 0]

    shape = (ZOOM_GRID,) + aim.shape[:-1]
    zgrid = np.linspace(lo[..., 2], hi[..., 2], ZOOM_GRID)                   # (Z, N, C)
    e = evaluate(np.broadcast_to(aim[..., 0], shape), np.broadcast_to(aim[..., 1], shape), zgrid)
    k = np.argmax(e, axis=0)
    z_best = np.take_along_axis(zgrid, k[None], 0)[0]
    best = e.max(axis=0)
    # Refine: zooms between the neighbours of the best grid point, times small aim offsets.
    step = (hi[..., 2] - lo[..., 2]) / (ZOOM_GRID - 1)
    fr = np.linspace(-1.0, 1.0, REFINE_GRID)
    offs = np.asarray(AIM_OFFSETS)
    Zr, O = REFINE_GRID, offs.size
    zr = np.clip(z_best + fr[:, None, None] * step, lo[..., 2], hi[..., 2])  # (Zr, N, C)
    half = np.arctan(tan_half_hfov(cam, zr))       # half the horizontal field of view there
    full = (Zr, O, O) + aim.shape[:-1]
    flat = (-1,) + aim.shape[:-1]
    zr_k = np.broadcast_to(zr[:, None, None], full).reshape(flat)
    half_k = np.broadcast_to(half[:, None, None], full).reshape(flat)
    dpan = np.broadcast_to(offs[None, :, None, None, None], full).reshape(flat)
    dtilt = np.broadcast_to(offs[None, None, :, None, None], full).reshape(flat)
    pan_k = np.clip(aim[..., 0] + dpan * half_k, lo[..., 0], hi[..., 0])
    tilt_k = np.clip(aim[..., 1] + dtilt * half_k * aspect, lo[..., 1], hi[..., 1])
    return np.maximum(best, evaluate(pan_k, tilt_k, zr_k).max(axis=0))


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
    lo, hi = cam.lo, cam.hi
    out = np.empty(T)
    # One target at a time (its own geometry only), so memory stays small on large layouts.
    for t in range(T):
        tg = TargetArrays(size=tgt.size[None, t:t + 1], difficulty=tgt.difficulty[t:t + 1],
                          speed=tgt.speed[t:t + 1], is_vehicle=tgt.is_vehicle[t:t + 1])
        geo = pair_geometry(cam, tg, xy[None, t:t + 1], heading[None, t:t + 1])
        # Aim of every camera at the target's box centre, clamped to the pan/tilt limits.
        aim = np.empty((1, C, 2))
        for c in range(C):
            b, e = bearing_to_point(cam.position[c].tolist(),
                                    (xy[t, 0], xy[t, 1], 0.5 * tgt.size[t, 2]))
            aim[0, c] = (min(max(wrap(b - cam.mount_yaw[c]), lo[c, 0]), hi[c, 0]),
                         min(max(e, lo[c, 1]), hi[c, 1]))
        out[t] = best_in_boxes(cam, tg, geo, np.zeros((1, 1, 2)), occ[None, :, t:t + 1],
                               scenario.visibility_km, params, lo[None], hi[None], aim).max()
    return out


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
