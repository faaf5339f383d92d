"""Targets on piecewise paths with turns and stops (motion.py), exact in time, in World and
BatchSim alike, and loadable from YAML."""
import math

import numpy as np
import pytest

from ptz_sim_node.batch import BatchSim
from ptz_sim_node.scenario import ScenarioError, load_scenario, scenario_to_dict
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.world import World
from simtools import one_camera, person


def walker(speed=1.0, waypoints=((20.0, 0.0, 2.0), (20.0, 10.0, 0.0))):
    return one_camera([person(0, 0.0, 0.0, speed=speed, waypoints=waypoints)])


def test_walks_legs_turns_stops_and_loops():
    w = World(walker(), seed=0)
    assert w.heading[0] == pytest.approx(0.0)              # faces its first leg
    w.advance(10.0)
    assert w.xy[0] == pytest.approx([10.0, 0.0])
    w.advance(11.0)                                        # 20 m reached at 20 s, waiting 2 s
    assert w.xy[0] == pytest.approx([20.0, 0.0]) and w.truth().targets[0].speed == 0.0
    w.advance(2.0)                                         # pause over at 22 s, 1 m up the 2nd leg
    assert w.xy[0] == pytest.approx([20.0, 1.0]) and w.heading[0] == pytest.approx(math.pi / 2)
    assert w.truth().targets[0].speed == pytest.approx(1.0)
    w.advance(9.0 + 10.0)                                  # the way back to the start: 10 m of 22.4
    back = np.array([20.0, 10.0]) + 10.0 * np.array([-20.0, -10.0]) / math.hypot(20, 10)
    assert w.xy[0] == pytest.approx(back)
    w.advance(math.hypot(20, 10) - 10.0 + 5.0)             # round the loop again
    assert w.xy[0] == pytest.approx([5.0, 0.0])


def test_one_long_advance_equals_many_short_ones():
    s = generate('complex', 0, 70)
    a, b = World(s, seed=0), World(s, seed=0)
    a.advance(30.0)
    for _ in range(300):
        b.advance(0.1)
    np.testing.assert_allclose(a.xy, b.xy, atol=1e-7)
    np.testing.assert_allclose(a.heading, b.heading, atol=1e-7)


def test_complex_suite_speeds_and_paths():
    people, vehicles, paths, stops = [], [], 0, 0
    for i in range(0, SIZES['complex'], 3):
        for t in generate('complex', 0, i).targets:
            if t.speed > 0:
                (people if t.class_name == 'person' else vehicles).append(t.speed)
                paths += bool(t.waypoints)
                stops += any(p > 0 for _, _, p in t.waypoints)
    assert 0.5 <= min(people) and max(people) <= 2.0 and 3.0 <= min(vehicles) and max(vehicles) <= 15.0
    assert paths == len(people) + len(vehicles) and stops > 0.3 * paths


def test_batch_follows_the_same_paths():
    sc = [generate('complex', 0, i) for i in (70, 80, 90)]
    b = BatchSim(sc, seed=0)
    ws = [World(s, seed=0) for s in sc]
    for dt in (0.7, 3.0, 0.2, 5.5):
        b.advance(dt)
        for w in ws:
            w.advance(dt)
    for n, w in enumerate(ws):
        np.testing.assert_allclose(b.xy[n, :w.num_targets], w.xy, atol=1e-9)


def test_waypoints_load_and_validate():
    d = scenario_to_dict(walker())
    d['targets'][0]['waypoints'] = [[20.0, 0.0], [20.0, 10.0, 3.0]]
    t = load_scenario(d).targets[0]
    assert t.waypoints == ((20.0, 0.0, 0.0), (20.0, 10.0, 3.0))
    d['targets'][0]['waypoints'] = [[20.0]]
    with pytest.raises(ScenarioError, match=r'^targets\[0\]\.waypoints\[0\]: must be \[x, y\]'):
        load_scenario(d)
    d['targets'][0]['waypoints'] = [[20.0, 0.0, -1.0]]
    with pytest.raises(ScenarioError, match=r'^targets\[0\]\.waypoints\[0\]\.pause: must be >= 0'):
        load_scenario(d)
    d['targets'][0]['waypoints'] = [[1e6, 0.0]]
    with pytest.raises(ScenarioError, match=r'^targets\[0\]\.waypoints\[0\]: .* outside bounds'):
        load_scenario(d)
    d['targets'][0].update(waypoints=[[20.0, 0.0]], speed=0.0)
    with pytest.raises(ScenarioError, match=r'^targets\[0\]\.speed: a target with waypoints needs speed > 0'):
        load_scenario(d)
