"""Synthetic inputs for gpa_node and its runtime: three poles 150 m apart on y = 0 facing +y,
one person in front of each, detections with rays, foot points and 128-long features as
lea_node publishes them; and a weights file of a freshly initialised planner."""
from __future__ import annotations

import math

import numpy as np

from ptz_common.detection import Detection
from ptz_common.head import HeadState
from ptz_gpa_node.observation import LeaReport
from ptz_gpa_node.planner import GpaPlanner, save_planner

CAMERAS = {'cam0': (-150.0, 0.0), 'cam1': (0.0, 0.0), 'cam2': (150.0, 0.0)}
# One person in front of each camera, inside its wide view only.
TARGETS = {'cam0': (-140.0, 100.0), 'cam1': (10.0, 120.0), 'cam2': (160.0, 90.0)}
FEATURE_DIM = 128


def weights(path) -> str:
    """A freshly initialised planner's weights at ``path``."""
    torch_seed = __import__('torch').manual_seed(0)
    del torch_seed
    save_planner(path, GpaPlanner(), meta={'test': 'fresh'})
    return str(path)


def pair_weights(path, stay_bias: float = -1e3) -> str:
    """A freshly initialised pair-head planner's weights at ``path``; its stay score is
    ``stay_bias`` (very low: every free camera takes a target)."""
    import torch
    from ptz_gpa_node.planner import PlannerConfig, make_net
    torch.manual_seed(0)
    net = make_net('pair', PlannerConfig())
    with torch.no_grad():
        net.stay_mlp[-1].bias.fill_(stay_bias)
    save_planner(path, GpaPlanner(net), meta={'test': 'fresh pair'})
    return str(path)


def head(cid: str, stamp: float) -> HeadState:
    x, y = CAMERAS[cid]
    return HeadState(mount_x=x, mount_y=y, mount_z=6.0, mount_yaw=math.pi / 2, camera_id=cid,
                     stamp=stamp)


def feature(k: int, dim: int = FEATURE_DIM) -> np.ndarray:
    f = np.random.default_rng(k).normal(size=dim).astype(np.float32)
    return f / np.linalg.norm(f)


def detection(cid: str, xy, k: int, conf: float = 0.6, truth_id: int = -1,
              dim: int = FEATURE_DIM) -> Detection:
    """Camera ``cid``'s detection of a person standing at ``xy`` (look ``k``)."""
    mx, my = CAMERAS[cid]
    d = math.hypot(xy[0] - mx, xy[1] - my)
    return Detection(class_name='person', confidence=conf, cx=320.0, cy=180.0, width=8.0,
                     height=20.0, image_width=640, image_height=360, truth_id=truth_id,
                     feature=feature(k, dim), bearing=math.atan2(xy[1] - my, xy[0] - mx),
                     elevation=-math.atan2(6.0, d), ground=(xy[0], xy[1], 0.0))


def frame(cid: str, truth_id: int = -1) -> list[Detection]:
    k = list(CAMERAS).index(cid)
    return [detection(cid, TARGETS[cid], k, truth_id=truth_id)]


def idle(stamp: float) -> LeaReport:
    return LeaReport(stamp=stamp)
