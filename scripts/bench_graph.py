#!/usr/bin/env python3
"""Node-graph latency and scale benchmark (issue 12 point 7), printed as JSON:

    source scripts/env.sh && python scripts/bench_graph.py [--cameras 3] [--rate 10] \\
        [--width 640 --height 360] [--duration 20] [--repeats 3] [--pooled-max 24] [--json OUT]

It starts the real executables (``scripts/launch_sim.sh``: sim_node, lea_node per camera,
gpa_node) and a bare pass-through graph (``scripts/bench_graph_nodes.py``) in its own
ROS_DOMAIN_ID (random in 1..100, locked against the tests' leases, unless ``--domain-id``) with
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, watches them from a probe node in this process
(``bench_graph_trace``), and stops every child it started, also on Ctrl-C or SIGTERM.

**Loop latency** (``latency``; 3 cameras, 640x360 rgb8, 10 Hz by default; one lea_node process
per camera, as launch_sim.sh starts them). One loop of camera c through decision k: the image c
published, the detections c's LEA published for it, the decision k of the planner that used
those detections, and the PTZ command c's LEA sent on taking its task from k, received.
Matching is causal, by stamps and decision steps (``bench_graph_trace.chains``): detections
carry their image's header stamp; the detections decision k used are c's newest the probe
received before k's header stamp (the planner's clock when it decided); c's LeaStatus naming
step k is published right after the commands of the frame on which c took the task. Times are
the DDS source timestamps of the publications and the probe's reception of the command (one
machine, one clock):

    total = command received - image published
          = image_to_detections + detections_to_assignment + assignment_to_command + command_delivery

``loop_ms`` is the median of ``total`` over the loops of a run, then over repeats. There is one
loop per (decision, camera that took a task from it); decisions come only when the planner's
rules call for one (an LEA finished, the idle period, ...). Two hops include a wait for a clock
rather than work, reported as ``waits``: ``wait_for_decision`` (detections published -> the
planner decides at its next check, gpa_node's 10 Hz check_rate; for a camera whose report did
not trigger the decision this includes the age of its newest detections, up to a frame period)
and ``wait_for_frame`` (assignment published -> the image of the frame the LEA acted on:
lea_node applies a task on its next frame, whose detections it needs to find the target).
``working_ms`` is ``total`` without the two waits.

**Bare round trip**: the same four hops through trivial rclpy pass-through nodes
(``scripts/bench_graph_nodes.py``) with the same message types and sizes (an rgb8 image,
DetectionArrays with ``--bare-detections`` 128-d features, an AssignmentArray with a row per
camera, PtzCommand, LeaStatus), the same QoS, the same process layout and the same two clocks
(its planner checks at 10 Hz and decides every 0.5 s, gpa_node's min_decision_interval; its LEA
acts on a task at its next image), measured by the same probe and code in the same invocation,
alternating which graph goes first. ``ratio`` = real loop_ms / bare loop_ms: what our processing
adds to moving the same data on the same clocks; ``working_ratio`` compares the loops without
their waits.

**Frames dropped**: per camera, the frames published in the window (one image per camera at
each simulator tick; the ticks are counted on /sim/truth, reliable with depth 100, whose stamp
every image of the tick carries; the bare simulator publishes the same) minus those whose stamp
came back on the camera's detections (lea_node publishes detections for every frame it
processes). ``frames_without_image`` counts the frames processed without their image (lea_node
goes on without it after ``sync_timeout``; their detections have no features): they are not
drops, but they fail the zero-drops acceptance too, and they do not count towards 5 Hz. ``assignments`` counts decisions missing from the step sequence the probe saw, and
new tasks (rows that do not repeat the LEA's running task) that the LEA did not take within 1 s.

**Scale** (``scale``; ``--pooled``: every LEA in one lea_pool process on one executor, with
sim_node and gpa_node): N cameras of the scale suite's layout at ``--rate``, one run per count
of ``--pooled-counts`` up to ``--pooled-max``, upward until a count fails. A count *holds 5 Hz*
when every camera's LEA processed at least 5.0 distinct frames per second of the window, each
with its image (median
over repeats of the slowest camera), sim_node set to publish every camera's image at
``--scale-rate`` (default ``--rate``; the tick rate it achieved is reported beside, since it
shares the cores). ``max_cameras_holding_5hz`` is the largest count that held.

The machine may be shared: every run records the 1-minute load average and the CPU share of
each process; compare the medians and ratios of one invocation. ``--quick`` is a smoke run for
the test (short windows, one repeat, small counts).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

try:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from ptz_sim_node.scenario import dump_scenario
    from ptz_sim_node.suites import SPACING, generate
except ImportError as exc:
    sys.exit(f'bench_graph: {exc}; run scripts/bootstrap.sh and source scripts/env.sh first')

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_graph_trace as tr  # noqa: E402
from bench_graph_procs import BenchError, Children, cpu_seconds, lease_domain  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
HOLD_HZ = 5.0


# ---- scenarios and parameters ----------------------------------------------------------------------

def scale_scenario(n: int, path: Path) -> Path:
    """N cameras of the scale suite's layout (poles 150 m apart, two targets per camera): the
    first N cameras of its 32-camera scenario and the targets in front of them."""
    base = generate('scale', 0, 20)
    if n > len(base.cameras):
        raise BenchError(f'--pooled counts above {len(base.cameras)} cameras are not supported')
    cams = base.cameras[:n]
    lo, hi = cams[0].position[0] - SPACING / 2, cams[-1].position[0] + SPACING / 2
    s = dataclasses.replace(base, name=f'bench_graph_{n}', cameras=cams,
                            targets=tuple(t for t in base.targets if lo <= t.position[0] <= hi),
                            description=f'bench_graph: {n} cameras of the scale layout')
    path.write_text(dump_scenario(s))
    return path


def sim_params(path: Path, rate: float, width: int, height: int) -> Path:
    # dt = 1 / rate keeps simulated time at wall-clock speed at any rate.
    path.write_text('/**:\n  ros__parameters:\n'
                    f'    image_width: {width}\n    image_height: {height}\n'
                    f'    rate_hz: {float(rate)}\n    dt: {1.0 / rate}\n')
    return path


def scenario_cameras(spec: str) -> list[str]:
    from ptz_sim_node.catalog import resolve
    return [c.id for c in resolve(spec).cameras]


# ---- one run -------------------------------------------------------------------------------------

class Bench:
    def __init__(self, args, domain: int, work: Path):
        self.args, self.domain, self.work = args, domain, work
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
        self.node = rclpy.create_node('bench_graph_probe')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.children: Children | None = None
        self.runs = 0

    def spin_until(self, pred, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return pred()

    def close(self) -> None:
        if self.children is not None:
            self.children.stop()
            self.children = None
        self.executor.shutdown()
        self.node.destroy_node()

    def _start(self, kind: str, cams: list[str], log_dir: Path, scenario: str, pooled: bool,
               rate: float) -> Children:
        a = self.args
        ch = Children(log_dir, self.env)
        self.children = ch
        if kind == 'real':
            params = sim_params(log_dir / 'sim_params.yaml', rate, a.width, a.height)
            ch.start('launch_sim', ['bash', str(ROOT / 'scripts' / 'launch_sim.sh'),
                                    '--scenario', scenario, '--sim-params', str(params),
                                    '--log-dir', str(log_dir / 'nodes'),
                                    *(['--pooled'] if pooled else [])],
                     pids_file=log_dir / 'nodes' / 'pids')
        else:
            nodes = [sys.executable, str(ROOT / 'scripts' / 'bench_graph_nodes.py')]
            csv = ','.join(cams)
            ch.start('bare_sim', nodes + ['sim', '--cameras', csv, '--rate', str(rate),
                                          '--width', str(a.width), '--height', str(a.height)])
            for c in cams:
                ch.start(f'bare_lea_{c}', nodes + ['lea', '--camera', c,
                                                   '--detections', str(a.bare_detections)])
            ch.start('bare_gpa', nodes + ['gpa', '--cameras', csv])
        return ch

    def run(self, kind: str, cams: list[str], scenario: str = '', pooled: bool = False,
            images: bool = True, rate: float | None = None) -> dict:
        """One run of the real or the bare graph: start, wait until every camera's detections
        and a decision flow, warm up, measure a window, stop. Returns the trace's summary."""
        a = self.args
        rate = rate or a.rate
        self.runs += 1
        log_dir = self.work / f'{self.runs:02d}-{kind}-{len(cams)}{"-pooled" if pooled else ""}'
        log_dir.mkdir(parents=True)
        load0 = os.getloadavg()[0]
        probe = tr.Probe(self.node, cams, images=images)
        t = probe.trace
        ch = self._start(kind, cams, log_dir, scenario, pooled, rate)
        try:
            def flowing():
                if ch.dead():
                    raise BenchError(f'{kind} graph: {", ".join(ch.dead())} exited; logs in {log_dir}')
                return all(t.detections[c] for c in cams) and bool(t.assignments)
            if not self.spin_until(flowing, a.start_timeout):
                quiet = [c for c in cams if not t.detections[c]]
                raise BenchError(f'{kind} graph: no detections from {quiet or "-"} '
                                 f'{"" if t.assignments else "and no assignment "}within '
                                 f'{a.start_timeout} s; logs in {log_dir}')
            self.spin_until(lambda: False, a.warmup)
            pids = ch.pids()
            cpu0 = {n: cpu_seconds(p) for n, p in pids.items()}
            t0 = time.time()
            self.spin_until(lambda: False, a.duration)
            t1 = time.time()
            cpu1 = {n: cpu_seconds(p) for n, p in pids.items()}
            # Loops begun in the window end within a frame or two; a reliable sample lost on the
            # way is repaired at the writer's next heartbeat (Fast DDS: up to 3 s), and the ones
            # after it wait for it.
            self.spin_until(lambda: False, 3.5)
            if ch.dead():
                raise BenchError(f'{kind} graph: {", ".join(ch.dead())} exited during the window; '
                                 f'logs in {log_dir}')
        finally:
            status = ch.stop()
            self.children = None
            probe.close()
        cpu = {n: round(100 * (cpu1[n] - cpu0[n]) / (t1 - t0), 1) for n in pids
               if cpu0.get(n) is not None and cpu1.get(n) is not None}
        out = {'graph': kind, 'cameras': len(cams), 'pooled': pooled, 'rate_hz': rate,
               'window_s': round(t1 - t0, 3), 'load_avg_1min': [round(load0, 2),
                                                                round(os.getloadavg()[0], 2)],
               'cpu_percent': cpu, 'exit_status': status, 'pids': pids, 'logs': str(log_dir)}
        frames = tr.frames(t, t0, t1)
        out.update(frames=frames, sim_tick_rate=round(len(tr.in_window(t.ticks, t0, t1, 'stamp'))
                                                     / (t1 - t0), 3))
        if images:
            found, counts = tr.chains(t, t0, t1)
            out.update(loop=tr.loop_summary(found), loop_counts=counts,
                       image_to_detections_all_frames=tr.image_hop(t, t0, t1),
                       image_stamp_to_publish=tr.stamp_to_publish(t, t0, t1),
                       assignments=tr.assignment_losses(t, t0, t1),
                       detections_per_frame=tr.detections_per_frame(t, t0, t1))
        out['frames_published'] = sum(f['published'] for f in frames.values())
        out['frames_dropped'] = sum(f['dropped'] for f in frames.values())
        out['frames_without_image'] = sum(f['without_image'] for f in frames.values())
        return out


# ---- phases --------------------------------------------------------------------------------------

def _median(values):
    values = [v for v in values if v is not None]
    return round(statistics.median(values), 3) if values else None


def latency_phase(bench: Bench, args) -> dict:
    scen = args.scenario
    if len(scenario_cameras(scen)) != args.cameras:
        scen = str(scale_scenario(args.cameras, bench.work / f'latency_{args.cameras}.yaml'))
    cams = scenario_cameras(scen)
    runs = []
    for r in range(args.repeats):
        order = ('bare', 'real') if r % 2 == 0 else ('real', 'bare')
        for kind in order:
            res = bench.run(kind, cams, scenario=scen)
            res['repeat'] = r
            runs.append(res)
            print(f'bench_graph: latency {kind} repeat {r}: loop '
                  f'{res["loop"]["total"]["median_ms"]} ms over {res["loop"]["loops"]} loops, '
                  f'{res["frames_dropped"]}/{res["frames_published"]} frames dropped', file=sys.stderr)

    def summary(kind):
        rs = [x for x in runs if x['graph'] == kind]
        hops = {h: _median([x['loop']['hops'][h]['median_ms'] for x in rs])
                for h in rs[0]['loop']['hops']}
        return {'loop_ms': _median([x['loop']['total']['median_ms'] for x in rs]),
                'loop_p90_ms': _median([x['loop']['total']['p90_ms'] for x in rs]),
                'sum_of_hop_medians_ms': _median([x['loop']['sum_of_hop_medians_ms'] for x in rs]),
                'hops_median_ms': hops,
                'waits_median_ms': {w: _median([x['loop']['waits'][w]['median_ms'] for x in rs])
                                    for w in ('wait_for_decision', 'wait_for_frame')},
                'working_ms': _median([x['loop']['working']['median_ms'] for x in rs]),
                'image_to_detections_all_frames_median_ms': _median(
                    [x['image_to_detections_all_frames']['median_ms'] for x in rs]),
                'image_stamp_to_publish_median_ms': _median(
                    [x['image_stamp_to_publish']['median_ms'] for x in rs]),
                'loops': sum(x['loop']['loops'] for x in rs),
                'frames_published': sum(x['frames_published'] for x in rs),
                'frames_dropped': sum(x['frames_dropped'] for x in rs),
                'frames_without_image': sum(x['frames_without_image'] for x in rs),
                'decisions_missing': sum(x['assignments']['decisions_missing'] for x in rs),
                'tasks_not_taken': sum(x['assignments']['tasks_not_taken'] for x in rs),
                'incomplete_loops': sum(x['loop_counts']['incomplete'] for x in rs)}

    bare, real = summary('bare'), summary('real')

    def ratio(key):
        return round(real[key] / bare[key], 3) if real[key] and bare[key] else None
    return {'cameras': args.cameras, 'scenario': scen, 'rate_hz': args.rate,
            'image': f'{args.width}x{args.height} rgb8', 'bare': bare, 'real': real,
            'ratio': ratio('loop_ms'), 'working_ratio': ratio('working_ms'), 'runs': runs}


def max_holding(measured: list[tuple[int, float]]) -> int | None:
    """The largest count that held 5 Hz before the first that did not, from (count, slowest
    LEA rate) in the order tried (upward); None when the first already failed."""
    best = None
    for n, slowest in measured:
        if slowest < HOLD_HZ:
            break
        best = n
    return best


def scale_phase(bench: Bench, args) -> dict:
    counts = [n for n in args.pooled_counts if n <= args.pooled_max]
    results = []
    for n in counts:
        scen = scale_scenario(n, bench.work / f'scale_{n}.yaml')
        cams = scenario_cameras(str(scen))
        runs = []
        for r in range(args.scale_repeats):
            res = bench.run('real', cams, scenario=str(scen), pooled=True, images=False,
                            rate=args.scale_rate)
            res['repeat'] = r
            res['slowest_rate'] = min(f['rate'] for f in res['frames'].values())
            res['median_rate'] = _median([f['rate'] for f in res['frames'].values()])
            runs.append(res)
            print(f'bench_graph: pooled {n} cameras repeat {r}: slowest LEA '
                  f'{res["slowest_rate"]} frames/s, median {res["median_rate"]}, sim '
                  f'{res["sim_tick_rate"]} Hz', file=sys.stderr)
        slowest = _median([x['slowest_rate'] for x in runs])
        sim_rate = _median([x['sim_tick_rate'] for x in runs])
        holds = slowest >= HOLD_HZ
        results.append({'cameras': n, 'slowest_lea_rate': slowest,
                        'median_lea_rate': _median([x['median_rate'] for x in runs]),
                        'sim_tick_rate': sim_rate, 'holds_5hz': holds, 'runs': runs})
        if not holds:
            break
    best = max_holding([(r['cameras'], r['slowest_lea_rate']) for r in results])
    return {'rate_hz': args.scale_rate, 'image': f'{args.width}x{args.height} rgb8',
            'counts': results, 'max_cameras_holding_5hz': best,
            'searched_up_to': args.pooled_max}


# ---- main ----------------------------------------------------------------------------------------

def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--cameras', type=int, default=3, help='cameras of the latency runs (default 3)')
    p.add_argument('--scenario', default='demo', help='latency scenario if it has --cameras '
                   'cameras (default demo); else the scale layout')
    p.add_argument('--rate', type=float, default=10.0, help='images per second per camera (10)')
    p.add_argument('--width', type=int, default=640)
    p.add_argument('--height', type=int, default=360)
    p.add_argument('--duration', type=float, default=20.0, help='measured window per run, s (20)')
    p.add_argument('--warmup', type=float, default=5.0, help='s after the graph flows before the window (5)')
    p.add_argument('--repeats', type=int, default=3, help='runs per graph of the latency phase (3)')
    p.add_argument('--scale-repeats', type=int, default=None,
                   help='runs per pooled camera count (default --repeats)')
    p.add_argument('--pooled-max', type=int, default=24, help='largest pooled count tried (24)')
    p.add_argument('--pooled-counts', default='8,12,16,20,24,28,32',
                   help='pooled camera counts tried, upward (default 8,12,16,20,24,28,32)')
    p.add_argument('--scale-rate', type=float, default=None, help='sim rate of the pooled runs (--rate)')
    p.add_argument('--bare-detections', type=int, default=2, help='detections per bare frame (2)')
    p.add_argument('--start-timeout', type=float, default=90.0)
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID (default: a free one in 1..100)')
    p.add_argument('--fastdds-profile', default=None, metavar='XML',
                   help='a Fast DDS profiles file for this process and every node it starts '
                        '(FASTRTPS_DEFAULT_PROFILES_FILE); default: the environment\'s, which '
                        'scripts/env.sh sets to scripts/fastdds_shm_localhost.xml for LOCALHOST '
                        'discovery, as every launcher gets it; \'\' for Fast DDS\'s own transports')
    p.add_argument('--skip-latency', action='store_true')
    p.add_argument('--skip-scale', action='store_true')
    p.add_argument('--keep-logs', action='store_true', help='keep the per-run node logs')
    p.add_argument('--json', default=None, help='also write the JSON here')
    p.add_argument('--quick', action='store_true', help='smoke run: 4 s windows, 1 repeat, '
                   'pooled count 2 only')
    a = p.parse_args(argv)
    a.pooled_counts = sorted(int(x) for x in a.pooled_counts.split(',') if x)
    if a.quick:
        a.duration, a.warmup, a.repeats, a.scale_repeats = min(a.duration, 4.0), min(a.warmup, 2.0), 1, 1
        a.pooled_counts, a.pooled_max = [2], min(a.pooled_max, 2)
    a.scale_rate = a.scale_rate or a.rate
    a.scale_repeats = a.scale_repeats or a.repeats
    if min(a.cameras, a.repeats, a.scale_repeats) < 1 or a.duration <= 0 or a.rate <= 0 \
            or a.scale_rate <= 0:
        p.error('--cameras, --repeats, --scale-repeats, --duration and the rates must be positive')
    if a.domain_id is not None and not 0 <= a.domain_id <= 232:
        p.error('--domain-id must be in 0..232')
    if a.fastdds_profile:
        if not Path(a.fastdds_profile).is_file():
            p.error(f'--fastdds-profile: {a.fastdds_profile!r} is not a file')
        a.fastdds_profile = str(Path(a.fastdds_profile).resolve())
    return a


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None) -> int:
    args = parse_args(argv)
    signal.signal(signal.SIGTERM, _raise_interrupt)   # SIGTERM cleans up as Ctrl-C does
    domain, lock = lease_domain(args.domain_id)
    work = Path(tempfile.mkdtemp(prefix='bench_graph-'))
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if args.fastdds_profile is not None:   # before rclpy.init: the probe's participant uses it too
        os.environ.pop('FASTDDS_DEFAULT_PROFILES_FILE', None)
        os.environ.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
        if args.fastdds_profile:
            os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = args.fastdds_profile
        else:
            os.environ['PTZ_FASTDDS_SHM'] = '0'    # the launchers' env.sh must not set it again
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    bench = Bench(args, domain, work)
    out = {'definition': {
        'loop_latency': 'per (decision k, camera c that took a task from it): DDS publication '
                        'of the image whose detections decision k used -> c\'s detections '
                        'published -> assignment k published -> c\'s PTZ command published on '
                        'taking the task -> that command received; loop_ms = median over the '
                        'loops of a run, then over repeats',
        'bare_round_trip': 'the same hops, message types, sizes, QoS and process layout through '
                           'pass-through rclpy nodes (scripts/bench_graph_nodes.py), on the same '
                           'clocks: planner checks at 10 Hz and decides every 0.5 s, LEA acts on '
                           'a task at its next image',
        'ratio': 'real loop_ms / bare loop_ms, same invocation, alternating order',
        'waits': 'wait_for_decision: detections published -> the planner\'s decision time (its '
                 'header stamp); wait_for_frame: assignment published -> publication of the image '
                 'of the frame the LEA sent the command on',
        'working': 'total minus the two waits; working_ratio = real / bare',
        'frames_dropped': 'frames published in the window (simulator ticks on /sim/truth, one '
                          'image per camera each) whose stamp never came back on the camera\'s '
                          'detections (frames the LEA did not process)',
        'frames_without_image': 'frames the LEA processed without their image (it goes on '
                                'without it after sync_timeout): detections without features',
        'holds_5hz': 'pooled mode: every camera\'s LEA processed >= 5.0 distinct frames/s of its '
                     'image stream, each with its image, over the window (median over repeats of the slowest camera), '
                     'sim_node set to --scale-rate (achieved tick rate reported)',
    }, 'config': {k: v for k, v in vars(args).items() if k not in ('json',)},
        'machine': {'cpus': os.cpu_count(), 'python': platform.python_version(),
                    'load_avg_1min_start': round(os.getloadavg()[0], 2)},
        'fastdds_profile': os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') or None,
        'domain_id': domain}
    rc = 0
    try:
        if not args.skip_latency:
            out['latency'] = latency_phase(bench, args)
        if not args.skip_scale:
            out['scale'] = scale_phase(bench, args)
    except BenchError as exc:
        print(f'bench_graph: error: {exc}', file=sys.stderr)
        out['error'] = str(exc)
        rc = 1
    except KeyboardInterrupt:
        print('bench_graph: interrupted; stopping every child', file=sys.stderr)
        rc = 130
    finally:
        bench.close()
        rclpy.try_shutdown()
        os.close(lock)
    out['machine']['load_avg_1min_end'] = round(os.getloadavg()[0], 2)
    out['acceptance'] = acceptance(out)
    text = json.dumps(out, indent=2)
    if rc != 130:
        print(text)
        if args.json:
            Path(args.json).write_text(text + '\n')
    if not args.keep_logs and rc == 0:
        import shutil
        shutil.rmtree(work, ignore_errors=True)
    elif rc != 130:
        print(f'bench_graph: logs in {work}', file=sys.stderr)
    return rc


def acceptance(out: dict) -> dict:
    acc = {}
    lat = out.get('latency')
    if lat:
        acc['loop_at_most_2x_bare'] = {'ratio': lat['ratio'],
                                       'met': lat['ratio'] is not None and lat['ratio'] <= 2.0}
        # The same test without the two clock waits, which dominate both loops.
        acc['working_at_most_2x_bare'] = {'ratio': lat['working_ratio'],
                                          'met': lat['working_ratio'] is not None
                                          and lat['working_ratio'] <= 2.0}
        acc['zero_drops'] = {'frames_dropped': lat['real']['frames_dropped'],
                             'frames_published': lat['real']['frames_published'],
                             # the transport's own share: the bare graph's drops, same run
                             'bare_frames_dropped': lat['bare']['frames_dropped'],
                             'decisions_missing': lat['real']['decisions_missing'],
                             'tasks_not_taken': lat['real']['tasks_not_taken'],
                             'frames_without_image': lat['real']['frames_without_image'],
                             'met': lat['real']['frames_dropped'] == 0
                             and lat['real']['frames_without_image'] == 0
                             and lat['real']['decisions_missing'] == 0
                             and lat['real']['tasks_not_taken'] == 0}
    sc = out.get('scale')
    if sc:
        best = sc['max_cameras_holding_5hz']
        acc['pooled_16_hold_5hz'] = {'max_cameras': best, 'met': best is not None and best >= 16}
    return acc


if __name__ == '__main__':
    sys.exit(main())
