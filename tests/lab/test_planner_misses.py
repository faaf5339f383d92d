"""scripts/planner_misses.py: its counts add up on a small run, and a bad count is refused."""
import json
import subprocess
import sys

from harness import ROOT

SCRIPT = ROOT / 'scripts' / 'planner_misses.py'


def test_counts_are_consistent_on_two_scenes():
    p = subprocess.run([sys.executable, str(SCRIPT), '--counts', '3', '--per-count', '2',
                        '--jobs', '1'], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    r = json.loads(p.stdout)
    assert r['scenes'] == 2 and r['targets'] == 6
    assert 0 <= r['missed_never_tracked_oracle_enhanced'] <= r['missed_never_tracked']
    assert 0 <= r['missed_tracked_oracle_enhanced'] <= r['missed_tracked']
    # the misses split in two, and the oracle's extra targets come from them
    assert r['missed_never_tracked'] + r['missed_tracked'] == r['targets'] - r['enhanced']
    assert r['oracle_enhanced'] - r['enhanced'] == (r['missed_never_tracked_oracle_enhanced']
                                                    + r['missed_tracked_oracle_enhanced']
                                                    - r['enhanced_oracle_not'])


def test_a_count_the_suite_lacks_is_refused():
    p = subprocess.run([sys.executable, str(SCRIPT), '--counts', '9'], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 2 and 'no scenes with [9] targets' in p.stderr and 'Traceback' not in p.stderr
