"""Association measured against simulator truth (motmetrics): a short base-suite run must keep
identities (IDF1 above a measured floor), the scoring must be able to fail, and the CLI prints
the JSON it documents. The tracker's blindness to truth ids is checked on simulator input."""
from __future__ import annotations

import dataclasses
import importlib.util
import io
import json
from contextlib import redirect_stdout

import numpy as np
import pytest

from harness import ROOT
from ptz_gpa_node.observation import PlannerInput
from ptz_gpa_node.tracks import GlobalTracker
from ptz_lab.association_eval import (EvalConfig, evaluate, planner_input, run_scenario,
                                      scenario_indices)
from ptz_lea_node.features import FeatureExtractor
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World

SHORT = EvalConfig(duration=30.0)

# Measured with SHORT on seed 0, scenarios at indices 0/50/100 (base) and 0/33/66 (complex),
# i.e. 2/3/4 targets, 30 s each with scanning cameras: IDF1 1.000 (base) and 0.987 (complex);
# seeds 1 and 2 gave 0.994/0.993 and 0.994/0.980. The floors leave a margin for changes that
# should not matter; without the foot point's centre-depth correction base drops to ~0.93.
IDF1_FLOOR = {'base': 0.95, 'complex': 0.90}


def test_scenario_indices_cover_the_target_counts():
    assert scenario_indices('base', 3) == [0, 50, 100]
    assert scenario_indices('complex', 3) == [0, 33, 66]
    with pytest.raises(ValueError):
        scenario_indices('base', 0)


@pytest.mark.parametrize('suite', ['base', 'complex'])
def test_association_keeps_identities(suite):
    res = evaluate(suite, 0, 3, SHORT)
    o = res['overall']
    assert o['num_objects'] > 100                    # it scored something
    assert o['idf1'] >= IDF1_FLOOR[suite], o
    assert o['recall'] >= 0.9 and o['precision'] >= 0.9, o
    assert set(res['per_scenario']) == set(res['scenarios'])


def test_scoring_can_fail():
    # The same run scored with a 1 cm match distance: foot points are never that close, so
    # identities cannot be confirmed and recall collapses.
    acc, _ = run_scenario(generate('base', 0, 50), 50, dataclasses.replace(SHORT, match_distance=0.01,
                                                                         duration=10.0),
                          FeatureExtractor())
    ev = acc.mot_events
    matched = int((ev['Type'] == 'MATCH').sum())
    missed = int((ev['Type'] == 'MISS').sum())
    assert missed > 10 * max(matched, 1)


def test_truth_id_scrambling_leaves_the_output_identical():
    scenario = generate('complex', 0, 70)
    rng = np.random.default_rng(0)

    def run(scramble: bool):
        world, tracker, feats, outs = World(scenario, seed=1), GlobalTracker(), FeatureExtractor(), []
        for _ in range(20):
            inp = planner_input(world, feats)
            if scramble:
                inp = PlannerInput(stamp=inp.stamp, cameras=tuple(dataclasses.replace(
                    c, detections=tuple(d.with_(truth_id=int(rng.integers(-1, 99))) for d in c.detections))
                    for c in inp.cameras))
            outs.append([(t.id, t.position, t.velocity, t.sightings, t.feature.tolist()
                          if t.feature is not None else None) for t in tracker.update(inp)])
            world.advance(0.5)
        return outs

    plain = run(False)
    assert sum(len(o) for o in plain) > 20
    assert plain == run(True)


def test_cli_prints_json():
    spec = importlib.util.spec_from_file_location('eval_association', ROOT / 'scripts' / 'eval_association.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    buf = io.StringIO()
    with redirect_stdout(buf):
        assert mod.main(['--suite', 'complex', '--scenarios', '1', '--duration', '3']) == 0
    out = json.loads(buf.getvalue())
    o = out['suites']['complex']['overall']
    for key in ('idf1', 'mota', 'num_switches', 'precision', 'recall'):
        assert key in o
    assert out['config']['duration'] == 3.0
