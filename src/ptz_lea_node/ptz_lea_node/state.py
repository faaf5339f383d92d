"""The LEA state vector, paper eq. 1-4.

    S_t = [x_offset, y_offset, area_target, c_target, a_{t-1}, d_{t-1}, x_trend, y_trend]

x/y offsets are the box centre minus the image centre, normalised by the frame size (eq. 2,
range -0.5..0.5, + right / + down as in the image); area_target is the box area over the frame
area (eq. 3); trends are the change of the offsets since the previous step (eq. 4).

The network also gets what eq. 1 leaves implicit but the head needs: whether the target is in
view at all, whether its box is cut by the image border, and the zoom position (a zoom-in at the
tele end does nothing). ``network_input`` is that extended vector, with a_{t-1} one-hot
(inputs 'v1', what the first trained policies read).

Inputs 'v2' add the ``Context`` the rule controller reads beside the box, and more of what the
executor knows: the field of view, how fast a full pan or tilt action moves the picture at this
zoom, the class, the planner's distance, how long the target went unseen before this sighting
and the track's apparent motion across the picture. A policy's weights say which inputs it reads.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .action import NUM_TYPES, TYPE_DIRECTIONS, ActionConfig, ActionType, LeaAction

STATE_NAMES = ('x_offset', 'y_offset', 'area_target', 'c_target', 'a_prev', 'd_prev',
               'x_trend', 'y_trend')
NETWORK_INPUT_DIM = 1 + 2 + 1 + 1 + NUM_TYPES + 1 + 2 + 1 + 1
# Bounds of network_input: offsets x2, trends x10 (a trend is a difference of two offsets).
NETWORK_INPUT_LOW = np.array([0, -1, -1, 0, 0] + [0] * NUM_TYPES + [0, -10, -10, 0, 0], np.float32)
NETWORK_INPUT_HIGH = np.array([1, 1, 1, 1, 1] + [1] * NUM_TYPES + [1, 10, 10, 1, 1], np.float32)
INPUTS = ('v1', 'v2')
CONTEXT_DIM = 8
# A hfov of HFOV_TELE rad (2 deg) maps to 1 in the context, 1 rad to 0.
HFOV_TELE = math.radians(2.0)


# v2: the previous action as its (pan, tilt, zoom) direction instead of a one-hot type (so that
# compound actions fit), then the context.
V2_BASE_DIM = 13


def input_dim(inputs: str = 'v1') -> int:
    """Length of ``LeaState.network_input`` for an inputs version."""
    if inputs not in INPUTS:
        raise ValueError(f'LEA inputs {inputs!r} are not one of {INPUTS}')
    return NETWORK_INPUT_DIM if inputs == 'v1' else V2_BASE_DIM + CONTEXT_DIM


def input_bounds(inputs: str = 'v1') -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of ``network_input`` for an inputs version (an observation space's box)."""
    if input_dim(inputs) == NETWORK_INPUT_DIM:
        return NETWORK_INPUT_LOW, NETWORK_INPUT_HIGH
    lo = np.array([0, -1, -1, 0, 0, -1, -1, -1, 0, -10, -10, 0, 0, 0, 0, 0, 0, 0, 0, -2, -2], np.float32)
    hi = np.array([1, 1, 1, 1, 1, 1, 1, 1, 1, 10, 10, 1, 1, 1, 2, 2, 1, 1, 1, 2, 2], np.float32)
    return lo, hi


@dataclass(frozen=True)
class Context:
    """What the head, the task and the track say beside the box (inputs 'v2')."""
    hfov: float = 1.0            # rad, horizontal field of view now
    pan_speed: float = 0.0       # frame widths per second a LEFT/RIGHT action moves the picture
    tilt_speed: float = 0.0      # frame heights per second an UP/DOWN action moves it
    vehicle: bool = False        # the followed detection's class is 'vehicle'
    distance: float = math.nan   # m, the planner's distance to the target (NaN: not known)
    unseen_for: float = 0.0      # s the target went unseen before this sighting (the gap since
                                 # the one before it; 0 before two sightings)
    x_rate: float = 0.0          # frame widths per second the track moves right in the picture
    y_rate: float = 0.0          # frame heights per second it moves down

    def vector(self) -> np.ndarray:
        d = self.distance
        return np.array([
            min(max(math.log(self.hfov) / math.log(HFOV_TELE), 0.0), 1.0),
            min(max(self.pan_speed, 0.0), 2.0), min(max(self.tilt_speed, 0.0), 2.0),
            float(self.vehicle),
            min(max(math.log10(d) / 3.0, 0.0), 1.0) if math.isfinite(d) and d > 0 else 0.0,
            min(max(self.unseen_for / 3.0, 0.0), 1.0),
            min(max(self.x_rate, -2.0), 2.0), min(max(self.y_rate, -2.0), 2.0)], np.float32)


def picture_speeds(hfov: float, vfov: float, max_pan_rate: float, max_tilt_rate: float,
                   action: ActionConfig) -> tuple[float, float]:
    """(frame widths, frame heights) per second a full pan / tilt action shifts the picture by,
    at the action's proportional speed (``ActionConfig.proportional_speed``)."""
    speed = float(action.proportional_speed(hfov))
    return speed * max_pan_rate / hfov, speed * max_tilt_rate / vfov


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
    a_prev: int                  # an ActionType, or a compound type (action.TYPE_DIRECTIONS)
    d_prev: float
    x_trend: float
    y_trend: float
    visible: bool
    truncated: bool
    zoom_fraction: float
    context: Context | None = None

    def vector(self) -> np.ndarray:
        """Eq. 1 exactly, in STATE_NAMES order."""
        return np.array([self.x_offset, self.y_offset, self.area_target, self.c_target,
                         float(self.a_prev), self.d_prev, self.x_trend, self.y_trend])

    def network_input(self, max_duration: float, inputs: str = 'v1') -> np.ndarray:
        """The network's input vector: 'v1' with a_{t-1} one-hot over the paper's types, 'v2'
        with its direction and the context (which must be given)."""
        if input_dim(inputs) == NETWORK_INPUT_DIM:
            if int(self.a_prev) >= NUM_TYPES:
                raise ValueError(f"LEA inputs 'v1' know the paper's {NUM_TYPES} action types only, "
                                 f'got type {int(self.a_prev)}')
            prev = np.zeros(NUM_TYPES)
            prev[int(self.a_prev)] = 1.0
        else:
            if self.context is None:
                raise ValueError("LEA inputs 'v2' need the state's context")
            prev = np.asarray(TYPE_DIRECTIONS[int(self.a_prev)], dtype=np.float64)
        # sqrt(area) is the box's linear size: areas span 1e-5..0.5, sizes a tamer 0.003..0.7.
        base = np.concatenate([
            [float(self.visible), 2 * self.x_offset, 2 * self.y_offset,
             math.sqrt(max(self.area_target, 0.0)), self.c_target],
            prev,
            [min(self.d_prev / max_duration, 1.0), 10 * self.x_trend, 10 * self.y_trend,
             float(self.truncated), self.zoom_fraction]]).astype(np.float32)
        if inputs == 'v1':
            return base
        return np.concatenate([base, self.context.vector()])


class StateBuilder:
    """Keeps a_{t-1}, d_{t-1} and the last seen offsets to form eq. 1 at each step."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._prev_action = LeaAction(ActionType.STAY, 1.0)
        self._prev_xy: tuple[float, float] | None = None
        self._first = True

    def build(self, obs: Observation, context: Context | None = None) -> LeaState:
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
            zoom_fraction=obs.zoom_fraction, context=context)

    def record(self, action: LeaAction) -> None:
        self._prev_action = action
        self._first = False
