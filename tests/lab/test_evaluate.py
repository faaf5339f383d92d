"""The evaluate command: shipped suite files, scenario selection, the JSON layout, clear
errors, and tables and charts whose content follows the results."""
import json

import numpy as np
import pytest

from ptz_lab import evaluate as ev
from ptz_lab.report import markdown, plots
from ptz_sim_node.suites import SIZES, generate

SUMMARY = {'ACR', 'VERA', 'IAC_mean', 'IAC_std', 'EAC_mean', 'EAC_std', 'AS', 'time_to_all_s',
           'episodes'}


@pytest.mark.parametrize('suite', sorted(SIZES))
def test_shipped_suite_files_are_the_generator_at_seed_0(suite):
    scenarios = ev.load_suite(suite, None)
    assert len(scenarios) == SIZES[suite]
    # Dispatch's 8-camera scenes take seconds each to draw (rejection sampling): not the last.
    picks = (0, SIZES[suite] // 2) if suite == 'dispatch' else (0, SIZES[suite] // 2, SIZES[suite] - 1)
    for i in picks:
        assert scenarios[i] == generate(suite, 0, i), (
            f'{suite}[{i}] differs from the generator: rerun scripts/make_eval_suites.py')


def test_select_takes_the_first_k_of_each_target_count():
    groups = ev.select(ev.load_suite('base', None), 3)
    assert list(groups) == [2, 3, 4]
    assert [i for i, _ in groups[3]] == [50, 51, 52]
    assert all(len(s.targets) == t for t, items in groups.items() for _, s in items)


def test_bad_configuration_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(ValueError, match='methods'):
        ev.EvalConfig(methods=('gnn', 'magic')).validate()
    with pytest.raises(ValueError, match='per-count'):
        ev.EvalConfig(per_count=0).validate()
    with pytest.raises(ValueError, match='lea-weights: no file'):
        ev.EvalConfig(lea_weights=str(tmp_path / 'none.pt')).validate()
    with pytest.raises(SystemExit) as exc:
        ev.main(['--methods', 'nope', '--json', str(tmp_path / 'x.json')])
    assert exc.value.code == 2
    # a learned method without its weights file: one line, exit 2, no traceback
    rc = ev.main(['--methods', 'mlp', '--per-count', '1', '--weights-dir', str(tmp_path),
                  '--json', str(tmp_path / 'x.json')])
    assert rc == 2 and 'no weights file' in capsys.readouterr().err


@pytest.fixture(scope='module')
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp('eval')
    rc = ev.main(['--suite', 'base', '--seed', '7', '--per-count', '1',
                  '--methods', 'gnn,hungarian,static,oracle', '--gpa-seeds', '1,3',
                  '--json', str(out / 'r.json'), '--markdown', str(out / 'r.md'),
                  '--plots', str(out / 'plots')])
    assert rc == 0
    return out, json.loads((out / 'r.json').read_text())


def test_json_layout_and_values(small):
    _, r = small
    assert r['suite'] == 'base' and r['seed'] == 7 and r['ceiling'] == 1.0
    assert r['ceiling_motion'] == 1.0 and r['moving_targets'] is False   # static, all in 30 s
    assert set(r['results']) == {'gnn', 'hungarian', 'static', 'oracle'}
    for m, cells in r['results'].items():
        assert set(cells) == {'2', '3', '4'}
        for t, cell in cells.items():
            assert SUMMARY <= set(cell) and cell['episodes'] == 1
            assert 0 <= cell['ACR'] <= 1 and 0 <= cell['VERA'] <= 1
    # no control never enhances; it keeps its wide views, so it still covers
    assert all(c['VERA'] == 0 and c['ACR'] > 0 for c in r['results']['static'].values())
    assert all(c['time_to_all_s'] == 30.0 for c in r['results']['static'].values())
    # the learned method: the mean of its seeds, and their spread
    g = r['results']['gnn']['3']
    seeds = [r['per_seed']['gnn'][s]['3'] for s in ('1', '3')]
    assert g['seeds'] == 2 and g['VERA'] == pytest.approx(np.mean([c['VERA'] for c in seeds]), abs=1e-4)
    assert g['seed_std']['VERA'] == pytest.approx(np.std([c['VERA'] for c in seeds]), abs=1e-4)


def test_tables_and_charts_follow_the_results(small):
    out, r = small
    md = (out / 'r.md').read_text()
    assert md == markdown(r)
    assert '| 4 | Static (no control) | ' in md and 'Oracle (truth)' in md
    row = next(line for line in md.splitlines() if line.startswith('| 2 | Hungarian |'))
    assert f'| {100 * r["results"]["hungarian"]["2"]["VERA"]:.1f} |' in row
    import cv2
    vera = cv2.imread(str(out / 'plots' / 'base_vera.png'))
    assert vera.ndim == 3 and vera.shape[0] > 200 and vera.std() > 10   # drawn, not blank
    # changing a result changes the chart
    r2 = json.loads(json.dumps(r))
    r2['results']['static']['2']['VERA'] = 1.0
    (out / 'p2').mkdir()
    plots(r2, out / 'p2')
    assert not np.array_equal(cv2.imread(str(out / 'p2' / 'base_vera.png')), vera)


def test_moving_targets_are_scored_against_ceiling_motion():
    """The frozen ceiling is no bound for moving targets: where the evaluated targets move the
    VERA / bound column and the VERA chart's line use ceiling_motion, elsewhere the ceiling."""
    groups = ev.select(ev.load_suite('complex', None), 1)
    cm = ev.ceiling_motion(groups, 30.0)
    assert cm['total'] == 9 and cm['by_count'].keys() == {'2', '3', '4'}
    assert ev.ceiling_motion(groups, 0.5)['reachable'] < cm['reachable']   # the budget counts
    cell = {'VERA': 0.5, 'ACR': 0.9}
    r = {'suite': 'complex', 'seed': None, 'ceiling': 1.0, 'ceiling_by_count': {'2': 1.0},
         'ceiling_motion': 0.8, 'ceiling_motion_by_count': {'2': 0.8}, 'moving_targets': True,
         'protocol': {'per_count': 1, 'max_steps': 10, 'max_episode_time_s': 30.0, 'gpa_seeds': [1]},
         'results': {'static': {'2': cell}}}
    md = markdown(r)
    assert 'VERA / ceiling_motion %' in md and '| 2 | Static (no control) | 90.0 | n/a | 50.0 | 62.5 |' in md
    assert 'ceiling_motion (some camera' in md and 'scored against ceiling_motion' in md
    md = markdown({**r, 'moving_targets': False})
    assert 'VERA / ceiling %' in md and '| 50.0 | 50.0 |' in md


def test_counts_pick_cells_and_jobs_give_the_same_json(tmp_path, capsys):
    """--counts keeps only those target counts; --jobs 2 runs the (method, seed) jobs in two
    processes with the same cells and per-episode rows as one process."""
    common = ['--suite', 'base', '--seed', '7', '--per-count', '1', '--counts', '3',
              '--methods', 'random,untrained', '--gpa-seeds', '1']
    assert ev.main(common + ['--json', str(tmp_path / 'a.json')]) == 0
    assert ev.main(common + ['--jobs', '2', '--json', str(tmp_path / 'b.json')]) == 0
    a, b = (json.loads((tmp_path / f).read_text()) for f in ('a.json', 'b.json'))
    assert set(a['results']['random']) == {'3'} and list(a['ceiling_by_count']) == ['3']
    for key in ('results', 'per_seed', 'episodes'):
        assert a[key] == b[key], key
    row = a['episodes']['random']['3'][0]
    assert row['scenario'] == 50 and row['targets'] == 3
    assert a['results']['random']['3']['VERA'] == pytest.approx(row['enhanced'] / 3, abs=1e-4)
    assert set(a['episodes']['untrained']) == {'1'}
    # A count the suite does not have, or a bad list: one clear line, exit 2.
    assert ev.main(['--suite', 'base', '--counts', '5', '--methods', 'static',
                    '--json', str(tmp_path / 'c.json')]) == 2
    assert 'no scenarios with [5] targets (its counts: 2,3,4)' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        ev.main(['--counts', 'two', '--json', str(tmp_path / 'c.json')])
    assert exc.value.code == 2
    with pytest.raises(ValueError, match='jobs'):
        ev.EvalConfig(jobs=0).validate()
