"""The GPA's Q network (paper section 3.3.4, eq. 5-7) and the joint-action helpers of its DQN
(eq. 11-12), on a ``PlannerGraph`` or a ``Batch`` of them.

Layout of every per-pair tensor: the flat camera x target pairs of ``graph.build_graph``,
row-major per graph and graphs concatenated (``g.pair_cam`` / ``g.pair_tgt`` name the batch-global
camera / target of each entry, ``g.feasible`` its mask). Per-camera tensors follow ``g.cam_node``
order (graph 0's cameras, then graph 1's, ...), per-graph tensors have one entry per graph. A
choice is a target's index within its own graph (a column of that graph's [C_g, T_g] matrix) or
NO_TARGET.

For the DQN (eq. 11-14), with q = net(batch):
    chosen, _ = greedy_choice(q, batch)             # eq. 6 per camera
    q_sa = joint_q(q, stored_choices, batch)        # eq. 11, [B]
    y = r + (1 - done) * gamma * max_joint_q(target_net(next_batch), next_batch)   # eq. 12
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from .graph import CAMERA_FEATURES, EDGE_FEATURES, GraphConfig, target_features
from .layers import EAGCN, RAEdgeConv, mlp

NO_TARGET = -1


@dataclass(frozen=True)
class GpaNetConfig:
    hidden: int = 64                  # node embedding size everywhere
    cam_dim: int = len(CAMERA_FEATURES)                # raw camera features (graph.py)
    tgt_dim: int = len(target_features(GraphConfig()))  # raw target features, default classes
    edge_dim: int = len(EDGE_FEATURES)                 # edge attributes (graph.py)

    @classmethod
    def for_graph(cls, cfg: GraphConfig, **kw) -> 'GpaNetConfig':
        """The input sizes that graphs built with ``cfg`` have (its class list sets tgt_dim)."""
        return cls(tgt_dim=len(target_features(cfg)), **kw)


class GpaNet(nn.Module):
    """Encoders per node type -> 2 x RAEdgeConv -> EAGCN, each stage as
    x <- LayerNorm(x + relu(layer(x))) -> linear camera and target heads. The score of camera d
    and target t is the inner product of their embeddings (eq. 5's s_{d,t}), used as Q^d(s, t).
    ``forward`` returns the flat pair scores [P] with infeasible pairs at -inf."""

    def __init__(self, cfg: GpaNetConfig = GpaNetConfig()):
        super().__init__()
        self.cfg = cfg
        h, e = cfg.hidden, cfg.edge_dim
        self.encode_cam = mlp([cfg.cam_dim, h, h])
        self.encode_tgt = mlp([cfg.tgt_dim, h, h])
        self.conv1 = RAEdgeConv(h, h, e)
        self.conv2 = RAEdgeConv(h, h, e)
        self.gcn = EAGCN(h, h, e)
        # Residual + LayerNorm around every stage: without them the default inits shrink node
        # embeddings ~7x over the stack, the head biases then dominate the inner products and
        # all targets start with nearly the same score.
        self.norms = nn.ModuleList(nn.LayerNorm(h) for _ in range(4))
        # Separate heads: a camera's query and a target's key need not live in the same space.
        self.cam_head = nn.Linear(h, h)
        self.tgt_head = nn.Linear(h, h)

    def embed(self, g) -> tuple[torch.Tensor, torch.Tensor]:
        """(camera embeddings [C_total, H], target embeddings [T_total, H])."""
        x = g.cam_x.new_zeros(g.num_nodes, self.cfg.hidden)
        x = x.index_put((g.cam_node,), self.encode_cam(g.cam_x))
        x = x.index_put((g.tgt_node,), self.encode_tgt(g.tgt_x))
        x = self.norms[0](x)
        for layer, norm in zip((self.conv1, self.conv2, self.gcn), self.norms[1:]):
            x = norm(x + torch.relu(layer(x, g.edge_index, g.edge_attr)))
        return self.cam_head(x[g.cam_node]), self.tgt_head(x[g.tgt_node])

    def forward(self, g) -> torch.Tensor:
        cam, tgt = self.embed(g)
        q = (cam[g.pair_cam] * tgt[g.pair_tgt]).sum(-1)
        return q.masked_fill(~g.feasible, float('-inf'))


def num_graphs(g) -> int:
    return int(g.num_graphs) if hasattr(g, 'num_graphs') else 1


def _row_start(g) -> torch.Tensor:
    """Flat pair index of each camera's first pair [C_total]."""
    return torch.cumsum(g.cam_ntgt, 0) - g.cam_ntgt


def _column(g) -> torch.Tensor:
    """Each pair's target index within its graph [P]."""
    return torch.arange(g.pair_cam.numel()) - _row_start(g)[g.pair_cam]


def _pair_of(chosen: torch.Tensor, g) -> torch.Tensor:
    """Flat pair index of each camera's choice; P (one past the last pair) for NO_TARGET."""
    return torch.where(chosen == NO_TARGET, g.pair_cam.numel(), _row_start(g) + chosen)


def _padded(values: torch.Tensor) -> torch.Tensor:
    """A per-pair tensor with one zero / False appended, where _pair_of sends NO_TARGET."""
    return torch.cat([values, values.new_zeros(1)])


def greedy_choice(q: torch.Tensor, g) -> tuple[torch.Tensor, torch.Tensor]:
    """Eq. 6 per camera: (choice [C_total] long, its Q [C_total]). A camera with no feasible
    target gets NO_TARGET and Q 0. Ties go to the lowest target index."""
    ncam = g.cam_ntgt.numel()
    qm = q.detach().masked_fill(~g.feasible, float('-inf'))
    best = torch.full((ncam,), float('-inf')).scatter_reduce(0, g.pair_cam, qm, 'amax')
    has = torch.zeros(ncam).index_add(0, g.pair_cam, g.feasible.float()) > 0
    at_best = g.feasible & (qm == best[g.pair_cam])
    big = torch.iinfo(torch.long).max
    col = torch.where(at_best, _column(g), torch.full_like(g.pair_cam, big))
    chosen = torch.full((ncam,), big).scatter_reduce(0, g.pair_cam, col, 'amin')
    chosen = torch.where(has, chosen, torch.full_like(chosen, NO_TARGET))
    return chosen, _padded(q)[_pair_of(chosen, g)]


def joint_q(q: torch.Tensor, chosen: torch.Tensor, g) -> torch.Tensor:
    """Eq. 11: per graph [B], the mean over its cameras of Q^d(s, a_d). Cameras whose choice is
    NO_TARGET are left out of the mean (set a busy camera's choice to NO_TARGET to leave it out);
    a graph with no choosing camera gets 0. Differentiable in q."""
    ncam = g.cam_ntgt.numel()
    if chosen.shape != (ncam,):
        raise ValueError(f'joint_q: chosen must have shape ({ncam},), got {tuple(chosen.shape)}')
    active = chosen != NO_TARGET
    if bool(((chosen < NO_TARGET) | (chosen >= g.cam_ntgt)).any()):
        raise ValueError('joint_q: a choice is outside its graph\'s targets')
    idx = _pair_of(chosen, g)
    if bool((active & ~_padded(g.feasible)[idx]).any()):
        raise ValueError('joint_q: a choice is infeasible for its camera')
    return _graph_mean(_padded(q)[idx], active, g)


def max_joint_q(q: torch.Tensor, g) -> torch.Tensor:
    """Eq. 12's max_a' Q(s', a') per graph [B]: every camera takes its best feasible target (the
    joint maximum, since eq. 11 is a mean of per-camera terms)."""
    chosen, _ = greedy_choice(q, g)
    return joint_q(q, chosen, g)


def _graph_mean(per_cam: torch.Tensor, active: torch.Tensor, g) -> torch.Tensor:
    b = num_graphs(g)
    total = per_cam.new_zeros(b).index_add(0, g.cam_graph, per_cam)
    count = per_cam.new_zeros(b).index_add(0, g.cam_graph, active.to(per_cam.dtype))
    return total / count.clamp_min(1.0)


def probabilities(q: torch.Tensor, g) -> torch.Tensor:
    """Eq. 5 per camera over its feasible targets [P]: 0 where infeasible; a camera with no
    feasible target has an all-zero row."""
    ncam = g.cam_ntgt.numel()
    qm = q.masked_fill(~g.feasible, float('-inf'))
    best = torch.full((ncam,), float('-inf')).scatter_reduce(0, g.pair_cam, qm.detach(), 'amax')
    best = torch.where(torch.isfinite(best), best, torch.zeros_like(best))
    e = torch.where(g.feasible, torch.exp(qm - best[g.pair_cam]), torch.zeros_like(qm))
    total = q.new_zeros(ncam).index_add(0, g.pair_cam, e)
    return e / total[g.pair_cam].clamp_min(torch.finfo(q.dtype).tiny)


def q_matrices(values: torch.Tensor, g) -> list[torch.Tensor]:
    """Any per-pair tensor (Q, probabilities, the mask) as one [C_g, T_g] matrix per graph."""
    cams, tgts = g.num_cams.tolist(), g.num_tgts.tolist()
    parts = torch.split(values, [c * t for c, t in zip(cams, tgts)])
    return [p.view(c, t) for p, c, t in zip(parts, cams, tgts)]
