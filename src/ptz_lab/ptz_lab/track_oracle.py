"""Oracle labels in the planner's own action space, for imitation (issue 22's DAgger). Training
only: it reads simulator truth to *label*; the learner's inputs stay the tracker's detections.

``oracle.OraclePlanner`` chooses among the scenario's true targets, found or not, which a
planner cannot: it only has the tracks its detections made. ``TrackOracle`` makes the oracle's
choice among those tracks, on the planner's own feasibility mask:

- each track is matched to the true target it follows: a track with a ground position to the
  nearest true position within ``match_m``; a position-unknown one to the true target nearest
  its sighting rays, within ``match_rad`` (unmatched tracks, e.g. a false or a split track that
  strayed, are never labelled);
- a pair is reachable where the matched target's per-camera ceiling clears the success
  threshold (``oracle.reachable_pairs``), and not given up on (as the oracle: an LEA FAILED or
  LOST it, or reported DONE on a target the success rule has not confirmed);
- the free cameras get the one-to-one assignment of least oracle cost over the reachable,
  still-to-do tracks that no busy LEA works on: the Hungarian cost on the true position and
  velocity (with lead), plus the oracle's margin and motion costs. A camera left over doubles up
  as the oracle does, and a camera that can enhance none of the tracks stays (NO_TARGET).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ptz_gpa_node.assignments import locked
from ptz_gpa_node.decoding import optimal_choice
from ptz_gpa_node.graph import GraphConfig
from ptz_gpa_node.model import NO_TARGET
from ptz_gpa_node.observation import GlobalTarget, PlannerInput
from ptz_common.success import DONE_CONFIDENCE

from .baselines import HungarianCost, hungarian_costs
from .oracle import MOTION_COST_S, double_up, gave_up, margin_cost, pair_ceilings


class TrackOracle:
    """Bound to an ``OptionEnv`` whose World it reads; ``reset`` at each episode."""

    def __init__(self, env, cost: HungarianCost = HungarianCost(),
                 graph: GraphConfig = GraphConfig(), match_m: float = 15.0,
                 match_rad: float = np.radians(2.0)):
        self.env, self.cost, self.graph = env, cost, graph
        self.match_m, self.match_rad = match_m, match_rad
        self._scenario = None
        self._reach = self._margin = None
        self._gave_up: set[tuple[int, int]] = set()     # (camera, true target index)

    def reset(self) -> None:
        self._gave_up = set()

    def _ceilings(self) -> None:
        w = self.env.world
        if w.scenario is not self._scenario:
            ceilings = pair_ceilings(w.scenario)
            self._scenario, self._reach = w.scenario, ceilings >= DONE_CONFIDENCE
            self._margin = margin_cost(ceilings)

    def match(self, inp: PlannerInput, targets: list[GlobalTarget]) -> np.ndarray:
        """[T] index of the true target each track follows, -1 where none."""
        w = self.env.world
        out = np.full(len(targets), -1, dtype=np.int64)
        mounts = {cam.camera_id: cam.head for cam in inp.cameras}
        for k, t in enumerate(targets):
            if t.position_known:
                d = np.hypot(w.xy[:, 0] - t.position[0], w.xy[:, 1] - t.position[1])
                j = int(np.argmin(d))
                if d[j] <= self.match_m:
                    out[k] = j
                continue
            best, arg = self.match_rad, -1
            for s in t.sightings:
                h = mounts.get(s.camera_id)
                if h is None:
                    continue
                bearing = np.arctan2(w.xy[:, 1] - h.mount_y, w.xy[:, 0] - h.mount_x)
                err = np.abs(np.angle(np.exp(1j * (bearing - s.bearing))))
                j = int(np.argmin(err))
                if err[j] <= best:
                    best, arg = float(err[j]), j
            out[k] = arg
        return out

    def choose(self, inp: PlannerInput, targets: list[GlobalTarget], mask: np.ndarray) -> np.ndarray:
        """[C] the oracle's track column per camera (NO_TARGET: stay) for the cameras whose LEA
        is free; busy cameras get NO_TARGET (they are locked). ``mask``: the graph's [C, T]."""
        self._ceilings()
        w = self.env.world
        C, T = len(inp.cameras), len(targets)
        choice = np.full(C, NO_TARGET, dtype=np.int64)
        free = ~np.array(locked(inp), dtype=bool)
        if T == 0 or not free.any():
            return choice
        j_of = self.match(inp, targets)
        col = {t.id: k for k, t in enumerate(targets)}
        enhanced = w.enhanced()
        for c, cam in enumerate(inp.cameras):
            k = col.get(cam.lea.target_id)
            if k is None or j_of[k] < 0:
                continue
            j = int(j_of[k])
            if gave_up(cam.lea, bool(enhanced[j])):
                self._gave_up.add((c, j))
        matched = j_of >= 0
        jj = np.where(matched, j_of, 0)
        reach_all = self._reach[:, jj] & matched[None] & mask
        reach = reach_all.copy()
        for c, j in self._gave_up:
            reach[c, matched & (j_of == j)] = False
        todo = matched & ~enhanced[jj]
        busy_j = {int(j_of[col[cam.lea.target_id]]) for cam in inp.cameras
                  if cam.lea.busy and cam.lea.target_id in col and j_of[col[cam.lea.target_id]] >= 0}
        taken = np.isin(j_of, list(busy_j)) & matched
        # The tracks as the oracle sees them: at their true positions and velocities.
        truth = [dataclasses.replace(t, position_known=True,
                                     position=(float(w.xy[j, 0]), float(w.xy[j, 1])),
                                     velocity=(float(w.vel[j, 0]), float(w.vel[j, 1])),
                                     enhanced=bool(enhanced[j]))
                 if m else t for t, j, m in zip(targets, jj, matched)]
        cost = hungarian_costs(inp, truth, reach_all, self.cost, self.graph, lead=True)
        speed = np.hypot(w.vel[jj, 0], w.vel[jj, 1])
        cost = np.where(reach_all, cost + self._margin[:, jj] + MOTION_COST_S * speed[None], cost)
        choice = optimal_choice(cost, reach & todo[None] & ~taken[None], free)
        double_up(choice, free, cost, (reach & todo[None], reach_all & todo[None], reach))
        choice[~free] = NO_TARGET
        return choice
