"""The pair-head planner network (issue 22): GpaNet's message passing, then a score per camera x
target pair from both embeddings and the pair's own features, and a "stay" score per camera.

    h_d, h_t = GpaNet.embed(g)                       (after 2 x RAEdgeConv and EAGCN)
    Q(d, t)  = MLP_pair([h_d || h_t || p_dt])        p_dt = g.pair_x (pairs.PAIR_FEATURES)
    Q(d, -)  = MLP_stay(h_d)                         stay: no task, the camera keeps its view

The inner product of the paper's head (eq. 5) cannot express "this lens cannot reach that far"
or "that slew takes 12 s": both are pair quantities, not a property of either node. The planner
decodes these scores jointly with ``decoding.joint_choice_with_stay``: one assignment of best
total score in which a camera may also stay.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from .graph import GraphConfig, target_features
from .layers import mlp
from .model import GpaNet, GpaNetConfig
from .pairs import PAIR_FEATURES


@dataclass(frozen=True)
class PairNetConfig(GpaNetConfig):
    pair_dim: int = len(PAIR_FEATURES)    # raw pair features (pairs.py)
    pair_hidden: int = 128                # width of the pair and stay MLPs

    @staticmethod
    def for_graph(cfg: GraphConfig, **kw) -> 'PairNetConfig':
        return PairNetConfig(tgt_dim=len(target_features(cfg)), **kw)


class PairNet(GpaNet):
    """``forward`` gives the flat pair scores [P] (infeasible pairs at -inf), ``values`` the
    pair scores and the per-camera stay scores [C_total] from one pass."""

    def __init__(self, cfg: PairNetConfig = PairNetConfig()):
        super().__init__(cfg)
        h, ph = cfg.hidden, cfg.pair_hidden
        self.pair_mlp = mlp([2 * h + cfg.pair_dim, ph, ph, 1])
        self.stay_mlp = mlp([h, ph, 1])

    def values(self, g) -> tuple[torch.Tensor, torch.Tensor]:
        cam, tgt = self.embed(g)
        x = torch.cat([cam[g.pair_cam], tgt[g.pair_tgt], g.pair_x], dim=-1)
        q = self.pair_mlp(x).squeeze(-1).masked_fill(~g.feasible, float('-inf'))
        return q, self.stay_mlp(cam).squeeze(-1)

    def forward(self, g) -> torch.Tensor:
        return self.values(g)[0]
