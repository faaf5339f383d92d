"""Record the small episode bag the replay tests use (tests/graph/data/replay/), or a new one.

    python scripts/make_replay_bag.py [--scenario suite:base:0:0] [--seed 0] [--out DIR]

It starts the simulated graph with scripts/launch_sim.sh, in a form whose planner decisions can
be replayed exactly:

- sim_node runs in lock-step mode; this script steps it one frame at a time and waits until every
  LEA has published its detections of the frame, and the graph has gone quiet;
- gpa_node runs on ``use_sim_time`` and this script publishes ``/clock`` (the wall time) once per
  frame, after the quiet: the planner's decision timer can then only fire between frames, on
  complete inputs, and every time it reads is a /clock value the bag keeps;
- the recording starts once the planner and the recorder hear every topic, with a reset (same
  seed, same world) whose frame both get; until the planner's first (slowest) decision is out,
  frames wait for it;
- messages stamped up to 5 s ahead of the planner's /clock are accepted (stamp_tolerance): its
  clock only moves between frames;
- LEA heartbeats (status_rate 0.1 Hz, gpa stale_timeout 15 s) are rare, so nearly every LeaStatus
  is one an LEA sent on its frame.

``record`` (ptz_bag) writes the bag: the planner's inputs (/<cam>/detections, /<cam>/lea/status,
/<cam>/ptz/state), /clock, its output /gpa/assignments, and what the metrics read (/sim/truth,
/<cam>/sim/detections). While it runs, this script scores the episode live from the same topics
(``ptz_lab.stream_record``) and writes that as live.json beside the bag, with the parameter
files the replay must use. Exit 1 when a /clock message came closer than --margin to a planner
input (a replay could then deliver the two in the other order): run it again.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from builtin_interfaces.msg import Time
from ptz_interfaces.msg import AssignmentArray, DetectionArray, LeaStatus, PtzState, SimTruth
from ptz_interfaces.srv import ResetSim, StepSim
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock

from graph_eval import stop  # scripts/: the same launcher and recorder stopping
from ptz_lab.metrics import summarise
from ptz_lab.stream_record import StreamEpisode, stamp_seconds

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / 'tests' / 'graph' / 'data' / 'replay'
CAMS_OF = {}  # filled from the scenario
DEEP = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)

PARAMS = {
    'sim.yaml': {'lockstep': True, 'image_width': 320, 'image_height': 180},
    'lea.yaml': {'status_rate': 0.1, 'policy': 'trained'},
    # gpa_s3.pt: the paper's DQN, the package default when the shipped bag was recorded.
    'gpa.yaml': {'use_sim_time': True, 'stale_timeout': 15.0, 'stamp_tolerance': 5.0,
                 'weights': 'gpa_s3.pt'},
}


def write_params(folder: Path) -> dict[str, Path]:
    out = {}
    for name, values in PARAMS.items():
        lines = ['/**:', '  ros__parameters:']
        lines += [f'    {k}: {json.dumps(v)}' for k, v in values.items()]
        (folder / name).write_text('\n'.join(lines) + '\n')
        out[name] = folder / name
    return out


def camera_ids(scenario: str) -> list[str]:
    from ptz_sim_node.catalog import resolve
    return [c.id for c in resolve(scenario).cameras]


class Stepper:
    """Steps the lock-step graph, publishes /clock between frames, scores the episode live."""

    def __init__(self, cams: list[str], quiet: float, settle: float, frame_wait: float = 0.6):
        self.node = rclpy.create_node('replay_stepper')
        self.frame_wait = frame_wait
        self.first_wait = 2.0
        self.cams, self.quiet, self.settle = cams, quiet, settle
        self.episode = StreamEpisode()
        self.clock_pub = self.node.create_publisher(Clock, '/clock', 10)
        self.step_client = self.node.create_client(StepSim, '/sim/step')
        self.reset_client = self.node.create_client(ResetSim, '/sim/reset')
        self.truth_stamp = None
        self.det_stamps = {c: None for c in cams}
        self.last_input = time.monotonic()
        n = self.node.create_subscription
        n(SimTruth, '/sim/truth', self.on_truth, DEEP)
        n(AssignmentArray, '/gpa/assignments', lambda m: self.episode.add_assignments(m), DEEP)
        for c in cams:
            n(DetectionArray, f'/{c}/sim/detections', self.episode.add_sim_detections, DEEP)
            n(DetectionArray, f'/{c}/detections', lambda m, c=c: self.on_dets(c, m), DEEP)
            n(LeaStatus, f'/{c}/lea/status', self.on_input, DEEP)
            n(PtzState, f'/{c}/ptz/state', self.on_input, qos_profile_sensor_data)

    def on_truth(self, msg):
        self.episode.add_truth(msg)
        self.truth_stamp = stamp_seconds(msg.header)

    def on_dets(self, cam, msg):
        self.det_stamps[cam] = stamp_seconds(msg.header)
        self.on_input(msg)

    def on_input(self, _msg):
        self.last_input = time.monotonic()

    def spin_until(self, pred, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > end:
                raise RuntimeError(f'make_replay_bag: timed out waiting for {what}')
            rclpy.spin_once(self.node, timeout_sec=0.01)

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda s=time.monotonic() + seconds: time.monotonic() >= s, seconds + 1, '')

    def tick_clock(self) -> None:
        ns = time.time_ns()
        self.clock_pub.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))

    def subscribed(self, topics: list[str], node_name: str) -> bool:
        """Every topic has ``node_name`` among its subscribers."""
        return all(any(i.node_name == node_name for i in self.node.get_subscriptions_info_by_topic(t))
                   for t in topics)

    def step(self, reset_seed: int | None = None) -> None:
        """One frame: a /sim/step (or the /sim/reset that starts the episode), the LEAs' work on
        it, quiet, /clock, and time for the planner."""
        before = self.truth_stamp
        if reset_seed is None:
            fut = self.step_client.call_async(StepSim.Request(steps=1))
        else:
            fut = self.reset_client.call_async(ResetSim.Request(seed=reset_seed))
        self.spin_until(fut.done, 10.0, '/sim/step')
        if not fut.result().success:
            raise RuntimeError(f'make_replay_bag: sim_node refused: {fut.result().message}')
        self.spin_until(lambda: self.truth_stamp is not None and self.truth_stamp != before, 10.0,
                        '/sim/truth of the new frame')
        s = self.truth_stamp
        # A best-effort frame can be lost on its way to an LEA (it then skips it), so waiting
        # for every camera is bounded; the quiet below and the margin check keep order safe.
        end = time.monotonic() + self.frame_wait
        self.spin_until(lambda: time.monotonic() > end or all(
            v is not None and abs(v - s) < 1e-6 for v in self.det_stamps.values()), 10.0, '')
        self.spin_until(lambda: time.monotonic() - self.last_input >= self.quiet, 10.0, 'quiet')
        self.tick_clock()
        self.spin_for(self.settle)   # the planner decides; its assignments reach the LEAs
        if not self.episode.decisions:
            # The planner's first decision is its slowest (model warm-up): no frame may come
            # before it is out, or live and replay would tick on different backlogs.
            end = time.monotonic() + self.first_wait
            self.spin_until(lambda: self.episode.decisions or time.monotonic() > end, 10.0, '')


def margins(bag: Path, cams: list[str]) -> float:
    """The smallest gap (s) between a /clock message on which the planner decided (the next
    message of the planner after it is a new decision) and any planner input. Elsewhere an
    input on the other side of a /clock only changes when a re-send goes out."""
    import bisect
    from ptz_bag.bag_io import read_messages
    inputs = {f'/{c}/{t}' for c in cams for t in ('detections', 'lea/status', 'ptz/state')}
    clock, other, decided = [], [], []
    seen_steps = set()
    for m in read_messages(bag, sorted(inputs | {'/clock', '/gpa/assignments'}), deserialize=True):
        t = m.timestamp_ns * 1e-9
        if m.topic == '/clock':
            clock.append(t)
        elif m.topic == '/gpa/assignments':
            if m.data.decision_step not in seen_steps and clock:
                seen_steps.add(m.data.decision_step)
                decided.append(clock[-1])
        else:
            other.append(t)
    other.sort()
    best = float('inf')
    for t in decided:
        i = bisect.bisect_left(other, t)
        for j in (i - 1, i):
            if 0 <= j < len(other):
                best = min(best, abs(other[j] - t))
    return best


def _interrupt(*_):
    raise KeyboardInterrupt   # SIGTERM too stops the graph and the recorder (the finally below)


def main() -> int:
    signal.signal(signal.SIGTERM, _interrupt)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--scenario', default='suite:base:0:0', help='sim_node scenario (default: %(default)s)')
    ap.add_argument('--seed', type=int, default=0, help='sim_node noise seed (default: %(default)s)')
    ap.add_argument('--out', type=Path, default=DEFAULT_OUT, help='folder to (re)write (default: %(default)s)')
    ap.add_argument('--max-frames', type=int, default=400, help='frames at most (default: %(default)s)')
    ap.add_argument('--quiet', type=float, default=0.05, help='s without planner input before /clock')
    ap.add_argument('--settle', type=float, default=0.08, help='s after /clock before the next step')
    ap.add_argument('--margin', type=float, default=0.015, help='s a /clock must keep from any input')
    args = ap.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    cams = camera_ids(args.scenario)
    work = Path(tempfile.mkdtemp(prefix='replay_bag_'))
    params = write_params(work)
    bag = work / 'bag'
    topics = ['/clock', '/sim/truth', '/gpa/assignments'] + [
        f'/{c}/{t}' for c in cams for t in ('detections', 'lea/status', 'ptz/state', 'sim/detections')]
    graph = subprocess.Popen(
        ['bash', str(ROOT / 'scripts/launch_sim.sh'), '--scenario', args.scenario, '--seed', str(args.seed),
         '--sim-params', str(params['sim.yaml']), '--lea-params', str(params['lea.yaml']),
         '--gpa-params', str(params['gpa.yaml']), '--log-dir', str(work / 'logs')],
        start_new_session=True)
    record_exe = ROOT / 'install/ptz_bag/lib/ptz_bag/record'
    recorder = subprocess.Popen([str(record_exe), '-o', str(bag), '--topics', *topics],
                                start_new_session=True, stdout=subprocess.DEVNULL)
    rclpy.init()
    stepper = Stepper(cams, args.quiet, args.settle)
    try:
        stepper.spin_until(lambda: stepper.step_client.service_is_ready()
                           and stepper.reset_client.service_is_ready(), 180.0, 'sim_node services')
        inputs = [f'/{c}/{t}' for c in cams for t in ('detections', 'lea/status', 'ptz/state')]
        stepper.spin_until(lambda: stepper.subscribed([t for t in topics if t != '/clock'],
                                                      'ptz_bag_record'), 180.0,
                           'the recorder to subscribe every topic')
        stepper.spin_until(lambda: stepper.subscribed(inputs + ['/clock'], 'gpa_node')
                           and stepper.subscribed(['/clock'], 'ptz_bag_record'), 180.0,
                           'gpa_node on its inputs and /clock')
        # Matching follows discovery by a moment; then the planner's clock starts, and a reset
        # (same seed: the same world) gives a first frame that the recorder and the planner
        # both hear, as a replay will.
        stepper.spin_for(2.0)
        stepper.tick_clock()
        stepper.spin_for(0.5)
        stepper.step(reset_seed=args.seed)
        frames = 1
        while frames < args.max_frames:
            stepper.step()
            frames += 1
            if stepper.episode.end_reason() not in (None, 'open'):
                break
        stepper.spin_for(0.5)
        reason = stepper.episode.end_reason()
        if reason in (None, 'open'):
            raise RuntimeError(f'make_replay_bag: the episode did not end within {frames} frames')
        record = stepper.episode.record()
        live = {'scenario': args.scenario, 'seed': args.seed, 'frames': frames, 'end': reason,
                'decisions': stepper.episode.decisions, 'steps': int(record.covered.shape[0]),
                'metrics': summarise([record]),
                'command': 'python scripts/make_replay_bag.py ' + ' '.join(sys.argv[1:])}
    finally:
        stepper.node.destroy_node()
        rclpy.try_shutdown()
        rc_rec = stop(recorder, 20.0)
        rc_graph = stop(graph, 60.0, work / 'logs')
    if rc_rec != 0:
        print(f'make_replay_bag: the recorder exited {rc_rec}', file=sys.stderr)
        return 1
    gap = margins(bag, cams)
    live['decision_clock_margin_s'] = gap
    live['bag_kib'] = round(sum(p.stat().st_size for p in bag.iterdir()) / 1024)
    print(json.dumps(live, indent=2))
    if gap < args.margin:
        print(f'make_replay_bag: a /clock the planner decided on came {gap * 1e3:.1f} ms from an input '
              f'(< {args.margin * 1e3:.0f} ms); run it again', file=sys.stderr)
        return 1
    if args.out.exists():
        shutil.rmtree(args.out)
    args.out.mkdir(parents=True)
    shutil.copytree(bag, args.out / 'bag')
    for name, path in params.items():
        shutil.copy(path, args.out / name)
    (args.out / 'live.json').write_text(json.dumps(live, indent=2) + '\n')
    size = sum(p.stat().st_size for p in (args.out / 'bag').iterdir())
    print(f'make_replay_bag: {args.out} ({size / 1024:.0f} KiB bag, graph exit {rc_graph})')
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
