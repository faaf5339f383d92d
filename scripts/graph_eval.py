"""Evaluate scenarios end to end through the ROS graph, beside the fast simulator.

    python scripts/graph_eval.py --scenarios base:0,base:1,complex:0 --out out/graph_eval
                                 [--json F] [--markdown F] [--max-wall 150] [--pooled] [--no-fast]

For each scenario ``<suite>:<index>`` (scenario ``index`` of the suite evaluate ships, seed 0,
with world seed ``index`` as evaluate uses it) this starts scripts/launch_sim.sh (sim_node, one
lea_node per camera, gpa_node with its shipped weights) and ptz_bag's ``record``, watches the
episode live (``ptz_lab.stream_record``: the evaluation's episode rule, from the first
decision to all enhanced, 10 steps or 30 s of simulated time) and stops the graph when it ends.
Each scenario leaves, under ``--out/<suite>-<index>/``: ``bag/`` (MCAP: truth, metrics, the
planner's inputs and decisions, LEA statuses and PTZ commands; no images), ``logs/`` (one per
node), ``launch.log`` and ``record.log`` (the launcher's and the recorder's own output),
``<cam>.png``, the last image of every camera, and, drawn from the bag by ptz_viz
(camera views re-rendered from the recorded head poses and truth, recorded boxes on top):
``mosaic.gif`` (every camera, boxes, the LEA targets with their offset arrows and insets, and
the map; ``PICTURE_FRAMES`` frames spread over the episode), ``mosaic.png`` (its last frame)
and ``topdown.png`` (the last frame's map: cameras, FOV wedges, targets, assignments).

Then it plays the same scenarios in the fast simulator (``evaluate``'s gnn runner with the same
weights, LEA and episode rule) and prints both tables: ACR, ACR_time, VERA, EAC, steps and time to all
enhanced, per scenario and over all of them. Why the two differ at all: the graph runs in wall-
clock time with asynchronous nodes (frames dropped on best-effort topics, decision and command
latency, the planner's trigger checked at 10 Hz), and sim_node draws its detector noise from its
own stream, so the same seed gives other noise than the fast simulator's.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SUITES = ('base', 'complex')
KEYS = ('VERA', 'ACR', 'ACR_time', 'EAC_mean', 'AS', 'time_to_all_s')
LINGER_S = 3.0       # s to listen on after the episode's end ...
LINGER_MAX_S = 20.0  # ... and at most this much longer while its frames are incomplete
PICTURE_FRAMES = 16   # GIF frames per scenario: about 0.2 s of rendering each


def parse_scenarios(text: str) -> list[tuple[str, int]]:
    out = []
    for item in (t.strip() for t in text.split(',') if t.strip()):
        suite, _, index = item.partition(':')
        if suite not in SUITES or not index.isdigit():
            raise argparse.ArgumentTypeError(f'scenario {item!r}: expected <{"|".join(SUITES)}>:<index>')
        out.append((suite, int(index)))
    if not out:
        raise argparse.ArgumentTypeError('no scenarios given')
    return out


def _interrupt(*_):
    raise KeyboardInterrupt


def stop(proc: subprocess.Popen, timeout: float, log_dir: Path | None = None) -> int:
    """Stop a launcher or the recorder (``ptz_common.supervisor``: SIGINT, ``timeout`` s, then
    SIGTERM, then SIGKILL); a launcher that had to be killed leaves its nodes running (they
    have process groups of their own): those named in ``log_dir``/pids are killed then.
    Popen's exit code."""
    from ptz_common import supervisor
    supervisor.stop(proc, supervisor.StopPolicy(interrupt_s=timeout))
    if log_dir is not None:
        supervisor.kill_recorded(log_dir / 'pids')
    return proc.returncode


class Monitor:
    """The test's eyes on one episode: the stream record and each camera's last image."""

    def __init__(self, node, cams: list[str]):
        from ptz_interfaces.msg import AssignmentArray, DetectionArray, SimTruth
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from sensor_msgs.msg import Image

        from diagnostic_msgs.msg import DiagnosticArray
        from ptz_common.health import GraphHealth
        from ptz_lab.stream_record import StreamEpisode
        deep = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.episode = StreamEpisode()
        self.images: dict = {}
        self.health = GraphHealth()       # every node's /diagnostics: one verdict for the graph
        self.subs = [node.create_subscription(SimTruth, '/sim/truth', self.episode.add_truth, deep),
                     node.create_subscription(DiagnosticArray, '/diagnostics', self.add_diagnostics, 100),
                     node.create_subscription(AssignmentArray, '/gpa/assignments',
                                              self.episode.add_assignments, latched)]
        for c in cams:
            self.subs.append(node.create_subscription(DetectionArray, f'/{c}/sim/detections',
                                                      self.episode.add_sim_detections, deep))
            self.subs.append(node.create_subscription(Image, f'/{c}/image_raw',
                                                      lambda m, c=c: self.images.__setitem__(c, m),
                                                      qos_profile_sensor_data))

    def add_diagnostics(self, msg) -> None:
        from ptz_common.health import level_value
        now = time.monotonic()
        for st in msg.status:
            self.health.update(st.name, level_value(st.level), st.message, now)

    def save_images(self, folder: Path) -> list[str]:
        import cv2
        import numpy as np
        names = []
        for cam, msg in sorted(self.images.items()):
            img = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)
            img = img[:, :msg.width * 3].reshape(msg.height, msg.width, 3)
            if msg.encoding == 'rgb8':
                img = img[:, :, ::-1]
            cv2.imwrite(str(folder / f'{cam}.png'), img)
            names.append(f'{cam}.png')
        return names


def write_pictures(folder: Path) -> dict:
    """The episode's mosaic GIF/PNG and top-down map from ``folder``/bag (ptz_viz); an 'error'
    instead where the bag cannot give them (the metrics do not depend on the pictures)."""
    from ptz_viz.animate import PictureConfig, write_pictures as write
    from ptz_viz.topic_frames import from_bag
    t0 = time.monotonic()
    try:
        done = write(from_bag(folder / 'bag'), folder, PictureConfig(frames=PICTURE_FRAMES))
    except (ValueError, OSError) as exc:
        return {'error': str(exc)}
    return {'files': sorted(Path(p).name for p in done['files'].values()),
            'seconds': round(time.monotonic() - t0, 1)}


def run_graph(suite: str, index: int, out: Path, max_wall: float, pooled: bool) -> dict:
    """One episode through the graph; its row (and the record) or an 'error'."""
    import rclpy

    from ptz_lab.metrics import summarise
    from ptz_sim_node.catalog import resolve
    spec = f'suite:{suite}:0:{index}'
    scenario = resolve(spec)
    cams = [c.id for c in scenario.cameras]
    out.mkdir(parents=True, exist_ok=True)
    topics = ['/sim/truth', '/sim/metrics', '/gpa/assignments', '/gpa/targets'] + [
        f'/{c}/{t}' for c in cams
        for t in ('sim/detections', 'detections', 'lea/status', 'ptz/state', 'ptz/cmd')]
    # The launcher's and the recorder's own lines (how each node stopped, what was written) are
    # kept beside the node logs.
    from ptz_common import supervisor
    graph = supervisor.spawn(['bash', ROOT / 'scripts/launch_sim.sh', '--scenario', spec, '--seed', index,
                              '--log-dir', out / 'logs', *(['--pooled'] if pooled else [])], out / 'launch.log')
    recorder = supervisor.spawn([ROOT / 'install/ptz_bag/lib/ptz_bag/record', '-o', out / 'bag',
                                 '--topics', *topics], out / 'record.log')
    node = rclpy.create_node(f'graph_eval_{suite}_{index}')
    mon = Monitor(node, cams)
    row = {'scenario': f'{suite}:{index}', 'name': scenario.name, 'targets': len(scenario.targets),
           'cameras': len(cams)}
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < max_wall:
            rclpy.spin_once(node, timeout_sec=0.05)
            if graph.poll() is not None:
                row['error'] = (f'the graph stopped (exit {graph.returncode}); see '
                                f'{out / "launch.log"} and the node logs in {out / "logs"}')
                break
            if mon.episode.end_reason() not in (None, 'open'):
                break
        row['wall_s'] = round(time.monotonic() - t0, 1)
        # The last frame's other topics may still be on their way (and the recorder, a process
        # of its own, may be a little behind): listen on before scoring and stopping.
        linger = time.monotonic() + LINGER_S
        deadline = linger + LINGER_MAX_S
        while time.monotonic() < linger or (mon.episode.incomplete_frames()
                                            and time.monotonic() < deadline):
            rclpy.spin_once(node, timeout_sec=0.05)
        row['incomplete_frames'] = mon.episode.incomplete_frames()
        row['decision_stamps'] = mon.episode.contents()['decisions']
        end = mon.episode.end_reason()
        row['end'] = end if end != 'open' else f'open after {max_wall:g} s wall'
        if end is not None:
            record = mon.episode.record()
            row['metrics'] = summarise([record])
            row['record'] = record
        elif 'error' not in row:
            row['error'] = f'no planner decision within {max_wall:g} s'
        row['images'] = mon.save_images(out)
        row['health'] = mon.health.summary(time.monotonic()).line()
    finally:
        node.destroy_node()
        t_stop = time.monotonic()
        stop(recorder, 20.0)
        t_rec = time.monotonic()
        rc = stop(graph, 60.0, out / 'logs')
        row['stop_s'] = {'recorder': round(t_rec - t_stop, 1),
                         'graph': round(time.monotonic() - t_rec, 1)}
    row['graph_exit'] = rc
    if 'error' not in row:
        row['pictures'] = write_pictures(out)   # the recorder has closed the bag
    return row


def run_fast(rows: list[dict]) -> None:
    """The same scenarios in the fast simulator, gnn with gpa_node's default weights."""
    from ptz_gpa_node.node_config import GpaNodeConfig
    from ptz_lab.evaluate import EvalConfig, episode_runner
    from ptz_lab.metrics import summarise
    from ptz_sim_node.catalog import resolve
    weights = Path(GpaNodeConfig.from_values(GpaNodeConfig.defaults()).weights_path)
    runners = {}
    for row in rows:
        suite, index = row['scenario'].split(':')
        if suite not in runners:
            runners[suite] = episode_runner(EvalConfig(suite=suite, methods=('gnn',)), 'gnn', weights)
        record = runners[suite](int(index), resolve(f'suite:{suite}:0:{index}'))
        row['fast'] = summarise([record])
        row['fast_record'] = record


def table(rows: list[dict], fast: bool) -> str:
    def cell(m, k):
        if m is None:
            return 'n/a'
        v = m.get(k)
        if v is None:
            return 'n/a'
        return f'{v:.1%}' if k in ('VERA', 'ACR', 'ACR_time') else f'{v:.2f}' if k == 'EAC_mean' else f'{v:.1f}'
    head = ['scenario', 'targets', 'end'] + [f'ROS {k}' for k in KEYS]
    if fast:
        head += [f'fast {k}' for k in KEYS]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for r in rows:
        vals = [r['scenario'], str(r['targets']), r.get('end') or r.get('error', '')]
        vals += [cell(r.get('metrics'), k) for k in KEYS]
        if fast:
            vals += [cell(r.get('fast'), k) for k in KEYS]
        lines.append('| ' + ' | '.join(vals) + ' |')
    return '\n'.join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='\n'.join(__doc__.splitlines()[1:]))
    ap.add_argument('--scenarios', type=parse_scenarios, default=parse_scenarios('base:0,base:1'),
                    help='comma-separated <base|complex>:<index> (default: base:0,base:1)')
    ap.add_argument('--out', type=Path, required=True, help='folder for bags, logs and pictures')
    ap.add_argument('--json', type=Path, help='write the results here (default: OUT/metrics.json)')
    ap.add_argument('--markdown', type=Path, help='write the table here (default: OUT/metrics.md)')
    ap.add_argument('--max-wall', type=float, default=150.0,
                    help='wall-clock seconds per scenario at most (default: %(default)s)')
    ap.add_argument('--pooled', action='store_true', help='all LEAs in one process (lea_pool)')
    ap.add_argument('--no-fast', action='store_true', help='skip the fast-simulator comparison')
    args = ap.parse_args()
    if not args.max_wall > 0:
        ap.error('--max-wall must be > 0')
    signal.signal(signal.SIGTERM, _interrupt)
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if args.out.exists() and any(args.out.iterdir()):
        ap.error(f'--out {args.out} exists and is not empty')
    args.out.mkdir(parents=True, exist_ok=True)

    import rclpy

    from ptz_common.ros.spin import init_for_clean_shutdown
    from ptz_lab.metrics import summarise
    init_for_clean_shutdown()
    rows = []
    try:
        for suite, index in args.scenarios:
            print(f'graph_eval: {suite}:{index} through the ROS graph ...', file=sys.stderr, flush=True)
            rows.append(run_graph(suite, index, args.out / f'{suite}-{index}', args.max_wall, args.pooled))
            r = rows[-1]
            vera = f', VERA {r["metrics"]["VERA"]:.0%}' if 'metrics' in r else ''
            print(f'graph_eval: {suite}:{index}: {r.get("error") or r["end"]}{vera}',
                  file=sys.stderr, flush=True)
            if 'health' in r:
                print(f'graph_eval: {suite}:{index}: graph health at the end: {r["health"]}',
                      file=sys.stderr, flush=True)
            if 'error' in r.get('pictures', {}):
                print(f'graph_eval: {suite}:{index}: no pictures: {r["pictures"]["error"]}',
                      file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        print('graph_eval: interrupted', file=sys.stderr)
        return 130
    finally:
        rclpy.try_shutdown()
    fast = not args.no_fast
    if fast:
        print('graph_eval: the same scenarios in the fast simulator ...', file=sys.stderr, flush=True)
        run_fast(rows)
    done = [r for r in rows if 'record' in r]
    result = {'scenarios': [f'{s}:{i}' for s, i in args.scenarios], 'out': str(args.out),
              'command': 'python scripts/graph_eval.py ' + ' '.join(sys.argv[1:]),
              'rows': [{k: v for k, v in r.items() if k not in ('record', 'fast_record')} for r in rows],
              'ros': summarise([r['record'] for r in done], censor_at=30.0) if done else None}
    if fast:
        result['fast'] = summarise([r['fast_record'] for r in rows], censor_at=30.0)
    overall = {'scenario': 'all', 'targets': sum(r['targets'] for r in rows), 'end': '',
               'metrics': result['ros'], 'fast': result.get('fast')}
    md = table(rows + [overall], fast)
    (args.json or args.out / 'metrics.json').write_text(json.dumps(result, indent=2) + '\n')
    (args.markdown or args.out / 'metrics.md').write_text(md + '\n')
    print(md)
    print(f'graph_eval: bags, logs and pictures in {args.out}', file=sys.stderr)
    return 0 if len(done) == len(rows) else 1


if __name__ == '__main__':
    sys.exit(main())
