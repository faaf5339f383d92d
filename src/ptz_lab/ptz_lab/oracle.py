"""The evaluation's ``oracle``: an assignment search that reads simulator truth - a reference
for what assignment alone can add, never a planner to deploy. Evaluation only: nothing at run
time or in training imports this module.

It knows what no planner can: every target's true position (found or not), which camera can
bring which target to the success threshold at all (the per-camera ceiling: noise-free, the
targets frozen at their start, ``ptz_lab.ceiling``), and which targets the success rule
has already confirmed. Each decision, the free cameras get the one-to-one assignment of least
total cost (``ptz_gpa_node.decoding.optimal_choice``, Hungarian) over the targets still to do that they can
enhance, the cost being ``baselines.hungarian_costs`` on the true positions and velocities (slew
to where the target will be, zoom time, range) plus ``margin_cost``: up to ``MARGIN_COST_S`` for
a pair whose ceiling only just clears the success threshold, plus ``MOTION_COST_S`` per m/s of
the target's true speed, so the quick still targets are done first (shortest task first is what
maximises the count done within the budget). A pair whose LEA gave up (FAILED
or LOST, or DONE on a target the success rule has not confirmed) is not sent again in the episode unless nothing else is left for that camera. A camera with nothing of its own to do doubles up on its cheapest target still to do,
or, with every target done, on its cheapest one; cameras that can enhance nothing stay idle.

The LEAs it drives are the same as every method's: they get a true position and velocity to aim
at and no appearance feature, and still have to find, centre and zoom on the target themselves. It is an
upper reference for the planners, not a bound: the suite's *ceiling* is the bound no method can
exceed, and a learned planner may beat the oracle's fixed cost.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ptz_common.success import DONE_CONFIDENCE
from ptz_gpa_node.assignments import make_assignments
from ptz_gpa_node.graph import GraphConfig
from ptz_gpa_node.model import NO_TARGET
from ptz_gpa_node.observation import LEA_DONE, LEA_FAILED, LEA_LOST, GlobalTarget, PlannerInput
from ptz_gpa_node.planner import Decision

from .baselines import HungarianCost, hungarian_costs, optimal_choice
from .ceiling import scenario_ceiling
from .option_env import OptionEnv


# A pair whose ceiling only just clears the success threshold takes an LEA long to enhance, if
# it manages at all (it has to frame the target almost perfectly): such a pair costs up to
# MARGIN_COST_S seconds more, falling linearly to 0 at a ceiling of EASY_CEILING.
EASY_CEILING = 0.97
MARGIN_COST_S = 10.0
# A target framed at the zoom its task needs (z ~ distance / metres_per_zoom) moves across the
# image at about speed / (metres_per_zoom * hfov) views per second, whatever its range: fast
# targets take an LEA longest to frame and hold, when it manages at all (a 10 m/s vehicle often
# outruns it for the whole episode). Each m/s of a target's speed costs this many seconds.
MOTION_COST_S = 2.0


def pair_ceilings(scenario) -> np.ndarray:
    """(C, T): the best noise-free confidence camera c alone can bring target t to (frozen at
    the start): the per-camera ceiling."""
    rows = [scenario_ceiling(dataclasses.replace(scenario, cameras=(cam,)))
            for cam in scenario.cameras]
    return np.array(rows, dtype=np.float64).reshape(len(scenario.cameras), len(scenario.targets))


def reachable_pairs(scenario) -> np.ndarray:
    """(C, T) bool: camera c alone can bring target t to the success threshold."""
    return pair_ceilings(scenario) >= DONE_CONFIDENCE


def margin_cost(ceilings: np.ndarray) -> np.ndarray:
    """Seconds added to a pair for how narrowly its ceiling clears the success threshold."""
    short = (EASY_CEILING - ceilings) / (EASY_CEILING - DONE_CONFIDENCE)
    return MARGIN_COST_S * np.clip(short, 0.0, 1.0)


def gave_up(lea, enhanced: bool) -> bool:
    """The LEA's report ``lea`` says it gave up on its target: FAILED or LOST, or DONE on a
    target the success rule has not confirmed (it enhanced something else in its place, a
    neighbour in the same direction, as good as giving up)."""
    return lea.state in (LEA_FAILED, LEA_LOST) or (lea.state == LEA_DONE and not enhanced)


def double_up(choice: np.ndarray, free: np.ndarray, cost: np.ndarray, pools) -> None:
    """In place: each free camera left without a target takes its cheapest in the first of
    ``pools`` ([C, T] masks, in order of preference) that has one for it."""
    for c in np.flatnonzero(free & (choice == NO_TARGET)):
        for pool in pools:
            if pool[c].any():
                choice[c] = int(np.argmin(np.where(pool[c], cost[c], np.inf)))
                break


class OraclePlanner:
    """Planner-shaped (``reset`` / ``observe`` / ``decide``) but bound to an ``OptionEnv`` whose
    World it reads (module docstring)."""

    name = 'oracle'

    def __init__(self, env: OptionEnv, cost: HungarianCost = HungarianCost(),
                 graph: GraphConfig = GraphConfig()):
        self.env, self.cost, self.graph = env, cost, graph
        self._inp: PlannerInput | None = None
        self._scenario = None
        self._reach = self._margin = None
        self._gave_up: set[tuple[int, int]] = set()   # (camera, target column) an LEA gave up on

    def reset(self) -> None:
        self._inp = None
        self._gave_up = set()

    def observe(self, inp: PlannerInput):
        self._inp = inp
        w = self.env.world
        if w.scenario is not self._scenario:      # a new episode's scenario
            ceilings = pair_ceilings(w.scenario)
            self._scenario, self._reach = w.scenario, ceilings >= DONE_CONFIDENCE
            self._margin = margin_cost(ceilings)
        return None

    def _targets(self) -> list[GlobalTarget]:
        """Every scenario target as a GlobalTarget with its true position (truth)."""
        w = self.env.world
        enhanced = w.enhanced()
        best = self.env.best
        return [GlobalTarget(id=int(tid), class_name=w.scenario.targets[j].class_name, position_known=True,
                             position=(float(w.xy[j, 0]), float(w.xy[j, 1])),
                             velocity=(float(w.vel[j, 0]), float(w.vel[j, 1])),
                             best_confidence=float(best[j]), enhanced=bool(enhanced[j]),
                             last_seen=w.time)
                for j, tid in enumerate(w.target_ids)]

    def decide(self, graph, decision_step: int) -> Decision:
        inp = self._inp
        if inp is None:
            raise RuntimeError('OraclePlanner.decide: observe() a planner input first')
        targets = self._targets()
        col = {t.id: j for j, t in enumerate(targets)}
        for c, cam in enumerate(inp.cameras):
            j = col.get(cam.lea.target_id)
            if j is not None and gave_up(cam.lea, targets[j].enhanced):
                self._gave_up.add((c, j))
        reach = self._reach.copy()
        for c, j in self._gave_up:
            reach[c, j] = False
        todo = ~np.array([t.enhanced for t in targets], dtype=bool)
        busy_on = {cam.lea.target_id for cam in inp.cameras if cam.lea.busy}
        free = np.array([not cam.lea.busy for cam in inp.cameras], dtype=bool)
        # One-to-one over what is still to do and not already being worked on ...
        mask = reach & todo[None] & ~np.isin([t.id for t in targets], list(busy_on))[None]
        cost = hungarian_costs(inp, targets, self._reach, self.cost, self.graph, lead=True)
        speed = np.array([np.hypot(*t.velocity) for t in targets])
        cost = np.where(self._reach, cost + self._margin + MOTION_COST_S * speed[None], cost)
        choice = optimal_choice(cost, mask, free)
        # ... then cameras left over double up on what is still to do, or anything reachable
        # (a pair given up on only as the last resort).
        double_up(choice, free, cost, (reach & todo[None], self._reach & todo[None], reach))
        ids = {cam.camera_id: (targets[int(k)].id if k != NO_TARGET else NO_TARGET)
               for cam, k in zip(inp.cameras, choice.tolist())}
        return Decision(assignments=make_assignments(inp, targets, ids, decision_step),
                        graph=graph, choice=choice, targets=targets)
