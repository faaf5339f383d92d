"""lea_node's parameters as one frozen dataclass, and the LEA core built from them.

``config/lea_node.yaml`` documents every field with its default (a test keeps them equal).
lea_node declares each field as a ROS parameter and calls ``from_values``; evaluation builds
its runtimes with ``make_runtime`` from the same dataclass, so both run the same rules with the
same numbers.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ptz_common import defaults as D
from ptz_common.params import config_from_values, dataclass_defaults

from .action import ActionConfig, ActionSpace
from .comparator import ComparatorConfig
from .detectors import BACKENDS, DetectorConfig
from .executor import SEARCH_PATTERNS, ExecutorConfig, LocalExecutor
from .features import FeatureConfig
from .policies import POLICIES
from .policy import Policy
from .runtime import LeaRuntime, RuntimeConfig
from .standalone import StandaloneConfig, StandalonePicker
from .task import TaskConfig


# image_raw subscription profiles (lea_node.image_qos builds them). 'reliable': a lost
# fragment of a large image is sent again; measured with 640x360 rgb8 at 10 Hz on this machine, a
# best-effort reader of a reliable publisher lost about half the frames (scripts/bench_graph.py).
# 'sensor_data' (best effort) is for camera drivers that publish best effort, which a reliable
# reader does not match.
IMAGE_QOS = ('reliable', 'sensor_data')


@dataclass(frozen=True)
class LeaNodeConfig:
    camera_id: str = ''                # '' = the namespace's last element (e.g. cam0)
    detector_backend: str = 'sim'      # sim | onnx | hog
    score_threshold: float = 0.25      # detections below this are dropped
    onnx_weights: str = ''             # .onnx file (onnx backend)
    onnx_format: str = 'yolov8'        # yolov8 | yolox | yolox_raw
    onnx_input_size: list = field(default_factory=lambda: [640, 640])  # [height, width]
    nms_iou: float = 0.45              # onnx NMS IoU
    hog_hit_threshold: float = 0.0     # hog SVM margin
    image_qos: str = 'reliable'        # image_raw subscription: reliable | sensor_data (best effort)
    policy: str = 'trained'            # trained | rule | rule_compound | menu_random | zoom_only | noop
    policy_weights: str = ''           # '' = the weights shipped in the package (any kind: dqn, pdqn, menu)
    durations: list = field(default_factory=lambda: [0.2, 0.5, 1.0, 2.0])  # s, action grid
    success_threshold: float = 0.9       # success rule: observed confidence a frame must reach (VERA threshold)
    confirm_frames: int = 3            # success rule: consecutive frames of the camera at it for DONE
    max_steps: int = 40                # actions per task before FAILED
    search_steps: int = 8              # search moves before LOST
    search_pattern: str = 'wide'       # 'wide' | 'centred' (executor.SEARCH_PATTERNS)
    search_dwell: float = 0.0          # s to watch each search point, keeping pace with the
                                       # target's predicted motion; 0 = move straight on
    search_follow: float = 0.0         # s past its last sighting that a lost moving target's
                                       # motion carries the search; 0 = search where it was lost
    budget: str = 'all'                # what max_steps counts: 'all' commands, or the 'policy' actions
    lost_after: int = 3                # missed frames while enhancing before searching again
    position_gate: float = 0.06        # rad, acquisition gate around the assigned bearing
    appearance_weight: float = 0.6     # comparator: appearance vs position
    min_appearance: float = 0.35       # comparator: cosine to the assigned feature below this rejects
    feature_dim: int = 128             # appearance feature length (0 = native)
    settle_time: float = 0.2           # s after a velocity command's end before deciding again
    keepalive_period: float = 0.15     # s between re-sends of a running velocity move (the
                                       # receivers' deadman stops it after 0.5 s of silence); 0 = off
    slew_timeout: float = 45.0         # s an absolute move may take
    sync_timeout: float = 0.3          # s to wait for the image of a sim detection frame
    input_timeout: float = 3.0         # s of silence on the detector's input before warning: blind
    standalone: bool = True            # enhance by itself when no GPA is heard
    standalone_timeout: float = 5.0    # s without assignments before standalone mode
    standalone_hold: float = 2.0       # s to keep an enhanced view in standalone mode
    patrol: str = 'off'                # after a task (planner mode): back to the 'start' pose (the
                                       # head's first state), a 'fixed' one (patrol_*), or 'off'
    patrol_pan: float = 0.0            # rad, the 'fixed' patrol pose
    patrol_tilt: float = 0.0           # rad
    patrol_zoom: float = 1.0           # magnification
    status_rate: float = 2.0           # Hz of LeaStatus heartbeats
    rule_zoom_time: float = D.ZOOM_TIME  # s, zoom_min -> zoom_max (not in PtzState; rule policy)

    @staticmethod
    def defaults() -> dict:
        return dataclass_defaults(LeaNodeConfig)

    @staticmethod
    def from_values(values: dict) -> 'LeaNodeConfig':
        """A validated config from parameter values (missing ones keep their defaults);
        ValueError names every bad parameter."""
        return config_from_values(LeaNodeConfig, values, 'lea_node')

    def validate(self) -> None:
        problems = []
        if self.detector_backend not in BACKENDS:
            problems.append(f'detector_backend {self.detector_backend!r} is not one of {BACKENDS}')
        if self.policy not in POLICIES:
            problems.append(f'policy {self.policy!r} is not one of {POLICIES}')
        if len(self.onnx_input_size) != 2:
            problems.append(f'onnx_input_size must be [height, width], got {list(self.onnx_input_size)}')
        if self.image_qos not in IMAGE_QOS:
            problems.append(f'image_qos {self.image_qos!r} is not one of {IMAGE_QOS}')
        if self.sync_timeout < 0:
            problems.append(f'sync_timeout must be >= 0, got {self.sync_timeout}')
        if not self.status_rate > 0:
            problems.append(f'status_rate must be > 0, got {self.status_rate}')
        if not self.input_timeout > 0:
            problems.append(f'input_timeout must be > 0, got {self.input_timeout}')
        builds = [self.runtime_config, self.executor_config]
        if self.search_pattern not in SEARCH_PATTERNS:
            problems.append(f'search_pattern {self.search_pattern!r} is not one of '
                            f'{tuple(SEARCH_PATTERNS)}')
            builds.pop()
        for build in builds:
            try:
                build().validate()
            except ValueError as exc:
                problems.append(str(exc))
        if problems:
            raise ValueError('lea_node parameters: ' + '; '.join(problems))

    # ---- the core's configs ------------------------------------------------------------
    def action_space(self) -> ActionSpace:
        return ActionSpace(ActionConfig(durations=tuple(float(d) for d in self.durations)))

    def executor_config(self) -> ExecutorConfig:
        return ExecutorConfig(
            task=TaskConfig(success_threshold=self.success_threshold,
                            confirm_frames=self.confirm_frames, max_steps=self.max_steps,
                            search_steps=self.search_steps, lost_after=self.lost_after),
            comparator=ComparatorConfig(position_gate=self.position_gate,
                                        appearance_weight=self.appearance_weight,
                                        min_appearance=self.min_appearance),
            search_pattern=SEARCH_PATTERNS[self.search_pattern], search_dwell=self.search_dwell,
            search_follow=self.search_follow, budget=self.budget)

    def runtime_config(self) -> RuntimeConfig:
        return RuntimeConfig(settle_time=self.settle_time, keepalive_period=self.keepalive_period,
                             slew_timeout=self.slew_timeout, standalone=self.standalone,
                             standalone_timeout=self.standalone_timeout,
                             standalone_hold=self.standalone_hold, patrol=self.patrol,
                             patrol_pan=self.patrol_pan, patrol_tilt=self.patrol_tilt,
                             patrol_zoom=self.patrol_zoom)

    def standalone_config(self) -> StandaloneConfig:
        return StandaloneConfig(timeout=self.standalone_timeout, hold=self.standalone_hold,
                                success_threshold=self.success_threshold)

    def detector_config(self) -> DetectorConfig:
        return DetectorConfig(
            backend=self.detector_backend, score_threshold=self.score_threshold,
            onnx_weights=self.onnx_weights, onnx_format=self.onnx_format,
            onnx_input_size=tuple(int(v) for v in self.onnx_input_size), nms_iou=self.nms_iou,
            hog_hit_threshold=self.hog_hit_threshold)

    def feature_config(self) -> FeatureConfig:
        return FeatureConfig(dim=self.feature_dim)

    def detector_input(self) -> tuple[str, str]:
        """The topic (relative name) the detector takes its frames from, and what to check when
        nothing arrives there."""
        if self.detector_backend == 'sim':
            return 'sim/detections', ('the sim detector takes the simulator\'s detections; with a '
                                      'real camera set detector_backend onnx or hog')
        hint = f'the {self.detector_backend} detector needs the camera\'s video there'
        if self.image_qos == 'reliable':
            hint += '; a camera driver that publishes best effort needs image_qos sensor_data'
        return 'image_raw', hint


def make_runtime(cfg: LeaNodeConfig, camera_id: str, policy: Policy, space: ActionSpace,
                 now: float) -> LeaRuntime:
    """The LEA core of one camera: executor (task machine, comparator, ``policy``) and the
    runtime rules around it; ``now`` starts the standalone timeout."""
    executor = LocalExecutor(policy, space, cfg.executor_config())
    picker = StandalonePicker(cfg.standalone_config()) if cfg.standalone else None
    return LeaRuntime(executor, camera_id, cfg.runtime_config(), picker, now)
