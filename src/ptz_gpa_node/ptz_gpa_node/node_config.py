"""gpa_node's parameters as one frozen dataclass, and the planner built from them, ROS-free.

``config/gpa.yaml`` documents every field with its default (a test keeps them equal). gpa_node
declares each field as a ROS parameter and calls ``from_values``; ``load_node_planner`` loads
the weights and refuses a missing or mismatched file with a ValueError that says why.

Only the planner settings that do not change what the network was trained on are parameters:
which pairs are feasible (``max_range``), the graph's neighbourhoods (``neighbours_k``,
``neighbour_radius``, ``cam_target_k``) and how long an unseen track is remembered
(``max_coast``). The feature scales and the class list shape the network's inputs; they come
with the weights (``planner.PlannerConfig`` defaults), and a weights file whose layout does not
fit is refused.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import torch
from ptz_common.params import config_from_values, dataclass_defaults

from .graph import GraphConfig
from .planner import DECODINGS, SHIPPED_WEIGHTS, GpaPlanner, PlannerConfig, load_planner
from .tracks import TrackerConfig

PACKAGE_WEIGHTS = SHIPPED_WEIGHTS
_CAMERA_ID = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')   # one ROS namespace token


@dataclass(frozen=True)
class GpaNodeConfig:
    camera_ids: list = field(default_factory=lambda: ['cam0', 'cam1', 'cam2'])  # /<id>/... topics
    # '' = the package's weights/gpa.pt; a bare file name (no folder) = one of the package's
    # shipped weights (gpa_s3.pt: the paper's DQN; pair_s1.pt ...); else a path.
    weights: str = ''
    feature_dim: int = 128             # appearance feature length; 0 = the first one heard
    # --- when to decide (paper figure 4) ------------------------------------------------
    decide_on_finished: int = 1        # decide once this many working LEAs finished
    min_decision_interval: float = 0.5  # s between two decisions at least
    max_decision_period: float = 20.0  # s: decide at the latest after this long
    idle_decision_period: float = 1.0  # s: decide this often while no camera has a task
    republish_period: float = 1.0      # s between re-sends of the standing decision
    check_rate: float = 10.0           # Hz of the trigger check
    # --- inputs ---------------------------------------------------------------------------
    stale_timeout: float = 1.5         # s without a camera's topic before it is left out
    stamp_tolerance: float = 0.5       # s a message stamp may be ahead of this node's clock
    warn_hold: float = 10.0            # s /diagnostics stays WARN after a bad input
    # --- planner ----------------------------------------------------------------------------
    max_range: float = 350.0           # m: a target farther from a mount is infeasible for it
    neighbours_k: int = 2              # camera-camera edges to the k nearest mounts ...
    neighbour_radius: float = 0.0      # ... and to all within this (m; 0 = none)
    cam_target_k: int = 0              # > 0: camera-target edges only to the k nearest (0 = all)
    max_coast: float = 30.0            # s an unseen global target is remembered
    decode: str = 'per_camera'         # 'per_camera': each free camera its own argmax (the paper's
                                       # eq. 6); 'joint': one assignment of best total Q (decoding.py)
    # --- restart ------------------------------------------------------------------------
    state_file: str = ''               # checkpoint written after every decision and read at start
                                       # (resume.py); '' = off (the launchers set one in their log dir)
    resume_max_age: float = 30.0       # s: an older checkpoint is not resumed from

    @staticmethod
    def defaults() -> dict:
        return dataclass_defaults(GpaNodeConfig)

    @staticmethod
    def from_values(values: dict) -> 'GpaNodeConfig':
        """A validated config from parameter values (missing ones keep their defaults);
        ValueError names every bad parameter."""
        return config_from_values(GpaNodeConfig, values, 'gpa_node')

    def validate(self) -> None:
        problems = []
        ids = list(self.camera_ids)
        if not ids:
            problems.append('camera_ids must name at least one camera')
        bad = [c for c in ids if not isinstance(c, str) or not _CAMERA_ID.match(c)]
        if bad:
            problems.append(f'camera_ids {bad} are not namespace names (a letter, then letters, '
                            f'digits or _)')
        if len(set(ids)) != len(ids):
            problems.append(f'camera_ids {ids} repeat a camera')
        if self.feature_dim < 0:
            problems.append(f'feature_dim must be >= 0, got {self.feature_dim}')
        if self.decide_on_finished < 1:
            problems.append(f'decide_on_finished must be >= 1, got {self.decide_on_finished}')
        for name in ('max_decision_period', 'idle_decision_period', 'republish_period',
                     'check_rate', 'stale_timeout', 'warn_hold', 'max_range', 'max_coast',
                     'resume_max_age'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                problems.append(f'{name} must be a finite number > 0, got {v}')
        for name in ('min_decision_interval', 'stamp_tolerance', 'neighbour_radius'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                problems.append(f'{name} must be a finite number >= 0, got {v}')
        if self.decode not in DECODINGS:
            problems.append(f'decode must be one of {DECODINGS}, got {self.decode!r}')
        if self.neighbours_k < 0 or self.cam_target_k < 0:
            problems.append('neighbours_k and cam_target_k must be >= 0')
        if math.isfinite(self.min_decision_interval) and math.isfinite(self.max_decision_period) \
                and self.min_decision_interval > self.max_decision_period:
            problems.append(f'min_decision_interval {self.min_decision_interval} is longer than '
                            f'max_decision_period {self.max_decision_period}')
        if problems:
            raise ValueError('gpa_node parameters: ' + '; '.join(problems))

    # ---- the core's configs ------------------------------------------------------------
    @property
    def weights_path(self) -> Path:
        if not self.weights:
            return PACKAGE_WEIGHTS
        path = Path(self.weights).expanduser()
        return PACKAGE_WEIGHTS.parent / path if path.name == self.weights else path

    def planner_config(self, hidden: int) -> PlannerConfig:
        base = PlannerConfig()
        graph = replace(base.graph, max_range=self.max_range, neighbours_k=self.neighbours_k,
                        neighbour_radius=self.neighbour_radius, cam_target_k=self.cam_target_k)
        tracker = replace(TrackerConfig(), max_coast=self.max_coast)
        return PlannerConfig(graph=graph, tracker=tracker, hidden=int(hidden), decode=self.decode)


def load_node_planner(cfg: GpaNodeConfig) -> GpaPlanner:
    """The planner with ``cfg``'s weights and settings; ValueError for a weights file that is
    missing, unreadable, or made for another network layout."""
    path = cfg.weights_path
    where = 'the package weights' if not cfg.weights else 'weights'
    if not path.is_file():
        if not cfg.weights:
            hint = ' (train them with train_gpa, or set the weights parameter)'
        elif path.parent == PACKAGE_WEIGHTS.parent:
            shipped = ', '.join(sorted(p.name for p in path.parent.glob('*.pt'))) or 'none'
            hint = f' (a bare file name is one of the package\'s weights: {shipped}; write ./{cfg.weights} for a file here)'
        else:
            hint = ''
        raise ValueError(f'{where} {path} does not exist{hint}')
    try:
        blob = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as exc:   # unpickling errors have no common base class
        raise ValueError(f'{where} {path}: not a GPA weights file ({type(exc).__name__}: '
                         f'{str(exc).strip()[:200]})') from None
    if not isinstance(blob, dict) or 'state_dict' not in blob:
        raise ValueError(f'{where} {path}: not a GPA weights file (no state_dict)')
    hidden = blob.get('hidden', 64)
    if isinstance(hidden, bool) or not isinstance(hidden, int) or hidden < 1:
        raise ValueError(f'{where} {path}: hidden size {hidden!r} is not a positive integer')
    # load_planner names a layout that does not fit (feature sizes, tensor shapes).
    return load_planner(path, cfg.planner_config(hidden))
