"""Train the LEA: double DQN over (action type x duration grid), CleanRL style, on the simulator.

    train_lea --seed 1 --total-timesteps 400000 --out-dir runs/lea_dqn [--weights-out PATH]

One file for the loop, one dataclass of arguments (each a command-line flag with its docstring as
help), many simulator envs stepped in lock-step (gymnasium SyncVectorEnv, same-step autoreset),
epsilon-greedy exploration, a replay buffer, a target network, and a greedy validation through
the full LeaRuntime and LocalExecutor (the code lea_node runs) every ``eval_every`` decisions;
the best validation checkpoint (success rate, then shortest time to success) is kept.
The envs (``lea_env.LeaEnv``) perceive as the executor does (comparator on rendered features, no
truth) and end an episode by the success rule. Training scenarios: base + complex suites mixed,
suite seeds 100..999 only (evaluation and validation use the others: ``lea_cases``). The P-DQN
variant with a continuous duration is ``train_lea_pdqn`` with the same budget and scenarios.

Writes, under ``out_dir``: ``lea_dqn.pt`` (best weights, kind 'dqn'), ``lea_dqn_last.pt``,
``training_log.json`` (arguments, the training curve binned per 5000 decisions, losses, every
validation, timing) and ``training_curve.png``.
"""
from __future__ import annotations

import dataclasses
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from ptz_lea_node.action import ActionConfig, ActionSpace
from ptz_lea_node.qnet import QNetwork, QPolicy, save_weights
from ptz_lea_node.state import NETWORK_INPUT_DIM

from .lea_env import LeaEnv, LeaEnvConfig
from .lea_reward import RewardConfig
from .train_common import (EpisodeLog, ReplayBuffer, common_problems, linear_schedule,
                           parse_dataclass_args, parse_seeds, parse_suites, run_main,
                           seed_everything, training_scenarios, validate, validation_cases,
                           validation_key, wrap_up)


@dataclass
class Args:
    exp_name: str = 'lea_dqn'
    """name of the run (log only)"""
    seed: int = 1
    """seeds torch, numpy, python and the envs"""
    total_timesteps: int = 400_000
    """environment decisions, all envs together (the decision budget; P-DQN gets the same)"""
    num_envs: int = 16
    """simulator envs stepped together"""
    learning_rate: float = 5e-4
    """Adam learning rate of the Q-network"""
    buffer_size: int = 100_000
    """replay buffer capacity (transitions)"""
    gamma: float = 0.95
    """discount, also the reward shaping's"""
    tau: float = 1.0
    """target network update rate (1 = hard copy)"""
    target_network_frequency: int = 500
    """gradient steps between target network updates"""
    batch_size: int = 256
    """transitions per gradient step"""
    start_e: float = 1.0
    """exploration epsilon at the start"""
    end_e: float = 0.05
    """exploration epsilon at the end of the decay"""
    exploration_fraction: float = 0.35
    """share of total_timesteps over which epsilon decays"""
    learning_starts: int = 5_000
    """decisions before the first gradient step"""
    train_frequency: int = 1
    """gradient steps per vector step"""
    hidden: int = 128
    """width of the Q-network's two hidden layers"""
    max_grad_norm: float = 10.0
    """gradient clipping norm"""
    suites: str = 'base,complex'
    """suites the training scenarios come from, mixed"""
    suite_seeds: str = '101,102,103,104,105,106'
    """suite seeds of the training scenarios (100..999 only)"""
    eval_every: int = 25_000
    """decisions between validations"""
    eval_cases: int = 100
    """validation cases (in view, seed 50, split over the suites)"""
    threads: int = 1
    """torch intra-op threads (the machine is shared)"""
    out_dir: str = 'runs/lea_dqn'
    """where weights, log and curve go"""
    weights_out: str = ''
    """also copy the best weights here (e.g. the package's)"""
    progress: bool = True
    """show a tqdm bar"""


def parse_args(argv=None) -> Args:
    return parse_dataclass_args(Args, argv, 'train_lea', __doc__.split('\n\n')[0], common_problems)


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env_cfg = LeaEnvConfig(action=ActionConfig(), reward=RewardConfig(gamma=args.gamma),
                           action_mode='discrete')
    space = ActionSpace(env_cfg.action)
    suites = parse_suites(args.suites)
    scenarios = training_scenarios(suites, parse_seeds(args.suite_seeds))
    envs = gym.vector.SyncVectorEnv([lambda: LeaEnv(scenarios, env_cfg)] * args.num_envs,
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    val_cases = validation_cases(args.eval_cases, suites)

    q = QNetwork(NETWORK_INPUT_DIM, space.n, args.hidden)
    target = QNetwork(NETWORK_INPUT_DIM, space.n, args.hidden)
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=args.learning_rate)
    rb = ReplayBuffer(args.buffer_size, NETWORK_INPUT_DIM, rng)

    log = {'args': dataclasses.asdict(args), 'algorithm': 'dqn',
           'action_durations': list(space.durations), 'training_views': len(scenarios),
           'losses': [], 'validation': [], 'wall_s': 0.0}
    episodes = EpisodeLog(args.num_envs)
    best_key, best_step = None, -1
    meta = {'seed': args.seed, 'total_timesteps': args.total_timesteps, 'suites': args.suites,
            'suite_seeds': args.suite_seeds, 'algorithm': 'double DQN (dueling MLP), duration grid'}
    obs, _ = envs.reset(seed=args.seed)
    t0 = time.perf_counter()
    n_iters = args.total_timesteps // args.num_envs
    next_eval = args.eval_every
    grad_steps = 0
    bar = tqdm(total=n_iters * args.num_envs, disable=not args.progress, unit='step',
               dynamic_ncols=True, desc='train_lea dqn')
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
        for i in np.flatnonzero(done_any):
            real_next[i] = infos['final_obs'][i]
        rb.add(obs, real_next, actions, rewards, term.astype(np.float32))
        episodes.add(step, rewards, done_any, infos)
        obs = next_obs

        if step >= args.learning_starts:
            for _ in range(args.train_frequency):
                b_obs, b_act, b_rew, b_next, b_done, _ = rb.sample(args.batch_size)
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
            tv = time.perf_counter()
            v = validate(QPolicy(q, space), space, val_cases)
            v['validation_wall_s'] = round(time.perf_counter() - tv, 1)
            q.train()
            v.update(step=step + args.num_envs, wall_s=round(time.perf_counter() - t0, 1),
                     epsilon=round(eps, 3))
            log['validation'].append(v)
            if best_key is None or validation_key(v) > best_key:
                best_key, best_step = validation_key(v), v['step']
                save_weights(out / 'lea_dqn.pt', q, env_cfg.action, args.hidden,
                             {**meta, 'validation': v, 'step': v['step']})
            tqdm.write(json.dumps(v), file=sys.stderr)
            bar.set_postfix(eps=f'{eps:.2f}', val_success=f'{v["success_rate"]:.2f}',
                            train_success=f'{episodes.recent_success():.2f}')
    bar.close()
    envs.close()
    save_weights(out / 'lea_dqn_last.pt', q, env_cfg.action, args.hidden,
                 {**meta, 'step': n_iters * args.num_envs})
    return wrap_up(log, episodes, args, Args, 'train_lea', out, 'LEA double DQN (duration grid)',
                   t0, n_iters * args.num_envs, best_key, best_step, 'lea_dqn.pt')


def main(argv=None) -> int:
    return run_main(parse_args, train, argv)


if __name__ == '__main__':
    sys.exit(main())
