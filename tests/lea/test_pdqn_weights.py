"""P-DQN's networks (shapes, ranges, one update step), the duration scale, and the weights file
of both kinds: round trip, kind dispatch, mismatches refused with a message."""
import numpy as np
import pytest
import torch

from ptz_lab.train_common import ReplayBuffer
from ptz_lab.train_lea_pdqn import pdqn_update
from ptz_lea_node.action import NUM_TYPES, ActionConfig, ActionSpace, ActionType, DurationScale
from ptz_lea_node.policies import make_policy
from ptz_lea_node.policies import load_policy
from ptz_lea_node.pqnet import ParamActor, ParamQNetwork, PDQNPolicy, save_pdqn_weights
from ptz_lea_node.qnet import QNetwork, QPolicy, save_weights
from ptz_lea_node.state import NETWORK_INPUT_DIM, Observation, StateBuilder
from ptz_lea_node.weights import WeightsError, read_weights

SPACE = ActionSpace(ActionConfig())


def nets(seed=0, hidden=32):
    torch.manual_seed(seed)
    return (ParamQNetwork(NETWORK_INPUT_DIM, NUM_TYPES, hidden), ParamQNetwork(NETWORK_INPUT_DIM, NUM_TYPES, hidden),
            ParamActor(NETWORK_INPUT_DIM, NUM_TYPES, hidden), ParamActor(NETWORK_INPUT_DIM, NUM_TYPES, hidden))


def test_duration_scale_is_log_uniform_and_invertible():
    s = DurationScale(0.2, 2.0)
    assert s.seconds(-1.0) == pytest.approx(0.2) and s.seconds(1.0) == pytest.approx(2.0)
    assert s.seconds(0.0) == pytest.approx(np.sqrt(0.4))
    d = np.array([0.2, 0.5, 1.0, 2.0])
    assert np.allclose(s.seconds(s.u(d)), d)
    assert s.seconds(5.0) == pytest.approx(2.0)   # clipped
    with pytest.raises(ValueError, match='d_min'):
        DurationScale(2.0, 0.2)


def test_pdqn_shapes_and_one_update_step():
    q, q_t, actor, actor_t = nets()
    q_t.load_state_dict(q.state_dict())
    actor_t.load_state_dict(actor.state_dict())
    x = torch.randn(5, NETWORK_INPUT_DIM)
    u = actor(x)
    assert u.shape == (5, NUM_TYPES) and float(u.detach().abs().max()) <= 1.0
    assert q(x, u).shape == (5, NUM_TYPES)
    rng = np.random.default_rng(0)
    rb = ReplayBuffer(64, NETWORK_INPUT_DIM, rng, param_dim=NUM_TYPES)
    n = 64
    rb.add(rng.standard_normal((n, NETWORK_INPUT_DIM)).astype(np.float32),
           rng.standard_normal((n, NETWORK_INPUT_DIM)).astype(np.float32),
           rng.integers(0, NUM_TYPES, n), rng.standard_normal(n).astype(np.float32),
           (rng.random(n) < 0.2).astype(np.float32),
           params=rng.uniform(-1, 1, (n, NUM_TYPES)).astype(np.float32))
    batch = rb.sample(32)
    assert batch[5].shape == (32, NUM_TYPES)
    before = [{k: v.clone() for k, v in m.state_dict().items()} for m in (q, q_t, actor, actor_t)]
    opt_q = torch.optim.Adam(q.parameters(), lr=1e-3)
    opt_a = torch.optim.Adam(actor.parameters(), lr=1e-3)
    # The actor's step must raise sum_k Q(s, x(s)) on the batch (Q held fixed).
    probe = batch[0]
    loss, actor_loss = pdqn_update((q, q_t, actor, actor_t), opt_q, opt_a, batch, 0.95, 0.1, 10.0)
    assert torch.isfinite(loss) and torch.isfinite(actor_loss)
    for m, old in zip((q, q_t, actor, actor_t), before):
        assert any(not torch.equal(old[k], v) for k, v in m.state_dict().items())
    # Targets moved by tau = 0.1 of the way towards the updated online networks.
    w = 'net.0.weight'
    assert torch.allclose(q_t.state_dict()[w], 0.9 * before[1][w] + 0.1 * q.state_dict()[w], atol=1e-6)
    with torch.no_grad():
        value_after = q(probe, actor(probe)).sum(1).mean()
        old_actor = ParamActor(NETWORK_INPUT_DIM, NUM_TYPES, 32)
        old_actor.load_state_dict(before[2])
        value_before = q(probe, old_actor(probe)).sum(1).mean()
    assert value_after > value_before


def test_weights_round_trip_for_both_kinds(tmp_path):
    torch.manual_seed(1)
    dqn = QNetwork(NETWORK_INPUT_DIM, SPACE.n, 32)
    save_weights(tmp_path / 'd.pt', dqn, SPACE.cfg, 32, {'seed': 1})
    q, _, actor, _ = nets(hidden=32)
    save_pdqn_weights(tmp_path / 'p.pt', actor, q, DurationScale(0.2, 2.0), SPACE.cfg, 32, {'seed': 2})
    assert read_weights(tmp_path / 'd.pt')['kind'] == 'dqn'
    assert read_weights(tmp_path / 'p.pt')['kind'] == 'pdqn'
    x = np.random.default_rng(0).standard_normal((3, NETWORK_INPUT_DIM)).astype(np.float32)
    pd = load_policy(tmp_path / 'd.pt', SPACE)
    assert isinstance(pd, QPolicy)
    with torch.no_grad():
        assert np.allclose(pd.q_values(x), dqn(torch.as_tensor(x)).numpy())
    pp = make_policy('trained', SPACE, str(tmp_path / 'p.pt'))   # lea_node's and eval's path
    assert isinstance(pp, PDQNPolicy)
    k, u, qv = pp.decide(x)
    with torch.no_grad():
        assert np.allclose(u, actor(torch.as_tensor(x)).numpy(), atol=1e-6)
    assert k.shape == (3,) and qv.shape == (3, NUM_TYPES)
    a = pp.act(StateBuilder().build(Observation(True, 0.1, 0.0, 0.01, 0.5)))
    assert a.type in set(ActionType) and 0.2 - 1e-9 <= a.duration <= 2.0 + 1e-9
    # Mismatches are refused with a message.
    with pytest.raises(WeightsError, match='pdqn weights, not dqn'):
        QPolicy.from_file(tmp_path / 'p.pt', SPACE)
    with pytest.raises(WeightsError, match='range'):
        PDQNPolicy.from_file(tmp_path / 'p.pt', ActionSpace(ActionConfig(durations=(0.5, 1.0))))
    with pytest.raises(WeightsError, match='durations'):
        load_policy(tmp_path / 'd.pt', ActionSpace(ActionConfig(durations=(0.5, 1.0))))
    blob = torch.load(tmp_path / 'p.pt', weights_only=True)
    torch.save({**blob, 'kind': 'sarsa'}, tmp_path / 'x.pt')
    with pytest.raises(WeightsError, match='kind'):
        load_policy(tmp_path / 'x.pt', SPACE)
    # A file from before kinds existed is a DQN file (the previously shipped weights).
    legacy = {k: v for k, v in torch.load(tmp_path / 'd.pt', weights_only=True).items() if k != 'kind'}
    torch.save(legacy, tmp_path / 'old.pt')
    assert isinstance(load_policy(tmp_path / 'old.pt', SPACE), QPolicy)


def test_multipass_q_values_each_type_on_its_own_parameter_only():
    """MP-DQN: Q_mp(s, u)_k = Q(s, u * e_k)_k, so changing u_j moves Q_j and no other type's
    value; the plain P-DQN network is coupled."""
    torch.manual_seed(0)
    mp = ParamQNetwork(NETWORK_INPUT_DIM, NUM_TYPES, 16, multipass=True)
    x, u = torch.randn(4, NETWORK_INPUT_DIM), torch.rand(4, NUM_TYPES) * 2 - 1
    q = mp(x, u)
    assert q.shape == (4, NUM_TYPES)
    for k in range(NUM_TYPES):
        expect = mp.net(torch.cat([x, u * torch.eye(NUM_TYPES)[k]], -1))[:, k]
        assert torch.allclose(q[:, k], expect, atol=1e-6)
    u2 = u.clone()
    u2[:, 2] = -u2[:, 2]
    d = (mp(x, u2) - q).abs().amax(0)
    assert d[2] > 1e-4 and torch.all(d[[k for k in range(NUM_TYPES) if k != 2]] == 0)
    plain = ParamQNetwork(NETWORK_INPUT_DIM, NUM_TYPES, 16)
    assert ((plain(x, u2) - plain(x, u)).abs().amax(0) > 1e-6).sum() > 1
