"""The LEA's hybrid action (paper section 3.2): a = (type, duration), and what it asks of the head.

Types follow LeaStatus.ACTION_*. Durations come from a fixed grid, so the DQN policy is a plain
DQN over types x durations (``ActionSpace``), or, for P-DQN, from a continuous range
(``DurationScale``). Each action becomes one velocity-with-duration command:
pan/tilt at a fraction of the head's top rate, zoom at a fraction of its zoom speed, then stop.
Pan and tilt rates shrink with the field of view ("proportional speed", as PTZ heads do), so a
0.2 s tap at 30x moves the picture about as much as at 1x: without it a 10 deg/s head would throw
a 2 deg-wide tele view five frames away per second.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from ptz_common.head import HeadState


class ActionType(IntEnum):
    STAY = 0
    UP = 1
    DOWN = 2
    LEFT = 3
    RIGHT = 4
    ZOOM_IN = 5
    ZOOM_OUT = 6


NUM_TYPES = len(ActionType)

# (pan, tilt, zoom) direction of each type. Pan + is counter-clockwise seen from above, i.e.
# the picture moves right when the head turns left; tilt + is up; zoom + is tele.
DIRECTIONS = {
    ActionType.STAY: (0, 0, 0),
    ActionType.UP: (0, 1, 0),
    ActionType.DOWN: (0, -1, 0),
    ActionType.LEFT: (1, 0, 0),
    ActionType.RIGHT: (-1, 0, 0),
    ActionType.ZOOM_IN: (0, 0, 1),
    ActionType.ZOOM_OUT: (0, 0, -1),
}


# Compound types: every other (pan, tilt, zoom) combination of directions, numbered after the
# paper's seven: pan and tilt together, or a slew with a zoom, in one action.
COMPOUND_DIRECTIONS = tuple(
    (p, t, z) for z in (0, 1, -1) for t in (0, 1, -1) for p in (0, 1, -1)
    if sum(x != 0 for x in (p, t, z)) >= 2)
TYPE_DIRECTIONS = tuple(DIRECTIONS[t] for t in ActionType) + COMPOUND_DIRECTIONS
# How many types each action set offers (types 0..n-1 of TYPE_DIRECTIONS).
TYPE_SETS = {'paper': NUM_TYPES, 'compound': len(TYPE_DIRECTIONS)}


def type_name(kind: int) -> str:
    """ActionType's name, or for a compound type its axes, e.g. 'LEFT+UP+ZOOM_IN'."""
    if int(kind) < NUM_TYPES:
        return ActionType(int(kind)).name
    p, t, z = TYPE_DIRECTIONS[int(kind)]
    parts = [n for n, on in (('LEFT', p > 0), ('RIGHT', p < 0), ('UP', t > 0), ('DOWN', t < 0),
                             ('ZOOM_IN', z > 0), ('ZOOM_OUT', z < 0)) if on]
    return '+'.join(parts)


@dataclass(frozen=True)
class LeaAction:
    type: int                    # an ActionType, or a compound type (TYPE_DIRECTIONS index)
    duration: float              # s

    def __post_init__(self):
        if not 0 <= int(self.type) < len(TYPE_DIRECTIONS):
            raise ValueError(f'action type must be in 0..{len(TYPE_DIRECTIONS) - 1}, got {self.type}')
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f'action duration must be a positive number of seconds, got {self.duration}')


@dataclass(frozen=True)
class ActionConfig:
    durations: tuple[float, ...] = (0.2, 0.5, 1.0, 2.0)  # s, the duration grid
    reference_hfov: float = 0.5          # rad (~29 deg): at or above this fov pan/tilt run at top speed
    min_rate_fraction: float = 0.02      # floor of the proportional pan/tilt speed
    zoom_rate_fraction: float = 1.0      # fraction of the head's zoom speed for zoom actions
    types: str = 'paper'                 # 'paper': the 7 one-axis types; 'compound': all 27

    @property
    def num_types(self) -> int:
        return TYPE_SETS[self.types]

    def proportional_speed(self, hfov):
        """The fraction of the head's top pan/tilt rate a move runs at in a view ``hfov`` rad
        wide (scalar or array): ``hfov / reference_hfov``, floored at ``min_rate_fraction``,
        at most 1."""
        return np.clip(np.asarray(hfov, dtype=np.float64) / self.reference_hfov,
                       self.min_rate_fraction, 1.0)

    def validate(self) -> None:
        if self.types not in TYPE_SETS:
            raise ValueError(f'action types {self.types!r} are not one of {tuple(TYPE_SETS)}')
        if not self.durations or any(not (math.isfinite(d) and d > 0) for d in self.durations):
            raise ValueError(f'action durations must be positive seconds, got {self.durations}')
        if list(self.durations) != sorted(set(self.durations)):
            raise ValueError(f'action durations must be strictly increasing, got {self.durations}')
        if not 0 < self.reference_hfov < math.pi:
            raise ValueError(f'reference_hfov must be in (0, pi), got {self.reference_hfov}')
        if not 0 < self.min_rate_fraction <= 1 or not 0 < self.zoom_rate_fraction <= 1:
            raise ValueError('min_rate_fraction and zoom_rate_fraction must be in (0, 1]')


@dataclass(frozen=True)
class VelocityRequest:
    """A head command in fractions of the head's top rates (the sim env's low-level action)."""
    pan_fraction: float          # -1..1 of max_pan_rate
    tilt_fraction: float         # -1..1 of max_tilt_rate
    zoom_fraction: float         # -1..1 of the zoom speed
    duration: float              # s

    def rates(self, head: HeadState, follow: tuple[float, float] = (0.0, 0.0)
              ) -> tuple[float, float, float]:
        """(pan_rate rad/s, tilt_rate rad/s, zoom_rate fraction) for a PtzCommand. ``follow``
        (rad/s): the target's estimated apparent motion (world bearing and elevation rates),
        added so that the head keeps pace with a moving target whatever the action (STAY holds
        it where it is in the picture); clamped to the head's top rates."""
        pan = self.pan_fraction * head.max_pan_rate + follow[0]
        tilt = self.tilt_fraction * head.max_tilt_rate + follow[1]
        return (min(max(pan, -head.max_pan_rate), head.max_pan_rate),
                min(max(tilt, -head.max_tilt_rate), head.max_tilt_rate), self.zoom_fraction)


class DurationScale:
    """A continuous duration (P-DQN's action parameter): u in [-1, 1] <-> seconds in
    [d_min, d_max], log-uniform, so that a 0.2 s tap is as easy to express as a 2 s move."""

    def __init__(self, d_min: float, d_max: float):
        if not 0 < d_min < d_max:
            raise ValueError(f'duration range must be 0 < d_min < d_max, got [{d_min}, {d_max}]')
        self.d_min, self.d_max = float(d_min), float(d_max)
        self._log_ratio = math.log(self.d_max / self.d_min)

    def seconds(self, u):
        u = np.clip(np.asarray(u, dtype=np.float64), -1.0, 1.0)
        return self.d_min * np.exp(self._log_ratio * (u + 1.0) / 2.0)

    def u(self, seconds):
        s = np.clip(np.asarray(seconds, dtype=np.float64), self.d_min, self.d_max)
        return 2.0 * np.log(s / self.d_min) / self._log_ratio - 1.0


class ActionSpace:
    """Index <-> (type, duration). STAY is one action per duration like the others: waiting
    lets motion blur settle and lets a moving target come back to the centre."""

    def __init__(self, cfg: ActionConfig = ActionConfig()):
        cfg.validate()
        self.cfg = cfg
        self.durations = tuple(float(d) for d in cfg.durations)
        self.num_types = cfg.num_types
        self.n = self.num_types * len(self.durations)

    def action(self, index: int) -> LeaAction:
        if not 0 <= int(index) < self.n:
            raise ValueError(f'action index {index} outside 0..{self.n - 1}')
        t, d = divmod(int(index), len(self.durations))
        return LeaAction(ActionType(t) if t < NUM_TYPES else t, self.durations[d])

    def index(self, action: LeaAction) -> int:
        if int(action.type) >= self.num_types:
            raise ValueError(f'action type {int(action.type)} is not in the {self.cfg.types!r} set')
        return int(action.type) * len(self.durations) + self.nearest_duration_index(action.duration)

    def nearest_duration_index(self, duration: float) -> int:
        return min(range(len(self.durations)), key=lambda i: abs(self.durations[i] - duration))

    def velocity(self, action: LeaAction, hfov: float) -> VelocityRequest:
        dp, dt, dz = TYPE_DIRECTIONS[int(action.type)]
        speed = float(self.cfg.proportional_speed(hfov))
        return VelocityRequest(pan_fraction=dp * speed, tilt_fraction=dt * speed,
                               zoom_fraction=dz * self.cfg.zoom_rate_fraction,
                               duration=action.duration)
