"""Evaluate LEA policies on seeded single-camera cases: success rate, steps, confidence gain.

    eval_lea --cases 200 --seed 0 --policies trained,rule,noop [--weights PATH] [--out FILE]

Every policy runs inside the same LocalExecutor (comparator, task state machine, slew/search)
that lea_node runs, on the simulator's World through ``sim_adapter``. Each decision frame is
rendered (the sim's renderer, at the published image size) and the detections get appearance
features from it, as lea_node gets them from image_raw; assignments carry the feature a GPA
would hold (``cases``). ``--no-features`` makes the comparator rely on position alone.
A case succeeds when the task reports DONE on the assigned target (the matched
detection's ground-truth id is the case's target): DONE on a distractor counts as a failure.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ptz_sim_node.world import World

from . import sim_adapter as sa
from .action import ActionConfig, ActionSpace
from .cases import KINDS, CaseConfig, LeaCase, make_cases
from .executor import ExecutorConfig, LocalExecutor
from .features import FeatureExtractor
from .policy import HeadModel, NoopPolicy, Policy, RulePolicy
from .task import TaskConfig, TaskSpec, TaskState

POLICIES = ('trained', 'rule', 'noop')


@dataclass
class EpisodeResult:
    source: str
    success: bool
    wrong_target: bool
    final_state: str
    steps: int
    sim_time: float               # s of simulated time
    start_confidence: float       # observed by the LEA at assignment (0 if not seen)
    best_confidence: float        # observed
    start_expected: float         # noise-free, at reset
    end_expected: float           # noise-free, at the end of the task
    states: list = field(default_factory=list)


def make_policy(name: str, space: ActionSpace, weights: str | None = None) -> Policy:
    if name == 'trained':
        from .qnet import DEFAULT_WEIGHTS, QPolicy
        return QPolicy.from_file(weights or DEFAULT_WEIGHTS, space)
    if name == 'rule':
        return RulePolicy(space, HeadModel())
    if name == 'noop':
        return NoopPolicy(duration=1.0)
    raise ValueError(f'unknown policy {name!r}; expected one of {POLICIES}')


def run_episode(case: LeaCase, policy: Policy, space: ActionSpace,
                cfg: ExecutorConfig = ExecutorConfig(), features: bool = True) -> EpisodeResult:
    world = World(case.scenario, seed=case.world_seed)
    ex = LocalExecutor(policy, space, cfg)
    fx = FeatureExtractor() if features else None
    head = sa.head_view(world, 0)
    dets = sa.detections(world, 0, head, fx)
    spec = TaskSpec(target_id=case.target_id, bearing=case.bearing, elevation=case.elevation,
                    distance=case.distance, truth_id=case.target_id,
                    feature=case.feature if features else None)
    ex.assign(spec, dets, head)
    t = 0.0
    status = ex.status()
    # Bounded by the task's step budget; the loop guard only protects against a bug there.
    for _ in range(10 * cfg.task.max_steps + 10):
        cmd, status = ex.step(dets, head)
        if cmd is None:
            break
        t += sa.execute(world, 0, cmd)
        head = sa.head_view(world, 0)
        dets = sa.detections(world, 0, head, fx)
    else:
        raise RuntimeError(f'{case.source}: task did not terminate')
    task = ex.machine.task
    idx = case.scenario.targets.index(next(x for x in case.scenario.targets if x.id == case.target_id))
    done = status.state == TaskState.DONE
    right = status.truth_id == case.target_id
    return EpisodeResult(
        source=case.source, success=done and right, wrong_target=done and not right,
        final_state=status.state.name, steps=status.steps, sim_time=round(t, 3),
        start_confidence=task.start_confidence, best_confidence=task.best_confidence,
        start_expected=case.start_expected,
        end_expected=float(world.expected_confidence(0)[idx]),
        states=[s.name for _, s in task.history])


def summarise(results: list[EpisodeResult]) -> dict:
    ok = [r for r in results if r.success]
    return {
        'episodes': len(results),
        'success_rate': len(ok) / len(results),
        'wrong_target': sum(r.wrong_target for r in results),
        'mean_steps': float(np.mean([r.steps for r in results])),
        # None (JSON null) when nothing succeeded: there is no mean to report.
        'mean_steps_successful': float(np.mean([r.steps for r in ok])) if ok else None,
        'mean_sim_time_successful': float(np.mean([r.sim_time for r in ok])) if ok else None,
        'mean_start_expected': float(np.mean([r.start_expected for r in results])),
        'mean_end_expected': float(np.mean([r.end_expected for r in results])),
        'mean_confidence_gain': float(np.mean([r.end_expected - r.start_expected for r in results])),
        'mean_observed_gain': float(np.mean([r.best_confidence - r.start_confidence for r in results])),
        'final_states': {s: sum(r.final_state == s for r in results)
                         for s in sorted({r.final_state for r in results})},
    }


def evaluate(policies, kinds, count: int, seed: int, weights: str | None = None,
             task_cfg: TaskConfig = TaskConfig(), details: bool = False,
             features: bool = True) -> dict:
    space = ActionSpace(ActionConfig())
    cfg = ExecutorConfig(task=task_cfg)
    out = {'seed': seed, 'cases': count, 'max_steps': task_cfg.max_steps,
           'done_confidence': task_cfg.done_confidence, 'features': features, 'results': {}}
    for kind in kinds:
        cases = make_cases(kind, count, seed, CaseConfig(done_confidence=task_cfg.done_confidence,
                                                         features=features))
        out['results'][kind] = {}
        for name in policies:
            policy = make_policy(name, space, weights)
            t0 = time.perf_counter()
            res = [run_episode(c, policy, space, cfg, features) for c in cases]
            summary = summarise(res)
            summary['wall_s'] = round(time.perf_counter() - t0, 2)
            if details:
                summary['episodes_detail'] = [asdict(r) for r in res]
            out['results'][kind][name] = summary
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='eval_lea', description=__doc__.split('\n\n')[0])
    ap.add_argument('--cases', type=int, default=200, help='cases per kind (default 200)')
    ap.add_argument('--seed', type=int, default=0, help='case seed (training uses >= 100)')
    ap.add_argument('--policies', default=','.join(POLICIES), help='comma list of ' + '/'.join(POLICIES))
    ap.add_argument('--kinds', default=','.join(KINDS), help='comma list of ' + '/'.join(KINDS))
    ap.add_argument('--weights', default=None, help='trained weights (default: the shipped ones)')
    ap.add_argument('--max-steps', type=int, default=TaskConfig().max_steps)
    ap.add_argument('--details', action='store_true', help='include every episode')
    ap.add_argument('--no-features', action='store_true',
                    help='no rendering: the comparator matches by position only')
    ap.add_argument('--out', default=None, help='also write the JSON here')
    a = ap.parse_args(argv)
    policies = [p for p in a.policies.split(',') if p]
    kinds = [k for k in a.kinds.split(',') if k]
    for p in policies:
        if p not in POLICIES:
            ap.error(f'unknown policy {p!r}; expected some of {POLICIES}')
    for k in kinds:
        if k not in KINDS:
            ap.error(f'unknown kind {k!r}; expected some of {KINDS}')
    if a.cases < 1:
        ap.error('--cases must be >= 1')
    try:
        res = evaluate(policies, kinds, a.cases, a.seed, a.weights,
                       TaskConfig(max_steps=a.max_steps), a.details, not a.no_features)
    except (ValueError, OSError) as exc:
        print(f'eval_lea: error: {exc}', file=sys.stderr)
        return 2
    text = json.dumps(res, indent=2, allow_nan=False)
    print(text)
    if a.out:
        with open(a.out, 'w') as f:
            f.write(text + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
