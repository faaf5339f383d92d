"""The Global Planner Agent, ROS-free: tracker -> graph joint state -> GNN Q -> assignments.

One ``observe`` per PlannerInput (the tracker must see each input once, in order), then
``decide`` on the graph it returned. The DQN trainer, the evaluation and gpa_node all drive
this one class, so the planner that is trained is the planner that runs.

A camera whose LEA is busy on a planner task keeps it (paper figure 4): its entry is repeated
locked by ``make_assignments`` and its choice is recorded as NO_TARGET, which leaves it out of
the joint Q (eq. 11) - the planner did not choose it. Exploration (training only) is
epsilon-greedy per choosing camera over its feasible targets.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ptz_common.assignment import AssignmentSet

from .assignments import locked as locked_cameras, make_assignments
from .decoding import joint_choice, joint_choice_with_stay
from .graph import GraphConfig, PlannerGraph, build_graph
from .mlp_net import MlpNet, MlpNetConfig
from .model import NO_TARGET, GpaNet, GpaNetConfig, greedy_choice, probabilities, q_matrices
from .observation import GlobalTarget, PlannerInput
from .pair_net import PairNet, PairNetConfig
from .tracks import GlobalTracker, TrackerConfig


# The shipped weights: train_gpa seed 3, the best of the three seeds on greedy validation VERA
# (scripts/gpa_train.sh --seed 3 --ship reproduces them).
SHIPPED_WEIGHTS = Path(__file__).resolve().parent / 'weights' / 'gpa.pt'


DECODINGS = ('per_camera', 'joint')


@dataclass(frozen=True)
class PlannerConfig:
    graph: GraphConfig = field(default_factory=GraphConfig)        # joint-state layout
    tracker: TrackerConfig = field(default_factory=TrackerConfig)  # detection fusion
    hidden: int = 64                                               # GNN embedding size
    decode: str = 'per_camera'   # the learned planner's choice: 'per_camera' (the paper's eq. 6,
                                 # each free camera its argmax) or 'joint' (one assignment of best
                                 # total Q over the free cameras, ``decoding.joint_choice``)

    def __post_init__(self):
        if self.decode not in DECODINGS:
            raise ValueError(f'planner decode {self.decode!r} is not one of {DECODINGS}')

    def net_config(self) -> GpaNetConfig:
        return GpaNetConfig.for_graph(self.graph, hidden=self.hidden)


@dataclass
class Decision:
    """One planner decision and what the DQN stores of it."""
    assignments: AssignmentSet
    graph: PlannerGraph
    choice: torch.Tensor          # [C] column of the chosen target per camera, NO_TARGET if none/locked
    targets: list[GlobalTarget]
    explored: bool = False        # some camera's choice was random


class TrackedPlanner:
    """What every planner observes (the GPA and the baselines alike): the tracker's global
    targets and the joint-state graph with its choice mask, so all choose among the same pairs."""

    def __init__(self, cfg: PlannerConfig = PlannerConfig()):
        self.cfg = cfg
        self.tracker = GlobalTracker(cfg.tracker)
        self._targets: list[GlobalTarget] = []
        self._inp: PlannerInput | None = None

    def reset(self) -> None:
        """A new episode: the tracker forgets every target."""
        self.tracker.reset()
        self._targets, self._inp = [], None

    def forget_targets(self) -> int:
        """The scene was cleared while running: every target forgotten, ids counting on
        (``GlobalTracker.forget``). How many tracks there were."""
        n = len(self.tracker.track_ids())
        self.tracker.forget()
        self._targets, self._inp = [], None
        return n

    def observe(self, inp: PlannerInput) -> PlannerGraph:
        """Fuse this input's detections into the tracks and build the joint-state graph."""
        self._targets = self.tracker.update(inp)
        self._inp = inp
        return build_graph(inp, self._targets, self.cfg.graph)


class GpaPlanner(TrackedPlanner):
    """The learned planner: ``net`` is the GNN (``GpaNet``), the table 3 ablation (``MlpNet``)
    or the pair-head network (``PairNet``, decoded jointly with a stay choice per camera)."""

    def __init__(self, net=None, cfg: PlannerConfig = PlannerConfig()):
        super().__init__(cfg)
        self.net = net if net is not None else GpaNet(cfg.net_config())

    def observe(self, inp: PlannerInput) -> PlannerGraph:
        graph = super().observe(inp)
        restrict = getattr(self.net, 'restrict', None)   # a fixed-size net's own mask
        return restrict(graph) if restrict is not None else graph

    def decide(self, graph: PlannerGraph, decision_step: int, epsilon: float = 0.0,
               rng: np.random.Generator | None = None) -> Decision:
        """Assign every camera on the graph of the last ``observe``: greedy on Q per camera
        (eq. 6) or jointly (``cfg.decode``), or a random feasible target with probability
        ``epsilon`` per camera."""
        inp, targets = self._inp, self._targets
        if inp is None:
            raise RuntimeError('GpaPlanner.decide: observe() a planner input first')
        mask = graph.mask_matrix().numpy()
        locked = np.array(locked_cameras(inp), dtype=bool)
        with torch.no_grad():
            if isinstance(self.net, PairNet):     # pair scores and stay, always decoded jointly
                q, stay = self.net.values(graph)
                choice = torch.as_tensor(joint_choice_with_stay(
                    q_matrices(q, graph)[0].numpy(), stay.numpy(), mask, ~locked))
            elif self.cfg.decode == 'joint' and len(targets):
                q = self.net(graph)
                choice = torch.as_tensor(joint_choice(q_matrices(q, graph)[0].numpy(), mask, ~locked))
            else:
                q = self.net(graph)
                choice = greedy_choice(q, graph)[0].clone()
            probs = q_matrices(probabilities(q, graph), graph)[0].numpy()
        explored = False
        for c, cam in enumerate(inp.cameras):
            if locked[c]:
                choice[c] = NO_TARGET             # locked: not the planner's choice
                continue
            if epsilon > 0 and rng is not None and rng.random() < epsilon:
                feasible = np.flatnonzero(mask[c])
                if len(feasible):
                    choice[c] = int(rng.choice(feasible))
                    explored = True
        ids = {cam.camera_id: (targets[int(k)].id if k != NO_TARGET else NO_TARGET)
               for cam, k in zip(inp.cameras, choice.tolist())}
        assignments = make_assignments(inp, targets, ids, decision_step,
                                       probabilities=probs if len(targets) else None)
        return Decision(assignments=assignments, graph=graph, choice=choice, targets=targets,
                        explored=explored)


def save_planner(path, planner: GpaPlanner, meta: dict | None = None) -> None:
    """Weights plus the configuration needed to rebuild the net (and what produced them)."""
    arch = net_arch(planner.net)
    torch.save({'state_dict': planner.net.state_dict(), 'hidden': planner.cfg.hidden,
                'arch': arch, 'net': vars(planner.net.cfg), 'meta': meta or {}}, path)


ARCHS = ('gnn', 'mlp', 'pair')


def net_arch(net) -> str:
    """The architecture name of a planner network (the weights file's 'arch')."""
    return 'mlp' if isinstance(net, MlpNet) else 'pair' if isinstance(net, PairNet) else 'gnn'


def make_net(arch: str, cfg: PlannerConfig, saved: dict | None = None):
    """A fresh Q network of architecture ``arch`` (one of ARCHS) for graphs of ``cfg``;
    ``saved`` (a weights file's 'net' entry) gives the MLP's slot sizes and the pair head's
    width."""
    if arch == 'gnn':
        return GpaNet(cfg.net_config())
    if arch == 'pair':
        saved = saved or {}
        kw = {k: t(saved[k]) for k, t in (('pair_hidden', int), ('prior', bool),
                                           ('prior_temperature', float)) if k in saved}
        return PairNet(PairNetConfig.for_graph(cfg.graph, hidden=cfg.hidden, **kw))
    if arch == 'mlp':
        saved = saved or {}
        kw = {k: int(saved[k]) for k in ('max_cameras', 'max_targets', 'hidden') if k in saved}
        return MlpNet(MlpNetConfig.for_graph(cfg.graph, **kw))
    raise ValueError(f'unknown network architecture {arch!r}; choose one of {", ".join(ARCHS)}')


def load_planner(path=SHIPPED_WEIGHTS, cfg: PlannerConfig | None = None) -> GpaPlanner:
    """A planner with the weights at ``path``; raises ValueError naming what does not fit."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f'GPA weights file {str(path)!r} does not exist')
    try:
        blob = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as exc:  # a truncated or foreign file: say which, not a pickle traceback
        raise ValueError(f'cannot read GPA weights {str(path)!r}: {str(exc).strip()[:200]}') from None
    if not isinstance(blob, dict) or 'state_dict' not in blob:
        raise ValueError(f'{path}: not a GPA weights file (no state_dict)')
    cfg = cfg or PlannerConfig(hidden=int(blob.get('hidden', 64)))
    saved = blob.get('net', {})
    arch = blob.get('arch', 'gnn')
    if arch not in ARCHS:
        raise ValueError(f'{path}: unknown network architecture {arch!r}')
    net = make_net(arch, cfg, saved)
    for key in ('hidden', 'cam_dim', 'tgt_dim', 'edge_dim', 'pair_dim'):
        if key in saved and hasattr(net.cfg, key) and saved[key] != getattr(net.cfg, key):
            raise ValueError(f'{path}: {key} {saved[key]} does not match this build\'s {getattr(net.cfg, key)}')
    try:
        net.load_state_dict(blob['state_dict'])
    except RuntimeError as exc:
        raise ValueError(f'{path}: weights do not fit the network: {str(exc).splitlines()[0]}') from None
    net.eval()
    return GpaPlanner(net, cfg)
