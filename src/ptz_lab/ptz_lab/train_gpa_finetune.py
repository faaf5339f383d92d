"""Fine-tune the pair-head planner on the measured objective (issue 22, step 3's RL): policy
improvement by search, with the shipped LEA in the loop and shared noise.

    train_gpa_finetune --seed 1 --init residual_s1.pt --out-dir out/gpa_finetune/s1

Each iteration draws ``scenes_per_iter`` training scenes (suite seed 100) and plays each one
``samples`` + 1 times on the same World noise stream (``world_seed``): once greedily, as the
planner runs, and ``samples`` times with exploration - Gumbel noise of scale ``noise`` on every
pair and stay score before the joint decoding (perturb-and-MAP: every sampled decision is still
one joint assignment). An episode scores what the evaluation measures:

    score = targets the success rule confirmed - time_weight * (time of the last one, or the
            episode's end when some are left) / max_episode_time

Where an explored episode scores more than the greedy one by ``min_gain``, its decisions become
labels (per free camera, cross-entropy over its feasible targets and "stay", as imitation's
loss); elsewhere the greedy episode's own decisions do (``anchor``). After each iteration the
network is trained on every label so far. The noise is
shared, so the episodes of a scene differ only where the decisions differ: a win is a better
decision sequence, not a luckier detector.

Why not the paper's DQN (eq. 11-14) here: the episode score is what the tables report, a semi-MDP
step's value would have to be learned from about ten steps per episode with variable durations,
and a Q function trained from scratch forgets the prior the network starts from. This is the
cross-entropy method / expert iteration on the planner's own decisions; its labels come from
rewards (simulator truth, as rewards may), its inputs stay the tracker's detections.

``init``: a pair weights file (a bare name: the package's shipped file, as gpa_node's
``weights``) or '' for a freshly initialised residual network, which decides exactly as the
Hungarian baseline (pair_net's prior): the "RL only" ablation. After each iteration the network is
validated on the same scenes each time (suite seed 50, never trained on), and the best
iteration's weights are kept; iteration -1 is the initial network, so fine-tuning that does not
help leaves it as it was. Writes ``log.json``, ``curve.png`` and ``pair.pt``.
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
from pathlib import Path

import numpy as np
import torch

from ptz_gpa_node.assignments import locked, make_assignments
from ptz_gpa_node.decoding import joint_choice_with_stay
from ptz_gpa_node.model import NO_TARGET, q_matrices
from ptz_gpa_node.planner import SHIPPED_WEIGHTS, load_planner, save_planner
from ptz_sim_node.suites import SIZES

from .baselines import make_planner
from .curves import plot_training_curve
from . import train_common
from .train_common import parse_dataclass_args, seed_everything
from .train_gpa_imitation import _env, _vera as suite_vera, fit, generate_missing, learner, parse_suites

VALIDATION_SUITE_SEED = 50


@dataclass(frozen=True)
class Args:
    seed: int = 1
    """seed of a fresh network's init, the scenario draws and the exploration noise"""
    init: str = 'residual_s1.pt'
    """the pair weights to start from (a bare name: gpa_node's shipped weights), or '' for
    a fresh residual network (untrained, it decides as Hungarian)"""
    iterations: int = 10
    """rounds of (play, select, train)"""
    scenes_per_iter: int = 32
    """training scenes per iteration"""
    samples: int = 4
    """explored episodes per scene, beside the greedy one"""
    noise: float = 2.0
    """scale of the Gumbel noise on the scores (score units: prior_temperature s of Hungarian
    cost per unit for a residual network)"""
    time_weight: float = 0.5
    """targets' worth of finishing at once rather than at max_episode_time"""
    min_gain: float = 0.05
    """an explored episode must beat the greedy one by this much to become labels"""
    anchor: bool = True
    """a scene where exploring did not win gives its greedy episode's decisions as labels: they
    hold the network to what it already does well (without them, measured on seed 1 from
    residual_s1.pt, dispatch validation fell from 94.6 to 79.7 % in two iterations)"""
    suites: str = 'complex:0.7,dispatch:0.3'
    """curriculum: suite:weight, the share of each iteration's scenes drawn from that suite"""
    suite_seed: int = 100
    """the training suites' generator seed (evaluation and validation use others)"""
    epochs: int = 4
    """passes over all labels after each iteration"""
    batch_size: int = 32
    """graphs per gradient step"""
    learning_rate: float = 3e-4
    """Adam learning rate"""
    hidden: int = 64
    """GNN embedding size (a fresh network only; a loaded one keeps its own)"""
    pair_hidden: int = 128
    """width of the pair and stay MLPs (a fresh network only)"""
    max_steps: int = 100
    """planner steps per episode at most (the evaluation's for dispatch and scale)"""
    max_episode_time: float = 30.0
    """s of simulated time per episode at most (the evaluation's budget)"""
    val_suites: str = 'complex:34-99,dispatch:0-11'
    """validation scenes, suite:first-last (suite seed 50), the same every iteration; complex
    34-99 are its 3- and 4-target scenes"""
    lea_weights: str = ''
    """the LEAs' policy weights (lea_node's policy_weights; '' = the shipped LEA)"""
    jobs: int = 2
    """processes playing episodes"""
    threads: int = 2
    """torch threads for the gradient steps"""
    out_dir: str = 'out/gpa_finetune'
    """where log.json, curve.png and pair.pt go"""


def parse_ranges(text: str) -> list[tuple[str, int]]:
    """'complex:34-99,dispatch:0-11' -> [(suite, index), ...]."""
    out = []
    for part in (p.strip() for p in text.split(',') if p.strip()):
        name, _, span = part.partition(':')
        lo, _, hi = span.partition('-')
        if name not in SIZES or not lo.isdigit() or not (hi or lo).isdigit():
            raise ValueError(f'{part!r}: expected <suite>:<first>-<last>, suite one of {list(SIZES)}')
        lo, hi = int(lo), int(hi or lo)
        if not 0 <= lo <= hi < SIZES[name]:
            raise ValueError(f'{part!r}: indices must lie in 0..{SIZES[name] - 1}, first <= last')
        out += [(name, i) for i in range(lo, hi + 1)]
    return out


def init_path(init: str) -> Path | None:
    """gpa_node's rule: a bare file name is one of the package's weights (./name for a file here)."""
    if not init:
        return None
    p = Path(init).expanduser()
    return SHIPPED_WEIGHTS.parent / p if p.name == init else p


def check(a: Args) -> list[str]:
    problems = []
    for field, fn in (('suites', parse_suites), ('val_suites', parse_ranges)):
        try:
            fn(getattr(a, field))
        except ValueError as exc:
            problems.append(f'{field}: {exc}')
    if min(a.iterations, a.scenes_per_iter, a.samples, a.epochs, a.batch_size, a.jobs,
           a.threads, a.max_steps) < 1:
        problems.append('iterations, scenes_per_iter, samples, epochs, batch_size, jobs, threads '
                        'and max_steps must be >= 1')
    if not (a.noise > 0 and a.learning_rate > 0 and a.max_episode_time > 0
            and a.time_weight >= 0 and a.min_gain >= 0):
        problems.append('noise, learning_rate and max_episode_time must be > 0, time_weight and '
                        'min_gain >= 0')
    path = init_path(a.init)
    if path is not None and not path.is_file():
        problems.append(f'init: no weights file {str(path)!r}')
    if a.lea_weights and not Path(a.lea_weights).is_file():
        problems.append(f'lea_weights: no file {a.lea_weights!r}')
    return problems


def start_network(a: Args):
    """The planner to fine-tune: ``init``'s weights, or a fresh residual network."""
    path = init_path(a.init)
    if path is None:
        return learner({**dataclasses.asdict(a), 'prior': True})
    planner = load_planner(path)
    if type(planner.net).__name__ != 'PairNet':
        raise ValueError(f'init: {path} is not a pair-head planner')
    return planner


# ---- episodes (in worker processes) ------------------------------------------------------

def explored_choice(planner, graph, noise: float, rng: np.random.Generator) -> np.ndarray:
    """[C] a joint choice from the pair and stay scores with Gumbel noise added."""
    inp = planner._inp
    mask = graph.mask_matrix().numpy()
    free = ~np.array(locked(inp), dtype=bool)
    with torch.no_grad():
        q, stay = planner.net.values(graph)
    q = q_matrices(q, graph)[0].numpy().astype(np.float64)
    stay = stay.numpy().astype(np.float64)
    q = q + rng.gumbel(scale=noise, size=q.shape)
    stay = stay + rng.gumbel(scale=noise, size=stay.shape)
    choice = joint_choice_with_stay(q, stay, mask, free)
    choice[~free] = NO_TARGET
    return choice


def episode(args_json: str, blob: bytes | None, job: tuple) -> dict:
    """One episode: ``job`` = (suite, scenario, world seed, noise seed or None for greedy);
    ``blob`` the pickled planner (None: Hungarian, the validation reference). Returns its
    labelled decisions and figures."""
    suite, scenario, world_seed, noise_seed = job
    a = json.loads(args_json)
    torch.set_num_threads(1)
    env = _env(args_json)
    planner = pickle.loads(blob) if blob is not None else make_planner('hungarian')
    rng = np.random.default_rng(noise_seed) if noise_seed is not None else None
    obs, _ = env.reset(seed=world_seed, options={'scenario': scenario, 'world_seed': world_seed})
    planner.reset()
    samples, done, step = [], False, 0
    while not done:
        step += 1
        graph = planner.observe(obs)
        inp, targets = planner._inp, planner._targets
        if rng is None:
            d = planner.decide(graph, step)
            assignments, choice = d.assignments, d.choice.numpy()
        else:
            choice = explored_choice(planner, graph, a['noise'], rng)
            ids = {cam.camera_id: (targets[int(k)].id if k != NO_TARGET else NO_TARGET)
                   for cam, k in zip(inp.cameras, choice.tolist())}
            assignments = make_assignments(inp, targets, ids, step)
        free = ~np.array(locked(inp), dtype=bool)
        if blob is not None and free.any() and len(targets):
            samples.append((graph, torch.from_numpy(np.asarray(choice, dtype=np.int64)),
                            torch.from_numpy(free)))
        obs, _, terminated, truncated, _ = env.step(assignments)
        done = terminated or truncated
    rec = env.record()
    t_all = rec.all_enhanced_time()
    end = float(t_all) if t_all is not None else float(rec.duration())
    score = rec.enhanced_count() - a['time_weight'] * min(end, a['max_episode_time']) / a['max_episode_time']
    return {'samples': pickle.dumps(samples), 'suite': suite, 'targets': rec.num_targets,
            'enhanced': rec.enhanced_count(), 'score': float(score)}


# ---- training ----------------------------------------------------------------------------

def _vera(results: list) -> dict:
    """VERA % per suite of ``results``, for every suite among them."""
    return suite_vera(results, sorted({r['suite'] for r in results}))


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mix = parse_suites(args.suites)
    names, weights = list(mix), np.array(list(mix.values()))
    weights = weights / weights.sum()
    args_json = json.dumps(dataclasses.asdict(args), sort_keys=True)
    planner = start_network(args)
    net = planner.net
    optimizer = torch.optim.Adam(net.parameters(), lr=args.learning_rate)
    pool = ProcessPoolExecutor(args.jobs, mp_context=mp.get_context('fork'))
    t0 = time.perf_counter()
    scenes: dict[tuple, object] = {}

    def run(jobs, with_net=True):
        net.eval()
        blob = pickle.dumps(planner) if with_net else None
        return list(pool.map(episode, [args_json] * len(jobs), [blob] * len(jobs), jobs))

    val_keys = [(s, VALIDATION_SUITE_SEED, i) for s, i in parse_ranges(args.val_suites)]
    generate_missing(pool, scenes, val_keys)
    val_jobs = [(k[0], scenes[k], 1000 + k[2], None) for k in val_keys]

    def validate() -> tuple[dict, float]:
        v = _vera(run(val_jobs))
        return v, float(np.mean(list(v.values())))

    reference = _vera(run(val_jobs, with_net=False))
    print(f'hungarian on the validation scenes: {reference}', file=sys.stderr, flush=True)
    val, score = validate()
    log_rows = [{'iteration': -1, 'labels': 0, 'improved': 0, 'validation_vera': val,
                 'validation_mean': round(score, 2), 'wall_s': round(time.perf_counter() - t0, 1)}]
    print(json.dumps(log_rows[-1]), file=sys.stderr, flush=True)
    best = score
    save_planner(out / 'pair.pt', planner, meta={'args': dataclasses.asdict(args), 'iteration': -1,
                                                 'command': command_line(args)})
    data = []
    for it in range(args.iterations):
        draws = rng.choice(len(names), size=args.scenes_per_iter, p=weights)
        keys = [(names[k], args.suite_seed, int(rng.integers(SIZES[names[k]]))) for k in draws]
        generate_missing(pool, scenes, keys)
        world = [int(rng.integers(2 ** 31)) for _ in keys]
        jobs = [(k[0], scenes[k], w, None if s == 0 else int(rng.integers(2 ** 31)))
                for k, w in zip(keys, world) for s in range(args.samples + 1)]
        results = run(jobs)
        improved, gains = 0, []
        for n in range(len(keys)):
            group = results[n * (args.samples + 1):(n + 1) * (args.samples + 1)]
            top = max(range(1, len(group)), key=lambda k: group[k]['score'])
            gains.append(group[top]['score'] - group[0]['score'])
            if gains[-1] > args.min_gain:
                data.extend(pickle.loads(group[top]['samples']))
                improved += 1
            elif args.anchor:
                data.extend(pickle.loads(group[0]['samples']))
        loss = fit(net, optimizer, data, args, rng) if data else float('nan')
        val, score = validate()
        log_rows.append({'iteration': it, 'labels': len(data), 'improved': improved,
                         'mean_gain': round(float(np.mean(gains)), 3),
                         'greedy_vera': _vera(results[::args.samples + 1]), 'loss': round(loss, 4),
                         'validation_vera': val, 'validation_mean': round(score, 2),
                         'wall_s': round(time.perf_counter() - t0, 1)})
        print(json.dumps(log_rows[-1]), file=sys.stderr, flush=True)
        if score > best:
            best = score
            save_planner(out / 'pair.pt', planner, meta={'args': dataclasses.asdict(args),
                                                         'iteration': it, 'command': command_line(args)})
    pool.shutdown()
    log = {'args': dataclasses.asdict(args), 'command': command_line(args),
           'wall_s': round(time.perf_counter() - t0, 1), 'hungarian_validation_vera': reference,
           'best_iteration': log_rows[int(np.argmax([r['validation_mean'] for r in log_rows]))]['iteration'],
           'iterations': log_rows}
    (out / 'log.json').write_text(json.dumps(log, indent=1))
    plot_curve(log, out / 'curve.png')
    return log


def command_line(args: Args) -> str:
    return train_common.command_line(args, 'train_gpa_finetune')


def plot_curve(log: dict, path: Path) -> None:
    rows = [{'episode': r['iteration'], 'improved': r['improved'], 'vera': r['validation_mean']}
            for r in log['iterations']]
    plot_training_curve({'episodes': rows, 'validation': []}, path,
                        (('improved', 'training scenes where exploring won', 'improved'),
                         ('vera', 'validation VERA, mean over suites (%)', 'vera')),
                        f'pair planner, search fine-tuning, seed {log["args"]["seed"]}, '
                        f'{log["wall_s"]:.0f} s wall (x: iteration; -1 = start)', window=1)


def main(argv=None) -> int:
    args = parse_dataclass_args(Args, argv, 'train_gpa_finetune', __doc__.splitlines()[0], check)
    log = train(args)
    best = next(r for r in log['iterations'] if r['iteration'] == log['best_iteration'])
    print(json.dumps({'out_dir': str(Path(args.out_dir).resolve()), 'wall_s': log['wall_s'],
                      'best_iteration': log['best_iteration'],
                      'hungarian_validation_vera': log['hungarian_validation_vera'],
                      'validation_vera': best['validation_vera']}, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
