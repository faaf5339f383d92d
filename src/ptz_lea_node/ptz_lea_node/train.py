"""Train the LEA: double DQN over (action type x duration), CleanRL style, on the simulator.

    train_lea --seed 1 --out-dir runs/lea [--weights-out PATH]

One file, one dataclass of arguments (each a command-line flag), many simulator envs stepped in
lock-step (gymnasium SyncVectorEnv, same-step autoreset), epsilon-greedy exploration, a replay
buffer, a target network, and a greedy validation through the full LeaRuntime and
LocalExecutor (the code lea_node runs) every ``eval_every`` steps. The best validation
checkpoint (success rate, then fewest steps) is kept. Training scenarios come from base-suite seeds 1.. (evaluation uses seed
0 and validation seed 50, neither of which training ever sees).

Writes, under ``out_dir``: ``lea_dqn.pt`` (best weights), ``lea_dqn_last.pt``,
``training_log.json`` (arguments, the training curve binned per 5000 decisions, losses, every
validation, timing) and ``training_curve.png``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import random
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from .action import ActionConfig, ActionSpace
from .cases import make_cases, single_camera
from .evaluate import run_episode, summarise
from .lea_env import LeaEnv, LeaEnvConfig
from .qnet import QNetwork, QPolicy, save_weights
from .reward import RewardConfig
from .state import NETWORK_INPUT_DIM


@dataclass
class Args:
    exp_name: str = 'lea_dqn'
    seed: int = 1                      # seeds torch, numpy, python and the envs
    total_timesteps: int = 400_000     # environment decisions, all envs together
    num_envs: int = 16                 # simulator envs stepped together
    learning_rate: float = 5e-4
    buffer_size: int = 100_000
    gamma: float = 0.95                # also the reward shaping's discount
    tau: float = 1.0                   # target network update rate (1 = hard copy)
    target_network_frequency: int = 500   # gradient steps between target updates
    batch_size: int = 256
    start_e: float = 1.0
    end_e: float = 0.05
    exploration_fraction: float = 0.35  # share of total_timesteps over which epsilon decays
    learning_starts: int = 5_000       # decisions before the first gradient step
    train_frequency: int = 1           # gradient steps per vector step
    hidden: int = 128                  # width of the Q-network's two hidden layers
    max_grad_norm: float = 10.0
    suite_seeds: str = '1,2,3,4,5,6'   # base-suite seeds the training scenarios come from
    eval_every: int = 25_000           # decisions between validations
    eval_cases: int = 100              # validation cases (in view), seed eval_seed
    eval_seed: int = 50
    threads: int = 1                   # torch intra-op threads (the machine is shared)
    out_dir: str = 'runs/lea'
    weights_out: str = ''              # also copy the best weights here (e.g. the package's)
    progress: bool = True              # tqdm bar


def parse_args(argv=None) -> Args:
    ap = argparse.ArgumentParser(prog='train_lea', description=__doc__.split('\n\n')[0])
    for f in dataclasses.fields(Args):
        flag = '--' + f.name.replace('_', '-')
        if f.type in ('bool', bool):
            ap.add_argument(flag, type=lambda s: s.lower() in ('1', 'true', 'yes'), default=f.default)
        else:
            kind = {'int': int, 'float': float, 'str': str}[f.type if isinstance(f.type, str)
                                                              else f.type.__name__]
            ap.add_argument(flag, type=kind, default=f.default)
    args = Args(**vars(ap.parse_args(argv)))
    problems = []
    if args.total_timesteps < args.num_envs:
        problems.append('--total-timesteps must be >= --num-envs')
    if args.num_envs < 1 or args.batch_size < 1 or args.buffer_size < args.batch_size:
        problems.append('need num_envs >= 1 and buffer_size >= batch_size >= 1')
    if not 0 < args.gamma < 1:
        problems.append('--gamma must be in (0, 1)')
    try:
        seeds = [int(s) for s in args.suite_seeds.split(',') if s.strip()]
    except ValueError:
        seeds = []
    if not seeds or 0 in seeds or args.eval_seed in seeds:
        problems.append('--suite-seeds must list base-suite seeds other than 0 (evaluation) '
                        f'and {args.eval_seed} (validation)')
    if problems:
        ap.error('; '.join(problems))
    return args


def linear_schedule(start_e: float, end_e: float, duration: int, t: int) -> float:
    slope = (end_e - start_e) / max(duration, 1)
    return max(slope * t + start_e, end_e)


class ReplayBuffer:
    def __init__(self, size: int, obs_dim: int, rng: np.random.Generator):
        self.obs = np.zeros((size, obs_dim), np.float32)
        self.next_obs = np.zeros((size, obs_dim), np.float32)
        self.actions = np.zeros(size, np.int64)
        self.rewards = np.zeros(size, np.float32)
        self.dones = np.zeros(size, np.float32)
        self.size, self.pos, self.full, self.rng = size, 0, False, rng

    def add(self, obs, next_obs, actions, rewards, dones) -> None:
        for i in range(len(actions)):
            p = self.pos
            self.obs[p], self.next_obs[p] = obs[i], next_obs[i]
            self.actions[p], self.rewards[p], self.dones[p] = actions[i], rewards[i], dones[i]
            self.pos = (p + 1) % self.size
            self.full = self.full or self.pos == 0

    def __len__(self) -> int:
        return self.size if self.full else self.pos

    def sample(self, n: int):
        idx = self.rng.integers(0, len(self), n)
        t = torch.as_tensor
        return (t(self.obs[idx]), t(self.actions[idx]), t(self.rewards[idx]),
                t(self.next_obs[idx]), t(self.dones[idx]))


def training_scenarios(seeds: list[int]):
    from ptz_sim_node.suites import SIZES, generate
    return [single_camera(generate('base', s, i), c)
            for s in seeds for i in range(SIZES['base']) for c in range(3)]


def validate(net: QNetwork, space: ActionSpace, cases) -> dict:
    policy = QPolicy(net, space)
    res = [run_episode(c, policy, space) for c in cases]
    s = summarise(res)
    return {k: s[k] for k in ('success_rate', 'mean_steps', 'mean_steps_successful',
                              'mean_confidence_gain', 'wrong_target')}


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


def plot_curve(log: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(14, 3.8))
    c = log['curve']
    if c['step']:
        ax[0].plot(c['step'], c['mean_return'])
        ax[1].plot(c['step'], c['success_rate'], label='training episodes (epsilon-greedy)')
    ax[0].set(title=f'episode return (mean per {c["bin_width"]} decisions)', xlabel='decisions')
    v = log['validation']
    if v:
        xs = [e['step'] for e in v]
        ax[1].plot(xs, [e['success_rate'] for e in v], 'o-', label='validation (greedy, executor)')
        ax[2].plot(xs, [e['mean_steps'] for e in v], 'o-')
    ax[1].set(title='success rate (confidence >= 0.9)', xlabel='decisions', ylim=(0, 1.02))
    ax[1].legend(loc='lower right', fontsize=8)
    ax[2].set(title='validation: mean steps per task', xlabel='decisions')
    from matplotlib.ticker import FuncFormatter
    for a in ax:
        a.grid(alpha=0.3)
        a.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f'{x / 1000:.0f}k'))
    fig.suptitle(f'LEA double DQN, seed {log["args"]["seed"]}, '
                 f'{log["wall_s"]:.0f} s wall', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def train(args: Args) -> dict:
    torch.set_num_threads(args.threads)
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env_cfg = LeaEnvConfig(action=ActionConfig(), reward=RewardConfig(gamma=args.gamma))
    space = ActionSpace(env_cfg.action)
    scenarios = training_scenarios([int(s) for s in args.suite_seeds.split(',') if s.strip()])
    envs = gym.vector.SyncVectorEnv([lambda: LeaEnv(scenarios, env_cfg)] * args.num_envs,
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    val_cases = make_cases('in_view', args.eval_cases, args.eval_seed)

    q = QNetwork(NETWORK_INPUT_DIM, space.n, args.hidden)
    target = QNetwork(NETWORK_INPUT_DIM, space.n, args.hidden)
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=args.learning_rate)
    rng = np.random.default_rng(args.seed)
    rb = ReplayBuffer(args.buffer_size, NETWORK_INPUT_DIM, rng)

    log = {'args': dataclasses.asdict(args), 'action_durations': list(space.durations),
           'episodes': {'step': [], 'return': [], 'length': [], 'success': []},
           'losses': [], 'validation': [], 'wall_s': 0.0}
    best_key, best_step = None, -1
    meta = {'seed': args.seed, 'total_timesteps': args.total_timesteps,
            'suite_seeds': args.suite_seeds, 'algorithm': 'double DQN (dueling MLP)'}
    obs, _ = envs.reset(seed=args.seed)
    ep_ret = np.zeros(args.num_envs)
    ep_len = np.zeros(args.num_envs, dtype=int)
    t0 = time.perf_counter()
    n_iters = args.total_timesteps // args.num_envs
    next_eval = args.eval_every
    grad_steps = 0
    bar = tqdm(total=n_iters * args.num_envs, disable=not args.progress, unit='step',
               dynamic_ncols=True, desc='train_lea')
    for it in range(n_iters):
        step = it * args.num_envs
        eps = linear_schedule(args.start_e, args.end_e,
                              int(args.exploration_fraction * args.total_timesteps), step)
        # Epsilon-greedy per env (CleanRL draws one coin for the whole vector).
        with torch.no_grad():
            actions = q(torch.as_tensor(obs)).argmax(1).numpy()
        explore = rng.random(args.num_envs) < eps
        actions = np.where(explore, rng.integers(0, space.n, args.num_envs), actions)
        next_obs, rewards, term, trunc, infos = envs.step(actions)
        real_next = next_obs.copy()
        done_any = term | trunc
        if done_any.any():
            for i in np.flatnonzero(done_any):
                real_next[i] = infos['final_obs'][i]
        rb.add(obs, real_next, actions, rewards, term.astype(np.float32))
        ep_ret += rewards
        ep_len += 1
        for i in np.flatnonzero(done_any):
            fi = infos['final_info']
            log['episodes']['step'].append(int(step + i))
            log['episodes']['return'].append(round(float(ep_ret[i]), 4))
            log['episodes']['length'].append(int(ep_len[i]))
            log['episodes']['success'].append(bool(fi['success'][i]))
            ep_ret[i], ep_len[i] = 0.0, 0
        obs = next_obs

        if step >= args.learning_starts:
            for _ in range(args.train_frequency):
                b_obs, b_act, b_rew, b_next, b_done = rb.sample(args.batch_size)
                with torch.no_grad():
                    # Double DQN: the online net picks, the target net values.
                    best = q(b_next).argmax(1, keepdim=True)
                    target_q = target(b_next).gather(1, best).squeeze(1)
                    td_target = b_rew + args.gamma * target_q * (1.0 - b_done)
                old = q(b_obs).gather(1, b_act[:, None]).squeeze(1)
                loss = F.smooth_l1_loss(old, td_target)
                opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(q.parameters(), args.max_grad_norm)
                opt.step()
                grad_steps += 1
                if grad_steps % args.target_network_frequency == 0:
                    for tp, qp in zip(target.parameters(), q.parameters()):
                        tp.data.copy_(args.tau * qp.data + (1.0 - args.tau) * tp.data)
            if it % 50 == 0:
                log['losses'].append((step, round(loss.item(), 5)))
        bar.update(args.num_envs)
        if step + args.num_envs >= next_eval or it == n_iters - 1:
            next_eval += args.eval_every
            q.eval()
            v = validate(q, space, val_cases)
            q.train()
            v['step'] = step + args.num_envs
            v['wall_s'] = round(time.perf_counter() - t0, 1)
            v['epsilon'] = round(eps, 3)
            log['validation'].append(v)
            key = (v['success_rate'], -v['mean_steps'])
            if best_key is None or key > best_key:
                best_key, best_step = key, v['step']
                save_weights(out / 'lea_dqn.pt', q, env_cfg.action, args.hidden,
                             {**meta, 'validation': v, 'step': v['step']})
            recent = log['episodes']['success'][-200:]
            tqdm.write(json.dumps(v), file=sys.stderr)
            bar.set_postfix(eps=f'{eps:.2f}', val_success=f'{v["success_rate"]:.2f}',
                            val_steps=f'{v["mean_steps"]:.2f}',
                            train_success=f'{np.mean(recent) if recent else 0:.2f}')
    bar.close()
    envs.close()
    save_weights(out / 'lea_dqn_last.pt', q, env_cfg.action, args.hidden,
                 {**meta, 'step': n_iters * args.num_envs})
    log['wall_s'] = round(time.perf_counter() - t0, 1)
    log['curve'] = bin_episodes(log.pop('episodes'), 5000)
    log['best'] = {'step': best_step, 'success_rate': best_key[0], 'mean_steps': -best_key[1]}
    log['torch_threads'] = args.threads
    log['command'] = 'train_lea ' + ' '.join(
        f'--{k.replace("_", "-")} {v}' for k, v in dataclasses.asdict(args).items()
        if v != getattr(Args, k))
    with open(out / 'training_log.json', 'w') as f:
        json.dump(log, f)
    plot_curve(log, out / 'training_curve.png')
    if args.weights_out:
        Path(args.weights_out).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / 'lea_dqn.pt', args.weights_out)
    return log


def main(argv=None) -> int:
    args = parse_args(argv)
    log = train(args)
    print(json.dumps({'out_dir': os.path.abspath(args.out_dir), 'wall_s': log['wall_s'],
                      'best': log['best'], 'last_validation': log['validation'][-1]}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
