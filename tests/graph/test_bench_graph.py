"""scripts/bench_graph.py: the loop matching, drop counts and assignment losses on a made-up
trace whose answers are known (no ROS), and a quick run of the whole benchmark against the real
executables whose JSON must be complete and self-consistent (the numbers themselves are the
benchmark's to report, not asserted here)."""
import dataclasses
import importlib.util
import json
import subprocess
import sys

import pytest

from harness import ROOT

from graph.launch_tools import alive

SCRIPTS = ROOT / 'scripts'


def _module(name):
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f'{name}.py')
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod          # dataclasses look their module up while defined
    spec.loader.exec_module(mod)
    return mod


tr = _module('bench_graph_trace')
Msg = tr.Msg

T0 = 100.0            # s, first tick
LAG = {'cam0': 0.002, 'cam1': 0.003}   # s, stamp -> image publication
PROC = 0.020          # s, image publication -> detections publication


def synthetic_trace():
    """Two cameras at 10 Hz for 5 s; cam1's LEA drops the frame of tick 7. Decision 1 at
    100.525 gives both cameras new tasks, which they take at tick 6 (100.6); decision 2 gives
    cam0 a task it never takes and repeats cam1's running task (locked); decision 3 is never
    seen; decision 4 assigns nothing."""
    t = tr.Trace(['cam0', 'cam1'])
    for k in range(50):
        s = round(T0 + 0.1 * k, 6)
        t.ticks.append(Msg(s, s + 0.001, s + 0.0015, step=k))
        for c in t.cameras:
            pub = s + LAG[c]
            t.images[c].append(Msg(s, pub, pub + 0.001))
            if not (c == 'cam1' and k == 7):
                t.detections[c].append(Msg(s, pub + PROC, pub + PROC + 0.001, count=2))
    for c in t.cameras:
        t.statuses[c].append(Msg(100.05, 100.05, 100.051, step=0, state=0, target=-1))
    t.assignments += [
        Msg(100.525, 100.530, 100.531, step=1, rows=(('cam0', 3, False), ('cam1', 4, False))),
        Msg(100.525, 101.530, 101.531, step=1, rows=(('cam0', 3, False), ('cam1', 4, False))),
        Msg(102.0, 102.004, 102.005, step=2, rows=(('cam0', 5, False), ('cam1', 4, True))),
        Msg(103.0, 103.004, 103.005, step=4, rows=(('cam0', -1, False), ('cam1', -1, False))),
    ]
    for c, target in (('cam0', 3), ('cam1', 4)):
        det_pub = 100.6 + LAG[c] + PROC
        t.commands[c].append(Msg(det_pub + 0.0005, det_pub + 0.0005, det_pub + 0.0015))
        t.statuses[c].append(Msg(det_pub + 0.0008, det_pub + 0.0008, det_pub + 0.001, step=1,
                                 state=3, target=target))
        t.commands[c].append(Msg(100.9, 100.9, 100.901))      # a keep-alive, later
    return t


def test_loops_are_matched_causally_and_their_hops_add_up():
    found, counts = tr.chains(synthetic_trace(), T0, T0 + 5.0)
    assert counts == {'decisions': 3, 'tasks_taken': 2, 'incomplete': 0}
    by_cam = {ch.camera: ch for ch in found}
    assert set(by_cam) == {'cam0', 'cam1'} and all(ch.step == 1 for ch in found)
    ch = by_cam['cam0']
    # The newest detections received before the decision's stamp (100.525): tick 5's.
    assert ch.image_pub == pytest.approx(100.502) and ch.det_pub == pytest.approx(100.522)
    assert ch.hops['image_to_detections'] == pytest.approx(0.020)
    assert ch.hops['detections_to_assignment'] == pytest.approx(0.008)
    assert ch.hops['assignment_to_command'] == pytest.approx(100.6225 - 100.530)
    assert ch.hops['command_delivery'] == pytest.approx(0.001)
    assert ch.total == pytest.approx(sum(ch.hops.values()))
    assert ch.waits['wait_for_decision'] == pytest.approx(100.525 - 100.522)
    assert ch.waits['wait_for_frame'] == pytest.approx(100.602 - 100.530)
    assert ch.working == pytest.approx(0.020 + 0.005 + (100.6225 - 100.602) + 0.001)
    s = tr.loop_summary(found)
    assert s['loops'] == 2 and s['total']['n'] == 2
    assert s['sum_of_hop_medians_ms'] == pytest.approx(s['total']['median_ms'], abs=1e-2)


def test_frames_dropped_are_ticks_without_detections():
    f = tr.frames(synthetic_trace(), T0, T0 + 5.0)
    assert f['cam0'] == {'published': 50, 'processed': 50, 'without_image': 0, 'dropped': 0,
                         'rate': 10.0}
    assert f['cam1'] == {'published': 50, 'processed': 49, 'without_image': 0, 'dropped': 1,
                         'rate': 9.8}
    # Frames processed without their image are not drops, but do not count towards the rate.
    t = synthetic_trace()
    t.detections['cam0'][3] = dataclasses.replace(t.detections['cam0'][3], featured=False)
    f = tr.frames(t, T0, T0 + 5.0)
    assert f['cam0'] == {'published': 50, 'processed': 50, 'without_image': 1, 'dropped': 0,
                         'rate': 9.8}
    assert tr.image_hop(synthetic_trace(), T0, T0 + 5.0)['median_ms'] == pytest.approx(20.0)


def test_assignment_losses_count_new_tasks_not_taken_and_missing_steps():
    losses = tr.assignment_losses(synthetic_trace(), T0, T0 + 5.0)
    # Step 1: two new tasks, both taken; step 2: cam0's new task is not taken and cam1's row
    # repeats its running task; step 3 never arrived; step 4 assigns nobody.
    assert losses == {'decisions': 3, 'decisions_missing': 1, 'new_tasks': 3, 'tasks_not_taken': 1}


def test_max_count_holding_stops_at_the_first_that_fails():
    bg = _module('bench_graph')
    assert bg.max_holding([(8, 9.0), (12, 6.1), (16, 5.0), (20, 4.9), (24, 5.5)]) == 16
    assert bg.max_holding([(8, 4.0), (12, 6.0)]) is None
    assert bg.max_holding([]) is None


@pytest.mark.slow
def test_quick_run_prints_complete_consistent_json(tmp_path):
    out_file = tmp_path / 'bench.json'
    p = subprocess.run([sys.executable, str(SCRIPTS / 'bench_graph.py'), '--quick', '--cameras', '2',
                        '--json', str(out_file)], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads(p.stdout)
    assert json.loads(out_file.read_text()) == res
    assert {'loop_latency', 'bare_round_trip', 'ratio', 'frames_dropped',
            'holds_5hz'} <= set(res['definition'])
    assert 1 <= res['domain_id'] <= 100 and res['machine']['load_avg_1min_start'] >= 0

    lat = res['latency']
    assert lat['cameras'] == 2 and len(lat['runs']) == 2
    runs = lat['runs'] + [r for c in res['scale']['counts'] for r in c['runs']]
    for run in runs:      # every child the benchmark started, and every node, is gone
        assert None not in run['exit_status'].values()
        assert not [n for n, pid in run['pids'].items() if alive(pid)], run['pids']
    for run in lat['runs']:
        frames = run['frames']
        assert set(frames) == {'cam0', 'cam1'}
        for f in frames.values():
            assert f['published'] > 0 and 0 <= f['processed'] <= f['published']
            assert f['dropped'] == f['published'] - f['processed']
            assert 0 <= f['without_image'] <= f['processed']
        assert run['frames_dropped'] == sum(f['dropped'] for f in frames.values())
        assert run['sim_tick_rate'] > 0 and run['image_to_detections_all_frames']['median_ms'] > 0
        loop = run['loop']
        assert loop['loops'] == loop['total']['n'] == run['loop_counts']['tasks_taken'] \
            - run['loop_counts']['incomplete']
        if loop['loops']:
            hops = [h['median_ms'] for h in loop['hops'].values()]
            assert all(h > 0 for h in hops) and loop['total']['median_ms'] > 0
            assert loop['waits']['wait_for_frame']['median_ms'] \
                <= loop['hops']['assignment_to_command']['p90_ms']
            assert 0 < loop['working']['median_ms'] <= loop['total']['p90_ms']
    bare = next(r for r in lat['runs'] if r['graph'] == 'bare')
    assert bare['loop']['loops'] > 0, 'the bare graph decides every 0.5 s: a 4 s window has loops'
    assert lat['bare']['loop_ms'] == bare['loop']['total']['median_ms']
    if lat['real']['loop_ms'] is not None:
        assert lat['ratio'] == pytest.approx(lat['real']['loop_ms'] / lat['bare']['loop_ms'], rel=1e-3)

    sc = res['scale']
    assert sc['counts'] and sc['counts'][0]['cameras'] == 2
    for c in sc['counts']:
        assert c['holds_5hz'] == (c['slowest_lea_rate'] >= 5.0)
        for run in c['runs']:
            assert run['pooled'] and set(run['cpu_percent']) >= {'sim_node', 'lea_pool', 'gpa_node'}
            assert len(run['frames']) == c['cameras']
    held = [c['cameras'] for c in sc['counts'] if c['holds_5hz']]
    assert sc['max_cameras_holding_5hz'] == (max(held) if held else None)
    acc = res['acceptance']
    assert acc['zero_drops']['met'] == (lat['real']['frames_dropped'] == 0
                                        and lat['real']['frames_without_image'] == 0
                                        and lat['real']['decisions_missing'] == 0
                                        and lat['real']['tasks_not_taken'] == 0)
    assert acc['pooled_16_hold_5hz']['met'] is False    # a quick run tries 2 cameras only
