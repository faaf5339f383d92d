"""Train the LEA on many cameras at once: rule-controller demonstrations, then double DQN (DQfD).

    train_lea_dqfd --seed 1 --total-timesteps 2000000 --types compound --out-dir runs/lea_dqfd

CleanRL style, one loop that reads top to bottom, on ``lea_batch_env.BatchLeaEnv`` (N cameras on
one ``BatchSim``, EnvPool's recv/send):

1. **Demonstrations.** The rule controller (``policy.RulePolicy``, the baseline to beat) runs in
   the env for ``demo_decisions``; its transitions fill a demonstration buffer that is kept for
   the whole run (Hester et al. 2018, "Deep Q-learning from Demonstrations").
2. **Pre-training** on the demonstrations alone for ``pretrain_steps`` gradient steps: the double
   DQN TD loss plus the large-margin loss ``max_a [Q(s, a) + l(a_E, a)] - Q(s, a_E)``
   (``l`` = ``margin`` for a != a_E, 0 for a_E), which puts the rule's action on top of the
   greedy policy while the TD loss learns what it is worth.
3. **Reinforcement learning**: epsilon-greedy on the learned Q, one gradient step every
   ``train_every`` decisions on batches of which ``demo_fraction`` are demonstrations (the margin
   loss applies to those only, weighted ``margin_weight``).

A greedy validation through the full LeaRuntime and LocalExecutor (the code lea_node runs, on
rendered features) every ``eval_every`` decisions keeps the best checkpoint (success rate, then
shortest time to success). Training scenarios: base + complex mixed, suite seeds 100..999 only.

Writes, under ``out_dir``: ``lea_dqfd.pt`` (best weights, kind 'dqn'), ``lea_dqfd_last.pt``,
``training_log.json`` (arguments, command, curve, losses, validations, timing) and
``training_curve.png``.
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

from ptz_lea_node.action import ActionConfig, ActionSpace
from ptz_lea_node.policies import make_policy
from ptz_lea_node.qnet import MenuPolicy, QNetwork, QPolicy, save_menu_weights, save_weights
from ptz_lea_node.rule_menu import DEFAULT_ENTRY, RuleMenu
from ptz_lea_node.state import INPUTS, input_dim

from .lea_batch_env import BatchLeaConfig, BatchLeaEnv
from .lea_env import LeaEnvConfig
from .lea_reward import RewardConfig
from .train_common import (ReplayBuffer, common_problems, linear_schedule, parse_dataclass_args,
                           parse_seeds, parse_suites, run_main, seed_everything,
                           training_scenarios, validate, validation_cases, validation_key, wrap_up,
                           partial_log)


PROG = 'train_lea_dqfd'
TITLE = 'LEA DQfD ({a.types} actions, inputs {a.inputs}, rule menu {a.menu})'


@dataclass
class Args:
    exp_name: str = 'lea_dqfd'
    """name of the run (log only)"""
    seed: int = 1
    """seeds torch, numpy, python and the env"""
    total_timesteps: int = 2_000_000
    """environment decisions after the demonstrations (the RL budget)"""
    num_envs: int = 256
    """cameras (single-camera worlds) stepped together"""
    types: str = 'compound'
    """action types: 'paper' (7 one-axis types) or 'compound' (27: axes together)"""
    inputs: str = 'v2'
    """state vector: 'v1' (the paper's eq. 1 extended) or 'v2' (with the head/track context)"""
    learning_rate: float = 2.5e-4
    """Adam learning rate"""
    buffer_size: int = 1_000_000
    """agent replay buffer capacity (transitions)"""
    gamma: float = 0.95
    """discount, also the reward shaping's"""
    target_network_frequency: int = 1000
    """gradient steps between hard target network updates"""
    batch_size: int = 256
    """transitions per gradient step"""
    start_e: float = 0.1
    """exploration epsilon when RL starts"""
    end_e: float = 0.01
    """exploration epsilon at the end of the decay"""
    exploration_fraction: float = 0.5
    """share of total_timesteps over which epsilon decays"""
    train_every: int = 16
    """decisions per gradient step"""
    n_step: int = 3
    """n-step returns: rewards summed over n decisions, then the bootstrap gamma^n"""
    demo_decisions: int = 100_000
    """rule-controller decisions in the demonstration buffer"""
    demonstrator: str = 'rule_compound'
    """the demonstrations' controller: 'rule' or 'rule_compound' (compound types only)"""
    menu: bool = False
    """learn which entry of the rule menu (``ptz_lea_node.rule_menu``) acts, per decision,
    instead of a grid action: a residual on the rule (compound types; demonstrations: its
    rule_compound entry)"""
    pretrain_steps: int = 20_000
    """gradient steps on the demonstrations before RL"""
    demo_fraction: float = 0.2
    """share of each RL batch drawn from the demonstrations"""
    margin: float = 0.8
    """large-margin loss: the margin of the demonstrated action"""
    margin_weight: float = 1.0
    """weight of the large-margin loss"""
    hidden: int = 128
    """width of the Q-network's two hidden layers"""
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
    eval_suites: str = ''
    """suites of the validation cases ('' = the training suites), e.g. 'complex', where
    policies differ (base in view is solved by every controller)"""
    threads: int = 1
    """torch intra-op threads (the machine is shared)"""
    out_dir: str = 'runs/lea_dqfd'
    """where weights, log and curve go"""
    weights_out: str = ''
    """also copy the best weights here"""
    progress: bool = True
    """show a tqdm bar"""


def problems(args: Args) -> list[str]:
    out = common_problems(args)
    if args.types not in ('paper', 'compound'):
        out.append("--types must be 'paper' or 'compound'")
    if args.inputs not in INPUTS:
        out.append(f'--inputs must be one of {INPUTS}')
    if args.types == 'compound' and args.inputs == 'v1':
        out.append("--types compound needs --inputs v2 (v1 knows the paper's types only)")
    if not 0.0 <= args.demo_fraction < 1.0:
        out.append('--demo-fraction must be in [0, 1)')
    if args.demo_decisions < args.batch_size and (args.pretrain_steps or args.demo_fraction):
        out.append('--demo-decisions must be >= --batch-size when demonstrations are used')
    if args.train_every < 1 or args.n_step < 1:
        out.append('--train-every and --n-step must be >= 1')
    if args.eval_suites:
        try:
            parse_suites(args.eval_suites)
        except ValueError as exc:
            out.append(f'--eval-suites: {exc}')
    if args.menu and (args.types != 'compound' or args.demonstrator != 'rule_compound'):
        out.append('--menu needs --types compound and --demonstrator rule_compound')
    return out + demonstrator_problems(args)


def demonstrator_problems(args) -> list[str]:
    if args.demonstrator not in ('rule', 'rule_compound'):
        return ["--demonstrator must be 'rule' or 'rule_compound'"]
    if args.demonstrator == 'rule_compound' and args.types != 'compound':
        return ['--demonstrator rule_compound needs --types compound']
    return []


def parse_args(argv=None) -> Args:
    return parse_dataclass_args(Args, argv, 'train_lea_dqfd', __doc__.split('\n\n')[0], problems)


class Episodes:
    """Return, length and success of every finished training episode (``bin_episodes`` rows)."""

    def __init__(self, n: int):
        self.ret, self.len = np.zeros(n), np.zeros(n, dtype=int)
        self.rows = {'step': [], 'return': [], 'length': [], 'success': []}

    def add(self, step: int, tr) -> None:
        np.add.at(self.ret, tr.ids, tr.reward)
        np.add.at(self.len, tr.ids, 1)
        for i, ok in zip(tr.ids[tr.ended].tolist(), tr.success[tr.ended].tolist()):
            self.rows['step'].append(step)
            self.rows['return'].append(round(float(self.ret[i]), 4))
            self.rows['length'].append(int(self.len[i]))
            self.rows['success'].append(bool(ok))
            self.ret[i], self.len[i] = 0.0, 0

    def recent_success(self, n: int = 500) -> float:
        s = self.rows['success'][-n:]
        return float(np.mean(s)) if s else 0.0


def td_and_margin(q, target, batch, gamma: float, margin: float, demo: torch.Tensor | None):
    """Double DQN TD loss, and the large-margin loss on the rows ``demo`` marks (or 0). The
    batch's last column is each row's bootstrap discount (gamma^n of an n-step return; empty:
    ``gamma``)."""
    obs, act, rew, nxt, done, disc = batch
    disc = disc[:, 0] if disc.numel() else torch.full_like(rew, gamma)
    with torch.no_grad():
        best = q(nxt).argmax(1, keepdim=True)
        td_target = rew + disc * target(nxt).gather(1, best).squeeze(1) * (1.0 - done)
    qs = q(obs)
    taken = qs.gather(1, act[:, None]).squeeze(1)
    td = F.smooth_l1_loss(taken, td_target)
    if demo is None or not bool(demo.any()):
        return td, torch.zeros(())
    l = torch.full_like(qs, margin)
    l.scatter_(1, act[:, None], 0.0)
    jm = ((qs + l).max(1).values - taken)[demo].mean()
    return td, jm


class NStep:
    """Turns each world's 1-step transitions into n-step ones (r_t + ... + gamma^(n-1) r_(t+n-1),
    the state n decisions on, and whether the episode ended in between), world by world.
    ``add`` returns (obs, action, return, next obs, done, discount gamma^k, params of the first
    transition or None), or None when no window closed."""

    def __init__(self, n: int, gamma: float, worlds: int):
        self.n, self.gamma = n, gamma
        self.open: list[list] = [[] for _ in range(worlds)]

    def add(self, tr) -> tuple | None:
        out = []
        params = getattr(tr, 'params', None)
        for k in range(len(tr.reward)):
            i = int(tr.ids[k])
            q = self.open[i]
            if q and not np.array_equal(q[-1][3], tr.obs[k]):
                # Not the same episode: its world was drawn anew with the task running.
                while q:
                    out.append(self._first(q))
                    q.pop(0)
            q.append((tr.obs[k], int(tr.action[k]), float(tr.reward[k]), tr.next_obs[k],
                      bool(tr.terminal[k]), None if params is None else params[k]))
            if tr.ended[k]:
                while q:                       # flush: shorter returns up to the episode's end
                    out.append(self._first(q))
                    q.pop(0)
            elif len(q) == self.n:
                out.append(self._first(q))
                q.pop(0)
        if not out:
            return None
        obs, act, ret, nxt, done, disc, par = zip(*out)
        return (np.stack(obs), np.asarray(act), np.asarray(ret), np.stack(nxt),
                np.asarray(done, np.float32), np.asarray(disc, np.float32),
                None if any(p is None for p in par) else np.stack(par))

    def _first(self, q: list) -> tuple:
        ret, g = 0.0, 1.0
        for obs, act, r, nxt, done, _ in q:
            ret += g * r
            g *= self.gamma
            if done:
                break
        return q[0][0], q[0][1], ret, nxt, float(done), g, q[0][5]


def cat_batches(a, b):
    return tuple(torch.cat([x, y]) for x, y in zip(a, b))


def train(args: Args) -> dict:
    rng = seed_everything(args.seed, args.threads)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    action_cfg = ActionConfig(types=args.types)
    space = ActionSpace(action_cfg)
    env_cfg = BatchLeaConfig(env=LeaEnvConfig(reward=RewardConfig(gamma=args.gamma),
                                              render_features=False),
                             inputs=args.inputs, num_envs=args.num_envs)
    suites = parse_suites(args.suites)
    env = BatchLeaEnv(training_scenarios(suites, parse_seeds(args.suite_seeds)), space, env_cfg,
                      seed=args.seed)
    val_cases = validation_cases(args.eval_cases, parse_suites(args.eval_suites) if args.eval_suites else suites)
    dim = input_dim(args.inputs)
    menu = RuleMenu(space) if args.menu else None
    n_out = len(menu) if menu else space.n
    q = QNetwork(dim, n_out, args.hidden)
    target = QNetwork(dim, n_out, args.hidden)
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=args.learning_rate)
    demo_rb = ReplayBuffer(max(args.demo_decisions, 1), dim, rng, param_dim=1)
    rb = ReplayBuffer(args.buffer_size, dim, rng, param_dim=1)
    nstep = NStep(args.n_step, args.gamma, args.num_envs)

    def store(buffer, tr) -> None:
        if menu is not None and tr.params is not None:   # learn the entry, not its grid action
            tr = dataclasses.replace(tr, action=tr.params[:, 0].astype(np.int64))
        b = nstep.add(tr)
        if b is not None:
            obs, act, ret, nxt, done, disc, _ = b
            buffer.add(obs, nxt, act, ret, done, disc[:, None])
    def send(ids, choice) -> None:
        """Grid actions (index per world) or, with the menu, its entries' actions."""
        if menu is None:
            env.send(ids, choice)
            return
        acts = [space.index(menu.action(int(k), s, h)) for k, (s, h) in zip(choice, env.states(ids))]
        env.send(ids, acts, params=np.asarray(choice, np.float32)[:, None])

    def save(path, extra: dict) -> None:
        if menu is None:
            save_weights(path, q, action_cfg, args.hidden, {**meta, **extra}, inputs=args.inputs)
        else:
            save_menu_weights(path, q, action_cfg, menu.names, args.hidden, {**meta, **extra},
                              inputs=args.inputs)

    def greedy():
        return QPolicy(q, space, args.inputs) if menu is None else MenuPolicy(q, menu, args.inputs)
    log = {'args': dataclasses.asdict(args), 'algorithm': 'dqfd', 'action_types': args.types,
           'inputs': args.inputs, 'action_durations': list(space.durations), 'losses': [],
           'validation': [], 'wall_s': 0.0, 'phases': {}}
    meta = {'seed': args.seed, 'total_timesteps': args.total_timesteps, 'suites': args.suites,
            'suite_seeds': args.suite_seeds, 'types': args.types, 'inputs': args.inputs,
            'algorithm': 'DQfD: rule demonstrations, margin pre-training, double DQN (dueling MLP)'
                         + (' over the rule menu' if menu else '')}
    episodes = Episodes(args.num_envs)
    t0 = time.perf_counter()
    best_key, best_step = None, -1
    grad_steps = 0

    def gradient_step(rl: bool) -> tuple[float, float]:
        nonlocal grad_steps
        if rl:
            n_demo = int(round(args.batch_size * args.demo_fraction)) if len(demo_rb) else 0
            batch = rb.sample(args.batch_size - n_demo)
            demo = torch.zeros(args.batch_size - n_demo, dtype=torch.bool)
            if n_demo:
                batch = cat_batches(batch, demo_rb.sample(n_demo))
                demo = torch.cat([demo, torch.ones(n_demo, dtype=torch.bool)])
        else:
            batch = demo_rb.sample(args.batch_size)
            demo = torch.ones(args.batch_size, dtype=torch.bool)
        td, jm = td_and_margin(q, target, batch, args.gamma, args.margin, demo)
        loss = td + args.margin_weight * jm
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(q.parameters(), args.max_grad_norm)
        opt.step()
        grad_steps += 1
        if grad_steps % args.target_network_frequency == 0:
            target.load_state_dict(q.state_dict())
        return td.item(), jm.item()

    def validation(step: int, eps: float) -> None:
        nonlocal best_key, best_step
        q.eval()
        tv = time.perf_counter()
        v = validate(greedy(), space, val_cases)
        v['validation_wall_s'] = round(time.perf_counter() - tv, 1)
        q.train()
        v.update(step=step, wall_s=round(time.perf_counter() - t0, 1), epsilon=round(eps, 3))
        log['validation'].append(v)
        if best_key is None or validation_key(v) > best_key:
            best_key, best_step = validation_key(v), step
            save(out / 'lea_dqfd.pt', {'validation': v, 'step': step})
        tqdm.write(json.dumps(v), file=sys.stderr)
        partial_log(log, episodes, args, Args, PROG, out, TITLE.format(a=args), t0)

    # 1. demonstrations: the rule controller drives every camera
    rule = make_policy(args.demonstrator, space)
    first = menu.names.index(DEFAULT_ENTRY) if menu else 0
    while len(demo_rb) < args.demo_decisions:
        ids, _, tr = env.recv()
        store(demo_rb, tr)
        episodes.add(0, tr)
        if menu is None:
            env.send(ids, [space.index(rule.act(s, h)) for s, h in env.states(ids)])
        else:
            send(ids, np.full(len(ids), first))
    log['phases']['demonstrations'] = {'decisions': env.decisions, 'wall_s': round(time.perf_counter() - t0, 1),
                                       'rule_success': episodes.recent_success(10 ** 9) if args.demo_decisions else None}
    # 2. pre-training on the demonstrations alone
    for k in range(args.pretrain_steps):
        td, jm = gradient_step(rl=False)
        if k % 500 == 0:
            log['losses'].append((0, round(td, 5), round(jm, 5)))
    log['phases']['pretraining'] = {'gradient_steps': args.pretrain_steps,
                                    'wall_s': round(time.perf_counter() - t0, 1)}
    validation(0, args.start_e)
    # 3. reinforcement learning, demonstrations kept in every batch
    start = env.decisions
    bar = tqdm(total=args.total_timesteps, disable=not args.progress, unit='dec', dynamic_ncols=True,
               desc='train_lea_dqfd')
    next_eval, next_train, step, eps = args.eval_every, args.batch_size, 0, args.start_e
    td = jm = 0.0
    while step < args.total_timesteps:
        ids, obs, tr = env.recv()
        store(rb, tr)
        episodes.add(step, tr)
        eps = linear_schedule(args.start_e, args.end_e,
                              int(args.exploration_fraction * args.total_timesteps), step)
        with torch.no_grad():
            actions = q(torch.as_tensor(obs)).argmax(1).numpy()
        explore = rng.random(len(ids)) < eps
        actions = np.where(explore, rng.integers(0, n_out, len(ids)), actions)
        send(ids, actions)
        step = env.decisions - start
        bar.update(len(ids))
        while len(rb) >= args.batch_size and step >= next_train:
            next_train += args.train_every
            td, jm = gradient_step(rl=True)
            if grad_steps % 2000 == 0:
                log['losses'].append((step, round(td, 5), round(jm, 5)))
        if step >= next_eval or step >= args.total_timesteps:
            next_eval += args.eval_every
            validation(step, eps)
            bar.set_postfix(eps=f'{eps:.3f}', val_success=f'{log["validation"][-1]["success_rate"]:.2f}',
                            train_success=f'{episodes.recent_success():.2f}')
    bar.close()
    save(out / 'lea_dqfd_last.pt', {'step': step})
    log['gradient_steps'] = grad_steps
    return wrap_up(log, episodes, args, Args, PROG, out, TITLE.format(a=args), t0, step,
                   best_key, best_step, 'lea_dqfd.pt')


def main(argv=None) -> int:
    return run_main(parse_args, train, argv)


if __name__ == '__main__':
    sys.exit(main())
