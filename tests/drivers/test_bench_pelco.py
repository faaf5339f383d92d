"""scripts/bench_pelco.py runs and prints the JSON it promises (short run; the numbers
themselves are reported by the benchmark, not asserted here, except that pacing never lets two
frames start closer than one frame time)."""
import json
import subprocess
import sys

import pytest

from harness import ROOT


@pytest.mark.slow
def test_bench_prints_json_with_rates_and_latency():
    out = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'bench_pelco.py'), '--seconds', '0.4',
                          '--repeat', '1', '--latency-frames', '5', '--bauds', '9600'],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    (s,) = res['sustained']
    assert s['baud'] == 9600 and s['wire_limit_fps'] == pytest.approx(9600 / 70)
    assert s["min_gap_ratio"] >= 1.0 - 1e-6 and s["all_frames_received"]
    assert 0 < s['median_host_ratio'] <= 1.0
    (lat,) = res['latency']
    assert lat['command_to_wire']['n'] == 5 and lat['command_to_device']['n'] == 5
