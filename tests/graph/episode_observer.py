"""Observe one simulated episode on the ROS graph and write the verdict of episode_check to a
JSON file.

    python tests/graph/episode_observer.py --cameras cam0,cam1,cam2 --out verdict.json [--timeout 50]

test_netns.py runs this with ``ip netns exec`` inside its test network: the pytest process stays
in the host's network namespace, where DDS discovery must stay on localhost, so the subscriber
that checks the episode has to be a process of its own on the test network. It joins the
ROS_DOMAIN_ID of its environment with the discovery settings found there, collects
``episode_check.EpisodeStreams`` until the simulator counts every target as enhanced (or
``--timeout`` s pass), runs ``EpisodeStreams.check`` and writes

    {"finished": bool, "episode_s": s, "error": null or the failed check, "confirmed":
     {target id: [camera, step]}, "ticks": n, "frames": {camera: frames received},
     "last_metrics": {...} or null, "nodes": ["/cam0/lea_node", ...]}

("nodes": the ROS nodes this process discovered; on a failure also "assignments" and
"last_status", what the planner checks saw). It prints "episode_observer: listening" once
subscribed. Exit status 0 when the episode finished and passed every check, 1 otherwise."""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # tests/: harness, graph

import harness  # noqa: E402
from graph.episode_check import EpisodeStreams  # noqa: E402

# s to keep listening after the episode's end. Over UDP a reliable sample that was lost (a starved
# process's socket buffer overflows) arrives once its writer's heartbeat has it repaired, within
# one heartbeat period (3 s, Fast DDS's default) unless the repair is lost too: the assignments
# and statuses published up to the end are then here.
REPAIR_S = 3.5


def observe(ros, cams, timeout: float, every_camera_works: bool = True) -> dict:
    ep = EpisodeStreams(ros, cams)
    print('episode_observer: listening', flush=True)
    t0 = time.monotonic()
    finished = ros.spin_until(ep.done, timeout)
    episode_s = time.monotonic() - t0
    end = ep.last_tick()
    if finished:
        ros.spin_until(lambda: ep.caught_up(end), 10.0)
        ros.spin_for(REPAIR_S)
    m = ep.metrics[-1] if ep.metrics else None
    verdict = {
        'finished': finished, 'episode_s': round(episode_s, 2), 'error': None, 'confirmed': {},
        'ticks': 0, 'frames': {},
        'last_metrics': None if m is None else {
            'step': m.step, 'num_targets': m.num_targets, 'num_enhanced': m.num_enhanced},
        'nodes': sorted(f'{ns.rstrip("/")}/{name}'
                        for name, ns in ros.node.get_node_names_and_namespaces()),
    }
    if not finished:
        verdict['error'] = f'not every target enhanced within {timeout} s'
    else:
        try:
            confirmed, window = ep.check(end, every_camera_works)
        except AssertionError:
            verdict['error'] = traceback.format_exc(limit=3)
    if verdict['error'] is not None:
        # What the planner checks saw: each AssignmentArray ("decision step: cameras") in
        # arrival order, and the last LeaStatus (state, target, decision step) of each camera.
        verdict['assignments'] = [f'{m.decision_step}: {",".join(a.camera_id for a in m.assignments)}'
                                  for m in ep.assigns]
        verdict['last_status'] = {c: [(s.state, s.global_target_id, s.decision_step)
                                      for s in ep.status[c][-3:]] for c in cams}
        return verdict
    verdict.update(confirmed={str(k): list(v) for k, v in confirmed.items()}, ticks=len(window),
                   frames=ep.frames_received(window))
    return verdict


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cameras', required=True, help='comma-separated camera ids')
    ap.add_argument('--out', required=True, type=Path, help='the verdict (JSON)')
    ap.add_argument('--timeout', type=float, default=50.0, help='s to wait for the episode to end')
    ap.add_argument('--idle-cameras-ok', action='store_true',
                    help='do not require every camera to have had a task before the end (a slow '
                         'camera may get its first one after the others enhanced every target)')
    args = ap.parse_args(argv)
    cams = [c for c in args.cameras.split(',') if c]
    ros = harness.RosHelper(int(os.environ['ROS_DOMAIN_ID']))
    try:
        verdict = observe(ros, cams, args.timeout, not args.idle_cameras_ok)
    finally:
        ros.close()
    tmp = args.out.with_name(args.out.name + '.tmp')
    tmp.write_text(json.dumps(verdict, indent=1))
    tmp.replace(args.out)   # the reader never sees half a file
    print(f'episode_observer: {"ok" if verdict["error"] is None else verdict["error"]}', flush=True)
    return 0 if verdict['error'] is None else 1


if __name__ == '__main__':
    sys.exit(main())
