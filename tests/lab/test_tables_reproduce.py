"""The committed evaluation tables reproduce: for each table JSON under
src/ptz_gpa_node/doc/eval, its printed command re-run on a small part (one method, one target
count, its first scenarios) gives exactly the committed per-episode figures, and the committed
cell is what its own episodes add up to."""
import json
import shlex
from pathlib import Path

import pytest

from harness import ROOT
from ptz_lab import evaluate as ev

EVAL = ROOT / 'src' / 'ptz_gpa_node' / 'doc' / 'eval'
TABLES = ('base', 'complex', 'scale', 'dispatch')
# A planner with nothing learned, the cheapest non-trivial one each table has: first found wins.
METHODS = ('hungarian', 'greedy', 'random')
EPISODES = {'base': 2, 'complex': 2, 'scale': 1, 'dispatch': 1}   # re-run per table


def _table(name):
    path = EVAL / f'{name}.json'
    assert path.is_file(), f'{path} is missing'
    return json.loads(path.read_text())


def _rerun_args(table, tmp_path, method, count, per_count):
    """The table's command with its outputs sent to tmp_path and only the small part kept."""
    argv = shlex.split(table['command'])
    assert argv[0] == 'evaluate', table['command']
    cfg, _ = ev.parse_args(argv[1:])
    args = ['--suite', cfg.suite, '--per-count', str(per_count), '--counts', str(count),
            '--methods', method, '--max-steps', str(cfg.max_steps),
            '--max-episode-time', str(cfg.max_episode_time), '--lea-patrol', cfg.lea_patrol,
            '--json', str(tmp_path / 'r.json')]
    if cfg.lea_weights:
        args += ['--lea-weights', str(ROOT / cfg.lea_weights)]
    if cfg.seed is not None:
        args += ['--seed', str(cfg.seed)]
    return args


@pytest.mark.slow
@pytest.mark.parametrize('name', TABLES)
def test_a_cell_of_each_committed_table_reproduces_from_its_command(name, tmp_path):
    table = _table(name)
    if 'episodes' not in table:
        pytest.skip(f'{name}.json predates per-episode rows: re-run its command '
                    f'({table["command"]})')
    method = next(m for m in METHODS if m in table['results'])
    count = min(table['episodes'][method], key=int)
    rows = table['episodes'][method][count]
    cell = table['results'][method][count]
    # The committed cell is what its own episodes add up to.
    assert cell['episodes'] == len(rows) >= 1
    assert cell['VERA'] == pytest.approx(sum(r['enhanced'] for r in rows) /
                                         sum(r['targets'] for r in rows), abs=1e-4)
    assert cell['AS'] == pytest.approx(sum(r['steps'] for r in rows) / len(rows), abs=1e-4)
    # Re-run the first episodes from the printed command: the same figures, exactly.
    k = EPISODES[name]
    args = _rerun_args(table, tmp_path, method, count, k)
    assert ev.main(args) == 0
    got = json.loads((tmp_path / 'r.json').read_text())
    assert got['episodes'][method][count] == rows[:k], (name, method, count)
    assert got['protocol']['max_steps'] == table['protocol']['max_steps']
    assert got['protocol']['max_episode_time_s'] == table['protocol']['max_episode_time_s']
    if k == len(rows):
        assert got['results'][method][count] == cell
