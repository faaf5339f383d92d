"""Occluders block lines of sight: a tree between camera and target hides it; a low rock hides
only its lower part; a building hides what stands behind it; a tree off the line does nothing."""
import math

import pytest

from ptz_sim_node.scenario import OccluderSpec
from ptz_sim_node.world import World
from simtools import one_camera, person, tree


def occluded(occluders, x=100.0, y=0.0):
    w = World(one_camera([person(0, x, y)], occluders=occluders, tilt=-math.atan2(6, x)), seed=0)
    return w, float(w.view().occluded[0, 0])


def test_tree_on_the_line_of_sight_hides_the_target():
    w, f = occluded([tree(60.0, 0.0, radius=2.5, height=12.0)])
    assert f == 1.0
    assert w.expected_confidence(0)[0] == 0.0 and w.detections(0) == []
    assert w.truth().targets[0].visible_in == ()


def test_tree_beside_the_line_of_sight_does_nothing():
    _, f = occluded([tree(60.0, 8.0, radius=2.0)])
    assert f == 0.0


def test_low_rock_hides_only_the_lower_part():
    rock = OccluderSpec(kind='rock', position=(97.0, 0.0), height=0.8, radius=1.0)
    w, f = occluded([rock])
    assert 0.0 < f < 1.0
    clear = World(one_camera([person(0, 100.0, 0.0)], tilt=-math.atan2(6, 100)), seed=0)
    assert 0 < w.expected_confidence(0)[0] < clear.expected_confidence(0)[0]


def test_building_hides_the_target_behind_it_but_not_beside_it():
    house = OccluderSpec(kind='building', position=(70.0, 0.0), height=8.0, size=(10.0, 6.0), yaw=0.3)
    _, behind = occluded([house])
    _, beside = occluded([house], x=100.0, y=40.0)
    assert behind == 1.0 and beside == 0.0


def test_a_tall_camera_sees_over_a_low_wall():
    wall = OccluderSpec(kind='building', position=(20.0, 0.0), height=2.0, size=(1.0, 20.0))
    # From 6 m the sight line to the target's feet at 100 m passes 20 m out at 4.8 m height.
    _, f = occluded([wall])
    assert f == 0.0
    w = World(one_camera([person(0, 100.0, 0.0)], occluders=[wall], height=1.5), seed=0)
    assert w.view().occluded[0, 0] == pytest.approx(1.0)


def test_occlusion_follows_moving_targets():
    w = World(one_camera([person(0, 100.0, -20.0, heading=math.pi / 2, speed=2.0)],
                         occluders=[tree(50.0, 0.0, radius=2.0, height=12.0)]), seed=0)
    seen = []
    for _ in range(20):
        w.advance(1.0)
        seen.append(float(w.view().occluded[0, 0]))
    assert seen[0] == 0.0 and max(seen) == 1.0 and seen[-1] == 0.0


def test_cache_culls_exactly():
    """OcclusionCache (static poles and occluders cached, only candidate occluders tested) gives
    exactly the full test's fractions, also when only the moving targets are recomputed."""
    import numpy as np
    from ptz_sim_node.batch import BatchSim
    from ptz_sim_node.occlusion import OcclusionCache, occluded_fraction
    from ptz_sim_node.suites import generate
    b = BatchSim([generate('complex', 0, i) for i in range(0, 100, 2)], seed=0)
    cache = OcclusionCache(b.cam.position, b.occ)
    prev = cache.fraction(b.xy, b.heading, b.tgt.size)
    for _ in range(4):
        b.advance(2.5)
        full = occluded_fraction(b.cam.position, b.xy, b.heading, b.tgt.size, b.occ)
        assert (full > 0).any()
        np.testing.assert_array_equal(cache.fraction(b.xy, b.heading, b.tgt.size), full)
        prev = cache.fraction(b.xy, b.heading, b.tgt.size, prev, b.speed > 0)
        np.testing.assert_array_equal(prev, full)


def test_world_keeps_occlusion_exact_while_targets_move():
    import numpy as np
    from ptz_sim_node.occlusion import occluded_fraction
    from ptz_sim_node.suites import generate
    for i in range(0, 100, 11):
        w = World(generate('complex', 0, i), seed=0)
        for _ in range(25):
            w.advance(0.7)
            full = occluded_fraction(w.cam.position, w.xy, w.heading, w.tgt.size, w.occ)
            # The frame computes occlusion only where it matters, for the pairs in view.
            v = w.view()
            np.testing.assert_array_equal(v.occluded[v.in_view], full[v.in_view])
            np.testing.assert_array_equal(w.occluded_fraction(), full)
