"""The paper's qualitative cases (figures 9-12) with the shipped GPA (gpa.pt, the pair planner's
seed 2) and each of the pair planner's three seeds (issue 22), and the shipped LEA, on the
shipped scenarios of those figures. Truth is read only here, to name which target each
assignment went to (the nearest true target to the assignment's fused position)."""
from __future__ import annotations

import numpy as np
import pytest

from ptz_common.assignment import NO_TARGET
from ptz_gpa_node.planner import SHIPPED_WEIGHTS, load_planner
from ptz_lab.option_env import OptionEnv, OptionEnvConfig
from ptz_sim_node.catalog import resolve

pytestmark = pytest.mark.skipif(not SHIPPED_WEIGHTS.is_file(), reason='no shipped GPA weights')
WEIGHTS = ('gpa.pt', 'pair_s1.pt', 'pair_s2.pt', 'pair_s3.pt')


@pytest.fixture(params=WEIGHTS)
def weights(request):
    return SHIPPED_WEIGHTS.parent / request.param


def episode(weights, name: str, seed: int = 0, steps: int | None = None, full: bool = False):
    """Run the figure's scenario with the shipped planner; returns (per decision: camera id ->
    true target index or None, the last info). ``full``: all 10 planner steps, without the
    paper's early end (mean confidence >= 0.8 twice), so that "in turn" has time to happen."""
    env = OptionEnv(OptionEnvConfig(scenarios=(resolve(name),), done_steps=100 if full else 2))
    obs, info = env.reset(seed=seed, options={'scenario': 0})
    planner = load_planner(weights)
    planner.reset()
    graph = planner.observe(obs)
    truth = np.array([t.position for t in env.world.scenario.targets])
    decisions, done, step = [], False, 0
    while not done and (steps is None or step < steps):
        step += 1
        d = planner.decide(graph, step)
        row = {}
        for a in d.assignments.assignments:
            if a.target_id == NO_TARGET or a.world_position is None:
                row[a.camera_id] = None
            else:
                row[a.camera_id] = int(np.argmin(np.linalg.norm(truth - np.array(a.world_position[:2]), axis=1)))
        decisions.append(row)
        obs, _, terminated, truncated, info = env.step(d.assignments)
        graph = planner.observe(obs)
        done = terminated or truncated
    return decisions, info


def test_figure9_three_spread_targets_one_per_camera(weights):
    first = episode(weights, 'figure9_spread', steps=1)[0][0]
    assert sorted(first.values()) == [0, 1, 2], first


def test_figure10_an_empty_camera_takes_one_of_two_in_one_view(weights):
    decisions, info = episode(weights, 'figure10_shared_view', full=True)
    first = decisions[0]
    # cam1 and cam2 see neither target at the start; at least one of them is sent to one.
    assert {first['cam1'], first['cam2']} & {0, 1}, first
    assert all(info['enhanced']), info['enhanced']


def test_figure11_idle_cameras_double_up(weights):
    first = episode(weights, 'figure11_two_targets', steps=1)[0][0]
    assert None not in first.values(), first
    assert set(first.values()) == {0, 1}, first


def test_figure12_the_fourth_target_is_enhanced_in_turn(weights):
    decisions, info = episode(weights, 'figure12_four_targets', full=True)
    waiting = {0, 1, 2, 3} - set(decisions[0].values())
    assert waiting, decisions[0]          # three cameras, four targets: one at least waits
    # A later decision sends a camera to each waiting target, and all four are enhanced.
    for t in waiting:
        assert any(t in d.values() for d in decisions[1:]), decisions
    assert all(info['enhanced']), info['enhanced']
