"""Evaluate LEA policies on seeded single-camera cases of a suite: success against the ceiling,
time to success, steps, confidence gain.

    eval_lea --suite {base,complex} --seed S --cases K --policies trained,rule,zoom_only,noop \
             --kinds in_view,out_of_view [--weights PATH] --out F.json

Every policy runs inside the same ``LeaRuntime`` (assignment rules, settle and readiness timing)
and ``LocalExecutor`` (comparator, task state machine, slew/search) that lea_node runs, built
from lea_node's default parameters (``config.LeaNodeConfig``, standalone mode off), on the
simulator's World in simulated time through ``lea_on_world``. Each decision frame is rendered (the
sim's renderer, at the published image size) and the detections get appearance features from
it, as lea_node gets them from image_raw; assignments carry the feature a GPA would hold
(``lea_cases``). ``--no-features`` makes the comparator rely on position alone.

Success is the one success rule, as the LEA applies it: the task reports DONE (observed
confidence >= 0.9 on ``confirm_frames`` consecutive frames of the camera's clock) **on the
assigned target** (the matched detection's ground-truth id is the case's target; DONE on a
distractor counts as a failure). Beside it, never instead of it, the noise-free variant: the
same rule fed the simulator's expected confidence of the assigned target on the same frames
(``World.enhanced_noise_free``) up to the task's end. The
``ceiling`` is the share of the evaluated cases whose target the case's camera can bring to
>= 0.9 at all (``ptz_lab.ceiling.target_ceiling`` on the case's single-camera scenario:
noise-free, targets frozen at their start). ``ceiling_motion`` is the share whose target the
case's camera can bring to >= 0.9 at some frame of the target's true path within the LEA's
budget (``max_task_time``, the longest a task can run), from the camera's start pose at its head
rates (``ptz_lab.ceiling_motion``): the bound where targets move (``moving_targets``), where each
summary's ``success_of_ceiling_motion`` is the figure to quote; for static targets the two agree.
Case seeds must be ones training never uses (``lea_cases.check_evaluation_seed``).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import yaml
from ptz_common.assignment import Assignment, AssignmentSet
from ptz_common.params import config_from_values
from ptz_common.success import SuccessRule
from ptz_lea_node.action import ActionSpace
from ptz_lea_node.config import LeaNodeConfig, make_runtime
from ptz_lea_node.features import FeatureExtractor
from ptz_lea_node.policies import POLICIES, make_policy
from ptz_lea_node.policy import Policy
from ptz_lea_node.task import TaskState
from ptz_sim_node.world import World

from . import lea_on_world as sa
from .lea_cases import KINDS, SUITES, CaseConfig, LeaCase, check_evaluation_seed, make_cases

# lea_node's defaults; evaluation has no planner to hear, so standalone mode stays off.
EVAL_CONFIG = LeaNodeConfig(standalone=False)


@dataclass
class EpisodeResult:
    source: str
    success: bool
    wrong_target: bool
    final_state: str
    success_noise_free: bool      # the success rule on the target's expected confidence
    steps: int
    sim_time: float               # s of simulated time, up to the final decision
    start_confidence: float       # observed by the LEA at assignment (0 if not seen)
    best_confidence: float        # observed
    start_expected: float         # noise-free, at reset
    end_expected: float           # noise-free, at the end of the task
    states: list = field(default_factory=list)


def case_assignment(case: LeaCase, world: World, cam: int = 0) -> AssignmentSet:
    """The planner decision a GPA would send for the case: its target id, appearance feature
    and (noisy) bearing, and a fused position on the ground at the case's range along that
    bearing, from which the runtime takes the distance as it does from a GPA's position, with
    the track's ground velocity."""
    m = world.head_state(cam)
    pos = (m.mount_x + case.distance * math.cos(case.bearing),
           m.mount_y + case.distance * math.sin(case.bearing), 0.0)
    a = Assignment(camera_id=world.camera_ids[cam], target_id=case.target_id,
                   feature=case.feature, bearing=case.bearing, elevation=case.elevation,
                   world_position=pos, velocity=case.velocity)
    return AssignmentSet(decision_step=1, target_ids=(case.target_id,), assignments=(a,),
                         stamp=world.time)


def max_task_time(cfg: LeaNodeConfig) -> float:
    """Simulated seconds no task can exceed: every step a full slew or the longest action."""
    return cfg.max_steps * (cfg.slew_timeout + max(cfg.durations) + cfg.settle_time) + 1.0


def run_episode(case: LeaCase, policy: Policy, space: ActionSpace,
                cfg: LeaNodeConfig = EVAL_CONFIG, features: bool = True,
                on_world=None) -> EpisodeResult:
    """One case through the runtime. ``on_world(world, target_index)``, if given, is called
    with the episode's World before the task starts: a probe that reads truth (an oracle
    teacher, ``scripts/probe_lea_oracle.py``) binds to it; no policy of the evaluation does."""
    runtime = make_runtime(cfg, case.scenario.cameras[0].id, policy, space, now=0.0)
    # The World keeps the noise-free variant of the LEA's own rule on every frame of the clock.
    world = World(case.scenario, seed=case.world_seed, rule=runtime.lea.machine.rule)
    if on_world is not None:
        on_world(world, [x.id for x in case.scenario.targets].index(case.target_id))
    fx = FeatureExtractor(cfg.feature_config()) if features else None
    if not features:
        case = replace(case, feature=None)
    idx = [x.id for x in case.scenario.targets].index(case.target_id)
    runtime.on_state(world.head_state(0))
    runtime.on_assignments(case_assignment(case, world), now=world.time)
    t = sa.run_task(world, 0, runtime, fx, max_task_time(cfg))
    status = runtime.status()
    task = runtime.lea.machine.task
    done = status.state == TaskState.DONE
    # Truth scores the outcome: DONE counts only on the assigned target.
    right = status.truth_id == case.target_id
    return EpisodeResult(
        source=case.source, success=done and right, wrong_target=done and not right,
        final_state=status.state.name, success_noise_free=bool(world.enhanced_noise_free()[idx]),
        steps=status.steps, sim_time=round(t, 3),
        start_confidence=task.start_confidence, best_confidence=task.best_confidence,
        start_expected=case.start_expected,
        end_expected=float(world.expected_confidence(0)[idx]),
        states=[s.name for _, s in task.history])


def summarise(results: list[EpisodeResult]) -> dict:
    ok = [r for r in results if r.success]
    mean_time = float(np.mean([r.sim_time for r in ok])) if ok else None
    return {
        'episodes': len(results),
        'success_rate': len(ok) / len(results),
        'success_rate_noise_free': sum(r.success_noise_free for r in results) / len(results),
        # Simulated seconds from the assignment to the DONE frame, over the successes (None:
        # nothing succeeded, there is no mean to report).
        'mean_time_to_success_s': mean_time,
        'wrong_target': sum(r.wrong_target for r in results),
        'mean_steps': float(np.mean([r.steps for r in results])),
        # None (JSON null) when nothing succeeded: there is no mean to report.
        'mean_steps_successful': float(np.mean([r.steps for r in ok])) if ok else None,
        'mean_sim_time_successful': mean_time,   # the same, under its earlier name
        'mean_start_expected': float(np.mean([r.start_expected for r in results])),
        'mean_end_expected': float(np.mean([r.end_expected for r in results])),
        'mean_confidence_gain': float(np.mean([r.end_expected - r.start_expected for r in results])),
        'mean_observed_gain': float(np.mean([r.best_confidence - r.start_confidence for r in results])),
        'final_states': {s: sum(r.final_state == s for r in results)
                         for s in sorted({r.final_state for r in results})},
    }


def case_ceiling(case: LeaCase) -> float:
    """Best noise-free confidence the case's camera can reach on its target (targets frozen)."""
    from .ceiling import target_ceiling
    return target_ceiling(case.scenario, [x.id for x in case.scenario.targets].index(case.target_id))


def ceiling_summary(cases_by_kind: dict, threshold: float) -> dict:
    per_kind = {}
    for kind, cases in cases_by_kind.items():
        best = [case_ceiling(c) for c in cases]
        per_kind[kind] = {'fraction': sum(b >= threshold for b in best) / len(best),
                          'reachable': sum(b >= threshold for b in best), 'cases': len(best),
                          'unreachable': [c.source for c, b in zip(cases, best) if b < threshold]}
    total = sum(k['cases'] for k in per_kind.values())
    reach = sum(k['reachable'] for k in per_kind.values())
    return {'fraction': reach / total if total else None, 'reachable': reach, 'cases': total,
            'threshold': threshold, 'per_kind': per_kind,
            'method': "ptz_lab.ceiling.target_ceiling on each case's single-camera scenario "
                      '(noise-free, targets frozen at their start, any pan/tilt/zoom)'}


def ceiling_motion_summary(cases_by_kind: dict, threshold: float, budget: float) -> dict:
    """``ceiling_summary`` for ceiling_motion: per case its camera, its target, ``budget`` s."""
    from .ceiling_motion import target_ceiling_motion
    per_kind = {}
    for kind, cases in cases_by_kind.items():
        res = [target_ceiling_motion(c.scenario, [x.id for x in c.scenario.targets].index(c.target_id),
                                     budget, threshold=threshold) for c in cases]
        ok = [bool(m.reachable[0]) for m in res]
        times = [float(m.first_time[0]) for m in res if m.reachable[0]]
        per_kind[kind] = {'fraction': sum(ok) / len(ok), 'reachable': sum(ok), 'cases': len(ok),
                          'first_time_median_s': round(float(np.median(times)), 2) if times else None,
                          'unreachable': [c.source for c, r in zip(cases, ok) if not r]}
    total = sum(k['cases'] for k in per_kind.values())
    reach = sum(k['reachable'] for k in per_kind.values())
    return {'fraction': reach / total if total else None, 'reachable': reach, 'cases': total,
            'threshold': threshold, 'budget_s': budget, 'per_kind': per_kind,
            'method': "ptz_lab.ceiling_motion.target_ceiling_motion on each case's single-camera "
                      "scenario (noise-free, the target's true path, the camera's start pose and "
                      "head rates, the LEA's budget)"}


_POLICIES: dict = {}


def _episode(job) -> EpisodeResult:
    """One case in a worker (or here): the policy is built once per process."""
    name, weights, case, cfg, features = job
    key = (name, weights)
    if key not in _POLICIES:
        _POLICIES[key] = make_policy(name, cfg.action_space(), weights, cfg.rule_zoom_time)
    return run_episode(case, _POLICIES[key], cfg.action_space(), cfg, features)


def evaluate(policies, kinds, count: int, seed: int, weights: str | None = None,
             max_steps: int = EVAL_CONFIG.max_steps, details: bool = False,
             features: bool = True, suite: str = 'base', ceiling: bool = True,
             variants: dict | None = None, jobs: int = 1, lea_params: dict | None = None) -> dict:
    """``variants``: name -> weights file of further trained policies, each a row of its own;
    ``jobs``: processes the episodes run in (every episode is seeded by its case alone, so the
    figures do not depend on it); ``lea_params``: lea_node parameters that differ from the
    evaluation's (``EVAL_CONFIG``), e.g. ``{'search_dwell': 2.0}``, for every row."""
    lea_params = dict(lea_params or {})
    # lea_node's own parameter check (names, types, values), then onto the evaluation's config.
    checked = config_from_values(LeaNodeConfig, lea_params, 'lea_node')
    cfg = replace(EVAL_CONFIG, max_steps=max_steps, **{k: getattr(checked, k) for k in lea_params})
    cfg.validate()
    variants = dict(variants or {})
    # (row name, policy, weights file)
    rows = [(name, name, weights if name == 'trained' else None) for name in policies]
    rows += [(f'variant:{n}', 'trained', str(path)) for n, path in variants.items()]
    out = {'suite': suite, 'seed': seed, 'cases': count, 'max_steps': cfg.max_steps,
           'success_threshold': cfg.success_threshold, 'confirm_frames': cfg.confirm_frames,
           'settle_time': cfg.settle_time, 'features': features,
           'weights': str(weights) if weights else 'shipped',
           'variants': {n: str(p) for n, p in variants.items()},
           'lea_params': {k: getattr(cfg, k) for k in lea_params}, 'ceiling': None,
           'ceiling_motion': None, 'moving_targets': None, 'results': {}}
    for _, policy_name, path in rows:   # a bad name or weights file fails here, not in a worker
        make_policy(policy_name, cfg.action_space(), path, cfg.rule_zoom_time)
    pool = None
    if jobs > 1:
        import multiprocessing as mp
        pool = mp.get_context('fork').Pool(jobs)
    cases_by_kind = {}
    for kind in kinds:
        cases = make_cases(kind, count, seed, CaseConfig(success_threshold=cfg.success_threshold,
                                                         features=features, suite=suite))
        cases_by_kind[kind] = cases
        out['results'][kind] = {}
        for name, policy_name, path in rows:
            t0 = time.perf_counter()
            job = [(policy_name, path, c, cfg, features) for c in cases]
            res = pool.map(_episode, job, chunksize=4) if pool is not None else list(map(_episode, job))
            summary = summarise(res)
            summary['wall_s'] = round(time.perf_counter() - t0, 2)
            if details:
                summary['episodes_detail'] = [asdict(r) for r in res]
            out['results'][kind][name] = summary
    if pool is not None:
        pool.close()
        pool.join()
    out['moving_targets'] = any(c.scenario.targets[[x.id for x in c.scenario.targets].index(c.target_id)].speed > 0
                                for cases in cases_by_kind.values() for c in cases)
    if ceiling:
        out['ceiling'] = ceiling_summary(cases_by_kind, cfg.success_threshold)
        out['ceiling_motion'] = ceiling_motion_summary(cases_by_kind, cfg.success_threshold,
                                                       max_task_time(cfg))
        for kind, by_policy in out['results'].items():
            frac = out['ceiling']['per_kind'][kind]['fraction']
            frac_m = out['ceiling_motion']['per_kind'][kind]['fraction']
            for summary in by_policy.values():
                summary['success_of_ceiling'] = summary['success_rate'] / frac if frac else None
                summary['success_of_ceiling_motion'] = summary['success_rate'] / frac_m if frac_m else None
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='eval_lea', description=__doc__.split('\n\n')[0])
    ap.add_argument('--suite', default='base', choices=SUITES, help='scenario suite (default base)')
    ap.add_argument('--cases', type=int, default=200, help='cases per kind (default 200)')
    ap.add_argument('--seed', type=int, default=0,
                    help='case seed: one training never uses (not 100..999, not 50; default 0)')
    ap.add_argument('--policies', default=','.join(POLICIES), help='comma list of ' + '/'.join(POLICIES))
    ap.add_argument('--kinds', default=','.join(KINDS), help='comma list of ' + '/'.join(KINDS))
    ap.add_argument('--weights', default=None,
                    help='trained weights of any kind (dqn, pdqn, menu) (default: the shipped ones)')
    ap.add_argument('--variants', default='',
                    help='further trained policies as NAME=PATH,NAME=PATH (rows variant:NAME)')
    ap.add_argument('--jobs', type=int, default=1, help='processes for the episodes (default 1)')
    ap.add_argument('--max-steps', type=int, default=EVAL_CONFIG.max_steps)
    ap.add_argument('--details', action='store_true', help='include every episode')
    ap.add_argument('--no-features', action='store_true',
                    help='no rendering: the comparator matches by position only')
    ap.add_argument('--no-ceiling', action='store_true',
                    help='skip the ceilings (ceiling and ceiling_motion null)')
    ap.add_argument('--lea-param', action='append', default=[], metavar='NAME=VALUE',
                    help='an lea_node parameter for every row (repeatable; VALUE in YAML, as '
                         'ros2 param takes it), e.g. search_dwell=2.0')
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
    if a.cases < 1 or a.jobs < 1:
        ap.error('--cases and --jobs must be >= 1')
    variants = {}
    for item in (x for x in a.variants.split(',') if x):
        name, sep, path = item.partition('=')
        if not sep or not name or not path or name in variants:
            ap.error(f'--variants: {item!r} is not NAME=PATH with a new NAME')
        variants[name] = path
    lea_params = {}
    for item in a.lea_param:
        name, sep, text = item.partition('=')
        if not sep or not name or name in lea_params:
            ap.error(f'--lea-param: {item!r} is not NAME=VALUE with a new NAME')
        try:
            lea_params[name] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            ap.error(f'--lea-param {name}: {text!r} is not a YAML value ({exc})')
    try:
        check_evaluation_seed(a.seed)
    except ValueError as exc:
        ap.error(str(exc))
    try:
        res = evaluate(policies, kinds, a.cases, a.seed, a.weights, a.max_steps, a.details,
                       not a.no_features, a.suite, not a.no_ceiling, variants, a.jobs, lea_params)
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
