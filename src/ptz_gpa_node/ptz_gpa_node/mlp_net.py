r"""The paper's table 3 ablation: the GPA's Q network without the graph (section 4.5.1).

"The MLP model directly flattens all observed states into a vector for input. In the output
part, the MLP network is required to accomplish the same task as the GNN: selecting a target
from the global target pool for each camera." Everything else (the joint state's contents, the
choice mask, the DQN loss and the training) is the GNN's, so ``MlpNet`` reads the same
``PlannerGraph`` and returns Q in the same flat pair layout (``model.py``), and ``train_gpa
--arch mlp`` trains it with the same loop.

Input, per graph, zero-padded to fixed slots (cameras in input order, targets in the tracker's
order; a slot's presence flag tells padding from a real zero):

.. math::
    v = [\,\mathrm{cam\_x}_{1..C_{max}},\ p^{cam}_{1..C_{max}},\
          \mathrm{tgt\_x}_{1..T_{max}},\ p^{tgt}_{1..T_{max}},\
          e_{c,t},\ f_{c,t}\ \ (c \le C_{max}, t \le T_{max})\,]

with :math:`e_{c,t}` the camera-target edge's geometric attributes (weight, dist, rel_bearing,
rel_elevation, in_fov, sighted: the same numbers the GNN's CAM_TARGET edges carry, so the MLP
is not denied information, only structure) and :math:`f_{c,t}` the choice mask. Output:
:math:`Q = \mathrm{MLP}(v) \in \mathbb{R}^{C_{max} \times T_{max}}`, gathered into the flat pair
layout; infeasible pairs, and pairs beyond the slots, are :math:`-\infty`. A fixed-size
network cannot take more cameras than ``max_cameras`` (``ValueError``); targets beyond
``max_targets`` are left unchosen (the tracker rarely holds more than twice the scene's).
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from .graph import CAM_TARGET, CAMERA_FEATURES, EDGE_FEATURES, GraphConfig, target_features
from .layers import mlp

PAIR_FEATURES = ('weight', 'dist', 'rel_bearing', 'rel_elevation', 'in_fov', 'sighted')
_PAIR_COLS = [EDGE_FEATURES.index(n) for n in PAIR_FEATURES]


@dataclass(frozen=True)
class MlpNetConfig:
    max_cameras: int = 3              # camera slots (the base and complex suites have 3)
    max_targets: int = 8              # target slots: the tracker's first 8 global targets
    hidden: int = 256                 # width of the two hidden layers
    cam_dim: int = len(CAMERA_FEATURES)
    tgt_dim: int = len(target_features(GraphConfig()))
    pair_dim: int = len(PAIR_FEATURES)

    @staticmethod
    def for_graph(cfg: GraphConfig, **kw) -> 'MlpNetConfig':
        return MlpNetConfig(tgt_dim=len(target_features(cfg)), **kw)

    @property
    def input_size(self) -> int:
        c, t = self.max_cameras, self.max_targets
        return c * (self.cam_dim + 1) + t * (self.tgt_dim + 1) + c * t * (self.pair_dim + 1)


class MlpNet(nn.Module):
    """Flattened joint state -> 3-layer MLP -> Q per (camera slot, target slot) (module docstring)."""

    def __init__(self, cfg: MlpNetConfig = MlpNetConfig()):
        super().__init__()
        self.cfg = cfg
        self.body = mlp([cfg.input_size, cfg.hidden, cfg.hidden, cfg.max_cameras * cfg.max_targets])

    def _slots(self, g):
        """Per camera / target / pair: (graph index, local slot) and whether it fits the slots."""
        cams, tgts = g.num_cams.view(-1), g.num_tgts.view(-1)
        if int(cams.max()) > self.cfg.max_cameras:
            raise ValueError(f'MlpNet: a graph has {int(cams.max())} cameras; this network has '
                             f'{self.cfg.max_cameras} slots (the MLP ablation is fixed-size)')
        cam_local = torch.arange(g.cam_graph.numel()) - (torch.cumsum(cams, 0) - cams)[g.cam_graph]
        tgt_local = torch.arange(g.tgt_graph.numel()) - (torch.cumsum(tgts, 0) - tgts)[g.tgt_graph]
        return cam_local, tgt_local

    def flatten(self, g) -> torch.Tensor:
        """[B, input_size] of a PlannerGraph or a batch of them."""
        cfg = self.cfg
        C, T = cfg.max_cameras, cfg.max_targets
        b = g.num_cams.numel()
        cam_local, tgt_local = self._slots(g)
        cam = g.cam_x.new_zeros(b, C, cfg.cam_dim + 1)
        cam[g.cam_graph, cam_local] = torch.cat([g.cam_x, g.cam_x.new_ones(len(cam_local), 1)], 1)
        tgt = g.cam_x.new_zeros(b, T, cfg.tgt_dim + 1)
        keep = tgt_local < T
        tgt[g.tgt_graph[keep], tgt_local[keep]] = torch.cat(
            [g.tgt_x, g.tgt_x.new_ones(len(tgt_local), 1)], 1)[keep]
        pair = g.cam_x.new_zeros(b, C, T, cfg.pair_dim + 1)
        # Camera -> target edges: map their nodes back to (camera, target) indices.
        node_cam = torch.full((g.num_nodes,), -1, dtype=torch.long)
        node_cam[g.cam_node] = torch.arange(g.cam_node.numel())
        node_tgt = torch.full((g.num_nodes,), -1, dtype=torch.long)
        node_tgt[g.tgt_node] = torch.arange(g.tgt_node.numel())
        src, dst = g.edge_index
        e = (g.edge_type == CAM_TARGET) & (node_cam[src] >= 0)
        ec, et = node_cam[src[e]], node_tgt[dst[e]]
        ok = tgt_local[et] < T
        ec, et = ec[ok], et[ok]
        pair[g.cam_graph[ec], cam_local[ec], tgt_local[et], :-1] = g.edge_attr[e][ok][:, _PAIR_COLS]
        pc, pt = g.pair_cam, g.pair_tgt
        okp = tgt_local[pt] < T
        pair[g.cam_graph[pc[okp]], cam_local[pc[okp]], tgt_local[pt[okp]], -1] = g.feasible[okp].to(pair.dtype)
        return torch.cat([cam.flatten(1), tgt.flatten(1), pair.flatten(1)], 1)

    def restrict(self, g):
        """``g`` with the pairs beyond the target slots made infeasible, so that the planner's
        choice, the stored transitions and the DQN targets all use the mask the network has
        (``GpaPlanner.observe`` applies it to every graph)."""
        _, tgt_local = self._slots(g)
        g.feasible = g.feasible & (tgt_local[g.pair_tgt] < self.cfg.max_targets)
        return g

    def forward(self, g) -> torch.Tensor:
        """Flat pair scores [P] (``model.py``'s layout), -inf where infeasible or beyond the slots."""
        cfg = self.cfg
        out = self.body(self.flatten(g)).view(-1, cfg.max_cameras, cfg.max_targets)
        cam_local, tgt_local = self._slots(g)
        pc, pt = g.pair_cam, g.pair_tgt
        fits = tgt_local[pt] < cfg.max_targets
        q = out[g.cam_graph[pc], cam_local[pc], tgt_local[pt].clamp_max(cfg.max_targets - 1)]
        return q.masked_fill(~(g.feasible & fits), float('-inf'))
