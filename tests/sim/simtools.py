"""Small scenarios for the simulator tests (importable as ``simtools`` from tests/sim)."""
from __future__ import annotations

import math

from ptz_sim_node.scenario import CameraSpec, OccluderSpec, Scenario, TargetSpec

DEG = math.pi / 180


def one_camera(targets=(), occluders=(), visibility_km=math.inf, **cam) -> Scenario:
    """A camera on a 6 m pole at the origin looking along +x (mount_yaw 0), pan/tilt 0, zoom 1."""
    spec = dict(id='cam0', position=(0.0, 0.0), height=6.0, mount_yaw=0.0)
    spec.update(cam)
    return Scenario(name='test', cameras=(CameraSpec(**spec),), targets=tuple(targets),
                    occluders=tuple(occluders), visibility_km=visibility_km)


def person(tid=0, x=100.0, y=0.0, **kw) -> TargetSpec:
    return TargetSpec(id=tid, class_name='person', position=(x, y), **kw)


def tree(x, y, radius=2.0, height=10.0) -> OccluderSpec:
    return OccluderSpec(kind='tree', position=(x, y), height=height, radius=radius)
