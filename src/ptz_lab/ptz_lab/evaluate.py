"""``evaluate``: the paper's tables 2-5 (section 4.3-4.6) on our simulator, every method on the
same scenarios, with the same LEA and the same episode rules. ROS-free.

    evaluate --suite base --per-count 50 --methods gnn,mlp,coverage_only,maddpg,hungarian,greedy,lea_only,static,oracle \\
             --json out/eval/base.json --markdown out/eval/base.md --plots out/eval/plots

**Scenarios.** Without ``--seed``: the shipped suite files (``ptz_lab/suites/<suite>.yaml.gz``,
suite seed 0, written by ``scripts/make_eval_suites.py``; training draws seed 100 and validation
seed 50, so neither has seen them). With ``--seed S``: the suite is generated afresh from S, an
unseen set whenever asked. ``--per-count K`` takes the first K scenarios of each target count;
``--counts 2,4`` only those target counts (a table's cell re-run alone, from its command).
Episode k of a scenario runs the World's noise stream ``world_seed`` = its suite index, the same
for every method.

**Episodes** (every method): an episode ends when the success rule (observed confidence >= 0.9
on consecutive frames of one camera, ``ptz_common.success``) has held for every target, or
after ``--max-episode-time`` s of simulated time, or (planners) ``--max-steps`` planner steps.
Not the paper's training termination (mean confidence >= 0.8 on two steps): that rule may stop
an episode with targets still to do, and would cap VERA by the rule instead of by the method.
The metrics (``metrics.py``, eq. 15-19) read one ``EpisodeRecord`` per episode (``record.py``).
The JSON's ``episodes`` keep each episode's own figures (``episode_row``) beside the cells, so
an episode, a cell or a table can be re-run and compared exactly.

**Methods.**
- ``gnn`` (ours), ``mlp`` (table 3), ``coverage_only`` (table 4, lambda = 1) and
  ``enhance_reward`` (beyond the paper: a reward bonus per target the success rule confirms,
  trained with this evaluation's episode end): the DQN planner with weights
  ``<weights-dir>/{gpa,mlp,coverage_only,enhance_reward}_s<seed>.pt`` for each ``--gpa-seeds``;
- ``gnn_pair`` (issue 22): the pair-head network (``ptz_gpa_node.pair_net``) trained by DAgger
  imitation (``train_gpa_imitation``), decoded jointly with a stay choice,
  ``<weights-dir>/pair_s<seed>.pt``; ``gnn_residual`` the same network scoring a residual on
  the Hungarian cost (``PairNetConfig.prior``; untrained it decides as ``hungarian``),
  ``<weights-dir>/residual_s<seed>.pt``; ``gnn_finetune`` that residual network fine-tuned on
  the episode score (``train_gpa_finetune``), ``<weights-dir>/finetune_s<seed>.pt``, and
  ``gnn_rl`` the same fine-tuning from an untrained residual network (no imitation),
  ``<weights-dir>/rl_only_s<seed>.pt``;
- ``maddpg`` (table 2): the flat multi-agent actor-critic, ``maddpg_s<seed>.pt``, driving the
  heads itself (no LEA, ``flat_env.py``);
- ``untrained``: the gnn's network freshly initialised from each ``--gpa-seeds`` seed, with
  its mask and decoding (``baselines.untrained_planner``): what training adds;
  ``untrained_pair`` the same for ``gnn_pair``'s network;
- ``hungarian``, ``hungarian_kf`` (the classical scheduler: Kalman-predicted positions, a
  slew-plus-zoom time cost), ``greedy``, ``random``, ``static``: ``baselines.py``;
- ``lea_only``: no planner, standalone LEAs (``lea_only.py``);
- ``oracle``: truth-informed assignment (``oracle.py``), an upper reference.
Learned methods report, per cell, the mean over seeds of each seed's value, and ``seed_std``
(the standard deviation over seeds). The JSON's top-level ``ceiling`` is the share of the
evaluated targets that some camera can bring to >= 0.9 at all (noise-free, frozen at the
start): what no method can exceed on static targets. ``ceiling_motion`` (``ptz_lab.ceiling_motion``)
is the share some camera can bring to >= 0.9 at some frame within ``--max-episode-time``, on the
targets' true paths, from the cameras' start poses at the heads' rates: the bound for moving
targets. ``moving_targets`` says whether the evaluated scenarios have any; where they do, the
tables score VERA against ``ceiling_motion``.
"""
from __future__ import annotations

import argparse
import contextlib
import functools
import gzip
import json
import math
import multiprocessing as mp
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import yaml
from tqdm import tqdm

from ptz_common.success import DONE_CONFIDENCE
from ptz_gpa_node.planner import SHIPPED_WEIGHTS, PlannerConfig
from ptz_lea_node.config import LeaNodeConfig
from ptz_sim_node.scenario import Scenario, ScenarioError, load_scenario
from ptz_sim_node.suites import SIZES, generate

from .baselines import make_planner, untrained_planner
from .ceiling import scenario_ceiling
from .ceiling_motion import scenario_ceiling_motion
from .episode import play
from .lea_only import LeaOnlyRunner
from .metrics import EpisodeRecord, summarise
from .option_env import OptionEnv, OptionEnvConfig
from .oracle import OraclePlanner

METHODS = ('gnn', 'gnn_joint', 'gnn_pair', 'gnn_residual', 'gnn_finetune', 'gnn_rl', 'mlp', 'coverage_only', 'enhance_reward', 'untrained', 'untrained_pair', 'maddpg', 'hungarian',
           'hungarian_kf', 'greedy', 'random', 'lea_only', 'static', 'oracle')
# The fine-tuned planners ship one training seed so far (issue 22): asked for by name only.
DEFAULT_METHODS = tuple(m for m in METHODS if m not in ('gnn_finetune', 'gnn_rl'))
# 'untrained' reads the gnn's file for its architecture only (baselines.untrained_planner).
LEARNED = {'gnn': 'gpa_s{}.pt', 'gnn_joint': 'gpa_s{}.pt', 'gnn_pair': 'pair_s{}.pt', 'gnn_residual': 'residual_s{}.pt',
           'gnn_finetune': 'finetune_s{}.pt', 'gnn_rl': 'rl_only_s{}.pt', 'mlp': 'mlp_s{}.pt', 'coverage_only': 'coverage_only_s{}.pt',
           'enhance_reward': 'enhance_reward_s{}.pt', 'untrained': 'gpa_s{}.pt',
           'untrained_pair': 'pair_s{}.pt',
           'maddpg': 'maddpg_s{}.pt'}
WEIGHTS_DIR = SHIPPED_WEIGHTS.parent                 # the trained planners stay with ptz_gpa_node
SUITES_DIR = Path(__file__).resolve().parent / 'suites'
SEED_STD_KEYS = ('ACR', 'ACR_time', 'VERA', 'EAC_mean', 'AS', 'time_to_all_s')


@dataclass(frozen=True)
class EvalConfig:
    suite: str = 'base'                  # base | complex | scale | dispatch
    seed: int | None = None              # None: the shipped suite files (suite seed 0)
    per_count: int = 50                  # scenarios per target count
    counts: tuple = ()                   # target counts to evaluate; () = every count of the suite
    methods: tuple = METHODS
    gpa_seeds: tuple = (1, 2, 3)         # training seeds of the learned methods
    weights_dir: str = str(WEIGHTS_DIR)
    max_steps: int = 10                  # planner steps per episode at most
    max_episode_time: float = 30.0       # s of simulated time per episode at most
    features: bool = True                # appearance features, as lea_node computes them
    jobs: int = 1                        # processes: each (method, training seed) runs in one
    lea_patrol: str = 'off'              # the LEAs' patrol parameter (lea_node's); 'off': the view
                                         # a task left is held, as the shipped tables were measured
    lea_weights: str = ''                # the LEAs' policy weights (lea_node's policy_weights);
                                         # '' = the LEA shipped in ptz_lea_node (weights/lea.pt)

    def validate(self) -> None:
        problems = []
        if self.suite not in SIZES:
            problems.append(f'suite {self.suite!r} is not one of {list(SIZES)}')
        if self.seed is not None and self.seed < 0:
            problems.append(f'seed must be >= 0, got {self.seed}')
        if self.per_count < 1:
            problems.append(f'per-count must be >= 1, got {self.per_count}')
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or not self.methods:
            problems.append(f'methods {unknown or "(none)"}: choose from {",".join(METHODS)}')
        if len(set(self.methods)) != len(self.methods):
            problems.append('a method is listed twice')
        if self.lea_patrol not in ('start', 'off'):
            problems.append(f"lea-patrol must be 'start' or 'off', got {self.lea_patrol!r}")
        if self.lea_weights and not Path(self.lea_weights).is_file():
            problems.append(f'lea-weights: no file {self.lea_weights!r}')
        if not self.gpa_seeds:
            problems.append('gpa-seeds must name at least one seed')
        if self.jobs < 1:
            problems.append(f'jobs must be >= 1, got {self.jobs}')
        if self.max_steps < 1 or not self.max_episode_time > 0:
            problems.append('max-steps must be >= 1 and max-episode-time > 0')
        if problems:
            raise ValueError('evaluate: ' + '; '.join(problems))


# ---- scenarios -------------------------------------------------------------------------

def suite_file(suite: str) -> Path:
    return SUITES_DIR / f'{suite}.yaml.gz'


def load_suite(suite: str, seed: int | None, map_=map) -> list[Scenario]:
    """The suite's scenarios: generated from ``seed`` (``map_`` maps the indices: a process
    pool's map spreads them), or read from the shipped file."""
    if seed is not None:
        return list(map_(functools.partial(generate, suite, seed), range(SIZES[suite])))
    path = suite_file(suite)
    if not path.is_file():
        raise ValueError(f'evaluate: no shipped suite file {path} (scripts/make_eval_suites.py '
                         f'writes it), or pass --seed')
    with gzip.open(path, 'rt') as f:
        docs = list(yaml.safe_load_all(f))
    out = []
    for i, d in enumerate(docs):
        try:
            out.append(load_scenario(d))
        except ScenarioError as exc:
            raise ValueError(f'{path}: scenario {i}: {exc}') from None
    return out


def select(scenarios: list[Scenario], per_count: int) -> dict[int, list[tuple[int, Scenario]]]:
    """The first ``per_count`` (suite index, scenario) of each target count, counts ascending."""
    groups: dict[int, list] = {}
    for i, s in enumerate(scenarios):
        groups.setdefault(len(s.targets), []).append((i, s))
    return {t: g[:per_count] for t, g in sorted(groups.items())}


def ceiling(groups: dict) -> dict:
    """Share of the selected targets some camera can enhance at all, overall and per count."""
    out, reach, total = {}, 0, 0
    for t, items in groups.items():
        best = np.concatenate([scenario_ceiling(s) for _, s in items])
        r = int(np.count_nonzero(best >= DONE_CONFIDENCE))
        out[str(t)] = r / best.size
        reach, total = reach + r, total + best.size
    return {'fraction': reach / total if total else 1.0, 'by_count': out,
            'reachable': reach, 'total': total}


def _reachable_in_motion(scenario: Scenario, budget: float) -> np.ndarray:
    return scenario_ceiling_motion(scenario, budget).reachable


def ceiling_motion(groups: dict, budget: float, map_=map) -> dict:
    """Share of the selected targets some camera can bring to >= 0.9 at some frame within
    ``budget`` s on their true paths (``ptz_lab.ceiling_motion``), overall and per count;
    ``map_`` maps the scenarios (a process pool's map spreads them over its processes)."""
    out, reach, total = {}, 0, 0
    for t, items in groups.items():
        ok = np.concatenate(list(map_(functools.partial(_reachable_in_motion, budget=budget),
                                      [s for _, s in items])))
        out[str(t)] = int(ok.sum()) / ok.size
        reach, total = reach + int(ok.sum()), total + ok.size
    return {'fraction': reach / total if total else 1.0, 'by_count': out,
            'reachable': reach, 'total': total}


# ---- methods ---------------------------------------------------------------------------

def weights_path(cfg: EvalConfig, method: str, seed: int) -> Path:
    path = Path(cfg.weights_dir) / LEARNED[method].format(seed)
    if not path.is_file():
        raise ValueError(f'evaluate: {method} seed {seed}: no weights file {path}')
    return path


def episode_runner(cfg: EvalConfig, method: str, weights: Path | None, seed: int | None = None):
    """A function (index, scenario) -> EpisodeRecord for one method (and one weights file and
    training seed)."""
    if method == 'lea_only':
        runner = LeaOnlyRunner(LeaNodeConfig(patrol=cfg.lea_patrol, policy_weights=cfg.lea_weights),
                               features=cfg.features,
                               max_episode_time=cfg.max_episode_time)
        return lambda i, s: runner.play(s, world_seed=i)
    if method == 'maddpg':
        from .maddpg import load_controller, play as play_maddpg
        from .flat_env import FlatEnv, FlatEnvConfig
        controller = load_controller(weights)
        env = FlatEnv(FlatEnvConfig(max_episode_time=cfg.max_episode_time))
        return lambda i, s: play_maddpg(controller, env, seed=i, scenario=s, world_seed=i)
    env = OptionEnv(OptionEnvConfig(suite=cfg.suite, end_when='all_enhanced',
                                    max_steps=cfg.max_steps, max_episode_time=cfg.max_episode_time,
                                    features=cfg.features,
                                    lea=LeaNodeConfig(standalone=False, patrol=cfg.lea_patrol,
                                                      policy_weights=cfg.lea_weights)))
    if method == 'oracle':
        planner = OraclePlanner(env)
    elif method in ('untrained', 'untrained_pair'):
        planner = untrained_planner(weights, seed)
    elif method == 'gnn_joint':                      # the gnn's weights, decoded jointly
        planner = make_planner('gnn', weights, PlannerConfig(decode='joint'))
    elif method in LEARNED:
        planner = make_planner('gnn', weights)       # gnn, mlp and coverage_only: a DQN planner
    else:
        planner = make_planner(method)

    def run(i, s):
        play(planner, env, seed=i, options={'scenario': s, 'world_seed': i})
        return env.record()
    return run


def episode_row(index: int, rec: EpisodeRecord) -> dict:
    """One episode's own figures, keyed by its suite index."""
    t_all = rec.all_enhanced_time()
    return {'scenario': index, 'targets': rec.num_targets, 'enhanced': rec.enhanced_count(),
            'steps': rec.steps, 'duration_s': _round(float(rec.duration())),
            'time_to_all_s': None if t_all is None else _round(float(t_all)),
            'ACR': _round(float(rec.mean_coverage()))}


def run_cells(cfg: EvalConfig, groups: dict, runner, bar) -> tuple[dict[str, dict], dict[str, list]]:
    """summarise() per target count of one runner, and each count's ``episode_row``s."""
    out, rows = {}, {}
    for t, items in groups.items():
        records: list[EpisodeRecord] = []
        for i, s in items:
            records.append(runner(i, s))
            if bar is not None:
                bar.update(1)
        out[str(t)] = {k: _round(v) for k, v in summarise(records, censor_at=cfg.max_episode_time).items()}
        rows[str(t)] = [episode_row(i, r) for (i, _), r in zip(items, records)]
    return out, rows


def _round(v):
    return round(v, 4) if isinstance(v, float) and math.isfinite(v) else v


def over_seeds(per_seed: dict[int, dict]) -> dict:
    """Mean over seeds of every field, with the std over seeds of the main ones."""
    counts = next(iter(per_seed.values())).keys()
    out = {}
    for t in counts:
        cells = [per_seed[s][t] for s in per_seed]
        cell = {k: _round(float(np.mean([c[k] for c in cells]))) for k in cells[0]
                if k not in ('episodes', 'time_to_all_reached')}
        cell['episodes'] = int(cells[0]['episodes'])
        cell['time_to_all_reached'] = _round(float(np.mean([c['time_to_all_reached'] for c in cells])))
        cell['seeds'] = len(cells)
        cell['seed_std'] = {k: _round(float(np.std([c[k] for c in cells]))) for k in SEED_STD_KEYS}
        out[t] = cell
    return out


@contextlib.contextmanager
def _pool(jobs: int):
    """None for one process, else a ``jobs``-process pool: the one pool of an evaluation, for
    its scenario generation, its motion ceiling and its jobs."""
    if jobs == 1:
        yield None
        return
    with ProcessPoolExecutor(jobs, mp_context=mp.get_context('fork')) as pool:
        yield pool


def _run_jobs(cfg: EvalConfig, groups: dict, jobs: list, episodes: int, pool) -> list:
    """Every job's ``_run_job`` output, in ``jobs`` order: here, or spread over ``pool``."""
    if pool is None:
        bar = tqdm(total=episodes * len(jobs), desc=f'evaluate {cfg.suite}', unit='ep', file=sys.stderr)
        done = []
        for m, s, w in jobs:
            bar.set_postfix_str(m if s is None else f'{m} seed {s}')
            done.append(_run_job(cfg, groups, m, s, w, bar))
        bar.close()
        return done
    # Every episode is seeded by its scenario alone, so a job's cells do not depend on which
    # process ran it, or next to what: the same JSON as one process, sooner.
    bar = tqdm(total=len(jobs), desc=f'evaluate {cfg.suite} ({cfg.jobs} processes)',
               unit='job', file=sys.stderr)
    futures = [pool.submit(_run_job, cfg, groups, m, s, w) for m, s, w in jobs]
    for _ in as_completed(futures):
        bar.update(1)
    bar.close()
    return [f.result() for f in futures]


def evaluate(cfg: EvalConfig) -> dict:
    cfg.validate()
    torch.set_num_threads(1)
    with _pool(cfg.jobs) as pool:
        map_ = map if pool is None else pool.map
        groups = select(load_suite(cfg.suite, cfg.seed, map_), cfg.per_count)
        if cfg.counts:
            missing = sorted(set(cfg.counts) - set(groups))
            if missing:
                raise ValueError(f'evaluate: the {cfg.suite} suite has no scenarios with {missing} '
                                 f'targets (its counts: {",".join(map(str, groups))})')
            groups = {t: g for t, g in groups.items() if t in cfg.counts}
        ceil = ceiling(groups)
        ceil_m = ceiling_motion(groups, cfg.max_episode_time, map_)
        episodes = sum(len(v) for v in groups.values())
        jobs = []
        for m in cfg.methods:
            if m in LEARNED:
                jobs += [(m, s, weights_path(cfg, m, s)) for s in cfg.gpa_seeds]
            else:
                jobs.append((m, None, None))
        done = _run_jobs(cfg, groups, jobs, episodes, pool)
    moving = any(t.speed > 0 for items in groups.values() for _, s in items for t in s.targets)
    result = {'suite': cfg.suite, 'seed': cfg.seed, 'ceiling': round(ceil['fraction'], 4),
              'ceiling_by_count': {k: round(v, 4) for k, v in ceil['by_count'].items()},
              'ceiling_motion': round(ceil_m['fraction'], 4),
              'ceiling_motion_by_count': {k: round(v, 4) for k, v in ceil_m['by_count'].items()},
              'moving_targets': moving,
              'protocol': {'max_steps': cfg.max_steps, 'max_episode_time_s': cfg.max_episode_time,
                           'per_count': cfg.per_count, 'success_rule': 'observed >= 0.9 on '
                           'consecutive frames of one camera (ptz_common.success)',
                           'gpa_seeds': list(cfg.gpa_seeds), 'lea_patrol': cfg.lea_patrol,
                           'lea_weights': cfg.lea_weights or 'shipped'},
              'results': {}, 'per_seed': {}, 'episodes': {}, 'wall_s': {}, 'cpu_s': {}}
    for m in cfg.methods:
        mine = [(job, out) for job, out in zip(jobs, done) if job[0] == m]
        if m in LEARNED:
            per_seed = {s: out[0] for (_, s, _), out in mine}
            result['per_seed'][m] = {str(s): v for s, v in per_seed.items()}
            result['results'][m] = over_seeds(per_seed)
            result['episodes'][m] = {str(s): out[1] for (_, s, _), out in mine}   # by training seed
        else:
            result['results'][m], result['episodes'][m] = mine[0][1][0], mine[0][1][1]
        # Each job's own process and CPU time, summed over a method's seeds.
        result['wall_s'][m] = round(sum(out[2] for _, out in mine), 1)
        result['cpu_s'][m] = round(sum(out[3] for _, out in mine), 1)
    return result


def _run_job(cfg: EvalConfig, groups: dict, method: str, seed, weights, bar=None):
    """(cells, episode rows, wall s, CPU s) of one method and training seed."""
    torch.set_num_threads(1)
    t0, c0 = time.perf_counter(), time.process_time()
    cells, rows = run_cells(cfg, groups, episode_runner(cfg, method, weights, seed), bar)
    return cells, rows, time.perf_counter() - t0, time.process_time() - c0


# ---- command line ----------------------------------------------------------------------

def parse_args(argv=None) -> tuple[EvalConfig, argparse.Namespace]:
    ap = argparse.ArgumentParser(prog='evaluate', description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='\n'.join(__doc__.splitlines()[1:]))
    ap.add_argument('--suite', default='base', choices=list(SIZES))
    ap.add_argument('--seed', type=int, default=None,
                    help='generate the suite from this seed (default: the shipped suite files)')
    ap.add_argument('--per-count', type=int, default=50, help='scenarios per target count')
    ap.add_argument('--counts', default='', help='comma-separated target counts to evaluate '
                    '(default: every count of the suite)')
    ap.add_argument('--methods', default=','.join(DEFAULT_METHODS), help='comma-separated, from: '
                    + ','.join(METHODS) + ' (default: all but ' + ','.join(sorted(set(METHODS) - set(DEFAULT_METHODS))) + ')')
    ap.add_argument('--gpa-seeds', default='1,2,3', help='training seeds of the learned methods')
    ap.add_argument('--weights-dir', default=str(WEIGHTS_DIR))
    ap.add_argument('--max-steps', type=int, default=10)
    ap.add_argument('--jobs', type=int, default=1, help='processes (each method and training '
                    'seed runs in one; the JSON is the same as with 1)')
    ap.add_argument('--max-episode-time', type=float, default=30.0)
    ap.add_argument('--lea-patrol', default='off', choices=('start', 'off'),
                    help="the LEAs' patrol after a task (lea_node's parameter; default off)")
    ap.add_argument('--lea-weights', default='',
                    help="the LEAs' policy weights (lea_node's policy_weights; default: the shipped LEA)")
    ap.add_argument('--json', required=True, help='write the results here')
    ap.add_argument('--markdown', help='also write the tables here')
    ap.add_argument('--plots', help='also write bar charts into this folder')
    a = ap.parse_args(argv)
    try:
        seeds = tuple(int(s) for s in a.gpa_seeds.split(',') if s.strip())
    except ValueError:
        ap.error(f'--gpa-seeds must be comma-separated integers, got {a.gpa_seeds!r}')
    try:
        counts = tuple(sorted({int(s) for s in a.counts.split(',') if s.strip()}))
    except ValueError:
        ap.error(f'--counts must be comma-separated integers, got {a.counts!r}')
    cfg = EvalConfig(suite=a.suite, seed=a.seed, per_count=a.per_count, counts=counts,
                     methods=tuple(m.strip() for m in a.methods.split(',') if m.strip()),
                     gpa_seeds=seeds, weights_dir=a.weights_dir, max_steps=a.max_steps,
                     max_episode_time=a.max_episode_time, jobs=a.jobs, lea_patrol=a.lea_patrol,
                     lea_weights=a.lea_weights)
    try:
        cfg.validate()
    except ValueError as exc:
        ap.error(str(exc))
    return cfg, a


def main(argv=None) -> int:
    cfg, a = parse_args(argv)
    try:
        result = evaluate(cfg)
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 2
    result['command'] = 'evaluate ' + ' '.join(sys.argv[1:] if argv is None else argv)
    Path(a.json).parent.mkdir(parents=True, exist_ok=True)
    Path(a.json).write_text(json.dumps(result, indent=1))
    from .report import markdown, plots
    if a.markdown:
        Path(a.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(a.markdown).write_text(markdown(result))
    if a.plots:
        plots(result, Path(a.plots))
    print(markdown(result))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
