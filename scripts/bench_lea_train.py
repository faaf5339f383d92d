#!/usr/bin/env python3
"""LEA training throughput, printed as JSON (medians over repeats, measured in one run, so the
ratios compare like with like on a shared machine):

    source scripts/env.sh && python scripts/bench_lea_train.py [--quick]

- ``serial_lea_env``: decisions per second of the old training env, 16 ``LeaEnv`` in a gymnasium
  ``SyncVectorEnv`` (one World each, rendered features), with random actions (which lose the
  target and reset often) and with the rule controller's: what ``train_lea`` steps (164
  decisions/s in its shipped log, learner included);
- ``batch_lea_env``: decisions per second of ``BatchLeaEnv`` (``--num-envs`` cameras on one
  ``BatchSim``, perception in arrays), with random actions and with the rule controller's
  (which builds a ``HeadState`` per decision in Python);
- ``learner``: gradient steps per second of the DQfD learner (double DQN + margin loss, batch
  256, dueling MLP) at the shipped network size;
- ``two_processes``: the batch env with random actions in two processes at once (the machine's
  two cores), decisions per second summed.

Every env draws training scenarios (base + complex, suite seed 101). Ratios are against the
serial env of the same run with the same policy.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import statistics
import time

import numpy as np


def _scenarios():
    from ptz_lab.train_common import training_scenarios
    return training_scenarios(['base', 'complex'], [101])


def serial(decisions: int, policy: str = 'random') -> float:
    import gymnasium as gym
    from ptz_lab.lea_env import LeaEnv, LeaEnvConfig
    from ptz_lea_node.policy import RulePolicy
    sc = _scenarios()
    envs = gym.vector.SyncVectorEnv([lambda: LeaEnv(sc, LeaEnvConfig())] * 16,
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    rng = np.random.default_rng(0)
    envs.reset(seed=0)
    n = envs.single_action_space.n
    space = envs.envs[0].space
    rule = RulePolicy(space)
    t0 = time.perf_counter()
    done = 0
    while done < decisions:
        if policy == 'rule':
            acts = [space.index(rule.act(e.state, e.sim.world.head_state(e.sim.cam))) for e in envs.envs]
        else:
            acts = rng.integers(n, size=16)
        envs.step(np.asarray(acts))
        done += 16
    return done / (time.perf_counter() - t0)


def batch(decisions: int, num_envs: int, policy: str, seed: int = 0) -> float:
    from ptz_lab.lea_batch_env import BatchLeaConfig, BatchLeaEnv
    from ptz_lea_node.action import ActionConfig, ActionSpace
    from ptz_lea_node.policy import RulePolicy
    space = ActionSpace(ActionConfig(types='compound'))
    env = BatchLeaEnv(_scenarios(), space, BatchLeaConfig(num_envs=num_envs), seed=seed)
    rule = RulePolicy(space)
    rng = np.random.default_rng(seed)
    for _ in range(50):                       # past the first frames of the worlds
        ids, _, _ = env.recv()
        env.send(ids, rng.integers(space.n, size=len(ids)))
    start, t0 = env.decisions, time.perf_counter()
    while env.decisions - start < decisions:
        ids, _, _ = env.recv()
        if policy == 'rule':
            env.send(ids, [space.index(rule.act(s, h)) for s, h in env.states(ids)])
        else:
            env.send(ids, rng.integers(space.n, size=len(ids)))
    return (env.decisions - start) / (time.perf_counter() - t0)


def learner(steps: int, hidden: int) -> float:
    import torch
    from ptz_lab.train_common import ReplayBuffer
    from ptz_lab.train_lea_dqfd import td_and_margin
    from ptz_lea_node.qnet import QNetwork
    from ptz_lea_node.state import input_dim
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    dim, n = input_dim('v2'), 27 * 4
    q, target = QNetwork(dim, n, hidden), QNetwork(dim, n, hidden)
    opt = torch.optim.Adam(q.parameters(), lr=2.5e-4)
    rb = ReplayBuffer(50_000, dim, rng)
    x = rng.standard_normal((50_000, dim)).astype(np.float32)
    rb.add(x, x, rng.integers(n, size=50_000), rng.standard_normal(50_000), np.zeros(50_000))
    demo = torch.zeros(256, dtype=torch.bool)
    demo[:51] = True
    t0 = time.perf_counter()
    for _ in range(steps):
        td, jm = td_and_margin(q, target, rb.sample(256), 0.95, 0.8, demo)
        opt.zero_grad()
        (td + jm).backward()
        torch.nn.utils.clip_grad_norm_(q.parameters(), 10.0)
        opt.step()
    return steps / (time.perf_counter() - t0)


def _worker(args):
    decisions, num_envs, seed = args
    return batch(decisions, num_envs, 'random', seed)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--quick', action='store_true', help='fewer decisions, one repeat')
    ap.add_argument('--num-envs', type=int, default=256, help='cameras of the batch env')
    ap.add_argument('--hidden', type=int, default=128, help="the learner's hidden width")
    a = ap.parse_args()
    reps = 1 if a.quick else 3
    n_serial, n_batch, n_steps = (300, 3000, 200) if a.quick else (1000, 20000, 1000)
    med = lambda f: statistics.median(f() for _ in range(reps))
    t0 = time.perf_counter()
    out = {'machine': {'cpus': os.cpu_count(), 'python': platform.python_version()},
           'repeats': reps, 'num_envs': a.num_envs}
    s = med(lambda: serial(n_serial))
    out['serial_lea_env_random_decisions_per_s'] = round(s, 1)
    s_rule = med(lambda: serial(n_serial, 'rule'))
    out['serial_lea_env_rule_decisions_per_s'] = round(s_rule, 1)
    r = med(lambda: batch(n_batch, a.num_envs, 'random'))
    out['batch_lea_env_random_decisions_per_s'] = round(r, 1)
    ru = med(lambda: batch(n_batch, a.num_envs, 'rule'))
    out['batch_lea_env_rule_decisions_per_s'] = round(ru, 1)
    out['learner_gradient_steps_per_s'] = round(med(lambda: learner(n_steps, a.hidden)), 1)
    with mp.get_context('fork').Pool(2) as pool:
        t1 = time.perf_counter()
        rates = pool.map(_worker, [(n_batch, a.num_envs, 1), (n_batch, a.num_envs, 2)])
        out['two_processes_wall_s'] = round(time.perf_counter() - t1, 1)
    out['batch_lea_env_two_processes_decisions_per_s'] = round(sum(rates), 1)
    out['ratio_batch_random_to_serial_random'] = round(r / s, 2)
    out['ratio_batch_rule_to_serial_rule'] = round(ru / s_rule, 2)
    out['ratio_two_processes_to_serial_random'] = round(sum(rates) / s, 2)
    out['wall_s'] = round(time.perf_counter() - t0, 1)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
