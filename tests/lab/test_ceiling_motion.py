"""ceiling_motion: the share of targets some camera can bring to >= 0.9 at some frame within the
budget, on the targets' true paths, from the start poses at the heads' rates (issue 20)."""
import dataclasses
import math

import numpy as np
import pytest

from ptz_common.command import HeadCommand
from ptz_lab import eval_lea
from ptz_lab.ceiling import scenario_ceiling
from ptz_lab.ceiling_motion import (TargetTracks, _size_bound, frame_instants,
                                    scenario_ceiling_motion, target_ceiling_motion)
from ptz_lab.episode import play
from ptz_lab.lea_cases import CaseConfig, make_cases
from ptz_lab.option_env import OptionEnv, OptionEnvConfig
from ptz_lab.oracle import OraclePlanner
from ptz_lea_node.policies import make_policy
from ptz_sim_node import confidence as conf_model
from ptz_sim_node.scenario import OccluderSpec, TargetSpec
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World
from sim.simtools import DEG, one_camera, person


def building(x, y, length, width, height=20.0):
    return OccluderSpec(kind='building', position=(x, y), size=(length, width), height=height)


@pytest.fixture
def first_hits(monkeypatch):
    """Every World made while the fixture is active records, per target, the first frame at
    which some camera that took it scored >= 0.9 noise-free (inf: never)."""
    worlds = []
    take = World._take_frame

    def recording(self, due, first=False):
        take(self, due, first)
        if first:
            self.first_hit = np.full(self.num_targets, math.inf)
            worlds.append(self)
        hit = (self.view().expected[due] >= 0.9).any(axis=0)
        self.first_hit = np.where(hit & np.isinf(self.first_hit), self.time, self.first_hit)

    monkeypatch.setattr(World, '_take_frame', recording)
    return worlds


def test_target_tracks_are_where_the_world_puts_the_targets():
    s = generate('complex', 0, 90)                      # paths with stops, a 15 m/s vehicle
    w = World(s, seed=0)
    tracks = TargetTracks(s, range(len(s.targets)))
    for t, _ in frame_instants(np.array([c.frame_rate for c in s.cameras]), 20.0):
        w.advance(t - w.time)
        tracks.advance_to(t)
        np.testing.assert_allclose(tracks.xy, w.xy, atol=1e-9)
        np.testing.assert_allclose(tracks.vel, w.vel, atol=1e-9)
    assert w.time == pytest.approx(20.0)


def test_no_run_on_the_world_reaches_a_target_earlier_than_ceiling_motion(first_hits):
    """The bound against real runs: the oracle on complex scenes, the rule LEA on complex
    single-camera cases (its budget, the longest task). Every frame at which the World scored a
    target >= 0.9 is at or after ceiling_motion's first time; every enhanced target (noisy or
    noise-free) is reachable."""
    env = OptionEnv(OptionEnvConfig(suite='complex', end_when='all_enhanced', max_steps=10,
                                    max_episode_time=30.0, features=False))
    planner = OraclePlanner(env)
    checked = []
    for i in (70, 90, 99):
        s = generate('complex', 0, i)
        play(planner, env, seed=i, options={'scenario': s, 'world_seed': i})
        checked.append((env.world, scenario_ceiling_motion(s, 30.0), None))
    cfg = eval_lea.EVAL_CONFIG
    space = cfg.action_space()
    rule = make_policy('rule', space, None, cfg.rule_zoom_time)
    for case in make_cases('out_of_view', 6, 0, CaseConfig(features=False, suite='complex')):
        idx = [x.id for x in case.scenario.targets].index(case.target_id)
        eval_lea.run_episode(case, rule, space, cfg, features=False)
        checked.append((first_hits[-1], target_ceiling_motion(case.scenario, idx, eval_lea.max_task_time(cfg)), idx))
    hits = 0
    for w, m, idx in checked:
        sel = slice(None) if idx is None else [idx]
        seen = w.first_hit[sel]
        assert np.all(m.reachable | np.isinf(seen)), (w.scenario.name, seen, m)
        assert np.all(m.reachable | ~w.enhanced()[sel]) and np.all(m.reachable | ~w.enhanced_noise_free()[sel])
        assert np.all(~np.isfinite(seen) | (m.first_time <= seen + 1e-9)), (w.scenario.name, seen, m.first_time)
        hits += int(np.isfinite(seen).sum())
    assert hits >= 12            # the runs did reach targets: the comparison has something to compare


def test_static_targets_with_a_long_budget_are_the_frozen_ceiling():
    scenes = [generate('base', 0, i) for i in (0, 60, 120)]
    # The complex scenes with their targets stopped: occluders and haze, one target hidden.
    for i in (21, 40, 75):
        s = generate('complex', 0, i)
        scenes.append(dataclasses.replace(s, targets=tuple(
            dataclasses.replace(t, speed=0.0, waypoints=()) for t in s.targets)))
    frozen = [scenario_ceiling(s) >= 0.9 for s in scenes]
    assert not all(f.all() for f in frozen)            # some target no camera can enhance
    for s, f in zip(scenes, frozen):
        m = scenario_ceiling_motion(s, 60.0)
        np.testing.assert_array_equal(m.reachable, f, err_msg=s.name)


def track(scenario, zoom, until=30.0):
    """A scripted head on the World: aim at the target every frame at ``zoom``; the first
    frame scoring >= 0.9 (inf: none)."""
    w = World(scenario, seed=0)
    while w.time < until - 1e-9:
        pan, tilt = w.pan_tilt_towards(0, w.target_center(0))
        w.command(0, HeadCommand.absolute(pan, tilt, zoom))
        w.advance(0.1)
        if w.expected_confidence(0)[0] >= 0.9:
            return w.time
    return math.inf


IDEAL_HEAD = dict(max_pan_accel=math.inf, max_tilt_accel=math.inf, max_zoom_accel=math.inf,
                  focus_time=0.0)


@pytest.mark.parametrize('head, slack', [({}, 1.5), (IDEAL_HEAD, 0.7)], ids=['real head', 'ideal head'])
@pytest.mark.parametrize('where, zoom', [
    ((60 * math.cos(150 * DEG), 60 * math.sin(150 * DEG)), 4.0),     # pan 150 deg up: a 15 s slew
    ((60 * math.cos(150 * DEG), -60 * math.sin(150 * DEG)), 4.0),    # and down
    ((7.0, 0.0), 1.0),                                               # tilt down 33 deg
    ((400.0, 0.0), 20.0),                                            # ahead, far: zoom time
], ids=['pan up', 'pan down', 'tilt', 'zoom'])
def test_a_target_reached_only_after_a_slew_or_zoom_needs_the_budget(where, zoom, head, slack):
    """Each axis's reach: the first time is when the head can first have got there, no later
    than a scripted head following the target does it, and a budget just short of it reaches
    nothing. The real head is later by its acceleration and refocusing; a head without either
    (the bound's relaxation) is later only by stopping on the target instead of a little
    before it."""
    s = one_camera([person(0, *where)], **head)
    reached = track(s, zoom)
    m = scenario_ceiling_motion(s, 30.0)
    assert m.reachable[0] and m.camera[0] == 0
    assert m.first_time[0] <= reached <= m.first_time[0] + slack
    short = scenario_ceiling_motion(s, m.first_time[0] - 0.05)
    assert not short.reachable[0] and math.isnan(short.first_time[0]) and short.camera[0] == -1
    assert scenario_ceiling_motion(s, m.first_time[0]).reachable[0]


def test_a_target_reachable_only_late_or_only_early_follows_its_path():
    # Walks out from behind a building after ~8 s: the frozen ceiling says never.
    emerging = one_camera([person(0, 80.0, 0.0, speed=1.5, heading=math.pi / 2)],
                          occluders=[building(40.0, 0.0, 10.0, 10.0)])
    reached = track(emerging, zoom=4.0)
    assert scenario_ceiling(emerging)[0] < 0.05
    assert not scenario_ceiling_motion(emerging, 5.0).reachable[0]
    m = scenario_ceiling_motion(emerging, 30.0)
    assert m.reachable[0] and 5.0 < m.first_time[0] <= reached < 30.0
    # Walks behind a long building at ~7 s while the head, starting 120 deg away, still turns:
    # the frozen ceiling says yes, no budget helps; facing it, the head gets there at once.
    leaving = one_camera([person(0, 50.0, 0.0, speed=2.0)], occluders=[building(70.0, 0.0, 10.0, 40.0)],
                         pan=-120 * DEG)
    assert scenario_ceiling(leaving)[0] >= 0.9
    assert not scenario_ceiling_motion(leaving, 60.0).reachable[0] and track(leaving, 2.0) == math.inf
    facing = dataclasses.replace(leaving, cameras=(dataclasses.replace(leaving.cameras[0], pan=0.0),))
    assert scenario_ceiling_motion(facing, 5.0).first_time[0] <= track(facing, 2.0) < 5.0


def test_a_head_that_follows_a_fast_target_counts_its_smaller_blur():
    """A vehicle crossing at 8 m/s, 60 m out, seen only near the crossing (pan limits +-10 deg):
    a still head's blur keeps it under 0.9, a head panning with it is sharp enough. The bound
    must count the head that follows it."""
    s = one_camera([TargetSpec(id=0, class_name='vehicle', position=(60.0, -60.0), speed=8.0,
                               heading=math.pi / 2)], pan_limits=(-10 * DEG, 10 * DEG))
    for zoom in (3.0, 4.0, 6.0):                       # held still on the crossing
        w = World(s, seed=0)
        w.command(0, HeadCommand.absolute(*w.pan_tilt_towards(0, (60.0, 0.0, 0.75)), zoom))
        peak = 0.0
        while w.time < 20.0:
            w.advance(0.1)
            peak = max(peak, float(w.expected_confidence(0)[0]))
        assert 0.5 < peak < 0.9
    reached = track(s, zoom=4.0)
    m = scenario_ceiling_motion(s, 30.0)
    assert reached < 30.0 and m.reachable[0] and m.first_time[0] <= reached


def test_the_pruning_bound_is_above_every_box_height():
    """Frames are skipped when c_max x size term x close-up penalty can nowhere reach the
    threshold; that bound must hold for every box height, hard targets and haze included."""
    p = conf_model.DEFAULT_PARAMS
    H = 1080.0
    h = np.geomspace(1.0, 5 * H, 4001)[:, None, None]
    difficulty = np.array([0.0, 0.5, 1.0])[None, :, None]
    depth = np.array([0.0, 0.5, 2.0])[None, None, :]
    # Every other factor at its best: centred, whole, unoccluded, sharp.
    conf = p.c_max * conf_model.size_term(h, difficulty, p, depth) * \
        (1.0 - p.close_drop * np.clip((h / H - p.close_start) / (1.0 - p.close_start), 0.0, 1.0))
    bound = _size_bound(p, H, difficulty, depth)
    assert np.all(conf <= bound + 1e-12)
    assert np.all(conf.max(axis=0) >= bound - 0.01)      # and close to the best: it prunes


def test_errors_name_the_problem():
    s = one_camera([person(0, 60.0, 0.0)])
    with pytest.raises(ValueError, match='no targets'):
        scenario_ceiling_motion(one_camera([]), 30.0)
    for bad in (-1.0, math.nan, math.inf, '30', True):
        with pytest.raises(ValueError, match='budget'):
            scenario_ceiling_motion(s, bad)
    with pytest.raises(ValueError, match='targets'):
        scenario_ceiling_motion(s, 30.0, targets=[1])
    with pytest.raises(IndexError, match='target_index'):
        target_ceiling_motion(s, 1, 30.0)
    # Budget 0: the start pose at frame 0 only, which is not aimed at this one.
    assert not scenario_ceiling_motion(one_camera([person(0, 60.0, 25.0)]), 0.0).reachable[0]
