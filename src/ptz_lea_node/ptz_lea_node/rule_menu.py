"""The rule menu: variants of the rule controller that a learned selector picks from, one per
decision (a residual on the rule, issue 21's warm start).

A selector never invents a move: each decision it chooses one entry, and that entry's controller
computes the (type, duration) action of the compound grid from the same state the rule reads.
Entries differ in how the rule trades centring against zoom:

    entry             what it does
    rule_compound     the rule zooming while it centres (``CompoundRulePolicy``), default gains
    rule              the paper-type rule (one axis per move)
    tolerance_0.12    counts a box as centred within 0.12 of the frame (a mover is rarely at 0.08)
    tolerance_0.16    ... within 0.16, and zooms to a larger box (0.18)
    size_0.18         zooms until the box is 0.18 of the frame before tapping
    size_0.25         ... 0.25
    max_size_0.2      stops tapping the zoom at 0.2 (keeps a fast mover in the picture)
    hold              STAY for the shortest duration (let the success rule's streak run)
    widen             ZOOM_OUT for the shortest duration (bring a fleeing target back)

Measured on validation cases (seed 50, 150 complex in view) with each entry alone: 88.0-93.3 %,
and 95.3 % of the cases are enhanced by at least one entry; the learner picks per decision.
Weights files of kind 'menu' name their entries (``MENU`` keys), so a file refers to
controllers by name and a changed menu is refused.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ptz_common import defaults as D
from ptz_common.head import HeadState

from .action import ActionSpace, ActionType, LeaAction
from .policy import CompoundRulePolicy, Policy, RuleConfig, RulePolicy
from .state import LeaState


@dataclass(frozen=True)
class Entry:
    """One menu entry: a rule controller (``rule``: its gains; ``compound``: the compound rule)
    or a fixed short action (``fixed``: an ActionType)."""
    rule: RuleConfig | None = None
    compound: bool = True
    fixed: ActionType | None = None


MENU: dict[str, Entry] = {
    'rule_compound': Entry(RuleConfig()),
    'rule': Entry(RuleConfig(), compound=False),
    'tolerance_0.12': Entry(RuleConfig(center_tolerance=0.12)),
    'tolerance_0.16': Entry(RuleConfig(center_tolerance=0.16, target_size=0.18)),
    'size_0.18': Entry(RuleConfig(target_size=0.18)),
    'size_0.25': Entry(RuleConfig(target_size=0.25)),
    'max_size_0.2': Entry(RuleConfig(max_size=0.2)),
    'hold': Entry(fixed=ActionType.STAY),
    'widen': Entry(fixed=ActionType.ZOOM_OUT),
}
DEFAULT_ENTRY = 'rule_compound'    # the demonstrator: what the selector starts from


class RuleMenu:
    """The entries ``names`` (default: all of ``MENU``, in its order) on a compound action
    space; ``actions(s, head)`` gives every entry's action for the state."""

    def __init__(self, space: ActionSpace, zoom_time: float = D.ZOOM_TIME,
                 names: tuple[str, ...] | None = None):
        names = tuple(MENU) if names is None else tuple(names)
        unknown = [n for n in names if n not in MENU]
        if unknown or not names:
            raise ValueError(f'unknown rule menu entries {unknown} (known: {tuple(MENU)})')
        if space.cfg.types != 'compound':
            space = ActionSpace(replace(space.cfg, types='compound'))
        self.space, self.names = space, names
        paper = ActionSpace(replace(space.cfg, types='paper'))
        self._policies: list[Policy | LeaAction] = []
        for n in names:
            e = MENU[n]
            if e.fixed is not None:
                self._policies.append(LeaAction(e.fixed, space.durations[0]))
            elif e.compound:
                self._policies.append(CompoundRulePolicy(space, zoom_time, e.rule))
            else:
                self._policies.append(RulePolicy(paper, zoom_time, e.rule))

    def __len__(self) -> int:
        return len(self.names)

    def action(self, k: int, s: LeaState, head: HeadState | None = None) -> LeaAction:
        """Entry ``k``'s action for state ``s``."""
        p = self._policies[k]
        return p if isinstance(p, LeaAction) else p.act(s, head)

    def actions(self, s: LeaState, head: HeadState | None = None) -> list[LeaAction]:
        return [self.action(k, s, head) for k in range(len(self))]


class RandomMenuPolicy(Policy):
    """A uniformly random entry of the menu each decision, the same sequence every task
    (seeded at ``reset``): the naive baseline of the learned selector, which shows what the
    menu gives without learning which entry to use when."""
    name = 'menu_random'

    def __init__(self, space: ActionSpace, zoom_time: float = D.ZOOM_TIME, seed: int = 0):
        self.menu, self.seed = RuleMenu(space, zoom_time), seed
        self.space = self.menu.space
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.seed)

    def act(self, state: LeaState, head: HeadState | None = None) -> LeaAction:
        return self.menu.action(int(self._rng.integers(len(self.menu))), state, head)
