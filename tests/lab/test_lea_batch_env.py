"""The batched LEA training env: EnvPool's recv/send contract, observations inside their
bounds, seeded, and able to tell a good controller from a naive one; its per-head BatchSim
commands; the DQfD trainer's n-step returns and margin loss."""
import numpy as np
import pytest
import torch

from ptz_lab.lea_batch_env import BatchLeaConfig, BatchLeaEnv
from ptz_lab.lea_cases import single_camera
from ptz_lab.train_lea_dqfd import NStep, td_and_margin
from ptz_lea_node.action import ActionConfig, ActionSpace
from ptz_lea_node.policy import RulePolicy
from ptz_lea_node.qnet import QNetwork
from ptz_lea_node.state import input_bounds
from ptz_sim_node.batch import BatchSim
from ptz_sim_node.suites import generate

SCENARIOS = ([single_camera(generate('base', 9, i), c) for i in range(0, 150, 15) for c in range(3)]
             + [single_camera(generate('complex', 9, i), c) for i in range(0, 100, 10) for c in range(3)])
SPACE = ActionSpace(ActionConfig(types='compound'))


def run(env, decisions, policy):
    rng = np.random.default_rng(0)
    trs = []
    while env.decisions < decisions:
        ids, obs, tr = env.recv()
        trs.append((ids.copy(), obs.copy(), tr))
        if policy == 'rule':
            rule = RulePolicy(SPACE)
            acts = [SPACE.index(rule.act(s, h)) for s, h in env.states(ids)]
        else:
            acts = rng.integers(SPACE.n, size=len(ids))
        env.send(ids, acts)
    return trs


def test_recv_send_contract_bounds_and_seeding():
    lo, hi = input_bounds('v2')
    a = run(BatchLeaEnv(SCENARIOS, SPACE, BatchLeaConfig(num_envs=16), seed=3), 300, 'random')
    b = run(BatchLeaEnv(SCENARIOS, SPACE, BatchLeaConfig(num_envs=16), seed=3), 300, 'random')
    for (ia, oa, ta), (ib, ob, tb) in zip(a, b):
        assert np.array_equal(ia, ib) and np.array_equal(oa, ob)
        assert np.array_equal(ta.reward, tb.reward) and np.array_equal(ta.next_obs, tb.next_obs)
    obs = np.concatenate([o for _, o, _ in a])
    assert obs.shape[1] == len(lo) and np.all(obs >= lo - 1e-6) and np.all(obs <= hi + 1e-6)
    ends = np.concatenate([t.ended for _, _, t in a])
    terms = np.concatenate([t.terminal for _, _, t in a])
    assert ends.sum() > 0 and np.all(ends[terms])          # a terminal transition ends its episode
    env = BatchLeaEnv(SCENARIOS, SPACE, BatchLeaConfig(num_envs=4), seed=0)
    ids, _, _ = env.recv()
    idle = [i for i in range(4) if i not in ids.tolist()]
    if idle:
        with pytest.raises(ValueError, match='not waiting'):
            env.send(np.array(idle[:1]), np.array([0]))
    with pytest.raises(ValueError, match='single-camera'):
        BatchLeaEnv([generate('base', 9, 0)], SPACE)


def test_the_rule_controller_enhances_most_tasks_and_random_actions_few():
    def success(policy):
        trs = run(BatchLeaEnv(SCENARIOS, SPACE, BatchLeaConfig(num_envs=32), seed=1), 1500, policy)
        ended = np.concatenate([t.ended for _, _, t in trs])
        ok = np.concatenate([t.success for _, _, t in trs])
        return ok.sum() / max(ended.sum(), 1), ended.sum()
    rule, n_rule = success('rule')
    rand, n_rand = success('random')
    assert n_rule > 50 and n_rand > 50
    assert rule > 0.75 and rand < 0.25, (rule, rand)


def test_commands_reach_only_the_heads_named():
    s = generate('base', 0, 3)
    b = BatchSim([s, s], seed=0)
    where = np.array([[True, False, False], [False, False, True]])
    b.command_velocity(np.full((2, 3, 3), 0.5), 1.0, where)
    b.advance(1.0)
    moved = np.abs(b.head.pos - BatchSim([s, s], seed=0).head.pos).sum(-1) > 1e-9
    assert np.array_equal(moved, where)
    b.command_absolute(np.zeros((2, 3)), np.zeros((2, 3)), np.ones((2, 3)), ~where)
    assert np.array_equal(b.head.mode[..., 0] == 2, ~where)
    with pytest.raises(ValueError, match='where: shape'):
        b.stop(np.ones(3, bool))
    h = b.head_state(1, 2)
    assert h.camera_id == s.cameras[2].id and h.pan == pytest.approx(b.head.pos[1, 2, 0])


class _T:
    """A transitions batch as BatchLeaEnv returns it."""
    def __init__(self, ids, rewards, terminal, ended, obs=None, nxt=None):
        n = len(ids)
        self.ids = np.asarray(ids)
        self.reward = np.asarray(rewards, float)
        self.terminal = np.asarray(terminal, bool)
        self.ended = np.asarray(ended, bool)
        self.action = np.zeros(n, int)
        self.obs = np.asarray(obs if obs is not None else np.zeros((n, 1)), np.float32)
        self.next_obs = np.asarray(nxt if nxt is not None else np.zeros((n, 1)), np.float32)


def test_n_step_returns_sum_discounted_rewards_and_stop_at_the_episode_end():
    ns = NStep(3, 0.5, 2)
    assert ns.add(_T([0], [1.0], [False], [False], [[0]], [[1]])) is None
    assert ns.add(_T([0], [2.0], [False], [False], [[1]], [[2]])) is None
    obs, act, ret, nxt, done, disc, _ = ns.add(_T([0], [4.0], [False], [False], [[2]], [[3]]))
    assert ret[0] == pytest.approx(1 + 0.5 * 2 + 0.25 * 4) and disc[0] == 0.125 and nxt[0, 0] == 3
    # A terminal transition flushes the world's window: shorter returns, no bootstrap.
    obs, act, ret, nxt, done, disc, _ = ns.add(_T([0], [8.0], [True], [True], [[3]], [[9]]))
    assert list(ret) == pytest.approx([2 + 0.5 * 4 + 0.25 * 8, 4 + 0.5 * 8, 8.0])
    assert list(done) == [1.0, 1.0, 1.0] and list(obs[:, 0]) == [1, 2, 3]


def test_the_margin_loss_is_zero_only_when_the_demonstrated_action_leads_by_the_margin():
    q = QNetwork(3, 4, 8)
    with torch.no_grad():
        for p in q.parameters():
            p.zero_()
        q.advantage.bias.copy_(torch.tensor([0.0, 1.0, 0.0, 0.0]))
    obs = torch.zeros(2, 3)
    batch = (obs, torch.tensor([1, 0]), torch.zeros(2), obs, torch.ones(2), torch.zeros(2, 0))
    demo = torch.tensor([True, False])
    _, jm = td_and_margin(q, q, batch, 0.9, 0.8, demo)
    assert jm.item() == pytest.approx(0.0)      # action 1 leads by 1.0 >= 0.8
    _, jm = td_and_margin(q, q, batch, 0.9, 0.8, torch.tensor([False, True]))
    assert jm.item() == pytest.approx(1.0 + 0.8)  # action 0 trails action 1 by 1.0, plus the margin
