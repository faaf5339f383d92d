"""Train the GPA: DQN on the graph joint state (paper section 3.3, eq. 11-14, table 1), CleanRL
style, against the option-level env with the shipped LEA in the loop.

    train_gpa --seed 1 --out-dir out/gpa_train/s1

Every planner step assigns all cameras (busy LEAs keep their tasks and are left out of the joint
Q); the env returns when a subset of LEAs finished. The joint Q is the mean over the choosing
cameras of Q^d(s, a_d) (eq. 11); the target is r + gamma * max_a' Q_target(s', a') (eq. 12,
the joint max is every camera's own max, as eq. 11 is a mean); the loss is Smooth-L1 (eq. 13-14).
The reward is eq. 8-10 with lambda = ``coverage_weight`` (0.5; 1.0 is table 4's coverage-only
ablation). Writes ``log.json`` (args, per-episode reward and metrics, wall time), ``curve.png``
and ``gpa.pt`` into ``--out-dir``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from ptz_gpa_node.graph import CAMERA_FEATURES
from ptz_gpa_node.model import NO_TARGET, greedy_choice, joint_q
from ptz_gpa_node.planner import GpaPlanner, PlannerConfig, make_net, save_planner

from .curves import plot_training_curve
from .episode import play
from .option_env import END_WHEN, OptionEnv, OptionEnvConfig
from .replay import ReplayMemory
from . import train_common
from .train_common import linear_schedule, parse_dataclass_args, seed_everything


@dataclass(frozen=True)
class Args:
    seed: int = 1
    """seed of the network init, exploration and the scenario draws"""
    episodes: int = 1000
    """training episodes (table 1)"""
    learning_rate: float = 1e-3
    """Adam learning rate (table 1)"""
    gamma: float = 0.9
    """discount per planner step (table 1)"""
    buffer_size: int = 5000
    """replay memory, in planner steps (table 1)"""
    batch_size: int = 256
    """transitions per gradient step (table 1)"""
    target_update_episodes: int = 5
    """episodes between target-network copies (table 1)"""
    epsilon_start: float = 1.0
    """exploration at the first episode"""
    epsilon_end: float = 0.1
    """exploration after epsilon_episodes (table 1)"""
    epsilon_episodes: int = 150
    """episodes of the linear epsilon decay (table 1)"""
    learning_starts: int = 256
    """transitions in memory before the first gradient step"""
    bootstrap_at_end: bool = True
    """bootstrap through the episode's success termination as through its 10-step limit: the
    cameras keep watching after an episode ends, and with rewards that are positive every step
    a terminal value of 0 would teach the planner to put success off (measured: greedy VERA fell
    below the random policy's within 200 episodes)"""
    train_frequency: int = 2
    """planner steps per gradient step (not in table 1; every second step halves the CPU
    cost, and each transition is still sampled ~100 times while it is in memory)"""
    coverage_weight: float = 0.5
    """lambda of eq. 10 (1.0 = coverage only, the table 4 ablation)"""
    enhance_bonus: float = 0.0
    """beyond the paper: reward per target the success rule confirms in a step (times this / the
    target count; option_env.py); 0 = the paper's eq. 10"""
    end_when: str = 'paper'
    """episode end: paper (mean confidence >= 0.8 on two steps) | all_enhanced (the evaluation's)"""
    max_episode_time: float = 0.0
    """s of simulated time per episode at most, 0 = no limit (the evaluation's budget is 30)"""
    suite: str = 'base'
    """training scenarios: base | complex (suite seed 100, never an evaluation seed)"""
    suite_seed: int = 100
    """the training suite's generator seed (evaluation uses others)"""
    hidden: int = 64
    """GNN embedding size"""
    arch: str = 'gnn'
    """Q network: gnn (the paper's) | mlp (table 3's ablation: the flattened state, mlp_net.py)"""
    mlp_hidden: int = 256
    """width of the MLP's hidden layers (arch mlp only)"""
    eval_every: int = 100
    """episodes between greedy validations (0 = none)"""
    eval_episodes: int = 12
    """validation episodes, the same scenarios each time (suite seed 50, never trained on)"""
    features: bool = True
    """render decision frames for appearance features, as lea_node does"""
    threads: int = 1
    """torch threads"""
    out_dir: str = 'out/gpa_train'
    """where log.json, curve.png and gpa.pt go"""


def check(a: Args) -> list[str]:
    problems = []
    if a.train_frequency < 1:
        problems.append('train_frequency must be >= 1')
    if a.episodes < 1 or a.batch_size < 1 or a.buffer_size < a.batch_size:
        problems.append('episodes and batch_size must be >= 1 and buffer_size >= batch_size')
    if not (0 < a.learning_rate and 0 <= a.gamma <= 1 and 0 <= a.coverage_weight <= 1):
        problems.append('learning_rate > 0, gamma and coverage_weight in [0, 1]')
    if not 0 <= a.epsilon_end <= a.epsilon_start <= 1:
        problems.append('0 <= epsilon_end <= epsilon_start <= 1')
    if a.end_when not in END_WHEN:
        problems.append(f'end_when {a.end_when!r} must be one of {list(END_WHEN)}')
    if not (a.enhance_bonus >= 0 and a.max_episode_time >= 0):
        problems.append('enhance_bonus and max_episode_time must be >= 0')
    if a.arch not in ('gnn', 'mlp'):
        problems.append(f'arch {a.arch!r} must be gnn or mlp')
    if a.suite not in ('base', 'complex'):
        problems.append(f'suite {a.suite!r} must be base or complex')
    return problems


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    episode = dict(coverage_weight=args.coverage_weight, enhance_bonus=args.enhance_bonus,
                   end_when=args.end_when, max_episode_time=args.max_episode_time or math.inf,
                   features=args.features)
    env = OptionEnv(OptionEnvConfig(suite=args.suite, suite_seed=args.suite_seed, **episode))
    env.rng = np.random.default_rng(args.seed)
    cfg = PlannerConfig(hidden=args.hidden)
    net_sizes = {'hidden': args.mlp_hidden}
    planner = GpaPlanner(make_net(args.arch, cfg, net_sizes), cfg)
    q_net = planner.net
    target_net = make_net(args.arch, cfg, net_sizes)
    target_net.load_state_dict(q_net.state_dict())
    optimizer = torch.optim.Adam(q_net.parameters(), lr=args.learning_rate)
    memory = ReplayMemory(args.buffer_size)

    val_env = OptionEnv(OptionEnvConfig(suite=args.suite, suite_seed=VALIDATION_SUITE_SEED, **episode))
    episodes, losses, validation = [], [], []
    t0, cpu0 = time.perf_counter(), time.process_time()
    decision = 0
    bar = tqdm(range(args.episodes), desc=f'train_gpa seed {args.seed}', unit='ep', file=sys.stderr)
    for ep in bar:
        epsilon = linear_schedule(args.epsilon_start, args.epsilon_end, args.epsilon_episodes, ep)
        obs, info = env.reset()
        planner.reset()
        graph = planner.observe(obs)
        ep_reward, ep_len, done, last = 0.0, 0, False, info
        while not done:
            decision += 1
            d = planner.decide(graph, decision, epsilon, rng)
            obs, reward, terminated, truncated, last = env.step(d.assignments)
            next_graph = planner.observe(obs)
            # Truncation at max_steps is a time limit, not a terminal state: bootstrap through it
            # (and through success too, with bootstrap_at_end; see Args).
            memory.add(graph, d.choice, reward, next_graph, terminated and not args.bootstrap_at_end)
            graph, done = next_graph, terminated or truncated
            ep_reward += reward
            ep_len += 1
            if len(memory) >= args.learning_starts and decision % args.train_frequency == 0:
                losses.append(_update(q_net, target_net, optimizer, memory, args, rng))
        if (ep + 1) % args.target_update_episodes == 0:
            target_net.load_state_dict(q_net.state_dict())
        episodes.append({'episode': ep, 'reward': round(ep_reward, 4),
                         'mean_reward': round(ep_reward / ep_len, 4), 'steps': ep_len,
                         'epsilon': round(epsilon, 3), 'targets': len(last['target_ids']),
                         'vera': last['vera'], 'coverage': round(last['coverage'], 4),
                         'sim_time': round(last['sim_time'], 2),
                         'loss': round(float(np.mean(losses[-ep_len:])), 5) if losses else None})
        if args.eval_every and ((ep + 1) % args.eval_every == 0 or ep == 0):
            validation.append({'episode': ep, **validate(planner, val_env, args.eval_episodes)})
        recent = episodes[-50:]
        bar.set_postfix(reward=f'{np.mean([e["mean_reward"] for e in recent]):.3f}',
                        vera=f'{np.mean([e["vera"] for e in recent]):.2f}', eps=f'{epsilon:.2f}')
    wall = time.perf_counter() - t0
    log = {'args': dataclasses.asdict(args), 'wall_s': round(wall, 1),
           'cpu_s': round(time.process_time() - cpu0, 1), 'validation': validation,
           'planner_steps': env.total_steps, 'lea_decisions': env.total_decisions,
           'command': command_line(args), 'episodes': episodes,
           'final_mean_reward_last100': round(float(np.mean([e['mean_reward'] for e in episodes[-100:]])), 4),
           'final_vera_last100': round(float(np.mean([e['vera'] for e in episodes[-100:]])), 4)}
    save_planner(out / 'gpa.pt', planner, meta={'args': dataclasses.asdict(args),
                                                'command': log['command'], 'wall_s': log['wall_s']})
    (out / 'log.json').write_text(json.dumps(log, indent=1))
    plot_curve(log, out / 'curve.png')
    return log


VALIDATION_SUITE_SEED = 50


def validate(planner: GpaPlanner, env: OptionEnv, count: int) -> dict:
    """Greedy episodes on the same ``count`` scenarios and noise streams every time."""
    vera, reward, steps = [], [], []
    for k in range(count):
        played = play(planner, env, seed=1000 + k, options={'scenario': k})
        vera.append(played[-1][2]['vera'])
        reward.append(float(np.mean([r for _, r, _ in played])))
        steps.append(len(played))
    return {'vera': round(float(np.mean(vera)), 4), 'mean_reward': round(float(np.mean(reward)), 4),
            'steps': round(float(np.mean(steps)), 2)}


def _update(q_net, target_net, optimizer, memory, args: Args, rng) -> float:
    g, chosen, r, g_next, terminal = memory.sample(args.batch_size, rng)
    with torch.no_grad():
        y = r + args.gamma * (1.0 - terminal) * choosing_max_q(target_net(g_next), g_next)   # eq. 12
    q_sa = joint_q(q_net(g), chosen, g)                                                # eq. 11
    loss = F.smooth_l1_loss(q_sa, y)                                                   # eq. 13-14
    optimizer.zero_grad()
    loss.backward()
    optimizer.step()
    return float(loss.detach())


_BUSY = CAMERA_FEATURES.index('lea_busy')


def choosing_max_q(q, g):
    """Eq. 12's max over the next joint action: the cameras that will choose take their best
    target; busy LEAs keep their tasks, so (as in the stored choices) they are left out."""
    chosen, _ = greedy_choice(q, g)
    chosen = torch.where(g.cam_x[:, _BUSY] > 0.5, torch.full_like(chosen, NO_TARGET), chosen)
    return joint_q(q, chosen, g)


def command_line(args: Args) -> str:
    return train_common.command_line(args, 'train_gpa')


def plot_curve(log: dict, path: Path) -> None:
    a = log['args']
    plot_training_curve(log, path, (('mean_reward', 'mean reward per planner step (eq. 10)', 'mean_reward'),
                                    ('vera', 'VERA at episode end (success rule)', 'vera')),
                        f'GPA DQN ({a.get("arch", "gnn")}), seed {a["seed"]}, lambda '
                        f'{a["coverage_weight"]}, {log["wall_s"]:.0f} s wall')


def main(argv=None) -> int:
    args = parse_dataclass_args(Args, argv, 'train_gpa', __doc__.splitlines()[0], check)
    log = train(args)
    print(json.dumps({'out_dir': str(Path(args.out_dir).resolve()), 'wall_s': log['wall_s'],
                      'planner_steps': log['planner_steps'],
                      'final_mean_reward_last100': log['final_mean_reward_last100'],
                      'final_vera_last100': log['final_vera_last100']}, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
