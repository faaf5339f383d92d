"""Hand-made planners to compare the learned GPA against (issue 11): what an engineer would
deploy without learning. ROS-free.

Every planner here has GpaPlanner's shape - ``reset()``, ``observe(inp) -> PlannerGraph``,
``decide(graph, decision_step) -> planner.Decision`` - and sees exactly what the GPA sees: the
same ``GlobalTracker`` fuses the detections, the same ``build_graph`` gives the feasibility mask
(pan/tilt limits, range, faulted heads, position-unknown targets only for the cameras sighting
them), and nothing reads simulator truth. A camera whose LEA is busy on a planner task keeps it
(``make_assignments`` locks it) and its choice is recorded as NO_TARGET, as in planner.py.

- ``hungarian``: the optimal one-to-one assignment (``scipy.optimize.linear_sum_assignment``)
  on a hand-made cost per camera x target (``HungarianCost``); cameras left over when there are
  more cameras than targets double up on their cheapest feasible target, and when there are
  more targets than cameras the rest wait for later decisions (enhanced targets cost more, so
  the others are enhanced in turn).
- ``hungarian_kf``: the classical scheduler: the same on Kalman-predicted positions, each
  camera x target pair costed where the track's velocity takes the target by the time that
  camera's slew reaches it (``hungarian_costs(lead=True)``).
- ``greedy``: cameras in input order each take their nearest unclaimed feasible target, or the
  nearest claimed one when every feasible target is claimed.
- ``static``: no control; every camera gets NO_TARGET (busy LEAs still keep their tasks).
- ``random``: the naive dispatcher: free cameras in a random order each take a uniformly drawn
  feasible target not yet claimed, or any feasible one when all are claimed (seeded: the same
  draws in every episode, so a table reproduces).
- ``untrained``: the GNN at initialisation (``untrained_planner``), with the trained
  network's architecture, mask and decoding: what training adds.

The LEAs' standalone mode (``lea_only`` of the evaluation) is not a planner: there no planner
message is sent at all, so it lives in the evaluation, not here.

``make_planner(name, weights)`` builds any of these or the GNN ('gnn', from a weights file).
"""
from __future__ import annotations

from os import PathLike

import numpy as np
import torch

from ptz_gpa_node.assignments import locked, make_assignments
from ptz_gpa_node.decoding import optimal_choice
from ptz_gpa_node.graph import GraphConfig, PlannerGraph
from ptz_gpa_node.model import NO_TARGET, GpaNet
from ptz_gpa_node.observation import GlobalTarget, PlannerInput
from ptz_gpa_node.pairs import HungarianCost, geometry, slew_seconds, zoom_share
from ptz_gpa_node.planner import (Decision, GpaPlanner, PlannerConfig, TrackedPlanner, load_planner,
                                  make_net, net_arch)
from ptz_lea_node.tracker import LEAD_ITERATIONS, MAX_LEAD

PLANNERS = ('gnn', 'hungarian', 'hungarian_kf', 'greedy', 'random', 'static')


class _TrackedPlanner(TrackedPlanner):
    """The baselines: the GPA's tracker and choice mask; a subclass picks the targets."""

    name = ''

    def decide(self, graph: PlannerGraph, decision_step: int) -> Decision:
        inp, targets = self._inp, self._targets
        if inp is None:
            raise RuntimeError(f'{type(self).__name__}.decide: observe() a planner input first')
        mask = graph.mask_matrix().numpy()
        free = ~np.array(locked(inp), dtype=bool)
        choice = np.full(len(inp.cameras), NO_TARGET, dtype=np.int64)
        if len(targets):
            choice = self._choose(inp, targets, mask, free)
        choice[~free] = NO_TARGET                 # locked: not the planner's choice
        ids = {cam.camera_id: (targets[int(k)].id if k != NO_TARGET else NO_TARGET)
               for cam, k in zip(inp.cameras, choice.tolist())}
        # No probability rows: these planners have no distribution over targets to report.
        assignments = make_assignments(inp, targets, ids, decision_step)
        return Decision(assignments=assignments, graph=graph, choice=torch.from_numpy(choice),
                        targets=targets)

    def _choose(self, inp: PlannerInput, targets: list[GlobalTarget], mask: np.ndarray,
                free: np.ndarray) -> np.ndarray:
        """[C] column of each camera's target or NO_TARGET (only free cameras are read)."""
        raise NotImplementedError


def busy_targets(inp: PlannerInput, targets: list[GlobalTarget]) -> np.ndarray:
    """[T] bool: the targets some busy LEA already works on (already taken)."""
    col = {t.id: j for j, t in enumerate(targets)}
    claimed = np.zeros(len(targets), dtype=bool)
    for cam in inp.cameras:
        if cam.lea.busy and cam.lea.target_id in col:
            claimed[col[cam.lea.target_id]] = True
    return claimed


def hungarian_costs(inp: PlannerInput, targets: list[GlobalTarget], mask: np.ndarray,
                    cost: HungarianCost = HungarianCost(),
                    graph: GraphConfig = GraphConfig(), lead: bool = False) -> np.ndarray:
    """[C, T] ``HungarianCost`` of every camera x target, ``cost.infeasible`` where ``mask``
    is False. ``graph`` gives the range scale (max_range, beyond which nothing is feasible)
    and the distance assumed for a position-unknown target (fallback_range), as the GPA's
    graph uses them. ``lead``: each pair is costed where the track's Kalman velocity takes the
    target by the time that camera's slew would reach it, not where it is now: the LEA's own
    lead rule (``ptz_lea_node.tracker``: ``LEAD_ITERATIONS`` fixed-point steps, at most
    ``MAX_LEAD`` s ahead)."""
    C, T = len(inp.cameras), len(targets)
    pos = np.array([t.position for t in targets], dtype=np.float64).reshape(T, 2)
    vel = np.array([t.velocity for t in targets], dtype=np.float64).reshape(T, 2)
    positions, arrive = None, np.zeros((C, T))
    for _ in range(LEAD_ITERATIONS if lead else 1):
        if lead:
            positions = pos[None] + vel[None] * np.minimum(arrive, MAX_LEAD)[..., None]
        need_pan, elevation, ground = geometry(inp, targets, graph.fallback_range, positions)
        slew = slew_seconds(inp, need_pan, elevation)
        arrive = np.nan_to_num(slew)
    zoom_s = cost.zoom_time * zoom_share(inp, ground, cost.metres_per_zoom)
    best = np.array([t.best_confidence for t in targets], dtype=np.float64)
    enhanced = np.array([t.enhanced for t in targets], dtype=np.float64)
    ids = np.array([t.id for t in targets], dtype=np.int64)
    busy_on = np.array([cam.lea.target_id for cam in inp.cameras if cam.lea.busy], dtype=np.int64)
    n_busy = (ids[:, None] == busy_on[None]).sum(1).astype(np.float64)
    total = (slew + zoom_s + cost.range_weight * ground / graph.max_range
             + (cost.confidence_weight * best + cost.enhanced_penalty * enhanced
                + cost.busy_penalty * n_busy)[None])
    return np.where(mask & np.isfinite(total), total, cost.infeasible)


class HungarianPlanner(_TrackedPlanner):
    """Optimal assignment on ``HungarianCost`` (see ``optimal_choice``)."""

    name = 'hungarian'
    lead = False

    def __init__(self, cfg: PlannerConfig = PlannerConfig(), cost: HungarianCost = HungarianCost()):
        super().__init__(cfg)
        self.cost = cost

    def _choose(self, inp, targets, mask, free):
        cost = hungarian_costs(inp, targets, mask, self.cost, self.cfg.graph, lead=self.lead)
        return optimal_choice(cost, mask, free)


class HungarianKfPlanner(HungarianPlanner):
    """The classical scheduler: ``hungarian`` on the tracks' Kalman-predicted positions, each
    pair costed where the target will be when that camera's slew gets there."""

    name = 'hungarian_kf'
    lead = True


class GreedyPlanner(_TrackedPlanner):
    """Nearest target first, cameras in input order (the order decides contested targets)."""

    name = 'greedy'

    def _choose(self, inp, targets, mask, free):
        _, _, dist = geometry(inp, targets, self.cfg.graph.fallback_range)
        claimed = busy_targets(inp, targets)
        choice = np.full(len(inp.cameras), NO_TARGET, dtype=np.int64)
        for c in np.flatnonzero(free):
            if not mask[c].any():
                continue
            pool = mask[c] & ~claimed
            if not pool.any():
                pool = mask[c]                    # everything feasible is taken: double up
            choice[c] = int(np.argmin(np.where(pool, dist[c], np.inf)))
            claimed[choice[c]] = True
        return choice


class RandomPlanner(_TrackedPlanner):
    """A uniformly drawn feasible assignment (module docstring); ``seed`` restarts the draws at
    every ``reset``."""

    name = 'random'

    def __init__(self, cfg: PlannerConfig = PlannerConfig(), seed: int = 0):
        super().__init__(cfg)
        self.seed = seed
        self._rng = np.random.default_rng(seed)

    def reset(self) -> None:
        super().reset()
        self._rng = np.random.default_rng(self.seed)

    def _choose(self, inp, targets, mask, free):
        claimed = busy_targets(inp, targets)
        choice = np.full(len(inp.cameras), NO_TARGET, dtype=np.int64)
        for c in self._rng.permutation(np.flatnonzero(free)):
            pool = np.flatnonzero(mask[c] & ~claimed)
            if pool.size == 0:
                pool = np.flatnonzero(mask[c])
            if pool.size:
                choice[c] = int(self._rng.choice(pool))
                claimed[choice[c]] = True
        return choice


class StaticPlanner(_TrackedPlanner):
    """No control: no camera is ever sent anywhere (the tracker still runs, so the evaluation
    sees the same targets)."""

    name = 'static'

    def _choose(self, inp, targets, mask, free):
        return np.full(len(inp.cameras), NO_TARGET, dtype=np.int64)


def untrained_planner(weights: str | PathLike, seed: int, cfg: PlannerConfig | None = None) -> GpaPlanner:
    """The network of the trained weights file ``weights`` (its architecture and width), freshly
    initialised from ``torch.manual_seed(seed)`` instead of loaded: the same mask and decoding
    as the trained planner, none of its learning."""
    trained = load_planner(weights, cfg)          # checks the file and gives the architecture
    arch = net_arch(trained.net)
    saved = torch.load(weights, map_location='cpu', weights_only=True).get('net', {})
    torch.manual_seed(seed)
    net = make_net(arch, trained.cfg, saved)
    net.eval()
    return GpaPlanner(net, trained.cfg)


def make_planner(name: str, weights: str | PathLike | GpaNet | None = None,
                 cfg: PlannerConfig | None = None):
    """A planner by name: 'gnn' (``weights`` a GPA weights file for ``load_planner``, or a
    GpaNet), 'hungarian', 'hungarian_kf', 'greedy', 'random' or 'static' (no weights). Raises ValueError otherwise; the
    GNN never silently runs with untrained weights."""
    if name == 'gnn':
        if weights is None:
            raise ValueError("make_planner('gnn') needs weights: a gpa.pt path or a GpaNet")
        if isinstance(weights, GpaNet):
            return GpaPlanner(weights, cfg or PlannerConfig())
        return load_planner(weights, cfg)
    classes = {'hungarian': HungarianPlanner, 'hungarian_kf': HungarianKfPlanner,
               'greedy': GreedyPlanner, 'random': RandomPlanner, 'static': StaticPlanner}
    if name not in classes:
        raise ValueError(f'unknown planner {name!r}; choose one of {", ".join(PLANNERS)}')
    if weights is not None:
        raise ValueError(f'planner {name!r} takes no weights')
    return classes[name](cfg or PlannerConfig())
