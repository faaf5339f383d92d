"""LEA policies over the state of eq. 1: the trained networks (``qnet.QPolicy``,
``pqnet.PDQNPolicy``) and the baselines they are measured against: a hand-written rule
controller, the same controller without pan and tilt (``zoom_only``), and a no-op.

``act`` gets the eq. 1 state and the head's current PtzState (``HeadState``); the trained policy
uses the state alone, the rule controller also reads the head's rates and zoom range from it."""
from __future__ import annotations

import abc
import math
from dataclasses import dataclass

from ptz_common import defaults as D
from ptz_common.head import HeadState

from .action import NUM_TYPES, TYPE_DIRECTIONS, ActionSpace, ActionType, LeaAction
from .head_model import HeadModel
from .state import LeaState


class Policy(abc.ABC):
    name = 'base'

    def reset(self) -> None:
        """Called at the start of every task."""

    @abc.abstractmethod
    def act(self, state: LeaState, head: HeadState | None = None) -> LeaAction:
        """The next action; ``head`` is the head's state now (None: unknown)."""


class NoopPolicy(Policy):
    """Never moves: what the fixed camera would see. Waits ``duration`` s per step."""
    name = 'noop'

    def __init__(self, duration: float = 1.0):
        self.duration = duration

    def act(self, state: LeaState, head: HeadState | None = None) -> LeaAction:
        return LeaAction(ActionType.STAY, self.duration)


@dataclass(frozen=True)
class RuleConfig:
    center_tolerance: float = 0.08   # |offset| (fraction of the frame) that counts as centred
    target_size: float = 0.12        # sqrt(area): the box is "large enough" from here ...
    max_size: float = 0.3            # ... and too large beyond this (close-up penalty)
    success_threshold: float = 0.9     # zooming stops once the detector is this sure


class RulePolicy(Policy):
    """Centre, then zoom until the box is large enough: the textbook PTZ controller.

    Each step fixes the worst-centred axis first (with the duration that would cancel the offset
    at the head's proportional speed), and only when centred zooms in, for the duration that
    should grow the box to target_size (then on, while the detector is still unsure, in short
    taps up to max_size). A truncated box zooms out. Durations are the grid's nearest not above
    the computed one, so it never overshoots on purpose.
    """
    name = 'rule'

    def __init__(self, space: ActionSpace, zoom_time: float = D.ZOOM_TIME,
                 cfg: RuleConfig = RuleConfig()):
        # Used when act() is not told the head's state (unit tests, tools): the paper's camera.
        self.default_head = HeadModel(zoom_time=zoom_time)
        self.space, self.zoom_time, self.cfg = space, zoom_time, cfg

    def _duration(self, seconds: float) -> float:
        fits = [d for d in self.space.durations if d <= seconds]
        return fits[-1] if fits else self.space.durations[0]

    def _head(self, head: HeadState | None) -> HeadModel:
        return self.default_head if head is None else HeadModel.from_state(head, self.zoom_time)

    def act(self, s: LeaState, head: HeadState | None = None) -> LeaAction:
        c = self.cfg
        h = self._head(head)
        if not s.visible:
            return LeaAction(ActionType.ZOOM_OUT, self._duration(1.0))
        if s.truncated and s.zoom_fraction > 0 and math.sqrt(s.area_target) > c.target_size:
            return LeaAction(ActionType.ZOOM_OUT, self.space.durations[0])
        hfov, vfov = h.hfov(s.zoom_fraction), h.vfov(s.zoom_fraction)
        speed = float(self.space.cfg.proportional_speed(hfov))
        # Frame fractions per second that panning / tilting shifts the picture by.
        x_rate = speed * h.max_pan_rate / hfov
        y_rate = speed * h.max_tilt_rate / vfov
        if max(abs(s.x_offset), abs(s.y_offset)) > c.center_tolerance:
            if abs(s.x_offset) >= abs(s.y_offset):
                kind = ActionType.RIGHT if s.x_offset > 0 else ActionType.LEFT
                return LeaAction(kind, self._duration(abs(s.x_offset) / x_rate))
            kind = ActionType.DOWN if s.y_offset > 0 else ActionType.UP
            return LeaAction(kind, self._duration(abs(s.y_offset) / y_rate))
        return self._zoom(s, h)

    def _zoom(self, s: LeaState, h: HeadModel) -> LeaAction:
        """Zoom in towards target_size (then in taps up to max_size) while unsure, else STAY."""
        c = self.cfg
        size = math.sqrt(max(s.area_target, 1e-12))
        if s.zoom_fraction < 1.0 and s.c_target < c.success_threshold:
            if size < c.target_size:
                seconds = math.log(c.target_size / size) / math.log(
                    h.zoom_limits[1] / h.zoom_limits[0]) * h.zoom_time
                return LeaAction(ActionType.ZOOM_IN, self._duration(seconds))
            if size < c.max_size:
                return LeaAction(ActionType.ZOOM_IN, self.space.durations[0])
        return LeaAction(ActionType.STAY, self.space.durations[0])


class CompoundRulePolicy(RulePolicy):
    """The rule controller with compound moves: where it would pan or tilt to centre a box
    that it will then zoom in on (small, unsure, not cut, short of the tele end), it zooms in
    during the same move, for the centring move's duration. Needs an action space with the
    compound types (``ActionConfig(types='compound')``). A baseline of its own, and the
    demonstrator of the compound-action learners."""
    name = 'rule_compound'

    def __init__(self, space: ActionSpace, zoom_time: float = D.ZOOM_TIME,
                 cfg: RuleConfig = RuleConfig()):
        if space.num_types <= NUM_TYPES:
            raise ValueError("rule_compound needs the compound action types (types='compound')")
        super().__init__(space, zoom_time, cfg)
        self._index = {d: k for k, d in enumerate(TYPE_DIRECTIONS)}

    def act(self, s: LeaState, head: HeadState | None = None) -> LeaAction:
        a = super().act(s, head)
        if not s.visible or a.type in (ActionType.STAY, ActionType.ZOOM_IN, ActionType.ZOOM_OUT):
            return a
        size = math.sqrt(max(s.area_target, 1e-12))
        if (s.zoom_fraction < 1.0 and s.c_target < self.cfg.success_threshold
                and size < self.cfg.target_size and not s.truncated):
            pan, tilt, _ = TYPE_DIRECTIONS[int(a.type)]
            return LeaAction(self._index[(pan, tilt, 1)], a.duration)
        return a


class ZoomOnlyPolicy(RulePolicy):
    """The rule controller without its centring: zoom in while the box is neither cut by the
    border nor large enough, zoom out when it is cut, never pan or tilt. A baseline that shows
    what zoom alone achieves; the distance to the rule controller is what centring is worth
    (and what the executor's scripted search must not hand out for free)."""
    name = 'zoom_only'

    def act(self, s: LeaState, head: HeadState | None = None) -> LeaAction:
        if not s.visible:
            return LeaAction(ActionType.ZOOM_OUT, self._duration(1.0))
        if s.truncated and s.zoom_fraction > 0:
            # Cut by the border: only a wider view brings the whole box back.
            return LeaAction(ActionType.ZOOM_OUT, self.space.durations[0])
        return self._zoom(s, self._head(head))
