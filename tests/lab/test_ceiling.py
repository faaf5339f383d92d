"""The ceiling: the share of a suite's targets some camera can bring to >= 0.9 at all (noise-free,
targets frozen at start). Base 100 %, complex >= 95 % (issue 9)."""
import numpy as np
import pytest

from ptz_lab.ceiling import suite_ceiling, target_ceiling
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World
from sim.simtools import one_camera, person, tree


def test_base_suite_ceiling_is_everything_and_complex_at_least_95_percent():
    base = suite_ceiling('base', 0)
    assert base['total'] == 450 and base['fraction'] == 1.0
    complex_ = suite_ceiling('complex', 0)
    assert complex_['total'] > 250 and complex_['fraction'] >= 0.95, complex_['unreachable']


def test_target_ceiling_is_what_the_world_reaches_at_its_best_pose():
    s = generate('complex', 0, 5)
    w = World(s, seed=0)
    for t in s.targets:
        w.set_target_state(t.id, speed=0.0)
    for i, t in enumerate(s.targets):
        best = 0.0
        for c in range(len(s.cameras)):
            pan, tilt = w.pan_tilt_towards(c, w.target_center(t.id))
            h = w.head_state(c)
            # Where an absolute move would leave the head, still (set_head_pose does not clamp;
            # the slew itself is the head model's, tested with it).
            pan, tilt = np.clip(pan, h.pan_min, h.pan_max), np.clip(tilt, h.tilt_min, h.tilt_max)
            for z in np.geomspace(1, 30, 12):
                w.set_head_pose(c, float(pan), float(tilt), float(np.clip(z, h.zoom_min, h.zoom_max)))
                best = max(best, float(w.expected_confidence(c)[i]))
        assert best - 1e-9 <= target_ceiling(s, i) <= best + 0.02


def test_a_target_hidden_from_every_camera_is_unreachable():
    s = one_camera([person(0, 100.0, 0.0)], occluders=[tree(50.0, 0.0, radius=3.0, height=30.0)])
    assert target_ceiling(s, 0) < 0.05
    with pytest.raises(IndexError, match='target_index'):
        target_ceiling(s, 1)
