"""The pair-head planner network (issue 22): GpaNet's message passing, then a score per camera x
target pair from both embeddings and the pair's own features, and a "stay" score per camera.

    h_d, h_t = GpaNet.embed(g)                       (after 2 x RAEdgeConv and EAGCN)
    Q(d, t)  = MLP_pair([h_d || h_t || p_dt])        p_dt = g.pair_x (pairs.PAIR_FEATURES)
    Q(d, -)  = MLP_stay(h_d)                         stay: no task, the camera keeps its view

The inner product of the paper's head (eq. 5) cannot express "this lens cannot reach that far"
or "that slew takes 12 s": both are pair quantities, not a property of either node. The planner
decodes these scores jointly with ``decoding.joint_choice_with_stay``: one assignment of best
total score in which a camera may also stay.

With ``prior`` the scores are a residual on the Hungarian baseline's cost ("learn the weights,
keep the solver"):

    Q(d, t) = -w . p_dt / T + MLP_pair(...)          w: PRIOR_WEIGHTS, T: prior_temperature
    Q(d, -) = -STAY_COST / T + MLP_stay(h_d)

w . p_dt is ``pairs.HungarianCost`` in seconds for a free camera (a test keeps
them equal), and both MLPs' last layers start at zero, so an untrained network decides as the
Hungarian baseline does and learning only has to find where to differ from it.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from .graph import GraphConfig
from .layers import mlp
from .model import GpaNet, GpaNetConfig
from .pairs import PAIR_FEATURES, SLEW_SCALE, HungarianCost

# HungarianCost's default weights in the units of the pair features (GraphConfig's default
# count_scale for "others"): seconds of slew and zoom, range, confidence, done, busy LEAs.
_COST = HungarianCost()
PRIOR_WEIGHTS = {'slew_s': SLEW_SCALE, 'zoom_s': _COST.zoom_time, 'range': _COST.range_weight,
                 'best_confidence': _COST.confidence_weight, 'enhanced': _COST.enhanced_penalty,
                 'others': _COST.busy_penalty * GraphConfig().count_scale}
# s: staying costs more than any target not yet done (their costs stay below ~50 s) and about
# what a done one costs, so the prior stays only where there is nothing left to enhance.
STAY_COST = 70.0


@dataclass(frozen=True)
class PairNetConfig(GpaNetConfig):
    pair_dim: int = len(PAIR_FEATURES)    # raw pair features (pairs.py)
    pair_hidden: int = 128                # width of the pair and stay MLPs
    prior: bool = False                   # scores are a residual on the Hungarian cost
    prior_temperature: float = 2.0        # s of Hungarian cost per unit of score


class PairNet(GpaNet):
    """``forward`` gives the flat pair scores [P] (infeasible pairs at -inf), ``values`` the
    pair scores and the per-camera stay scores [C_total] from one pass."""

    def __init__(self, cfg: PairNetConfig = PairNetConfig()):
        super().__init__(cfg)
        h, ph = cfg.hidden, cfg.pair_hidden
        self.pair_mlp = mlp([2 * h + cfg.pair_dim, ph, ph, 1])
        self.stay_mlp = mlp([h, ph, 1])
        if cfg.prior:
            w = torch.zeros(cfg.pair_dim)
            for name, v in PRIOR_WEIGHTS.items():
                w[PAIR_FEATURES.index(name)] = v
            self.register_buffer('prior_w', w / cfg.prior_temperature)
            for head in (self.pair_mlp, self.stay_mlp):
                torch.nn.init.zeros_(head[-1].weight)
                torch.nn.init.zeros_(head[-1].bias)

    def values(self, g) -> tuple[torch.Tensor, torch.Tensor]:
        cam, tgt = self.embed(g)
        # The first layer on [h_d || h_t || p] is W_d h_d + W_t h_t + W_p p + b: the embedding
        # parts are computed once per camera and per target, not once per pair (C x T of them).
        # Infeasible pairs are never chosen: only the feasible ones are scored.
        first, h = self.pair_mlp[0], self.cfg.hidden
        w_cam, w_tgt, w_pair = first.weight.split([h, h, self.cfg.pair_dim], dim=1)
        idx = g.feasible.nonzero().squeeze(-1)
        z = ((cam @ w_cam.T)[g.pair_cam[idx]] + (tgt @ w_tgt.T)[g.pair_tgt[idx]]
             + F.linear(g.pair_x[idx], w_pair, first.bias))
        score = self.pair_mlp[1:](z).squeeze(-1)
        stay = self.stay_mlp(cam).squeeze(-1)
        if self.cfg.prior:
            score = score - g.pair_x[idx] @ self.prior_w
            stay = stay - STAY_COST / self.cfg.prior_temperature
        q = cam.new_full(g.feasible.shape, float('-inf'))
        return q.index_put((idx,), score), stay

    def forward(self, g) -> torch.Tensor:
        return self.values(g)[0]
