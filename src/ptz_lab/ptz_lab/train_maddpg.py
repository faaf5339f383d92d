"""Train the flat MADDPG baseline (paper table 2) on the camera-level env, CleanRL style.

    train_maddpg --seed 1 --out-dir out/maddpg_train/s1

Each joint step every camera's actor samples its (action type, duration) on its own
input (straight-through Gumbel-softmax for the discrete parts, a tanh-squashed Gaussian for the
duration, ``maddpg``); the env moves all heads at once with the LEA's motion primitives and
returns the team reward of eq. 8-10. Transitions go to a replay memory; every
``train_frequency`` joint steps one MADDPG update (``maddpg.Maddpg.update``: every agent's
centralised critic and actor, then soft target updates) runs on a batch.

The budget is the GPA's: table 1's values where they apply (lr 1e-3, gamma 0.9, replay 5000,
batch 256, Adam), the training suite (base, suite seed 100), and the same CPU time per seed.
The GPA's 1000 episodes cost ~350-360 s of CPU per seed on the workspace's machine. A MADDPG
episode's cost depends on what the agents learn: its 60 s hold 30-120 joint steps (short or
long moves), and each step costs an update every second step. Measured with 600 episodes
per seed: seed 1 343 s of CPU (46168 joint steps), seed 2 203 s (23651), seed 3 313 s
(38955); a least-squares fit gives ~0.09 s per episode (the World's frames) plus ~6.4 ms
per joint step. So the budget is counted in joint steps, which is deterministic and tracks
CPU: ``total_steps`` = 46000 (~330-360 s by that fit, whether the agents learn short or long
moves), within the GPA's 1000 episodes. ``cpu_s`` per episode in log.json shows each run's.
(The reformulated env, flat_env version 2, retrained on the frame clock: 975-1016 s of CPU for
42-46k joint steps per seed, with two seeds side by side: the budget in steps now gives MADDPG
more CPU than the GPA, not less.)
Writes ``log.json`` (args, per-episode reward and metrics, CPU and wall time, the command),
``curve.png`` and ``maddpg.pt`` (the actors) into ``--out-dir``.
"""
from __future__ import annotations

import dataclasses
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ptz_sim_node.suites import SIZES, generate

from .curves import plot_training_curve
from .flat_env import FlatEnv, FlatEnvConfig
from .maddpg import Maddpg, MaddpgConfig, MaddpgController, ReplayBuffer, play, save_actors
from .metrics import summarise
from . import train_common
from .train_common import parse_dataclass_args, seed_everything

VALIDATION_SUITE_SEED = 50     # as train_gpa: never trained on, never evaluated on


@dataclass(frozen=True)
class Args:
    seed: int = 1
    """seed of the network init, exploration and the scenario draws"""
    episodes: int = 1000
    """at most this many training episodes (the GPA's 1000)"""
    total_steps: int = 46000
    """joint-step budget: training ends with the episode in which it is reached (0 = none);
    the GPA's CPU budget (module docstring)"""
    learning_rate: float = 1e-3
    """Adam learning rate of actors and critics (the GPA's table 1 value)"""
    gamma: float = 0.9
    """discount per joint step (table 1)"""
    buffer_size: int = 5000
    """replay memory, in joint steps (table 1)"""
    batch_size: int = 256
    """joint transitions per update (table 1)"""
    tau: float = 0.01
    """soft target update: theta' <- tau theta + (1 - tau) theta' after every update"""
    gumbel_temperature: float = 1.0
    """temperature of the straight-through Gumbel-softmax (action type)"""
    learning_starts: int = 256
    """transitions in memory before the first update (as train_gpa)"""
    train_frequency: int = 2
    """joint steps per update (as train_gpa: every second step halves the update cost, and
    each transition is still sampled ~100 times while it is in memory)"""
    bootstrap_at_end: bool = True
    """bootstrap through the all-enhanced termination as through the time limit (as train_gpa:
    the cameras keep watching after an episode ends, and with rewards positive every step a
    terminal value of 0 would teach the agents to put success off)"""
    coverage_weight: float = 0.5
    """lambda of eq. 10"""
    suite: str = 'base'
    """training scenarios: base | complex (suite seed 100, never an evaluation seed)"""
    suite_seed: int = 100
    """the training suite's generator seed (evaluation uses 0, validation 50)"""
    max_episode_time: float = 60.0
    """s of simulated time before an episode is truncated (the evaluation episodes' limit)"""
    hidden: int = 64
    """units of each of the two hidden layers of actors and critics"""
    eval_every: int = 100
    """episodes between greedy validations (0 = none)"""
    eval_episodes: int = 12
    """validation episodes, spread over the suite, the same every time (suite seed 50)"""
    threads: int = 1
    """torch threads"""
    out_dir: str = 'out/maddpg_train'
    """where log.json, curve.png and maddpg.pt go"""


def check(a: Args) -> list[str]:
    problems = []
    if a.total_steps < 0:
        problems.append('total_steps must be >= 0 (0 = no step budget)')
    if a.episodes < 1 or a.batch_size < 1 or a.buffer_size < a.batch_size:
        problems.append('episodes and batch_size must be >= 1 and buffer_size >= batch_size')
    if a.train_frequency < 1 or a.learning_starts < 0:
        problems.append('train_frequency must be >= 1 and learning_starts >= 0')
    if not (a.learning_rate > 0 and 0 <= a.gamma <= 1 and 0 < a.tau <= 1):
        problems.append('learning_rate > 0, gamma in [0, 1], tau in (0, 1]')
    if not (a.gumbel_temperature > 0 and 0 <= a.coverage_weight <= 1 and a.max_episode_time > 0):
        problems.append('gumbel_temperature > 0, coverage_weight in [0, 1], max_episode_time > 0')
    if a.suite not in ('base', 'complex'):
        problems.append(f'suite {a.suite!r} must be base or complex')
    if a.suite_seed == VALIDATION_SUITE_SEED or a.suite_seed == 0:
        problems.append('suite_seed 0 (evaluation) and 50 (validation) are not training seeds')
    if a.eval_every < 0 or a.eval_episodes < 1 or a.hidden < 1 or a.threads < 1:
        problems.append('eval_every >= 0, eval_episodes, hidden and threads >= 1')
    return problems


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env_cfg = FlatEnvConfig(suite=args.suite, suite_seed=args.suite_seed,
                            coverage_weight=args.coverage_weight,
                            max_episode_time=args.max_episode_time)
    env = FlatEnv(env_cfg)
    env.rng = np.random.default_rng(args.seed)
    val_env = FlatEnv(dataclasses.replace(env_cfg, suite_seed=VALIDATION_SUITE_SEED))
    # One agent per camera: every scenario of a suite has the same cameras.
    agents = len(generate(args.suite, args.suite_seed, 0).cameras)
    cfg = MaddpgConfig.for_env(env, agents, args.hidden)
    learner = Maddpg(cfg, lr=args.learning_rate, gamma=args.gamma, tau=args.tau,
                     temperature=args.gumbel_temperature)
    explorer = MaddpgController(learner.actors, explore=True, temperature=args.gumbel_temperature)
    greedy = MaddpgController(learner.actors)
    memory = ReplayBuffer(args.buffer_size, cfg, rng)

    episodes, validation = [], []
    t0, cpu0 = time.perf_counter(), time.process_time()
    joint_steps = updates = 0
    bar = tqdm(range(args.episodes), desc=f'train_maddpg seed {args.seed}', unit='ep', file=sys.stderr)
    for ep in bar:
        obs, _ = env.reset()
        explorer.reset()
        ep_reward, ep_len, done, info, losses = 0.0, 0, False, {}, []
        while not done:
            x, vec, action = explorer.step(obs)
            obs, reward, terminated, truncated, info = env.step(action)
            # The next input holds the action just taken as the agents' previous action.
            memory.add(x, vec, reward, explorer.inputs(obs), terminated and not args.bootstrap_at_end)
            done = terminated or truncated
            ep_reward += reward
            ep_len += 1
            joint_steps += 1
            if len(memory) >= args.learning_starts and joint_steps % args.train_frequency == 0:
                losses.append(learner.update(*memory.sample(args.batch_size)))
                updates += 1
        episodes.append({
            'episode': ep, 'reward': round(ep_reward, 4), 'mean_reward': round(ep_reward / ep_len, 4),
            'steps': ep_len, 'targets': len(info['target_ids']), 'vera': round(info['vera'], 4),
            'coverage': round(info['coverage'], 4), 'sim_time': round(info['sim_time'], 2),
            'cpu_s': round(time.process_time() - cpu0, 1),
            'critic_loss': round(float(np.mean([l['critic_loss'] for l in losses])), 5) if losses else None,
            'actor_loss': round(float(np.mean([l['actor_loss'] for l in losses])), 5) if losses else None})
        out_of_steps = bool(args.total_steps) and joint_steps >= args.total_steps
        final = out_of_steps or ep == args.episodes - 1
        # The last validation is always of the weights that are saved.
        if args.eval_every and ((ep + 1) % args.eval_every == 0 or ep == 0 or final):
            validation.append({'episode': ep, **validate(greedy, val_env, args.eval_episodes)})
        recent = episodes[-50:]
        bar.set_postfix(reward=f'{np.mean([e["mean_reward"] for e in recent]):.3f}',
                        vera=f'{np.mean([e["vera"] for e in recent]):.2f}',
                        steps=f'{np.mean([e["steps"] for e in recent]):.0f}')
        if out_of_steps:
            break
    bar.close()
    last = episodes[-100:]
    log = {'args': dataclasses.asdict(args), 'wall_s': round(time.perf_counter() - t0, 1),
           'cpu_s': round(time.process_time() - cpu0, 1), 'joint_steps': joint_steps,
           'stopped_by': 'total_steps' if args.total_steps and joint_steps >= args.total_steps
           else 'episodes',
           'updates': updates, 'command': command_line(args), 'validation': validation,
           'episodes': episodes,
           'final_mean_reward_last100': round(float(np.mean([e['mean_reward'] for e in last])), 4),
           'final_vera_last100': round(float(np.mean([e['vera'] for e in last])), 4)}
    save_actors(out / 'maddpg.pt', learner.actors,
                meta={'args': log['args'], 'command': log['command'], 'cpu_s': log['cpu_s']})
    (out / 'log.json').write_text(json.dumps(log, indent=1))
    plot_curve(log, out / 'curve.png')
    return log


def validate(controller: MaddpgController, env: FlatEnv, count: int) -> dict:
    """Greedy episodes on ``count`` scenarios spread over the suite, same noise streams each time."""
    n = len(env.cfg.scenarios) or SIZES[env.cfg.suite]
    records = [play(controller, env, seed=1000 + k, scenario=(k * n) // count) for k in range(count)]
    s = summarise(records)
    return {'vera': round(s['VERA'], 4), 'acr': round(s['ACR'], 4), 'steps': round(s['AS'], 2)}


def command_line(args: Args) -> str:
    return train_common.command_line(args, 'train_maddpg')


def plot_curve(log: dict, path: Path) -> None:
    plot_training_curve(log, path, (('mean_reward', 'mean reward per joint step (eq. 10)', None),
                                    ('vera', 'VERA at episode end (success rule)', 'vera'),
                                    ('steps', 'joint steps per episode', 'steps')),
                        f'flat MADDPG, seed {log["args"]["seed"]}, {len(log["episodes"])} episodes, '
                        f'{log["cpu_s"]:.0f} s CPU')


def main(argv=None) -> int:
    args = parse_dataclass_args(Args, argv, 'train_maddpg', __doc__.splitlines()[0], check)
    log = train(args)
    print(json.dumps({'out_dir': str(Path(args.out_dir).resolve()), 'cpu_s': log['cpu_s'],
                      'wall_s': log['wall_s'], 'joint_steps': log['joint_steps'],
                      'final_mean_reward_last100': log['final_mean_reward_last100'],
                      'final_vera_last100': log['final_vera_last100'],
                      'validation': log['validation'][-1] if log['validation'] else None}, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
