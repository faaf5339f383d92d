"""The trained LEA: a Q-network over (type x duration) actions and the policy that uses it.

Weights files (``weights``, kind 'dqn') hold the ``state_dict`` with the action grid and the
network shape it was trained for, so a file that does not fit the running configuration is
refused with a message instead of driving the head with a mismatched action table.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import torch
from ptz_common.head import HeadState
from torch import nn

from .action import ActionConfig, ActionSpace, LeaAction
from .policy import Policy
from .state import LeaState, input_dim
from .weights import DEFAULT_WEIGHTS, WEIGHTS_DIR, WeightsError, read_weights, save

__all__ = ['QNetwork', 'QPolicy', 'MenuPolicy', 'save_weights', 'save_menu_weights', 'load_weights', 'WeightsError',
           'DEFAULT_WEIGHTS', 'WEIGHTS_DIR']


class QNetwork(nn.Module):
    """Dueling MLP: Q(s, a) = V(s) + A(s, a) - mean_a A(s, a)."""

    def __init__(self, n_inputs: int, n_actions: int, hidden: int = 128):
        super().__init__()
        self.body = nn.Sequential(nn.Linear(n_inputs, hidden), nn.ReLU(),
                                  nn.Linear(hidden, hidden), nn.ReLU())
        self.value = nn.Linear(hidden, 1)
        self.advantage = nn.Linear(hidden, n_actions)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.body(x)
        a = self.advantage(h)
        return self.value(h) + a - a.mean(-1, keepdim=True)


def save_weights(path, net: QNetwork, action_cfg: ActionConfig, hidden: int, meta: dict,
                 inputs: str = 'v1') -> None:
    save(path, {'kind': 'dqn', 'state_dict': net.state_dict(), 'durations': list(action_cfg.durations),
                'reference_hfov': action_cfg.reference_hfov, 'types': action_cfg.types,
                'inputs': inputs, 'hidden': hidden, 'meta': meta})


def load_weights(path, kind: str = 'dqn') -> tuple[QNetwork, dict]:
    """The Q-network of a 'dqn' or 'menu' file (the same dueling MLP) and the file's dict."""
    blob = read_weights(path, kind)
    n_actions = blob['state_dict']['advantage.weight'].shape[0]
    net = QNetwork(input_dim(blob['inputs']), n_actions, int(blob['hidden']))
    net.load_state_dict(blob['state_dict'])
    net.eval()
    return net, blob


def _action_config(path, blob: dict, space: ActionSpace | None) -> ActionConfig:
    """The action set a file was trained with, on the LEA's configured space (``space``), whose
    durations must be the file's."""
    cfg = ActionConfig(durations=tuple(blob['durations']), reference_hfov=blob['reference_hfov'],
                       types=blob['types'])
    if space is not None and tuple(space.durations) != tuple(cfg.durations):
        raise WeightsError(f'{path} was trained with durations {cfg.durations}, the LEA is '
                           f'configured with {space.durations}')
    return cfg if space is None else dataclasses.replace(space.cfg, types=blob['types'])


class QPolicy(Policy):
    """Greedy in the learned Q-values."""
    name = 'trained'

    def __init__(self, net: QNetwork, space: ActionSpace, inputs: str = 'v1'):
        if net.advantage.out_features != space.n:
            raise WeightsError(f'Q-network has {net.advantage.out_features} actions, the action '
                               f'space {space.n}')
        self.net, self.space, self.inputs = net, space, inputs

    @staticmethod
    def from_file(path=DEFAULT_WEIGHTS, space: ActionSpace | None = None) -> 'QPolicy':
        """The policy of a weights file; ``space``: the LEA's configured actions, whose
        durations the file must have been trained with (its type set comes from the file)."""
        net, blob = load_weights(path)
        return QPolicy(net, ActionSpace(_action_config(path, blob, space)), blob['inputs'])

    def q_values(self, x: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.net(torch.as_tensor(x, dtype=torch.float32)).numpy()

    def act(self, state: LeaState, head: HeadState | None = None) -> LeaAction:
        x = state.network_input(self.space.durations[-1], self.inputs)
        return self.space.action(int(np.argmax(self.q_values(x[None])[0])))


def save_menu_weights(path, net: QNetwork, action_cfg: ActionConfig, names, hidden: int,
                      meta: dict, inputs: str = 'v2') -> None:
    """A rule-menu selector: ``net`` has one output per entry of ``names`` (``rule_menu.MENU``)."""
    save(path, {'kind': 'menu', 'state_dict': net.state_dict(), 'durations': list(action_cfg.durations),
                'reference_hfov': action_cfg.reference_hfov, 'types': 'compound',
                'menu': list(names), 'inputs': inputs, 'hidden': hidden, 'meta': meta})


class MenuPolicy(Policy):
    """Greedy in the learned Q-values over the rule menu's entries: each decision the entry
    with the highest value computes the action (``rule_menu``)."""
    name = 'trained'

    def __init__(self, net: QNetwork, menu, inputs: str = 'v2'):
        if net.advantage.out_features != len(menu):
            raise WeightsError(f'Q-network has {net.advantage.out_features} outputs, the rule '
                               f'menu {len(menu)} entries')
        self.net, self.menu, self.inputs = net, menu, inputs
        self.space = menu.space
        self.last_entry = -1          # the entry chosen last (for logs and tests)

    @staticmethod
    def from_file(path, space: ActionSpace | None = None, zoom_time: float | None = None) -> 'MenuPolicy':
        from ptz_common import defaults as D

        from .rule_menu import RuleMenu
        net, blob = load_weights(path, 'menu')
        cfg = _action_config(path, blob, space)
        try:
            menu = RuleMenu(ActionSpace(cfg), D.ZOOM_TIME if zoom_time is None else zoom_time,
                            tuple(blob['menu']))
        except ValueError as exc:
            raise WeightsError(f'{path}: {exc}') from None
        return MenuPolicy(net, menu, blob['inputs'])

    def act(self, state: LeaState, head: HeadState | None = None) -> LeaAction:
        x = state.network_input(self.space.durations[-1], self.inputs)
        with torch.no_grad():
            q = self.net(torch.as_tensor(x[None], dtype=torch.float32)).numpy()[0]
        self.last_entry = int(np.argmax(q))
        return self.menu.action(self.last_entry, state, head)
