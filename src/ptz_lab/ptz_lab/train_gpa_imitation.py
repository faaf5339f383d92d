"""Train the pair-head planner by imitation (issue 22, step 3): DAgger on the oracle's choices
among the planner's own tracks, over a curriculum of suites, with the shipped LEA in the loop.

    train_gpa_imitation --seed 1 --out-dir out/gpa_imitation/s1

Round r rolls out ``episodes_per_round`` episodes on the option-level env (the evaluation's
episode: until every target is enhanced, ``max_steps`` planner steps or ``max_episode_time``).
At every decision the learner (``PairNet``, decoded jointly with a stay choice per camera)
decides from its tracker's graph, and ``track_oracle.TrackOracle`` labels the same graph; the
env executes the oracle's choice with probability beta = ``beta_decay`` ** r (round 0 is the
oracle's own roll-in), else the learner's. Every (graph, label) pair is kept, and after each
round the network is trained on all of them: per free camera, cross-entropy over its feasible
targets and "stay", the label being the oracle's column. The oracle reads simulator truth to
label only; the learner's inputs are its detections, as at run time.

After each round the learner is validated alone on the same scenarios each time (suite seed
50, never trained on), beside the Hungarian baseline on them; the best round's weights are
kept. Writes ``log.json`` (args, per-round figures, wall time), ``curve.png`` and ``pair.pt``.
"""
from __future__ import annotations

import dataclasses
import json
import multiprocessing as mp
import pickle
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from ptz_gpa_node.assignments import locked, make_assignments
from ptz_gpa_node.model import NO_TARGET
from ptz_gpa_node.planner import GpaPlanner, PlannerConfig, make_net, save_planner
from ptz_lea_node.config import LeaNodeConfig
from ptz_sim_node.suites import SIZES, generate

from .baselines import make_planner
from .curves import plot_training_curve
from .option_env import OptionEnv, OptionEnvConfig
from .replay import collate
from . import train_common
from .train_common import parse_dataclass_args, seed_everything
from .track_oracle import TrackOracle

VALIDATION_SUITE_SEED = 50


@dataclass(frozen=True)
class Args:
    seed: int = 1
    """seed of the network init, the scenario draws and the roll-in coin"""
    rounds: int = 6
    """DAgger rounds (collect, then train on everything collected)"""
    episodes_per_round: int = 60
    """episodes rolled out per round"""
    beta_decay: float = 0.5
    """round r executes the oracle's choice with probability beta_decay ** r"""
    suites: str = 'dispatch:0.4,complex:0.3,base:0.15,scale:0.15'
    """curriculum: suite:weight, the share of each round's episodes drawn from that suite"""
    suite_seed: int = 100
    """the training suites' generator seed (evaluation and validation use others)"""
    epochs: int = 8
    """passes over all collected decisions after each round"""
    batch_size: int = 32
    """graphs per gradient step"""
    learning_rate: float = 1e-3
    """Adam learning rate"""
    hidden: int = 64
    """GNN embedding size"""
    pair_hidden: int = 128
    """width of the pair and stay MLPs"""
    prior: bool = False
    """score pairs as a residual on the Hungarian cost (pair_net's prior): untrained, the
    network decides as the Hungarian baseline; training learns where to differ"""
    max_steps: int = 100
    """planner steps per episode at most (the evaluation's for dispatch and scale)"""
    max_episode_time: float = 30.0
    """s of simulated time per episode at most (the evaluation's budget)"""
    val_episodes: int = 8
    """validation episodes per suite of the curriculum (suite seed 50, the same each round)"""
    lea_weights: str = ''
    """the LEAs' policy weights (lea_node's policy_weights; '' = the shipped LEA)"""
    jobs: int = 2
    """processes rolling out episodes"""
    threads: int = 2
    """torch threads for the gradient steps"""
    out_dir: str = 'out/gpa_imitation'
    """where log.json, curve.png and pair.pt go"""


def parse_suites(text: str) -> dict[str, float]:
    out = {}
    for part in text.split(','):
        name, _, weight = part.strip().partition(':')
        if name not in SIZES:
            raise ValueError(f'suite {name!r} is not one of {list(SIZES)}')
        try:
            w = float(weight or 1.0)
        except ValueError:
            raise ValueError(f'suite weight {weight!r} of {name} is not a number') from None
        if not w > 0:
            raise ValueError(f'suite weight of {name} must be > 0')
        out[name] = w
    return out


def check(a: Args) -> list[str]:
    problems = []
    try:
        parse_suites(a.suites)
    except ValueError as exc:
        problems.append(f'suites: {exc}')
    if min(a.rounds, a.episodes_per_round, a.epochs, a.batch_size, a.jobs, a.threads,
           a.max_steps) < 1:
        problems.append('rounds, episodes_per_round, epochs, batch_size, jobs, threads and '
                        'max_steps must be >= 1')
    if not (0 <= a.beta_decay <= 1 and a.learning_rate > 0 and a.max_episode_time > 0):
        problems.append('beta_decay in [0, 1], learning_rate and max_episode_time > 0')
    if a.val_episodes < 0:
        problems.append('val_episodes must be >= 0')
    if a.lea_weights and not Path(a.lea_weights).is_file():
        problems.append(f'lea_weights: no file {a.lea_weights!r}')
    return problems


# ---- roll-outs (in worker processes) ---------------------------------------------------

@lru_cache(maxsize=None)
def _env(args_json: str) -> OptionEnv:
    a = json.loads(args_json)
    return OptionEnv(OptionEnvConfig(end_when='all_enhanced', max_steps=a['max_steps'],
                                     max_episode_time=a['max_episode_time'],
                                     lea=LeaNodeConfig(standalone=False, patrol='off',
                                                       policy_weights=a['lea_weights'])))


def learner(a: dict) -> GpaPlanner:
    """A fresh learner for the Args ``a`` (as a dict: the roll-out processes get them as JSON)."""
    cfg = PlannerConfig(hidden=a['hidden'])
    return GpaPlanner(make_net('pair', cfg, {'pair_hidden': a['pair_hidden'], 'prior': a['prior']}), cfg)


def rollout(args_json: str, state: dict | None, job: tuple) -> dict:
    """One episode: ``job`` = (suite, scenario, world seed, beta, coin seed); ``state``
    the learner's weights (None: hungarian, for the validation reference). Returns the labelled
    decisions (when beta is not None) and the episode's figures."""
    suite, scenario, world_seed, beta, coin = job
    a = json.loads(args_json)
    state = pickle.loads(state) if state is not None else None
    torch.set_num_threads(1)
    env = _env(args_json)
    if state is None:
        planner = make_planner('hungarian')
    else:
        planner = learner(a)
        planner.net.load_state_dict(state)
        planner.net.eval()
    oracle = TrackOracle(env) if beta is not None else None
    rng = np.random.default_rng(coin)
    obs, _ = env.reset(seed=world_seed, options={'scenario': scenario, 'world_seed': world_seed})
    planner.reset()
    if oracle is not None:
        oracle.reset()
    samples, done, step = [], False, 0
    while not done:
        step += 1
        graph = planner.observe(obs)
        d = planner.decide(graph, step)
        assignments = d.assignments
        if oracle is not None:
            inp, targets = planner._inp, planner._targets
            label = oracle.choose(inp, targets, graph.mask_matrix().numpy())
            free = ~np.array(locked(inp), dtype=bool)
            if free.any() and len(targets):
                samples.append((graph, torch.from_numpy(label), torch.from_numpy(free)))
            if rng.random() < beta:
                ids = {cam.camera_id: (targets[int(k)].id if k != NO_TARGET else NO_TARGET)
                       for cam, k in zip(inp.cameras, label.tolist())}
                assignments = make_assignments(inp, targets, ids, step)
        obs, _, terminated, truncated, info = env.step(assignments)
        done = terminated or truncated
    rec = env.record()
    # Plain pickle: multiprocessing's pickler would send every tensor as a shared-memory file
    # descriptor, and thousands of them exhaust the descriptors ("received 0 items of ancdata").
    return {'samples': pickle.dumps(samples), 'suite': suite, 'targets': rec.num_targets,
            'enhanced': rec.enhanced_count(), 'steps': step}


# ---- learning ----------------------------------------------------------------------------

def imitation_loss(net, samples: list) -> torch.Tensor:
    """Mean cross-entropy, over the free cameras of ``samples`` [(graph, label, free)], of the
    oracle's column among each camera's feasible targets and its stay score."""
    g = collate([s[0] for s in samples])
    label = torch.cat([s[1] for s in samples])
    free = torch.cat([s[2] for s in samples])
    q, stay = net.values(g)
    ncam, width = g.cam_ntgt.numel(), int(g.cam_ntgt.max()) if g.cam_ntgt.numel() else 0
    logits = q.new_full((ncam, width + 1), float('-inf'))
    col = torch.arange(g.pair_cam.numel()) - (torch.cumsum(g.cam_ntgt, 0) - g.cam_ntgt)[g.pair_cam]
    logits[g.pair_cam, col] = q
    logits[:, width] = stay
    target = torch.where(label == NO_TARGET, torch.full_like(label, width), label)
    return F.cross_entropy(logits[free], target[free])


def fit(net, optimizer, data: list, args: Args, rng: np.random.Generator) -> float:
    net.train()
    losses = []
    for _ in range(args.epochs):
        order = rng.permutation(len(data))
        for k in range(0, len(order), args.batch_size):
            loss = imitation_loss(net, [data[i] for i in order[k:k + args.batch_size]])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            losses.append(float(loss.detach()))
    net.eval()
    return float(np.mean(losses[-max(1, len(losses) // args.epochs):]))


def _vera(results: list, suites) -> dict:
    out = {}
    for s in suites:
        rs = [r for r in results if r['suite'] == s]
        if rs:
            out[s] = round(100.0 * sum(r['enhanced'] for r in rs) / max(1, sum(r['targets'] for r in rs)), 2)
    return out


def generate_missing(pool, scenes: dict, keys) -> None:
    """Into ``scenes``, the (suite, seed, index) of ``keys`` not made yet, generated in ``pool``
    (dispatch scenes take seconds each)."""
    todo = sorted(set(keys) - set(scenes))
    for key, scene in zip(todo, pool.map(generate, *zip(*todo)) if todo else ()):
        scenes[key] = scene


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mix = parse_suites(args.suites)
    names, weights = list(mix), np.array(list(mix.values()))
    weights = weights / weights.sum()
    args_json = json.dumps(dataclasses.asdict(args), sort_keys=True)
    planner = learner(dataclasses.asdict(args))
    net = planner.net
    optimizer = torch.optim.Adam(net.parameters(), lr=args.learning_rate)
    pool = ProcessPoolExecutor(args.jobs, mp_context=mp.get_context('fork'))
    t0 = time.perf_counter()
    scenes: dict[tuple, object] = {}

    def run(state, jobs):
        blob = pickle.dumps(state) if state is not None else None
        return list(pool.map(rollout, [args_json] * len(jobs), [blob] * len(jobs), jobs))

    val_keys = [(s, VALIDATION_SUITE_SEED, i) for s in names for i in range(min(args.val_episodes, SIZES[s]))]
    generate_missing(pool, scenes, val_keys)
    val_jobs = [(k[0], scenes[k], 1000 + k[2], None, 0) for k in val_keys]

    reference = _vera(run(None, val_jobs), names) if val_jobs else {}
    print(f'hungarian on the validation scenes: {reference}', file=sys.stderr, flush=True)
    data, rounds, best = [], [], (-1.0, None)
    for r in range(args.rounds):
        beta = args.beta_decay ** r
        draws = rng.choice(len(names), size=args.episodes_per_round, p=weights)
        keys = [(names[k], args.suite_seed, int(rng.integers(SIZES[names[k]]))) for k in draws]
        generate_missing(pool, scenes, keys)
        jobs = [(k[0], scenes[k], int(rng.integers(2 ** 31)), beta, int(rng.integers(2 ** 31)))
                for k in keys]
        state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        results = run(state, jobs)
        for res in results:
            data.extend(pickle.loads(res.pop('samples')))
        loss = fit(net, optimizer, data, args, rng)
        state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        val = _vera(run(state, val_jobs), names) if val_jobs else {}
        score = float(np.mean(list(val.values()))) if val else float(r)
        rounds.append({'round': r, 'beta': round(beta, 4), 'decisions': len(data),
                       'rollout_vera': _vera(results, names), 'loss': round(loss, 4),
                       'validation_vera': val, 'validation_mean': round(score, 2),
                       'wall_s': round(time.perf_counter() - t0, 1)})
        print(json.dumps(rounds[-1]), file=sys.stderr, flush=True)
        if score > best[0]:
            best = (score, state)
            save_planner(out / 'pair.pt', planner, meta={'args': dataclasses.asdict(args),
                                                         'round': r, 'command': command_line(args)})
    pool.shutdown()
    log = {'args': dataclasses.asdict(args), 'command': command_line(args),
           'wall_s': round(time.perf_counter() - t0, 1), 'hungarian_validation_vera': reference,
           'best_round': int(np.argmax([x['validation_mean'] for x in rounds])),
           'rounds': rounds}
    (out / 'log.json').write_text(json.dumps(log, indent=1))
    plot_curve(log, out / 'curve.png')
    return log


def command_line(args: Args) -> str:
    return train_common.command_line(args, 'train_gpa_imitation')


def plot_curve(log: dict, path: Path) -> None:
    rows = [{'episode': x['round'], 'loss': x['loss'], 'vera': x['validation_mean']}
            for x in log['rounds']]
    plot_training_curve({'episodes': rows, 'validation': []}, path,
                        (('loss', 'imitation loss (cross-entropy)', 'loss'),
                         ('vera', 'validation VERA, mean over suites (%)', 'vera')),
                        f'pair planner, DAgger, seed {log["args"]["seed"]}, {log["wall_s"]:.0f} s wall (x: DAgger round)', window=1)


def main(argv=None) -> int:
    args = parse_dataclass_args(Args, argv, 'train_gpa_imitation', __doc__.splitlines()[0], check)
    log = train(args)
    print(json.dumps({'out_dir': str(Path(args.out_dir).resolve()), 'wall_s': log['wall_s'],
                      'best_round': log['best_round'],
                      'hungarian_validation_vera': log['hungarian_validation_vera'],
                      'validation_vera': log['rounds'][log['best_round']]['validation_vera']},
                     indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
