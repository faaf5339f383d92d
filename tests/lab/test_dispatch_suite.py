"""The dispatch suite (ptz_sim_node.dispatch): its layout holds what its docstring promises,
checked against the exact per-camera ceiling (ptz_lab.ceiling) and the World itself."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ptz_lab.oracle import reachable_pairs
from ptz_sim_node import dispatch
from ptz_sim_node.confidence import DEFAULT_PARAMS
from ptz_sim_node.suites import SIZES, generate
from ptz_sim_node.world import World

INDICES = (0, 17, 58)          # 3, 4 and 8 cameras


@pytest.fixture(scope='module')
def scenes():
    return {i: generate('dispatch', 0, i) for i in INDICES}


def _seen_by(s, cams) -> np.ndarray:
    """[T] whether cameras ``cams`` (indices), never moving, see each target of ``s`` at some
    frame until the last arrival is in (noise-free score >= 0.3)."""
    w = World(s, seed=0)
    seen = np.zeros(len(s.targets), dtype=bool)
    while w.time < dispatch.ARRIVE_S[1] + 1.0:
        w.advance(0.1)
        seen |= np.max([w.expected_confidence(c) for c in cams], axis=0) >= 0.3
    return seen


def test_groups_cameras_reach_and_more_targets_than_cameras(scenes):
    assert SIZES['dispatch'] == 60
    for i, s in scenes.items():
        C = len(s.cameras)
        assert C == dispatch.CAMERA_COUNTS[i // dispatch.PER_GROUP]
        assert len(s.targets) == dispatch.num_targets(C) > C
        reach = {c.zoom_limits[1] for c in s.cameras}
        assert 4.0 in reach and 30.0 in reach, s.description     # a spotter and a long camera
        # Half short (rounded down), one long (scarce), the rest mid.
        zooms = sorted(c.zoom_limits[1] for c in s.cameras)
        assert zooms.count(4.0) == C // 2 and zooms.count(30.0) == 1
        assert zooms.count(12.0) == C - C // 2 - 1 >= 1
    # Target counts differ per group, so evaluate's per-count groups are the camera groups.
    assert len({dispatch.num_targets(c) for c in dispatch.CAMERA_COUNTS}) == len(dispatch.CAMERA_COUNTS)


def test_every_target_has_a_capable_camera_that_does_not_see_it_at_the_start(scenes):
    for s in scenes.values():
        reach = reachable_pairs(s)                     # exact: noise-free, frozen at the start
        lay = dispatch.Layout(s.cameras)
        assert reach.any(axis=0).all(), s.name         # the frozen ceiling is 100 %
        for j, t in enumerate(s.targets):
            start = lay.start_scores(t)
            # No camera that can enhance it sees it at the start, even through the noise ...
            assert (start[reach[:, j]] < dispatch.HIDDEN).all(), (s.name, j, start, reach[:, j])
            # ... and whoever sees it cannot enhance it.
            assert not (reach[:, j] & (start >= DEFAULT_PARAMS.detect_threshold)).any()


def test_spotted_targets_are_detected_and_arrivals_come_into_view(scenes):
    kinds = set()
    for s in scenes.values():
        lay = dispatch.Layout(s.cameras)
        start = np.array([lay.start_scores(t).max() for t in s.targets])
        spotted = start >= dispatch.SPOT
        kinds |= set(spotted.tolist())      # a small scene may draw no arrival; the three do
        # Nobody moves: an arrival is out of every view at first, then walks into a spotter's.
        seen = _seen_by(s, range(len(s.cameras)))
        for j, t in enumerate(s.targets):
            if not spotted[j]:
                assert start[j] < dispatch.HIDDEN and t.speed > 0, (s.name, j)
                assert seen[j], f'{s.name}: target {j} never comes into a start view'
    assert kinds == {True, False}


def test_every_capable_lens_has_work_of_its_own_and_arrivals_stay(scenes):
    """Each target is drawn for a mid or long camera that can enhance it, the least loaded
    first: every such camera can enhance some target; an arrival stops where it came in."""
    for s in scenes.values():
        reach = reachable_pairs(s)
        for c, cam in enumerate(s.cameras):
            if cam.zoom_limits[1] > dispatch.KINDS['short']['zoom_limits'][1]:
                assert reach[c].any(), (s.name, cam.id)
        lay = dispatch.Layout(s.cameras)
        for t in s.targets:
            if (lay.start_scores(t) < dispatch.HIDDEN).all():          # an arrival
                assert len(t.waypoints) == 1 and t.waypoints[0][2] >= dispatch.STAY_S


def test_watchers_see_nothing_at_the_start_and_arrivals_come_to_them(scenes):
    """Half the spotters (rounded down) watch for arrivals: their start views are empty, so a
    planner that sends them elsewhere misses what comes in; arrivals enter their views where
    a watcher's view can take one (all of them in these two scenes, 172 of the suite's 265 arrivals
    in scenes with watchers)."""
    counts = set()
    for s in scenes.values():
        watch = dispatch.watchers(s.cameras)
        shorts = [c for c in s.cameras if c.zoom_limits[1] == dispatch.KINDS['short']['zoom_limits'][1]]
        assert len(watch) == len(shorts) // 2
        counts.add(len(watch))
        if not watch:
            continue
        lay = dispatch.Layout(s.cameras)
        seen = _seen_by(s, watch)
        arrivals = []
        for j, t in enumerate(s.targets):
            start = lay.start_scores(t)
            assert (start[watch] < dispatch.HIDDEN).all(), (s.name, j, start)
            if (start < dispatch.HIDDEN).all():
                arrivals.append(j)
        assert arrivals and seen[arrivals].all(), (s.name, arrivals, seen)
    assert counts == {0, 1, 2}                   # 3, 4 and 8 cameras


def test_seeded_and_fresh(scenes):
    assert generate('dispatch', 0, 17) == scenes[17]
    other = generate('dispatch', 1, 17)
    assert other != scenes[17] and len(other.cameras) == len(scenes[17].cameras)


def test_best_expected_is_below_the_exact_ceiling():
    """The generator's reach estimate (aim at the centre, a zoom grid) claims no more than the
    ceiling's finer search finds (up to the grids' resolution), so its margins hold."""
    from ptz_lab.ceiling import scenario_ceiling
    s = generate('dispatch', 0, 0)
    for t_index, t in enumerate(s.targets):
        est = dispatch.best_expected(s.cameras, t)
        for c, cam in enumerate(s.cameras):
            exact = scenario_ceiling(dataclasses.replace(s, cameras=(cam,)))[t_index]
            assert est[c] <= exact + 1e-3, (t_index, c, est[c], exact)
            assert math.isfinite(est[c])
