"""Train the LEA with a continuous duration on many cameras at once: MP-DQN from rule
demonstrations.

    train_lea_mpdqn --seed 1 --total-timesteps 2000000 --types compound --out-dir runs/lea_mpdqn

The hybrid-action variant of ``train_lea_dqfd`` (same env, ``lea_batch_env.BatchLeaEnv``, same
three phases, same validation and outputs), with MP-DQN (``pqnet``: an actor gives every type its
duration parameter u_k, a multi-pass Q-network values each type given only its own u_k)
instead of a duration grid:

1. **Demonstrations**: the rule controller's (type, duration) with u = the duration on the
   actor's log scale (``action.DurationScale.u``), for every type.
2. **Pre-training**: the Q-network's TD loss plus the large-margin loss over types at the
   demonstrated parameters, and the actor cloned to the demonstrated duration of the
   demonstrated type (squared error on u_{a_E}).
3. **RL**: P-DQN updates (the Q-network on replayed parameters, the actor climbing
   sum_k Q(s, x(s))_k), the margin and cloning losses kept on the demonstration rows of each
   batch; exploration: epsilon random types and parameters, Gaussian noise on the actor's u.

Writes ``lea_mpdqn.pt`` (best, kind 'pdqn' with ``multipass``), ``lea_mpdqn_last.pt``,
``training_log.json`` and ``training_curve.png`` under ``out_dir``.
"""
from __future__ import annotations

import dataclasses
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from ptz_lea_node.action import ActionConfig, ActionSpace, DurationScale
from ptz_lea_node.policies import make_policy
from ptz_lea_node.pqnet import ParamActor, ParamQNetwork, PDQNPolicy, save_pdqn_weights
from ptz_lea_node.state import INPUTS, input_dim

from .lea_batch_env import BatchLeaConfig, BatchLeaEnv
from .lea_env import LeaEnvConfig
from .lea_reward import RewardConfig
from .train_common import (ReplayBuffer, common_problems, linear_schedule, parse_dataclass_args,
                           parse_seeds, parse_suites, run_main, seed_everything,
                           training_scenarios, validate, validation_cases, validation_key, wrap_up,
                           partial_log)
from .train_lea_dqfd import Episodes, NStep, demonstrator_problems
from .train_lea_pdqn import soft_update


PROG = 'train_lea_mpdqn'
TITLE = 'LEA MP-DQN ({a.types} actions, inputs {a.inputs})'


@dataclass
class Args:
    exp_name: str = 'lea_mpdqn'
    """name of the run (log only)"""
    seed: int = 1
    """seeds torch, numpy, python and the env"""
    total_timesteps: int = 2_000_000
    """environment decisions after the demonstrations (the RL budget)"""
    num_envs: int = 256
    """cameras (single-camera worlds) stepped together"""
    types: str = 'compound'
    """action types: 'paper' (7) or 'compound' (27)"""
    inputs: str = 'v2'
    """state vector ('v2': with the head/track context)"""
    learning_rate: float = 2.5e-4
    """Adam learning rate of the Q-network"""
    actor_learning_rate: float = 1e-4
    """Adam learning rate of the actor"""
    buffer_size: int = 1_000_000
    """agent replay buffer capacity"""
    gamma: float = 0.95
    """discount, also the reward shaping's"""
    tau: float = 0.005
    """Polyak rate of the target networks"""
    batch_size: int = 256
    """transitions per gradient step"""
    start_e: float = 0.05
    """probability of a random type and parameters when RL starts"""
    end_e: float = 0.01
    """... at the end of the decay"""
    start_noise: float = 0.2
    """std of the Gaussian noise on the actor's u when RL starts"""
    end_noise: float = 0.05
    """... at the end of the decay"""
    exploration_fraction: float = 0.5
    """share of total_timesteps over which exploration decays"""
    train_every: int = 16
    """decisions per gradient step"""
    n_step: int = 3
    """n-step returns"""
    demo_decisions: int = 100_000
    """rule-controller decisions in the demonstration buffer"""
    demonstrator: str = 'rule_compound'
    """the demonstrations' controller: 'rule' or 'rule_compound' (compound types only)"""
    pretrain_steps: int = 20_000
    """gradient steps on the demonstrations before RL"""
    demo_fraction: float = 0.1
    """share of each RL batch drawn from the demonstrations"""
    margin: float = 0.8
    """large-margin loss over types: the margin of the demonstrated type"""
    margin_weight: float = 1.0
    """weight of the large-margin loss"""
    clone_weight: float = 1.0
    """weight of the actor's cloning loss on demonstrations"""
    hidden: int = 128
    """width of the hidden layers"""
    max_grad_norm: float = 10.0
    """gradient clipping norm"""
    suites: str = 'base,complex'
    """suites the training scenarios come from, mixed"""
    suite_seeds: str = '101,102,103,104,105,106'
    """suite seeds of the training scenarios (100..999 only)"""
    eval_every: int = 250_000
    """decisions between validations"""
    eval_cases: int = 100
    """validation cases (in view, seed 50, split over the suites)"""
    threads: int = 1
    """torch intra-op threads"""
    out_dir: str = 'runs/lea_mpdqn'
    """where weights, log and curve go"""
    weights_out: str = ''
    """also copy the best weights here"""
    progress: bool = True
    """show a tqdm bar"""


def problems(args: Args) -> list[str]:
    out = common_problems(args)
    if args.types not in ('paper', 'compound'):
        out.append("--types must be 'paper' or 'compound'")
    if args.inputs not in INPUTS or (args.types == 'compound' and args.inputs == 'v1'):
        out.append(f'--inputs must be one of {INPUTS} (v2 for compound types)')
    if not 0.0 <= args.demo_fraction < 1.0 or args.train_every < 1 or args.n_step < 1:
        out.append('--demo-fraction in [0, 1), --train-every and --n-step >= 1')
    return out + demonstrator_problems(args)


def parse_args(argv=None) -> Args:
    return parse_dataclass_args(Args, argv, 'train_lea_mpdqn', __doc__.split('\n\n')[0], problems)


def q_loss(nets, batch, demo, args: Args) -> torch.Tensor:
    """TD loss of the multi-pass Q-network on replayed parameters, plus the margin over types
    on the ``demo`` rows."""
    q, q_t, actor, actor_t = nets
    obs, kind, ret, nxt, done, extra = batch
    u, disc = extra[:, :-1], extra[:, -1]
    with torch.no_grad():
        q_next = q_t(nxt, actor_t(nxt)).max(1).values
        td_target = ret + disc * q_next * (1.0 - done)
    qs = q(obs, u)
    taken = qs.gather(1, kind[:, None]).squeeze(1)
    loss = F.smooth_l1_loss(taken, td_target)
    if bool(demo.any()):
        l = torch.full_like(qs, args.margin)
        l.scatter_(1, kind[:, None], 0.0)
        loss = loss + args.margin_weight * ((qs + l).max(1).values - taken)[demo].mean()
    return loss


def actor_loss(nets, batch, demo, args: Args) -> torch.Tensor:
    """Minus the summed Q of the actor's parameters (the Q-network held fixed), plus cloning
    of the demonstrated type's duration on the ``demo`` rows."""
    q, _, actor, _ = nets
    obs, kind, _, _, _, extra = batch
    x = actor(obs)
    loss = -q(obs, x).sum(1).mean()
    if bool(demo.any()):
        k = kind[demo][:, None]
        loss = loss + args.clone_weight * F.mse_loss(x[demo].gather(1, k).squeeze(1),
                                                     extra[demo, :-1].gather(1, k).squeeze(1))
    return loss


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    action_cfg = ActionConfig(types=args.types)
    space = ActionSpace(action_cfg)
    scale = DurationScale(space.durations[0], space.durations[-1])
    K = space.num_types
    env_cfg = BatchLeaConfig(env=LeaEnvConfig(reward=RewardConfig(gamma=args.gamma),
                                              render_features=False),
                             inputs=args.inputs, num_envs=args.num_envs)
    suites = parse_suites(args.suites)
    env = BatchLeaEnv(training_scenarios(suites, parse_seeds(args.suite_seeds)), space, env_cfg,
                      seed=args.seed)
    val_cases = validation_cases(args.eval_cases, suites)
    dim = input_dim(args.inputs)
    actor, actor_t = ParamActor(dim, K, args.hidden), ParamActor(dim, K, args.hidden)
    q = ParamQNetwork(dim, K, args.hidden, multipass=True)
    q_t = ParamQNetwork(dim, K, args.hidden, multipass=True)
    actor_t.load_state_dict(actor.state_dict())
    q_t.load_state_dict(q.state_dict())
    opt_q = torch.optim.Adam(q.parameters(), lr=args.learning_rate)
    opt_a = torch.optim.Adam(actor.parameters(), lr=args.actor_learning_rate)
    nets = (q, q_t, actor, actor_t)
    # Params column: every type's u, then the row's bootstrap discount (n-step).
    demo_rb = ReplayBuffer(max(args.demo_decisions, 1), dim, rng, param_dim=K + 1)
    rb = ReplayBuffer(args.buffer_size, dim, rng, param_dim=K + 1)
    nstep = NStep(args.n_step, args.gamma, args.num_envs)
    log = {'args': dataclasses.asdict(args), 'algorithm': 'mpdqn', 'action_types': args.types,
           'inputs': args.inputs, 'duration_range': [scale.d_min, scale.d_max], 'losses': [],
           'validation': [], 'wall_s': 0.0, 'phases': {}}
    meta = {'seed': args.seed, 'total_timesteps': args.total_timesteps, 'suites': args.suites,
            'suite_seeds': args.suite_seeds, 'types': args.types, 'inputs': args.inputs,
            'algorithm': 'MP-DQN from rule demonstrations (margin + cloning), continuous duration'}
    episodes = Episodes(args.num_envs)
    t0 = time.perf_counter()
    best_key, best_step = None, -1

    def store(buffer, tr) -> None:
        b = nstep.add(tr)
        if b is not None:
            obs, act, ret, nxt, done, disc, par = b
            buffer.add(obs, nxt, act, ret, done, np.concatenate([par, disc[:, None]], 1))

    def gradient_step(rl: bool) -> tuple[float, float]:
        if rl:
            n_demo = int(round(args.batch_size * args.demo_fraction))
            batch = rb.sample(args.batch_size - n_demo)
            demo = torch.zeros(args.batch_size - n_demo, dtype=torch.bool)
            if n_demo:
                d = demo_rb.sample(n_demo)
                batch = tuple(torch.cat([x, y]) for x, y in zip(batch, d))
                demo = torch.cat([demo, torch.ones(n_demo, dtype=torch.bool)])
        else:
            batch = demo_rb.sample(args.batch_size)
            demo = torch.ones(args.batch_size, dtype=torch.bool)
        loss_q = q_loss(nets, batch, demo, args)
        opt_q.zero_grad()
        loss_q.backward()
        torch.nn.utils.clip_grad_norm_(q.parameters(), args.max_grad_norm)
        opt_q.step()
        # The actor's step leaves gradients on Q; opt_q.zero_grad() clears them next time.
        loss_a = actor_loss(nets, batch, demo, args)
        opt_a.zero_grad()
        loss_a.backward()
        torch.nn.utils.clip_grad_norm_(actor.parameters(), args.max_grad_norm)
        opt_a.step()
        soft_update(q_t, q, args.tau)
        soft_update(actor_t, actor, args.tau)
        return loss_q.item(), loss_a.item()

    def validation(step: int, eps: float) -> None:
        nonlocal best_key, best_step
        actor.eval()
        q.eval()
        tv = time.perf_counter()
        v = validate(PDQNPolicy(actor, q, scale, space, args.inputs), space, val_cases)
        v['validation_wall_s'] = round(time.perf_counter() - tv, 1)
        actor.train()
        q.train()
        v.update(step=step, wall_s=round(time.perf_counter() - t0, 1), epsilon=round(eps, 3))
        log['validation'].append(v)
        if best_key is None or validation_key(v) > best_key:
            best_key, best_step = validation_key(v), step
            save_pdqn_weights(out / 'lea_mpdqn.pt', actor, q, scale, action_cfg, args.hidden,
                              {**meta, 'validation': v, 'step': step}, inputs=args.inputs)
        tqdm.write(json.dumps(v), file=sys.stderr)
        partial_log(log, episodes, args, Args, PROG, out, TITLE.format(a=args), t0)

    # 1. demonstrations: the rule controller's (type, duration), u for every type
    rule = make_policy(args.demonstrator, space)
    while len(demo_rb) < args.demo_decisions:
        ids, obs, tr = env.recv()
        if len(tr.reward):
            store(demo_rb, tr)
        episodes.add(0, tr)
        acts = [rule.act(s, h) for s, h in env.states(ids)]
        kinds = np.array([int(a.type) for a in acts])
        secs = np.array([a.duration for a in acts])
        u = np.repeat(scale.u(secs)[:, None], K, axis=1).astype(np.float32)
        env.send(ids, kinds, secs, params=u)
    log['phases']['demonstrations'] = {'decisions': env.decisions, 'wall_s': round(time.perf_counter() - t0, 1),
                                       'rule_success': episodes.recent_success(10 ** 9)}
    # 2. pre-training on the demonstrations alone
    for k in range(args.pretrain_steps):
        lq, la = gradient_step(rl=False)
        if k % 500 == 0:
            log['losses'].append((0, round(lq, 5), round(la, 5)))
    log['phases']['pretraining'] = {'gradient_steps': args.pretrain_steps,
                                    'wall_s': round(time.perf_counter() - t0, 1)}
    validation(0, args.start_e)
    # 3. RL
    start = env.decisions
    bar = tqdm(total=args.total_timesteps, disable=not args.progress, unit='dec', dynamic_ncols=True,
               desc='train_lea_mpdqn')
    decay = int(args.exploration_fraction * args.total_timesteps)
    next_eval, next_train, step, eps, grad_steps = args.eval_every, args.batch_size, 0, args.start_e, 0
    while step < args.total_timesteps:
        ids, obs, tr = env.recv()
        if len(tr.reward):
            store(rb, tr)
        episodes.add(step, tr)
        eps = linear_schedule(args.start_e, args.end_e, decay, step)
        noise = linear_schedule(args.start_noise, args.end_noise, decay, step)
        with torch.no_grad():
            x = torch.as_tensor(obs)
            u = actor(x)
            kinds = q(x, u).argmax(1).numpy()
        u = np.clip(u.numpy() + noise * rng.standard_normal(u.shape), -1, 1).astype(np.float32)
        explore = rng.random(len(ids)) < eps
        kinds = np.where(explore, rng.integers(0, K, len(ids)), kinds)
        u[explore] = rng.uniform(-1, 1, (int(explore.sum()), K))
        secs = scale.seconds(u[np.arange(len(ids)), kinds])
        env.send(ids, kinds, secs, params=u)
        step = env.decisions - start
        bar.update(len(ids))
        while len(rb) >= args.batch_size and step >= next_train:
            next_train += args.train_every
            lq, la = gradient_step(rl=True)
            grad_steps += 1
            if grad_steps % 2000 == 0:
                log['losses'].append((step, round(lq, 5), round(la, 5)))
        if step >= next_eval or step >= args.total_timesteps:
            next_eval += args.eval_every
            validation(step, eps)
    bar.close()
    save_pdqn_weights(out / 'lea_mpdqn_last.pt', actor, q, scale, action_cfg, args.hidden,
                      {**meta, 'step': step}, inputs=args.inputs)
    log['gradient_steps'] = grad_steps + args.pretrain_steps
    return wrap_up(log, episodes, args, Args, PROG, out, TITLE.format(a=args), t0, step,
                   best_key, best_step, 'lea_mpdqn.pt')


def main(argv=None) -> int:
    return run_main(parse_args, train, argv)


if __name__ == '__main__':
    sys.exit(main())
