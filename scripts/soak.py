"""A long run of the simulated graph: episodes in a loop, everything recorded, then the checks.

    scripts/soak.sh --minutes 10 [--scenario demo] [--out out/soak-<time>]

Starts the recorder (ptz_bag's record, on the reliable topics below), then the graph
(scripts/launch_sim.sh: sim_node, one lea_node per camera, gpa_node), and runs episodes one after
the other: when the simulator counts every target enhanced, or ``--episode-s`` s after the
episode began, it calls /sim/reset with the next seed and then /gpa_node/clear_targets (the
planner would otherwise take the new episode's targets for the old ones, already enhanced,
wherever they stand where old ones stood). Every ``--sample-s`` s it reads each
process's resident memory (VmRSS). After ``--minutes`` it stops the graph (Ctrl-C to the
launcher), then the recorder, and checks:

- ``all_recorded``: no message missing from the bag. The recorder compares each publisher's
  sequence numbers with what it got (``ptz_bag.sequence``): a number between the first and
  the last recorded that is not in the bag was published and lost;
- ``memory_flat``: each process's resident memory after warm-up (the first ``--warmup`` of the
  run) grew by at most 10 % (max over the rest against the first sample after warm-up);
- ``queues_flat``: no queue grows: each topic's median end-to-end latency over its last 200
  messages is at most twice that of its first 200 plus 20 ms;
- ``no_node_died``: the launcher stopped cleanly (exit 0) and left no node running.

It prints one JSON object (also written to OUT/soak.json) and exits 0 when every check holds,
1 when one fails, 2 for bad arguments.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

from ptz_common import supervisor

ROOT = Path(__file__).resolve().parents[1]
GROWTH_LIMIT = 0.10


def topics(cams: list[str]) -> list[str]:
    """The reliable topics recorded (best-effort ones may drop by design)."""
    per_cam = ('detections', 'lea/status', 'ptz/cmd', 'ptz/state')
    return ['/gpa/assignments', '/gpa/targets', '/sim/metrics'] + [f'/{c}/{t}' for c in cams for t in per_cam]


def rss_kib(pid: int) -> int | None:
    try:
        text = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return None
    m = re.search(r'^VmRSS:\s+(\d+) kB', text, re.M)
    return int(m.group(1)) if m else None


def pids(log_dir: Path) -> dict[str, int]:
    """{node: pid} from a launcher's pids file (a name's last line is its current process)."""
    return {n: pid for n, pid in supervisor.recorded(log_dir / 'pids') if n != 'launcher'}


def memory_check(samples: dict[str, list[tuple[float, int]]], warm_until: float) -> dict:
    out = {}
    for name, series in samples.items():
        after = [kib for t, kib in series if t >= warm_until]
        if len(after) < 2:
            continue
        growth = (max(after) - after[0]) / after[0]
        out[name] = {'rss_mib_after_warmup': round(after[0] / 1024, 1),
                     'rss_mib_max': round(max(after) / 1024, 1), 'growth': round(growth, 3)}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='soak', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--minutes', type=float, required=True, help='length of the run')
    ap.add_argument('--scenario', default='demo', help="sim_node's scenario (default demo)")
    ap.add_argument('--episode-s', type=float, default=60.0, help='s before an open episode is reset')
    ap.add_argument('--sample-s', type=float, default=5.0, help='s between memory samples')
    ap.add_argument('--warmup', type=float, default=0.3, help='share of the run before memory counts')
    ap.add_argument('--out', type=Path, default=None, help='folder for the bag, logs and soak.json')
    args = ap.parse_args(argv)
    if not (args.minutes > 0 and args.episode_s > 0 and args.sample_s > 0 and 0 <= args.warmup < 1):
        ap.error('--minutes, --episode-s and --sample-s must be > 0 and --warmup in [0, 1)')
    out = args.out or ROOT / 'out' / f'soak-{time.strftime("%Y%m%d-%H%M%S")}'
    out.mkdir(parents=True, exist_ok=True)

    import rclpy
    from ptz_common.ros.spin import init_for_clean_shutdown
    from ptz_interfaces.msg import SimMetrics
    from ptz_interfaces.srv import ResetSim
    from std_srvs.srv import Trigger
    from ptz_sim_node.catalog import resolve
    cams = [c.id for c in resolve(args.scenario).cameras]

    recorder = supervisor.spawn([ROOT / 'install/ptz_bag/lib/ptz_bag/record', '-o', out / 'bag',
                                 '--topics', *topics(cams), '--qos-depth', '1000'], out / 'record.log')
    graph = supervisor.spawn(['bash', ROOT / 'scripts/launch_sim.sh', '--scenario', args.scenario,
                              '--log-dir', out / 'logs'], out / 'launch.log')
    init_for_clean_shutdown()
    node = rclpy.create_node('soak')
    metrics: list = []
    node.create_subscription(SimMetrics, '/sim/metrics', metrics.append, 10)
    reset = node.create_client(ResetSim, '/sim/reset')
    clear = node.create_client(Trigger, '/gpa_node/clear_targets')
    t0 = time.monotonic()
    end = t0 + args.minutes * 60.0
    warm_until = t0 + args.warmup * (end - t0)
    samples: dict[str, list[tuple[float, int]]] = {}
    episodes, seed, episode_start, next_sample = [], 0, t0, t0
    pending = pending_clear = None
    try:
        while time.monotonic() < end and graph.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.1)
            now = time.monotonic()
            if now >= next_sample:
                next_sample = now + args.sample_s
                for name, pid in {**pids(out / 'logs'), 'record': recorder.pid}.items():
                    kib = rss_kib(pid)
                    if kib is not None:
                        samples.setdefault(name, []).append((now, kib))
            m = metrics[-1] if metrics else None
            done = m is not None and m.num_targets > 0 and m.num_enhanced == m.num_targets
            if pending is None and (done or now - episode_start >= args.episode_s) \
                    and reset.service_is_ready() and clear.service_is_ready():
                episodes.append({'seed': seed, 'seconds': round(now - episode_start, 1),
                                 'enhanced': f'{m.num_enhanced}/{m.num_targets}' if m else '0/0'})
                seed += 1
                metrics.clear()
                pending = reset.call_async(ResetSim.Request(seed=seed))
            if pending is not None and pending.done():
                if pending_clear is None:
                    pending_clear = clear.call_async(Trigger.Request())
                elif pending_clear.done():
                    pending, pending_clear, episode_start = None, None, time.monotonic()
    except KeyboardInterrupt:
        print('soak: interrupted', file=sys.stderr)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        supervisor.stop(graph, supervisor.StopPolicy(interrupt_s=60.0))
        leftovers = supervisor.kill_recorded(out / 'logs' / 'pids')   # a launcher that was killed
        time.sleep(2.0)             # the last messages reach the recorder (and its repairs)
        supervisor.stop(recorder, supervisor.StopPolicy(interrupt_s=30.0))
        graph_rc, record_rc = graph.returncode, recorder.returncode
    text = (out / 'record.log').read_text()
    m = re.search(r'^record: sequence check (\{.*\})$', text, re.M)
    seq = json.loads(m.group(1)) if m else {}
    memory = memory_check(samples, warm_until)
    queues = {t: (s['latency_ms_first'], s['latency_ms_last']) for t, s in seq.items()
              if s['latency_ms_first'] is not None}
    result = {
        'minutes': args.minutes, 'scenario': args.scenario, 'episodes': len(episodes),
        # Not a check (the soak judges the plumbing), but a graph that degrades shows here.
        'episodes_all_enhanced': sum(e['enhanced'].split('/')[0] == e['enhanced'].split('/')[1] != '0'
                                     for e in episodes),
        'episode_list': episodes,
        'topics': seq, 'memory': memory,
        'checks': {
            'all_recorded': bool(seq) and set(seq) == set(topics(cams))
            and all(s['missing'] == 0 and not s['several_publishers'] for s in seq.values()),
            'memory_flat': bool(memory) and all(v['growth'] <= GROWTH_LIMIT for v in memory.values()),
            'queues_flat': bool(queues) and all(last <= 2 * first + 20.0 for first, last in queues.values()),
            'no_node_died': graph_rc == 0 and not leftovers,
        },
        'recorded': sum(s['recorded'] for s in seq.values()),
        'missing': sum(s['missing'] for s in seq.values()),
        'graph_exit': graph_rc, 'left_running': leftovers, 'record_exit': record_rc, 'out': str(out),
    }
    (out / 'soak.json').write_text(json.dumps(result, indent=1) + '\n')
    print(json.dumps(result, indent=1))
    return 0 if all(result['checks'].values()) else 1


if __name__ == '__main__':
    sys.exit(main())
