"""The trained LEA with a continuous duration: P-DQN over the paper's hybrid action.

The paper's LEA (its reference [31]) chooses (action type, duration) with a parameterised-action
DQN (P-DQN, Xiong et al. 2018) instead of a duration grid:

- the **actor** x(s) gives every type k its duration x_k(s) in [d_min, d_max];
- the **Q-network** Q(s, x_1..x_K) values every type given all those durations;
- the action is (k*, x_k*(s)) with k* = argmax_k Q(s, x(s))_k.

**MP-DQN** (Bester et al. 2019, "Multi-Pass Deep Q-Networks"): fed all K parameters at once,
Q(s, u)_k also depends on the other types' u_j, so the actor's gradient for u_j is pushed
around by the values of types that will not be taken. The multi-pass Q-network runs K passes,
pass k seeing only its own parameter (u masked by the one-hot e_k), and keeps output k of pass k:

    Q_mp(s, u)_k = Q(s, u * e_k)_k

(``ParamQNetwork(multipass=True)``; the weights file says which, ``multipass``).

Durations are produced on a log scale (``action.DurationScale``), d = d_min (d_max / d_min)^((u + 1)
/ 2) with u in [-1, 1] (tanh): the grid's 0.2, 0.5, 1, 2 s are about evenly spaced in u, so short
taps are as easy to express as long moves. The networks exchange u, never seconds.
Weights files: ``weights``, kind 'pdqn'.
"""
from __future__ import annotations

import numpy as np
import torch
from ptz_common.head import HeadState
from torch import nn

from .action import (NUM_TYPES, TYPE_SETS, ActionConfig, ActionSpace, ActionType, DurationScale,
                     LeaAction)
from .policy import Policy
from .state import NETWORK_INPUT_DIM, LeaState, input_dim
from .weights import DEFAULT_WEIGHTS, WeightsError, read_weights, save


def _mlp(n_in: int, hidden: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                         nn.Linear(hidden, n_out))


class ParamActor(nn.Module):
    """x(s): one duration parameter u_k in [-1, 1] per action type."""

    def __init__(self, n_inputs: int = NETWORK_INPUT_DIM, n_types: int = NUM_TYPES, hidden: int = 128):
        super().__init__()
        self.net = _mlp(n_inputs, hidden, n_types)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(x))


class ParamQNetwork(nn.Module):
    """Q(s, u_1..u_K): the value of each type given every type's duration parameter; with
    ``multipass`` MP-DQN's K passes, each seeing only its own type's parameter."""

    def __init__(self, n_inputs: int = NETWORK_INPUT_DIM, n_types: int = NUM_TYPES, hidden: int = 128,
                 multipass: bool = False):
        super().__init__()
        self.n_types, self.multipass = n_types, multipass
        self.net = _mlp(n_inputs + n_types, hidden, n_types)
        self.register_buffer('eye', torch.eye(n_types), persistent=False)

    def forward(self, x: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        if not self.multipass:
            return self.net(torch.cat([x, u], dim=-1))
        b, k = u.shape
        xs = x[:, None, :].expand(b, k, x.shape[-1])
        us = u[:, None, :] * self.eye[None]                  # pass j: only u_j
        out = self.net(torch.cat([xs, us], dim=-1))          # (B, K passes, K outputs)
        return out.diagonal(dim1=1, dim2=2)


def save_pdqn_weights(path, actor: ParamActor, q: ParamQNetwork, scale: DurationScale,
                      action_cfg: ActionConfig, hidden: int, meta: dict, inputs: str = 'v1') -> None:
    save(path, {'kind': 'pdqn', 'state_dict': q.state_dict(), 'actor_state_dict': actor.state_dict(),
                'duration_range': [scale.d_min, scale.d_max], 'n_types': q.n_types,
                'multipass': q.multipass, 'inputs': inputs,
                'reference_hfov': action_cfg.reference_hfov, 'hidden': hidden, 'meta': meta})


def load_pdqn_weights(path) -> tuple[ParamActor, ParamQNetwork, DurationScale, dict]:
    blob = read_weights(path, 'pdqn')
    hidden, k = int(blob['hidden']), int(blob['n_types'])
    if k not in TYPE_SETS.values():
        raise WeightsError(f'{path} has {k} action types, the LEA {tuple(TYPE_SETS.values())}')
    dim = input_dim(blob['inputs'])
    actor = ParamActor(dim, k, hidden)
    q = ParamQNetwork(dim, k, hidden, multipass=bool(blob.get('multipass', False)))
    try:
        actor.load_state_dict(blob['actor_state_dict'])
        q.load_state_dict(blob['state_dict'])
    except (KeyError, RuntimeError) as exc:
        raise WeightsError(f'{path} is not a complete P-DQN file: {str(exc)[:200]}') from None
    actor.eval()
    q.eval()
    return actor, q, DurationScale(*blob['duration_range']), blob


class PDQNPolicy(Policy):
    """Greedy: the type with the best Q at the actor's durations, with its own duration."""
    name = 'trained'

    def __init__(self, actor: ParamActor, q: ParamQNetwork, scale: DurationScale,
                 space: ActionSpace | None = None, inputs: str = 'v1'):
        self.actor, self.q, self.scale, self.inputs = actor, q, scale, inputs
        self.max_duration = scale.d_max     # normalises d_{t-1} in the state, as in training
        self.space = space

    @staticmethod
    def from_file(path=DEFAULT_WEIGHTS, space: ActionSpace | None = None) -> 'PDQNPolicy':
        actor, q, scale, blob = load_pdqn_weights(path)
        if space is not None and (abs(space.durations[0] - scale.d_min) > 1e-9
                                  or abs(space.durations[-1] - scale.d_max) > 1e-9):
            raise WeightsError(f'{path} chooses durations in [{scale.d_min}, {scale.d_max}] s, the '
                               f'LEA is configured with durations {space.durations} (first and '
                               f'last must be that range)')
        return PDQNPolicy(actor, q, scale, space, blob['inputs'])

    def decide(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(types (B,), u (B, K), Q (B, K)) for a batch of network inputs."""
        with torch.no_grad():
            xt = torch.as_tensor(x, dtype=torch.float32)
            u = self.actor(xt)
            qv = self.q(xt, u)
        return qv.argmax(1).numpy(), u.numpy(), qv.numpy()

    def act(self, state: LeaState, head: HeadState | None = None) -> LeaAction:
        k, u, _ = self.decide(state.network_input(self.max_duration, self.inputs)[None])
        t = int(k[0])
        return LeaAction(ActionType(t) if t < NUM_TYPES else t, float(self.scale.seconds(u[0, t])))
