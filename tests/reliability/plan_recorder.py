"""Record what the planner decides and what the LEAs report, with arrival times, as JSON lines.

    python tests/reliability/plan_recorder.py --cameras cam0,cam1,cam2 --out plan.jsonl

test_link_faults.py runs this inside its test network (on the GCU host, with ``ip netns exec``),
where pytest's own process cannot listen. Each line is one message, flushed at once so the test
reads it while it cuts links:

    {"t": time.monotonic(), "topic": "/gpa/assignments", "step": 7, "rows": {"cam0": 3, ...},
     "locked": ["cam0"]}
    {"t": ..., "topic": "/cam1/lea/status", "state": 3, "target": 3, "step": 7, "standalone": false}

CLOCK_MONOTONIC is one clock for every network namespace of the machine, so the times compare
with the test's. It prints "plan_recorder: listening" once subscribed and runs until SIGINT or
SIGTERM (exit 0)."""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # tests/: harness, graph

import harness  # noqa: E402
from graph.episode_check import DEEP  # noqa: E402
from ptz_interfaces.msg import AssignmentArray, LeaStatus  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cameras', required=True, help='comma-separated camera ids')
    ap.add_argument('--out', required=True, type=Path, help='JSON lines, appended')
    args = ap.parse_args(argv)
    ros = harness.RosHelper(int(os.environ['ROS_DOMAIN_ID']))
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):     # after rclpy's own handlers, to replace them
        signal.signal(sig, lambda *_: stop.append(1))
    with open(args.out, 'a') as out:
        def write(record):
            out.write(json.dumps({'t': time.monotonic(), **record}) + '\n')
            out.flush()

        ros.node.create_subscription(AssignmentArray, '/gpa/assignments', lambda m: write({
            'topic': '/gpa/assignments', 'step': m.decision_step,
            'rows': {a.camera_id: a.global_target_id for a in m.assignments},
            'locked': sorted(a.camera_id for a in m.assignments if a.locked)}), DEEP)
        for cam in (c for c in args.cameras.split(',') if c):
            ros.node.create_subscription(LeaStatus, f'/{cam}/lea/status', lambda m, c=cam: write({
                'topic': f'/{c}/lea/status', 'state': m.state, 'target': m.global_target_id,
                'step': m.decision_step, 'standalone': m.message.startswith('[standalone]')}), DEEP)
        print('plan_recorder: listening', flush=True)
        try:
            while not stop:
                ros.executor.spin_once(timeout_sec=0.05)
        finally:
            ros.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
