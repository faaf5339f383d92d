#!/usr/bin/env python3
"""How well could a policy do with this executor and action space? A probe: an LEA policy
that reads simulator truth, run through the real runtime and executor (``eval_lea.run_episode``)
on seeded cases, printing JSON.

It is a would-be teacher for imitation (its labels may train a learner whose inputs stay
detections), never a policy to deploy. At each decision it tries every (type, duration) action
of the compound set on a copy of the episode's World: the move, with the head keeping pace with
the target's true bearing rate as the executor's follow does, the settle, then a hold of
``--hold`` s following the target; the action's score is the third-best noise-free confidence
of the target over the hold's frames (three frames make the success rule) minus
``--time-cost`` per second of the move. It plays the best. A hold long enough for the lens to
refocus after a zoom (1.5 s) is what lets it zoom at all: with 0.5 s every zoom scores worse
than staying.

    source scripts/env.sh && python scripts/probe_lea_oracle.py --suite complex --kind in_view \\
        --seed 50 --cases 150 [--first 0] [--hold 1.5] [--time-cost 0.05]

About 25 s per episode on one core (108 World copies per decision).
"""
from __future__ import annotations

import argparse
import collections
import copy
import json
import sys
import time

import numpy as np

from ptz_common.command import HeadCommand
from ptz_lab.eval_lea import EVAL_CONFIG, run_episode
from ptz_lab.lea_cases import KINDS, SUITES, CaseConfig, make_cases
from ptz_lea_node.action import NUM_TYPES, ActionConfig, ActionSpace, ActionType, LeaAction
from ptz_lea_node.policy import Policy


class LookaheadOracle(Policy):
    name = 'lookahead_oracle'

    def __init__(self, space: ActionSpace, hold: float, time_cost: float):
        self.space, self.hold, self.time_cost = space, hold, time_cost
        self.world, self.target = None, -1

    def bind(self, world, target_index: int) -> None:
        self.world, self.target = world, target_index

    def _bearing_rate(self) -> float:
        w, t = self.world, self.target
        p, xy, v = w.cam.position[0], w.xy[t], w.vel[t]
        rx, ry = xy[0] - p[0], xy[1] - p[1]
        return float((rx * v[1] - ry * v[0]) / max(rx * rx + ry * ry, 1e-6))

    def _score(self, action: LeaAction, head, rate: float) -> float:
        c = copy.deepcopy(self.world)
        pr, tr, zr = self.space.velocity(action, head.hfov).rates(head, (rate, 0.0))
        c.command(0, HeadCommand.velocity(pr, tr, zr, action.duration))
        c.advance(action.duration + EVAL_CONFIG.settle_time)
        follow = min(max(rate, -head.max_pan_rate), head.max_pan_rate)
        c.command(0, HeadCommand.velocity(follow, 0.0, 0.0, self.hold))
        end, seen = c.time + self.hold, []
        while c.time < end - 1e-6:
            c.advance(c.next_frame_time(0) - c.time)
            seen.append(float(c.expected_confidence(0)[self.target]))
        third = sorted(seen)[-3] if len(seen) >= 3 else min(seen)
        return third - self.time_cost * action.duration

    def act(self, state, head=None) -> LeaAction:
        rate = self._bearing_rate()
        actions = [LeaAction(ActionType(k) if k < NUM_TYPES else k, d)
                   for k in range(self.space.num_types) for d in self.space.durations]
        return max(actions, key=lambda a: self._score(a, head, rate))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='probe_lea_oracle', description=__doc__.split('\n\n')[0])
    ap.add_argument('--suite', default='complex', choices=SUITES)
    ap.add_argument('--kind', default='in_view', choices=KINDS)
    ap.add_argument('--seed', type=int, default=50, help='case seed (default 50, validation)')
    ap.add_argument('--cases', type=int, default=150)
    ap.add_argument('--first', type=int, default=0, help='skip the cases before this index')
    ap.add_argument('--hold', type=float, default=1.5, help='s held after each tried action')
    ap.add_argument('--time-cost', type=float, default=0.05, help='score per second of a move')
    a = ap.parse_args(argv)
    if a.cases < 1 or not 0 <= a.first < a.cases or a.hold <= 0 or a.time_cost < 0:
        ap.error('need --cases >= 1, 0 <= --first < --cases, --hold > 0, --time-cost >= 0')
    space = ActionSpace(ActionConfig(durations=EVAL_CONFIG.durations, types='compound'))
    oracle = LookaheadOracle(space, a.hold, a.time_cost)
    cases = make_cases(a.kind, a.cases, a.seed, CaseConfig(suite=a.suite))
    rows, t0 = [], time.perf_counter()
    for i in range(a.first, a.cases):
        r = run_episode(cases[i], oracle, space, on_world=oracle.bind)
        rows.append({'case': i, 'source': r.source, 'final_state': r.final_state,
                     'success': r.success, 'steps': r.steps, 'sim_time': r.sim_time})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    ok = [r for r in rows if r['success']]
    print(json.dumps({
        'suite': a.suite, 'kind': a.kind, 'seed': a.seed, 'cases': [a.first, a.cases],
        'hold_s': a.hold, 'time_cost': a.time_cost, 'episodes': len(rows),
        'success_rate': len(ok) / len(rows),
        'mean_time_to_success_s': float(np.mean([r['sim_time'] for r in ok])) if ok else None,
        'final_states': dict(collections.Counter(r['final_state'] for r in rows)),
        'wall_s': round(time.perf_counter() - t0, 1), 'episodes_detail': rows}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
