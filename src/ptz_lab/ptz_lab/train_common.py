"""What the two LEA trainers (``train_lea``: DQN over the duration grid, ``train_lea_pdqn``:
P-DQN with a continuous duration) share, so that they differ only in their learning loop: the
command line from a dataclass, the training scenarios (base + complex mixed, suite seeds ``TRAINING_SEEDS``),
the replay buffer, the greedy validation through the full runtime, and the log and curve.
"""
from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import torch

from ptz_lea_node.action import ActionSpace
from ptz_lea_node.policy import Policy

from .eval_lea import run_episode, summarise
from .lea_cases import SUITES, TRAINING_SEEDS, VALIDATION_SEED, CaseConfig, check_training_seeds, \
    make_cases, single_camera


# ---- command line ----------------------------------------------------------------------------

def field_docs(cls) -> dict[str, str]:
    """The docstring under each dataclass field (CleanRL / tyro convention), for --help."""
    docs, prev = {}, None
    for node in ast.parse(inspect.getsource(cls)).body[0].body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            prev = node.target.id
        elif (prev and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
              and isinstance(node.value.value, str)):
            docs[prev] = ' '.join(node.value.value.split())
            prev = None
        else:
            prev = None
    return docs


def _boolean(text: str) -> bool:
    """A flag's true/false word (argparse turns the ValueError into a usage error naming it)."""
    words = {'1': True, 'true': True, 'yes': True, '0': False, 'false': False, 'no': False}
    if text.lower() not in words:
        raise ValueError(text)
    return words[text.lower()]


_boolean.__name__ = 'true/false'


def parse_dataclass_args(cls, argv, prog: str, description: str, check) -> object:
    """One flag per field (``--total-timesteps``), typed by the field, help from its docstring;
    ``check(args) -> [problem, ...]`` refuses bad combinations with argparse's exit code 2."""
    ap = argparse.ArgumentParser(prog=prog, description=description)
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        flag = '--' + f.name.replace('_', '-')
        kind = f.type if isinstance(f.type, str) else f.type.__name__
        helptext = f'{docs.get(f.name, "")} (default {f.default})'
        if kind == 'bool':
            ap.add_argument(flag, type=_boolean, default=f.default, help=helptext)
        else:
            ap.add_argument(flag, type={'int': int, 'float': float, 'str': str}[kind],
                            default=f.default, help=helptext)
    args = cls(**vars(ap.parse_args(argv)))
    problems = check(args)
    if problems:
        ap.error('; '.join(problems))
    return args


def command_line(args, prog: str) -> str:
    """The command that reproduces a run: ``prog`` and every flag that differs from its
    dataclass's default (the seed always)."""
    defaults = type(args)()
    flags = [f'--{k.replace("_", "-")} {v}' for k, v in dataclasses.asdict(args).items()
             if v != getattr(defaults, k) or k == 'seed']
    return f'{prog} ' + ' '.join(flags)


def common_problems(args) -> list[str]:
    """Checks both trainers' shared fields."""
    problems = []
    if args.total_timesteps < args.num_envs:
        problems.append('--total-timesteps must be >= --num-envs')
    if args.num_envs < 1 or args.batch_size < 1 or args.buffer_size < args.batch_size:
        problems.append('need num_envs >= 1 and buffer_size >= batch_size >= 1')
    if not 0 < args.gamma < 1:
        problems.append('--gamma must be in (0, 1)')
    try:
        check_training_seeds(parse_seeds(args.suite_seeds))
    except ValueError as exc:
        problems.append(f'--suite-seeds: {exc}')
    try:
        parse_suites(args.suites)
    except ValueError as exc:
        problems.append(f'--suites: {exc}')
    if args.eval_cases < 1 or args.eval_every < 1:
        problems.append('--eval-cases and --eval-every must be >= 1')
    return problems


def parse_seeds(text: str) -> list[int]:
    try:
        return [int(s) for s in text.split(',') if s.strip()]
    except ValueError:
        raise ValueError(f'not a comma list of integers: {text!r}') from None


def parse_suites(text: str) -> list[str]:
    suites = [s.strip() for s in text.split(',') if s.strip()]
    if not suites or any(s not in SUITES for s in suites):
        raise ValueError(f'{text!r} must be a comma list of {SUITES}')
    return suites


# ---- data ------------------------------------------------------------------------------------

def training_scenarios(suites: list[str], seeds: list[int]):
    """Every single-camera view of every scenario of ``suites`` x ``seeds`` (training seeds only:
    evaluation and validation never see them). Mixed suites share one list, each view drawn
    equally often, so a suite's share is its share of views (base 450, complex 300 per seed)."""
    from ptz_sim_node.suites import SIZES, generate
    check_training_seeds(seeds)
    out = []
    for suite in suites:
        for s in seeds:
            for i in range(SIZES[suite]):
                full = generate(suite, s, i)
                out += [single_camera(full, c) for c in range(len(full.cameras))]
    return out


def validation_cases(count: int, suites: list[str]):
    """``count`` in-view cases of seed VALIDATION_SEED, split evenly over ``suites``."""
    out = []
    for k, suite in enumerate(suites):
        n = count // len(suites) + (1 if k < count % len(suites) else 0)
        if n:
            out += make_cases('in_view', n, VALIDATION_SEED, CaseConfig(suite=suite))
    return out


def validate(policy: Policy, space: ActionSpace, cases) -> dict:
    """The greedy policy through the full LeaRuntime and LocalExecutor, on the cases."""
    s = summarise([run_episode(c, policy, space) for c in cases])
    return {k: s[k] for k in ('success_rate', 'success_rate_noise_free', 'mean_time_to_success_s',
                              'mean_steps', 'mean_steps_successful', 'mean_confidence_gain',
                              'wrong_target')}


def validation_key(v: dict) -> tuple:
    """Best checkpoint: highest success, then shortest time to success."""
    t = v['mean_time_to_success_s']
    return (v['success_rate'], -(t if t is not None else float('inf')))


class ReplayBuffer:
    """Transitions of all envs; ``param_dim`` > 0 also stores the continuous action parameters
    (P-DQN: every type's duration parameter, as fed to the Q-network)."""

    def __init__(self, size: int, obs_dim: int, rng: np.random.Generator, param_dim: int = 0):
        self.obs = np.zeros((size, obs_dim), np.float32)
        self.next_obs = np.zeros((size, obs_dim), np.float32)
        self.actions = np.zeros(size, np.int64)
        self.params = np.zeros((size, param_dim), np.float32)
        self.rewards = np.zeros(size, np.float32)
        self.dones = np.zeros(size, np.float32)
        self.size, self.pos, self.full, self.rng = size, 0, False, rng

    def add(self, obs, next_obs, actions, rewards, dones, params=None) -> None:
        for i in range(len(actions)):
            p = self.pos
            self.obs[p], self.next_obs[p] = obs[i], next_obs[i]
            self.actions[p], self.rewards[p], self.dones[p] = actions[i], rewards[i], dones[i]
            if params is not None:
                self.params[p] = params[i]
            self.pos = (p + 1) % self.size
            self.full = self.full or self.pos == 0

    def __len__(self) -> int:
        return self.size if self.full else self.pos

    def sample(self, n: int):
        idx = self.rng.integers(0, len(self), n)
        t = torch.as_tensor
        return (t(self.obs[idx]), t(self.actions[idx]), t(self.rewards[idx]),
                t(self.next_obs[idx]), t(self.dones[idx]), t(self.params[idx]))


def linear_schedule(start: float, end: float, duration: int, t: int) -> float:
    slope = (end - start) / max(duration, 1)
    return max(slope * t + start, end) if end <= start else min(slope * t + start, end)


def seed_everything(seed: int, threads: int) -> np.random.Generator:
    import random
    torch.set_num_threads(threads)
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    return np.random.default_rng(seed)


# ---- log -------------------------------------------------------------------------------------

class EpisodeLog:
    """Per-episode return, length and success of the (exploring) training episodes."""

    def __init__(self, num_envs: int):
        self.ret = np.zeros(num_envs)
        self.len = np.zeros(num_envs, dtype=int)
        self.rows = {'step': [], 'return': [], 'length': [], 'success': []}

    def add(self, step: int, rewards, done, infos) -> None:
        self.ret += rewards
        self.len += 1
        for i in np.flatnonzero(done):
            self.rows['step'].append(int(step + i))
            self.rows['return'].append(round(float(self.ret[i]), 4))
            self.rows['length'].append(int(self.len[i]))
            self.rows['success'].append(bool(infos['final_info']['success'][i]))
            self.ret[i], self.len[i] = 0.0, 0

    def recent_success(self, n: int = 200) -> float:
        s = self.rows['success'][-n:]
        return float(np.mean(s)) if s else 0.0


def bin_episodes(ep: dict, width: int) -> dict:
    """Training episodes summarised per ``width`` decisions: count, mean return, success rate,
    mean length (the raw per-episode lists would make the log megabytes long)."""
    steps = np.asarray(ep['step'], dtype=np.int64)
    out = {'bin_width': width, 'step': [], 'episodes': [], 'mean_return': [], 'success_rate': [],
           'mean_length': []}
    if steps.size == 0:
        return out
    ret, suc, length = (np.asarray(ep[k], dtype=np.float64) for k in ('return', 'success', 'length'))
    for b in range(int(steps.max()) // width + 1):
        m = (steps >= b * width) & (steps < (b + 1) * width)
        if m.any():
            out['step'].append((b + 1) * width)
            out['episodes'].append(int(m.sum()))
            out['mean_return'].append(round(float(ret[m].mean()), 4))
            out['success_rate'].append(round(float(suc[m].mean()), 4))
            out['mean_length'].append(round(float(length[m].mean()), 3))
    return out


def plot_curve(log: dict, path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter
    fig, ax = plt.subplots(1, 3, figsize=(14, 3.8))
    c = log['curve']
    if c['step']:
        ax[0].plot(c['step'], c['mean_return'])
        ax[1].plot(c['step'], c['success_rate'], label='training episodes (exploring)')
    ax[0].set(title=f'episode return (mean per {c["bin_width"]} decisions)', xlabel='decisions')
    v = log['validation']
    if v:
        xs = [e['step'] for e in v]
        ax[1].plot(xs, [e['success_rate'] for e in v], 'o-', label='validation (greedy, runtime)')
        ax[2].plot(xs, [e['mean_time_to_success_s'] if e['mean_time_to_success_s'] is not None
                        else np.nan for e in v], 'o-')
    ax[1].set(title='success rate (success rule, 3 frames >= 0.9)', xlabel='decisions',
              ylim=(0, 1.02))
    ax[1].legend(loc='lower right', fontsize=8)
    ax[2].set(title='validation: mean sim time to success (s)', xlabel='decisions')
    for a in ax:
        a.grid(alpha=0.3)
        a.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f'{x / 1000:.0f}k'))
    fig.suptitle(f'{title}, seed {log["args"]["seed"]}, {log["wall_s"]:.0f} s wall', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def finish_log(log: dict, episodes: EpisodeLog, args, defaults, prog: str, out: Path,
               title: str) -> None:
    """Bin the curve, name the command, write training_log.json and training_curve.png."""
    log['curve'] = bin_episodes(episodes.rows, 5000)
    log['command'] = prog + ' ' + ' '.join(
        f'--{k.replace("_", "-")} {v}' for k, v in dataclasses.asdict(args).items()
        if v != getattr(defaults, k) or k == 'seed')   # the seed always: it is the experiment
    with open(out / 'training_log.json', 'w') as f:
        json.dump(log, f)
    plot_curve(log, out / 'training_curve.png', title)


def partial_log(log: dict, episodes, args, defaults, prog: str, out: Path, title: str,
                t0: float) -> None:
    """The log and curve so far (``partial``: true), written at each validation, so that a run
    cut off before its end keeps its curve with the best weights saved so far."""
    snapshot = dict(log, partial=True, wall_s=round(time.perf_counter() - t0, 1))
    finish_log(snapshot, episodes, args, defaults, prog, out, title)


def wrap_up(log: dict, episodes: EpisodeLog, args, defaults, prog: str, out: Path, title: str,
            t0: float, decisions: int, best_key, best_step: int, best_file: str) -> dict:
    """The end of a training run, the same for both trainers: wall time and throughput, the best
    validation, the log and curve files, and the best weights copied to ``args.weights_out``."""
    log['wall_s'] = round(time.perf_counter() - t0, 1)
    log['decisions_per_s'] = round(decisions / max(log['wall_s'], 1e-9), 1)
    # Throughput of training alone (validations excluded): what a longer budget scales with.
    train_s = log['wall_s'] - sum(v['validation_wall_s'] for v in log['validation'])
    log['training_decisions_per_s'] = round(decisions / max(train_s, 1e-9), 1)
    log['best'] = {'step': best_step, 'success_rate': best_key[0] if best_key else None,
                   'mean_time_to_success_s': -best_key[1] if best_key and best_key[1] != -float('inf')
                   else None}
    log['torch_threads'] = args.threads
    finish_log(log, episodes, args, defaults, prog, out, title)
    if args.weights_out:
        Path(args.weights_out).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / best_file, args.weights_out)
    return log


def run_main(parse_args, train, argv=None) -> int:
    """A trainer's command line: parse, train, print the summary as JSON."""
    args = parse_args(argv)
    log = train(args)
    print(json.dumps({'out_dir': os.path.abspath(args.out_dir), 'wall_s': log['wall_s'],
                      'decisions_per_s': log['decisions_per_s'],
                      'training_decisions_per_s': log['training_decisions_per_s'], 'best': log['best'],
                      'last_validation': log['validation'][-1]}, indent=2))
    return 0


__all__ = ['TRAINING_SEEDS', 'parse_dataclass_args', 'common_problems', 'parse_seeds',
           'parse_suites', 'training_scenarios', 'validation_cases', 'validate', 'validation_key',
           'ReplayBuffer', 'linear_schedule', 'seed_everything', 'EpisodeLog', 'bin_episodes',
           'plot_curve', 'finish_log', 'partial_log', 'wrap_up', 'run_main']
