"""One joint assignment from a camera x target matrix (issue 22's joint decoding).

The paper's planner lets every free camera take its own argmax (eq. 6), so two cameras can pick
one target in one decision. Decoded jointly, the free cameras get the one-to-one assignment of
best total score (``scipy.optimize.linear_sum_assignment``; rectangular: min(C, T) pairs); a
free camera left without a target (more free cameras than feasible targets, or it lost a
contested one) doubles up on its own best feasible target. Targets left over wait for a later
decision. The Hungarian baseline decodes its hand-made costs the same way; the learned planner
decodes its Q-values.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from .model import NO_TARGET

_INFEASIBLE = 1e9      # a finite stand-in: linear_sum_assignment refuses inf in a square solve


def optimal_choice(cost: np.ndarray, mask: np.ndarray, free: np.ndarray) -> np.ndarray:
    """[C] target column per camera of least total ``cost`` [C, T] over the feasible pairs
    ``mask`` [C, T] of the ``free`` [C] cameras; NO_TARGET for cameras not free or with no
    feasible target."""
    cost = np.asarray(cost, dtype=np.float64)
    mask = np.asarray(mask, dtype=bool)
    if cost.shape != mask.shape or cost.ndim != 2 or len(free) != cost.shape[0]:
        raise ValueError(f'optimal_choice: cost {cost.shape}, mask {mask.shape} and free '
                         f'({len(free)},) do not fit')
    C = cost.shape[0]
    choice = np.full(C, NO_TARGET, dtype=np.int64)
    rows = np.flatnonzero(np.asarray(free, dtype=bool) & mask.any(axis=1))
    if len(rows) == 0:
        return choice
    # The caller's value for an infeasible pair is kept (it only has to be dearer than any
    # feasible one); non-finite entries get a finite stand-in.
    safe = np.where(np.isfinite(cost), cost, _INFEASIBLE)
    r, k = linear_sum_assignment(safe[rows])
    ok = mask[rows[r], k]
    choice[rows[r[ok]]] = k[ok]
    for c in rows[choice[rows] == NO_TARGET]:
        choice[c] = int(np.argmin(np.where(mask[c], safe[c], np.inf)))
    return choice


def joint_choice(value: np.ndarray, mask: np.ndarray, free: np.ndarray) -> np.ndarray:
    """``optimal_choice`` maximising the total ``value`` [C, T] (e.g. the planner's Q matrix);
    infeasible pairs cost more than any feasible one."""
    value = np.asarray(value, dtype=np.float64)
    mask = np.asarray(mask, dtype=bool)
    cost = np.where(mask, -value, _INFEASIBLE)
    return optimal_choice(cost, mask, free)


def joint_choice_with_stay(value: np.ndarray, stay: np.ndarray, mask: np.ndarray,
                           free: np.ndarray) -> np.ndarray:
    """One assignment of best total score where each free camera may also stay (NO_TARGET):
    ``value`` [C, T] the pair scores, ``stay`` [C] each camera's score for staying. Every free
    camera gets a target or its own stay column, each target at most one camera; a camera that
    stays although its best feasible target scores above staying (another camera won it)
    doubles up on that target."""
    value = np.asarray(value, dtype=np.float64)
    stay = np.asarray(stay, dtype=np.float64)
    mask = np.asarray(mask, dtype=bool)
    C, T = value.shape
    if mask.shape != (C, T) or stay.shape != (C,) or len(free) != C:
        raise ValueError(f'joint_choice_with_stay: value {value.shape}, stay {stay.shape}, mask '
                         f'{mask.shape} and free ({len(free)},) do not fit')
    choice = np.full(C, NO_TARGET, dtype=np.int64)
    rows = np.flatnonzero(np.asarray(free, dtype=bool))
    if len(rows) == 0:
        return choice
    n = len(rows)
    cost = np.full((n, T + n), _INFEASIBLE)
    cost[:, :T] = np.where(mask[rows] & np.isfinite(value[rows]), -value[rows], _INFEASIBLE)
    cost[np.arange(n), T + np.arange(n)] = -stay[rows]
    r, k = linear_sum_assignment(cost)
    to_target = k < T
    choice[rows[r[to_target]]] = k[to_target]
    for c in rows[choice[rows] == NO_TARGET]:
        if mask[c].any():
            best = int(np.argmax(np.where(mask[c], value[c], -np.inf)))
            if value[c, best] > stay[c]:
                choice[c] = best
    return choice
