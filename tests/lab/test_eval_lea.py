"""Cases are seeded and reproducible; the executor runs episodes on the simulator's World and the
evaluation scores the right target only, with the noise-free variant and the ceiling beside it;
eval_lea's command line writes the new keys and rejects bad arguments and seen seeds."""
import json
import subprocess

import pytest

from harness import executable
from ptz_lab.eval_lea import EVAL_CONFIG, make_policy, max_task_time, run_episode, summarise
from ptz_lab.lea_cases import make_cases
from ptz_lea_node.action import ActionConfig, ActionSpace


def test_cases_are_seeded_and_match_their_kind():
    a = make_cases('in_view', 12, seed=3)
    b = make_cases('in_view', 12, seed=3)
    assert [(c.source, c.target_id, c.bearing) for c in a] == [(c.source, c.target_id, c.bearing) for c in b]
    assert all(0.25 <= c.start_expected < 0.9 and len(c.scenario.cameras) == 1 for c in a)
    out = make_cases('out_of_view', 5, seed=3)
    assert all(c.start_expected == 0.0 and c.distance <= 250 for c in out)
    assert make_cases('in_view', 3, seed=4)[0].source != a[0].source or \
        make_cases('in_view', 3, seed=4)[0].bearing != a[0].bearing
    with pytest.raises(ValueError, match='kind'):
        make_cases('sideways', 3, seed=0)


def test_out_of_view_assignments_carry_the_trackers_measured_errors():
    """Out of view the assignment is truth plus a row of the fused tracker's errors (bearing,
    elevation, ln distance, velocity) from the shipped pool; 'gaussian' is the old model."""
    import math
    import numpy as np
    from ptz_lab.lea_cases import ERRORS_FILE, CaseConfig, error_pool
    from ptz_sim_node.world import World
    pool = error_pool('complex')
    assert pool.shape[1] == 6 and len(pool) > 1000
    blob = json.loads(ERRORS_FILE.read_text())
    assert blob['command'].startswith('python scripts/eval_association.py') and set(blob['suites']) == {'base', 'complex'}
    cases = make_cases('out_of_view', 6, seed=3, cfg=CaseConfig(suite='complex'))
    rows = {tuple(np.round(r[:5], 6)) for r in pool}
    moving = 0
    for c in cases:
        w = World(c.scenario, seed=c.world_seed)
        i = w.target_ids.index(c.target_id)
        b, e = w.bearing_to(0, w.target_center(c.target_id))
        d = float(np.linalg.norm(w.target_center(c.target_id) - w.cam.position[0]))
        err = (round(math.remainder(c.bearing - b, 2 * math.pi), 6), round(c.elevation - e, 6),
               round(math.log(c.distance / d), 6), round(c.velocity[0] - w.vel[i][0], 6),
               round(c.velocity[1] - w.vel[i][1], 6))
        assert any(all(abs(x - y) < 2e-6 for x, y in zip(err, r)) for r in rows), err
        moving += any(c.velocity)
    assert moving > 0
    old = make_cases('out_of_view', 6, seed=3, cfg=CaseConfig(suite='complex', errors='gaussian'))
    assert all(c.velocity == (0.0, 0.0) for c in old)
    with pytest.raises(ValueError, match='errors'):
        make_cases('out_of_view', 1, seed=3, cfg=CaseConfig(errors='exact'))


def test_rule_beats_noop_and_out_of_view_slews_first():
    space = ActionSpace(ActionConfig())
    cases = make_cases('in_view', 10, seed=7)
    rule = summarise([run_episode(c, make_policy('rule', space), space) for c in cases])
    noop = summarise([run_episode(c, make_policy('noop', space), space) for c in cases])
    assert rule['success_rate'] >= 0.8 > noop['success_rate']
    assert noop['success_rate'] == 0.0 and noop['success_rate_noise_free'] == 0.0
    assert rule['mean_confidence_gain'] > noop['mean_confidence_gain'] + 0.1
    ep = run_episode(make_cases('out_of_view', 1, seed=7)[0], make_policy('rule', space), space)
    assert ep.states[0] in ('SEARCHING', 'ENHANCING', 'DONE') and ep.start_confidence == 0.0
    assert ep.steps >= 1


def test_eval_lea_command_line(tmp_path):
    exe = str(executable('ptz_lab', 'eval_lea'))
    dest = tmp_path / 'eval.json'
    out = subprocess.run([exe, '--suite', 'complex', '--seed', '3', '--cases', '3',
                          '--policies', 'rule,zoom_only', '--kinds', 'in_view', '--out', str(dest)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    res = json.loads(dest.read_text())
    assert res == json.loads(out.stdout)
    assert (res['suite'], res['seed'], res['confirm_frames']) == ('complex', 3, 3)
    for name in ('rule', 'zoom_only'):
        r = res['results']['in_view'][name]
        assert r['episodes'] == 3 and 0 <= r['success_rate'] <= 1
        assert 0 <= r['success_rate_noise_free'] <= 1 and 'success_of_ceiling' in r
        # The layout of doc/evaluation.json, plus the time to success.
        assert {'mean_steps', 'mean_confidence_gain', 'final_states', 'wrong_target'} <= set(r)
        assert (r['mean_time_to_success_s'] is None) == (r['success_rate'] == 0)
        if r['mean_time_to_success_s'] is not None:
            assert r['mean_time_to_success_s'] == r['mean_sim_time_successful'] > 0
    c = res['ceiling']
    assert c['cases'] == 3 and 0 <= c['fraction'] <= 1 and c['per_kind']['in_view']['cases'] == 3
    # The bound for moving targets, with the LEA's budget; nothing beats it noise-free.
    m = res['ceiling_motion']
    assert res['moving_targets'] is True and m['cases'] == 3 and m['per_kind']['in_view']['cases'] == 3
    assert m['budget_s'] == max_task_time(EVAL_CONFIG)
    for r in res['results']['in_view'].values():
        assert r['success_rate_noise_free'] <= m['fraction'] and 'success_of_ceiling_motion' in r
    # Seeds training uses (100..999) or that select its checkpoint (50) are refused.
    for seed in ('100', '50'):
        bad = subprocess.run([exe, '--seed', seed, '--cases', '1'], capture_output=True,
                             text=True, timeout=60)
        assert bad.returncode == 2 and 'not unseen' in bad.stderr
    bad = subprocess.run([exe, '--policies', 'magic'], capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and 'unknown policy' in bad.stderr
    bad = subprocess.run([exe, '--policies', 'trained', '--weights', '/nonexistent.pt',
                          '--cases', '1'], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'does not exist' in bad.stderr and 'Traceback' not in bad.stderr
    bad = subprocess.run([exe, '--policies', 'rule', '--variants', 'x=/nonexistent.pt',
                          '--cases', '1'], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'does not exist' in bad.stderr
    bad = subprocess.run([exe, '--variants', 'nameonly'], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'NAME=PATH' in bad.stderr


def test_variants_are_rows_of_their_own_and_jobs_change_nothing():
    from ptz_lab.eval_lea import evaluate
    from ptz_lea_node.weights import DEFAULT_WEIGHTS
    one = evaluate(['rule'], ['in_view'], 4, 3, suite='complex', ceiling=False,
                   variants={'shipped': str(DEFAULT_WEIGHTS)})
    two = evaluate(['rule'], ['in_view'], 4, 3, suite='complex', ceiling=False,
                   variants={'shipped': str(DEFAULT_WEIGHTS)}, jobs=2)
    assert set(one['results']['in_view']) == {'rule', 'variant:shipped'}
    for name in one['results']['in_view']:
        a, b = one['results']['in_view'][name], two['results']['in_view'][name]
        a.pop('wall_s'), b.pop('wall_s')
        assert a == b


def test_lea_params_reach_every_row_and_bad_ones_are_refused(tmp_path):
    """--lea-param sets an lea_node parameter for the evaluation: it is in the JSON, it changes
    the episodes that use it (a search that watches each point takes longer to give up), and a
    bad name, type or value is a clear error."""
    from ptz_lab.eval_lea import evaluate
    def run(params):
        r = evaluate(['noop'], ['out_of_view'], 8, 3, suite='complex', ceiling=False,
                     details=True, lea_params=params)
        return r, [(e['final_state'], e['sim_time']) for e in
                   r['results']['out_of_view']['noop']['episodes_detail']]
    base, plain = run({})
    dwell, watched = run({'search_dwell': 2.0, 'search_pattern': 'centred'})
    assert dwell['lea_params'] == {'search_dwell': 2.0, 'search_pattern': 'centred'}
    assert base['lea_params'] == {}
    # Some of these targets are hidden or missed on arrival: their searches differ.
    assert any(s == 'LOST' for s, _ in plain) and watched != plain
    exe = str(executable('ptz_lab', 'eval_lea'))
    for arg, text in (('search_dwel=2', 'unknown'), ('search_dwell=abc', 'expected float'),
                      ('search_pattern=spiral', 'is not one of'), ('search_dwell=-1', 'search_dwell'),
                      ('nonsense', 'NAME=VALUE')):
        bad = subprocess.run([exe, '--cases', '1', '--lea-param', arg], capture_output=True,
                             text=True, timeout=60)
        assert bad.returncode == 2 and text in bad.stderr and 'Traceback' not in bad.stderr, bad.stderr
