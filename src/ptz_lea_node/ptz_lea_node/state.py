"""The LEA state vector, paper eq. 1-4.

    S_t = [x_offset, y_offset, area_target, c_target, a_{t-1}, d_{t-1}, x_trend, y_trend]

x/y offsets are the box centre minus the image centre, normalised by the frame size (eq. 2,
range -0.5..0.5, + right / + down as in the image); area_target is the box area over the frame
area (eq. 3); trends are the change of the offsets since the previous step (eq. 4).

The network also gets what eq. 1 leaves implicit but the head needs: whether the target is in
view at all, whether its box is cut by the image border, and the zoom position (a zoom-in at the
tele end does nothing). ``network_input`` is that extended vector, with a_{t-1} one-hot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .action import NUM_TYPES, ActionType, LeaAction

STATE_NAMES = ('x_offset', 'y_offset', 'area_target', 'c_target', 'a_prev', 'd_prev',
               'x_trend', 'y_trend')
NETWORK_INPUT_DIM = 1 + 2 + 1 + 1 + NUM_TYPES + 1 + 2 + 1 + 1
# Bounds of network_input: offsets x2, trends x10 (a trend is a difference of two offsets).
NETWORK_INPUT_LOW = np.array([0, -1, -1, 0, 0] + [0] * NUM_TYPES + [0, -10, -10, 0, 0], np.float32)
NETWORK_INPUT_HIGH = np.array([1, 1, 1, 1, 1] + [1] * NUM_TYPES + [1, 10, 10, 1, 1], np.float32)


@dataclass(frozen=True)
class Observation:
    """What the LEA sees of its target in one frame."""
    visible: bool
    x_offset: float = 0.0        # -0.5..0.5
    y_offset: float = 0.0
    area: float = 0.0            # box area / frame area
    confidence: float = 0.0      # 0 when not detected
    truncated: bool = False
    zoom_fraction: float = 0.0   # 0 = widest .. 1 = tele end, log scale

    @staticmethod
    def from_detection(det, zoom_fraction: float) -> 'Observation':
        if det is None:
            return Observation(visible=False, zoom_fraction=zoom_fraction)
        return Observation(visible=True, x_offset=det.x_offset, y_offset=det.y_offset,
                           area=det.area_ratio, confidence=det.confidence,
                           truncated=det.truncated, zoom_fraction=zoom_fraction)


def zoom_fraction(zoom: float, zoom_limits: tuple[float, float]) -> float:
    lo, hi = zoom_limits
    if hi <= lo:
        return 0.0
    z = min(max(zoom, lo), hi)
    return math.log(z / lo) / math.log(hi / lo)


@dataclass(frozen=True)
class LeaState:
    x_offset: float
    y_offset: float
    area_target: float
    c_target: float
    a_prev: ActionType
    d_prev: float
    x_trend: float
    y_trend: float
    visible: bool
    truncated: bool
    zoom_fraction: float

    def vector(self) -> np.ndarray:
        """Eq. 1 exactly, in STATE_NAMES order."""
        return np.array([self.x_offset, self.y_offset, self.area_target, self.c_target,
                         float(self.a_prev), self.d_prev, self.x_trend, self.y_trend])

    def network_input(self, max_duration: float) -> np.ndarray:
        onehot = np.zeros(NUM_TYPES)
        onehot[int(self.a_prev)] = 1.0
        # sqrt(area) is the box's linear size: areas span 1e-5..0.5, sizes a tamer 0.003..0.7.
        return np.concatenate([
            [float(self.visible), 2 * self.x_offset, 2 * self.y_offset,
             math.sqrt(max(self.area_target, 0.0)), self.c_target],
            onehot,
            [min(self.d_prev / max_duration, 1.0), 10 * self.x_trend, 10 * self.y_trend,
             float(self.truncated), self.zoom_fraction]]).astype(np.float32)


class StateBuilder:
    """Keeps a_{t-1}, d_{t-1} and the last seen offsets to form eq. 1 at each step."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._prev_action = LeaAction(ActionType.STAY, 1.0)
        self._prev_xy: tuple[float, float] | None = None
        self._first = True

    def build(self, obs: Observation) -> LeaState:
        if obs.visible and self._prev_xy is not None:
            xt, yt = obs.x_offset - self._prev_xy[0], obs.y_offset - self._prev_xy[1]
        else:
            xt = yt = 0.0
        if obs.visible:
            self._prev_xy = (obs.x_offset, obs.y_offset)
        return LeaState(
            x_offset=obs.x_offset if obs.visible else 0.0,
            y_offset=obs.y_offset if obs.visible else 0.0,
            area_target=obs.area if obs.visible else 0.0,
            c_target=obs.confidence if obs.visible else 0.0,
            a_prev=self._prev_action.type, d_prev=0.0 if self._first else self._prev_action.duration,
            x_trend=xt, y_trend=yt, visible=obs.visible, truncated=obs.truncated,
            zoom_fraction=obs.zoom_fraction)

    def record(self, action: LeaAction) -> None:
        self._prev_action = action
        self._first = False
