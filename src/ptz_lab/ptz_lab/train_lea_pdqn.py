"""Train the LEA with a continuous duration: P-DQN over the hybrid action (type, duration), the
paper's choice (its reference [31]), CleanRL style, on the simulator.

    train_lea_pdqn --seed 1 --total-timesteps 400000 --out-dir runs/lea_pdqn [--weights-out PATH]

P-DQN (Xiong et al. 2018, "Parametrized Deep Q-Networks Learning"): an actor x(s) gives every
action type k its duration parameter u_k in [-1, 1] (``action.DurationScale``: log scale over
[0.2, 2] s), a Q-network Q(s, u_1..u_K) values every type given all of them, and the agent
takes (argmax_k Q, u_k). Per gradient step:

    Q-network:  y = r + gamma (1 - done) max_k Q'(s', x'(s'))_k,   Smooth-L1(Q(s, u)_a, y)
    actor:      maximise sum_k Q(s, x(s))_k  (the Q-network held fixed)
    targets:    Polyak averages of both networks (rate ``tau``)

Exploration: with probability epsilon a random type and random parameters, otherwise the greedy
type with the actor's parameters plus Gaussian noise. Everything else is ``train_lea``'s: the envs
(``lea_env.LeaEnv`` in hybrid mode, perceiving as the executor does), the base + complex mixed
scenarios, the decision budget, the validation through the full runtime and the outputs:
``lea_pdqn.pt`` (best, kind 'pdqn'), ``lea_pdqn_last.pt``, ``training_log.json``,
``training_curve.png``.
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

from ptz_lea_node.action import NUM_TYPES, ActionConfig, ActionSpace, DurationScale
from ptz_lea_node.pqnet import ParamActor, ParamQNetwork, PDQNPolicy, save_pdqn_weights
from ptz_lea_node.state import NETWORK_INPUT_DIM

from .lea_env import LeaEnv, LeaEnvConfig
from .lea_reward import RewardConfig
from .train_common import (EpisodeLog, ReplayBuffer, common_problems, linear_schedule,
                           parse_dataclass_args, parse_seeds, parse_suites, run_main,
                           seed_everything, training_scenarios, validate, validation_cases,
                           validation_key, wrap_up)


@dataclass
class Args:
    exp_name: str = 'lea_pdqn'
    """name of the run (log only)"""
    seed: int = 1
    """seeds torch, numpy, python and the envs"""
    total_timesteps: int = 400_000
    """environment decisions, all envs together (the decision budget; DQN gets the same)"""
    num_envs: int = 16
    """simulator envs stepped together"""
    learning_rate: float = 5e-4
    """Adam learning rate of the Q-network"""
    actor_learning_rate: float = 1e-4
    """Adam learning rate of the duration actor (slower than Q, as P-DQN needs)"""
    buffer_size: int = 100_000
    """replay buffer capacity (transitions)"""
    gamma: float = 0.95
    """discount, also the reward shaping's"""
    tau: float = 0.01
    """Polyak rate of both target networks per gradient step"""
    batch_size: int = 256
    """transitions per gradient step"""
    start_e: float = 1.0
    """probability of a random (type, parameters) at the start"""
    end_e: float = 0.05
    """... at the end of the decay"""
    exploration_fraction: float = 0.35
    """share of total_timesteps over which epsilon and the parameter noise decay"""
    start_noise: float = 0.3
    """std of the Gaussian noise on the actor's u (range [-1, 1]) at the start"""
    end_noise: float = 0.05
    """... at the end of the decay"""
    learning_starts: int = 5_000
    """decisions before the first gradient step"""
    train_frequency: int = 1
    """gradient steps per vector step"""
    hidden: int = 128
    """width of both networks' two hidden layers"""
    max_grad_norm: float = 10.0
    """gradient clipping norm (both networks)"""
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
    out_dir: str = 'runs/lea_pdqn'
    """where weights, log and curve go"""
    weights_out: str = ''
    """also copy the best weights here (e.g. the package's)"""
    progress: bool = True
    """show a tqdm bar"""


def check(args: Args) -> list[str]:
    problems = common_problems(args)
    if not 0 < args.tau <= 1:
        problems.append('--tau must be in (0, 1]')
    if min(args.start_noise, args.end_noise) < 0:
        problems.append('--start-noise and --end-noise must be >= 0')
    return problems


def parse_args(argv=None) -> Args:
    return parse_dataclass_args(Args, argv, 'train_lea_pdqn', __doc__.split('\n\n')[0], check)


def soft_update(target: torch.nn.Module, online: torch.nn.Module, tau: float) -> None:
    with torch.no_grad():
        for tp, p in zip(target.parameters(), online.parameters()):
            tp.mul_(1.0 - tau).add_(tau * p)


def pdqn_update(nets, opt_q, opt_a, batch, gamma: float, tau: float, max_grad_norm: float):
    """One P-DQN gradient step on a replay batch; ``nets`` = (q, q_target, actor, actor_target).
    Returns (Q loss, actor loss) tensors."""
    q, q_t, actor, actor_t = nets
    b_obs, b_kind, b_rew, b_next, b_done, b_u = batch
    with torch.no_grad():
        q_next = q_t(b_next, actor_t(b_next)).max(1).values
        td_target = b_rew + gamma * q_next * (1.0 - b_done)
    old = q(b_obs, b_u).gather(1, b_kind[:, None]).squeeze(1)
    loss = F.smooth_l1_loss(old, td_target)
    opt_q.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(q.parameters(), max_grad_norm)
    opt_q.step()
    # The actor climbs the Q-network's value of its parameters; only the actor's optimiser
    # steps (the gradients this leaves on Q are cleared by opt_q.zero_grad() next time).
    actor_loss = -q(b_obs, actor(b_obs)).sum(1).mean()
    opt_a.zero_grad()
    actor_loss.backward()
    torch.nn.utils.clip_grad_norm_(actor.parameters(), max_grad_norm)
    opt_a.step()
    soft_update(q_t, q, tau)
    soft_update(actor_t, actor, tau)
    return loss, actor_loss


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env_cfg = LeaEnvConfig(action=ActionConfig(), reward=RewardConfig(gamma=args.gamma),
                           action_mode='hybrid')
    space = ActionSpace(env_cfg.action)
    scale = DurationScale(space.durations[0], space.durations[-1])
    suites = parse_suites(args.suites)
    scenarios = training_scenarios(suites, parse_seeds(args.suite_seeds))
    envs = gym.vector.SyncVectorEnv([lambda: LeaEnv(scenarios, env_cfg)] * args.num_envs,
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    val_cases = validation_cases(args.eval_cases, suites)

    K = NUM_TYPES
    actor, actor_t = ParamActor(NETWORK_INPUT_DIM, K, args.hidden), ParamActor(NETWORK_INPUT_DIM, K, args.hidden)
    q, q_t = ParamQNetwork(NETWORK_INPUT_DIM, K, args.hidden), ParamQNetwork(NETWORK_INPUT_DIM, K, args.hidden)
    actor_t.load_state_dict(actor.state_dict())
    q_t.load_state_dict(q.state_dict())
    opt_q = torch.optim.Adam(q.parameters(), lr=args.learning_rate)
    opt_a = torch.optim.Adam(actor.parameters(), lr=args.actor_learning_rate)
    rb = ReplayBuffer(args.buffer_size, NETWORK_INPUT_DIM, rng, param_dim=K)
    nets = (q, q_t, actor, actor_t)

    log = {'args': dataclasses.asdict(args), 'algorithm': 'pdqn',
           'duration_range': [scale.d_min, scale.d_max], 'training_views': len(scenarios),
           'losses': [], 'validation': [], 'wall_s': 0.0}
    episodes = EpisodeLog(args.num_envs)
    best_key, best_step = None, -1
    meta = {'seed': args.seed, 'total_timesteps': args.total_timesteps, 'suites': args.suites,
            'suite_seeds': args.suite_seeds, 'algorithm': 'P-DQN, continuous duration'}
    obs, _ = envs.reset(seed=args.seed)
    t0 = time.perf_counter()
    n_iters = args.total_timesteps // args.num_envs
    decay = int(args.exploration_fraction * args.total_timesteps)
    next_eval = args.eval_every
    bar = tqdm(total=n_iters * args.num_envs, disable=not args.progress, unit='step',
               dynamic_ncols=True, desc='train_lea pdqn')
    for it in range(n_iters):
        step = it * args.num_envs
        eps = linear_schedule(args.start_e, args.end_e, decay, step)
        noise = linear_schedule(args.start_noise, args.end_noise, decay, step)
        with torch.no_grad():
            x = torch.as_tensor(obs)
            u = actor(x)
            kinds = q(x, u).argmax(1).numpy()
        u = np.clip(u.numpy() + noise * rng.standard_normal(u.shape), -1.0, 1.0).astype(np.float32)
        explore = rng.random(args.num_envs) < eps
        kinds = np.where(explore, rng.integers(0, K, args.num_envs), kinds)
        u[explore] = rng.uniform(-1.0, 1.0, (int(explore.sum()), K))
        chosen = u[np.arange(args.num_envs), kinds][:, None]
        next_obs, rewards, term, trunc, infos = envs.step((kinds, chosen))
        real_next = next_obs.copy()
        done_any = term | trunc
        for i in np.flatnonzero(done_any):
            real_next[i] = infos['final_obs'][i]
        # All K parameters are stored: the Q-network was (and will be) fed all of them.
        rb.add(obs, real_next, kinds, rewards, term.astype(np.float32), params=u)
        episodes.add(step, rewards, done_any, infos)
        obs = next_obs

        if step >= args.learning_starts:
            for _ in range(args.train_frequency):
                loss, actor_loss = pdqn_update(nets, opt_q, opt_a, rb.sample(args.batch_size),
                                               args.gamma, args.tau, args.max_grad_norm)
            if it % 50 == 0:
                log['losses'].append((step, round(loss.item(), 5), round(actor_loss.item(), 5)))
        bar.update(args.num_envs)
        if step + args.num_envs >= next_eval or it == n_iters - 1:
            next_eval += args.eval_every
            actor.eval()
            q.eval()
            tv = time.perf_counter()
            v = validate(PDQNPolicy(actor, q, scale, space), space, val_cases)
            v['validation_wall_s'] = round(time.perf_counter() - tv, 1)
            actor.train()
            q.train()
            v.update(step=step + args.num_envs, wall_s=round(time.perf_counter() - t0, 1),
                     epsilon=round(eps, 3), noise=round(noise, 3))
            log['validation'].append(v)
            if best_key is None or validation_key(v) > best_key:
                best_key, best_step = validation_key(v), v['step']
                save_pdqn_weights(out / 'lea_pdqn.pt', actor, q, scale, env_cfg.action,
                                  args.hidden, {**meta, 'validation': v, 'step': v['step']})
            tqdm.write(json.dumps(v), file=sys.stderr)
            bar.set_postfix(eps=f'{eps:.2f}', val_success=f'{v["success_rate"]:.2f}',
                            train_success=f'{episodes.recent_success():.2f}')
    bar.close()
    envs.close()
    save_pdqn_weights(out / 'lea_pdqn_last.pt', actor, q, scale, env_cfg.action, args.hidden,
                      {**meta, 'step': n_iters * args.num_envs})
    return wrap_up(log, episodes, args, Args, 'train_lea_pdqn', out, 'LEA P-DQN (continuous duration)',
                   t0, n_iters * args.num_envs, best_key, best_step, 'lea_pdqn.pt')


def main(argv=None) -> int:
    return run_main(parse_args, train, argv)


if __name__ == '__main__':
    sys.exit(main())
