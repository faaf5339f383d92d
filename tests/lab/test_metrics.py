"""The evaluation metrics (metrics.py, eq. 15-19) on hand-computed episodes: every expected
number is written out with its arithmetic, and the episodes are chosen so that the plausible
wrong definitions (ACR over all steps pooled, VERA as a mean of shares, IAC over all targets
pooled, sample std, EAC over enhanced targets only, time-to-all over finished episodes only)
give different numbers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ptz_lab.metrics import (SUMMARY_KEYS, EpisodeRecord, acr, average_steps, eac, iac, summarise,
                             time_to_all, vera)


def episode_a() -> EpisodeRecord:
    """2 targets, 3 steps; both enhanced by step 3."""
    return EpisodeRecord(
        covered=[[1, 0], [1, 1], [1, 1]],            # rates 1/2, 1, 1
        enhanced=[[0, 0], [1, 0], [1, 1]],           # all enhanced at step 3 (t = 15 s)
        initial_confidence=[0.6, 0.4],               # mean 0.5
        final_confidence=[0.95, 0.9],                # mean 0.925
        step_times=[4.0, 9.0, 15.0])


def episode_b() -> EpisodeRecord:
    """4 targets, 2 steps; target 3 is never enhanced."""
    return EpisodeRecord(
        covered=[[1, 1, 1, 0], [1, 1, 1, 1]],        # rates 3/4, 1
        enhanced=[[0, 0, 0, 0], [1, 1, 1, 0]],       # 3 of 4 enhanced, never all
        initial_confidence=[0.5, 0.7, 0.3, 0.3],     # mean 1.8 / 4 = 0.45
        final_confidence=[0.9, 0.95, 0.92, 0.43],    # mean 3.2 / 4 = 0.8
        step_times=[5.0, 12.0])


def test_two_target_three_step_episode():
    a = [episode_a()]
    # ACR: (1/2 + 1 + 1) / 3 = 2.5 / 3
    assert acr(a) == pytest.approx(2.5 / 3)
    # VERA: 2 enhanced / 2 targets
    assert vera(a) == 1.0
    # IAC: (0.6 + 0.4) / 2 = 0.5; one episode: std 0
    assert iac(a) == pytest.approx((0.5, 0.0))
    # EAC: (0.95 + 0.9) / 2 = 0.925; std 0
    assert eac(a) == pytest.approx((0.925, 0.0))
    assert average_steps(a) == 3.0
    # all enhanced at the end of step 3: 15 s - 0 s
    t = time_to_all(a)
    assert (t.mean_s, t.reached, t.episodes, t.mean_reached_s) == (15.0, 1, 1, 15.0)


def test_four_target_episode_one_never_enhanced():
    b = [episode_b()]
    # ACR: (3/4 + 1) / 2 = 0.875
    assert acr(b) == pytest.approx(0.875)
    # VERA: 3 / 4
    assert vera(b) == pytest.approx(0.75)
    # IAC: (0.5 + 0.7 + 0.3 + 0.3) / 4 = 0.45
    assert iac(b) == pytest.approx((0.45, 0.0))
    # EAC over all 4 detected targets, the unenhanced one too: (0.9 + 0.95 + 0.92 + 0.43) / 4
    # = 3.2 / 4 = 0.8 (over the enhanced ones only it would be 2.77 / 3 = 0.9233)
    assert eac(b) == pytest.approx((0.8, 0.0))
    assert average_steps(b) == 2.0
    # never all enhanced: censored at its end, 12 s; reached by none
    t = time_to_all(b)
    assert t.mean_s == 12.0 and t.reached == 0 and t.episodes == 1
    assert math.isnan(t.mean_reached_s)


def test_two_episodes_of_different_lengths_and_target_counts():
    eps = [episode_a(), episode_b()]
    # ACR: per episode first: (2.5/3 + 0.875) / 2 = (0.83333 + 0.875) / 2 = 0.8541667
    # (pooled over the 5 steps it would be (0.5 + 1 + 1 + 0.75 + 1) / 5 = 0.85)
    assert acr(eps) == pytest.approx((2.5 / 3 + 0.875) / 2)
    assert acr(eps) != pytest.approx(0.85, abs=1e-3)
    # VERA: targets counted: (2 + 3) / (2 + 4) = 5/6 (mean of shares: (1 + 0.75)/2 = 0.875)
    assert vera(eps) == pytest.approx(5 / 6)
    # IAC: per-episode means 0.5 and 0.45: mean 0.475, population std |0.5 - 0.475| = 0.025
    # (pooled over the 6 targets: 2.8 / 6 = 0.4667; sample std: 0.0354)
    assert iac(eps) == pytest.approx((0.475, 0.025))
    # EAC: per-episode means 0.925 and 0.8: mean 0.8625, std 0.0625
    assert eac(eps) == pytest.approx((0.8625, 0.0625))
    # AS: (3 + 2) / 2
    assert average_steps(eps) == 2.5
    # time to all: a reached at 15 s, b censored at 12 s: (15 + 12) / 2 = 13.5
    t = time_to_all(eps)
    assert (t.mean_s, t.reached, t.episodes, t.mean_reached_s) == (13.5, 1, 2, 15.0)


def test_time_to_all_censored_at_the_budget():
    eps = [episode_a(), episode_b()]
    # b never finished and ran 12 s; with a 30 s budget it counts 30 s: (15 + 30) / 2 = 22.5
    t = time_to_all(eps, censor_at=30.0)
    assert (t.mean_s, t.reached, t.mean_reached_s) == (22.5, 1, 15.0)
    # a finished episode keeps its own time, even past the budget's floor
    assert time_to_all([episode_a()], censor_at=5.0).mean_s == 15.0
    # a budget shorter than the unfinished episode's run does not shorten it
    assert time_to_all([episode_b()], censor_at=5.0).mean_s == 12.0
    assert summarise(eps, censor_at=30.0)['time_to_all_s'] == 22.5
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match='censor_at'):
            time_to_all(eps, censor_at=bad)


def test_all_enhanced_at_step_two_with_a_late_start():
    ep = EpisodeRecord(
        covered=[[1, 1, 0], [1, 1, 1], [1, 1, 1]],
        enhanced=[[1, 0, 0], [1, 1, 1], [1, 1, 1]],
        initial_confidence=[0.8, 0.5, 0.6], final_confidence=[0.9, 0.9, 0.9],
        step_times=[102.0, 105.0, 109.0], start_time=100.0)
    # the end of step 2 is 105 s, the episode began at 100 s: 5 s (not 105, nor the end, 9)
    t = time_to_all([ep])
    assert t.mean_s == 5.0 and t.reached == 1 and t.mean_reached_s == 5.0


def test_target_never_detected_counts_for_vera_and_acr_not_for_iac_eac():
    ep = EpisodeRecord(
        covered=[[1, 0, 0], [1, 1, 0]],              # target 2 never seen: rates 1/3, 2/3
        enhanced=[[0, 0, 0], [1, 0, 0]],
        initial_confidence=[0.6, 0.2, None], final_confidence=[0.9, 0.5, None],
        step_times=[1.0, 2.0])
    # ACR: (1/3 + 2/3) / 2 = 0.5 (m = 3, all the scene's targets)
    assert acr([ep]) == pytest.approx(0.5)
    # VERA: 1 / 3 (the unseen target is a target not enhanced)
    assert vera([ep]) == pytest.approx(1 / 3)
    # IAC over the M_i = 2 detected targets: (0.6 + 0.2) / 2 = 0.4; EAC (0.9 + 0.5) / 2 = 0.7
    assert iac([ep]) == pytest.approx((0.4, 0.0))
    assert eac([ep]) == pytest.approx((0.7, 0.0))


def test_episode_without_detections_is_left_out_of_iac_eac():
    blind = EpisodeRecord(covered=[[0, 0]], enhanced=[[0, 0]],
                          initial_confidence=[None, None], final_confidence=[None, None],
                          step_times=[3.0])
    # IAC/EAC: only episode a has a C_i: (0.5, 0), (0.925, 0)
    assert iac([episode_a(), blind]) == pytest.approx((0.5, 0.0))
    assert eac([episode_a(), blind]) == pytest.approx((0.925, 0.0))
    # ACR still counts it: (2.5/3 + 0) / 2
    assert acr([episode_a(), blind]) == pytest.approx(2.5 / 6)
    m, s = iac([blind])
    assert math.isnan(m) and math.isnan(s)


def test_summarise_layout_and_values():
    s = summarise([episode_a(), episode_b()])
    assert tuple(s) == SUMMARY_KEYS
    assert s['ACR'] == pytest.approx((2.5 / 3 + 0.875) / 2)
    assert s['VERA'] == pytest.approx(5 / 6)
    assert (s['IAC_mean'], s['IAC_std']) == pytest.approx((0.475, 0.025))
    assert (s['EAC_mean'], s['EAC_std']) == pytest.approx((0.8625, 0.0625))
    assert s['AS'] == 2.5
    assert s['time_to_all_s'] == 13.5 and s['time_to_all_reached'] == 1
    assert s['episodes'] == 2 and isinstance(s['episodes'], int)
    for k in ('ACR', 'VERA'):
        assert 0.0 <= s[k] <= 1.0


def test_record_normalises_and_accepts_numpy():
    ep = EpisodeRecord(covered=np.array([[True, False]]), enhanced=np.zeros((1, 2), int),
                       initial_confidence=np.array([0.0, 1.0]),
                       final_confidence=(0.0, 1.0), step_times=np.array([0.5]))
    assert ep.covered.dtype == bool and ep.enhanced.dtype == bool
    assert ep.initial_confidence == (0.0, 1.0) and ep.steps == 1 and ep.num_targets == 2


GOOD = dict(covered=[[1, 0], [1, 1]], enhanced=[[0, 0], [1, 0]],
            initial_confidence=[0.5, 0.4], final_confidence=[0.9, 0.6], step_times=[1.0, 2.0])


@pytest.mark.parametrize('change, message', [
    (dict(enhanced=[[0, 0]]), 'shape'),                              # flags of different lengths
    (dict(covered=[[1, 0], [1]]), 'flags'),                          # ragged
    (dict(covered=[[1, 0, 1], [1, 1, 1]]), 'shape'),                 # 3 targets vs 2
    (dict(covered=[[1, 2], [1, 1]]), '0/1'),
    (dict(covered=[[1, 0]], enhanced=[[0, 0]], step_times=[1.0],
          initial_confidence=[0.5], final_confidence=[0.9]), '1 values for 2'),
    (dict(initial_confidence=[0.5, 1.2]), 'outside'),
    (dict(final_confidence=[-0.1, 0.6]), 'outside'),
    (dict(initial_confidence=[float('nan'), 0.4]), 'NaN'),
    (dict(final_confidence=[0.9, 'high']), 'not a number'),
    (dict(covered=np.zeros((0, 2)), enhanced=np.zeros((0, 2)), step_times=[]), 'no steps'),
    (dict(covered=np.zeros((2, 0)), enhanced=np.zeros((2, 0)),
          initial_confidence=[], final_confidence=[]), 'no targets'),
    (dict(enhanced=[[1, 0], [0, 0]]), 'cumulative'),
    (dict(initial_confidence=[0.5, None], final_confidence=[0.9, None]), 'covered'),
    (dict(covered=[[1, 0], [1, 0]], enhanced=[[0, 0], [0, 1]],
          initial_confidence=[0.5, None], final_confidence=[0.9, None]), 'enhanced'),
    (dict(final_confidence=[0.9, None]), 'both'),
    (dict(step_times=[1.0]), 'step_times'),
    (dict(step_times=[2.0, 1.0]), 'non-decreasing'),
    (dict(step_times=[1.0, 2.0], start_time=1.5), 'before start_time'),
    (dict(step_times=[1.0, float('inf')]), 'finite'),
])
def test_bad_records_raise(change, message):
    EpisodeRecord(**GOOD)                            # the unchanged record is fine
    with pytest.raises(ValueError, match=message):
        EpisodeRecord(**{**GOOD, **change})


@pytest.mark.parametrize('fn', [acr, vera, iac, eac, average_steps, time_to_all, summarise])
def test_no_episodes_or_wrong_type_raise(fn):
    with pytest.raises(ValueError, match='no episodes'):
        fn([])
    with pytest.raises(ValueError, match='not an EpisodeRecord'):
        fn([dict(GOOD)])


def test_one_vera_per_episode_and_no_vera_without_targets():
    from ptz_lab.metrics import enhanced_share
    from ptz_lab.record import EpisodeRecorder
    from ptz_sim_node.scenario import CameraSpec, Scenario
    from ptz_sim_node.world import World
    assert enhanced_share([True, False, False, True]) == 0.5
    with pytest.raises(ValueError, match='without targets'):
        enhanced_share([])
    empty = World(Scenario(name='empty', cameras=(CameraSpec(id='cam0'),), targets=()), seed=0)
    with pytest.raises(ValueError, match='no targets'):
        EpisodeRecorder(empty)
