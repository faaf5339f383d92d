"""Pick an LEA policy by name, for lea_node and evaluation alike.

torch is imported only for ``trained`` (``weights``), so a node running a baseline policy starts
without it.
"""
from __future__ import annotations

from dataclasses import replace

from ptz_common import defaults as D

from .action import ActionSpace
from .policy import CompoundRulePolicy, NoopPolicy, Policy, RulePolicy, ZoomOnlyPolicy

POLICIES = ('trained', 'rule', 'rule_compound', 'menu_random', 'zoom_only', 'noop')


def make_policy(name: str, space: ActionSpace, weights: str | None = None,
                zoom_time: float = D.ZOOM_TIME) -> Policy:
    """``weights``: the trained policy's file, DQN, P-DQN or rule menu by its ``kind`` ('' or None: the
    weights shipped in the package);
    ``zoom_time``: the rule controller's zoom traverse time (s, not in PtzState)."""
    if name == 'trained':
        from .weights import DEFAULT_WEIGHTS
        return load_policy(weights or DEFAULT_WEIGHTS, space, zoom_time)
    if name == 'rule':
        return RulePolicy(space, zoom_time)
    if name == 'rule_compound':
        if space.cfg.types != 'compound':    # its moves need the compound types
            space = ActionSpace(replace(space.cfg, types='compound'))
        return CompoundRulePolicy(space, zoom_time)
    if name == 'menu_random':
        from .rule_menu import RandomMenuPolicy
        return RandomMenuPolicy(space, zoom_time)
    if name == 'zoom_only':
        return ZoomOnlyPolicy(space, zoom_time)
    if name == 'noop':
        return NoopPolicy(duration=1.0)
    raise ValueError(f'unknown policy {name!r}; expected one of {POLICIES}')


def load_policy(path, space: ActionSpace | None = None, zoom_time: float = D.ZOOM_TIME) -> Policy:
    """The greedy policy of a weights file of any kind (``weights`` documents the format);
    ``zoom_time`` reaches the rule controllers of a menu file."""
    from .weights import read_weights
    kind = read_weights(path)['kind']
    if kind == 'menu':
        from .qnet import MenuPolicy
        return MenuPolicy.from_file(path, space, zoom_time)
    if kind == 'pdqn':
        from .pqnet import PDQNPolicy
        return PDQNPolicy.from_file(path, space)
    from .qnet import QPolicy
    return QPolicy.from_file(path, space)
