"""The rule menu and its learned selector (kind 'menu' weights): every entry computes a grid
action from the state, entry rule_compound is the compound rule, and a weights file names its
entries so that a changed menu is refused."""
import numpy as np
import pytest
import torch

from ptz_lea_node.action import ActionConfig, ActionSpace, ActionType
from ptz_lea_node.policies import load_policy, make_policy
from ptz_lea_node.qnet import MenuPolicy, QNetwork, WeightsError, save_menu_weights
from ptz_lea_node.rule_menu import DEFAULT_ENTRY, MENU, RuleMenu
from ptz_lea_node.state import Context, Observation, StateBuilder, input_dim


def state(x=0.1, y=0.0, area=0.004, conf=0.5, zf=0.2):
    return StateBuilder().build(Observation(True, x, y, area, conf, zoom_fraction=zf),
                                Context(hfov=0.5, pan_speed=0.3, tilt_speed=0.5, distance=80.0))


def test_entries_give_grid_actions_and_differ_where_their_gains_do():
    space = ActionSpace(ActionConfig())
    menu = RuleMenu(space)
    assert menu.space.cfg.types == 'compound' and len(menu) == len(MENU)
    compound = make_policy('rule_compound', space)
    for s in (state(), state(x=0.11), state(x=0.0, area=0.02), state(conf=0.95, x=0.0)):
        acts = menu.actions(s)
        for a in acts:
            menu.space.index(a)            # every action is on the compound grid
        assert acts[menu.names.index(DEFAULT_ENTRY)] == compound.act(s)
    # An offset of 0.11 is off-centre for the default rule (0.08) and centred for 0.12.
    acts = dict(zip(menu.names, menu.actions(state(x=0.11, area=0.02))))
    assert acts['rule_compound'].type != acts['tolerance_0.12'].type
    assert acts['tolerance_0.12'].type == ActionType.ZOOM_IN
    assert acts['hold'].type == ActionType.STAY and acts['widen'].type == ActionType.ZOOM_OUT
    assert int(acts['rule'].type) < len(ActionType)        # the paper-type rule: one axis


def test_unknown_entries_are_refused():
    with pytest.raises(ValueError, match='unknown rule menu entries'):
        RuleMenu(ActionSpace(ActionConfig()), names=('rule', 'bold'))


def test_menu_weights_round_trip_and_refusals(tmp_path):
    torch.manual_seed(0)
    names = ('rule_compound', 'size_0.18', 'hold')
    net = QNetwork(input_dim('v2'), len(names), 16)
    path = tmp_path / 'menu.pt'
    save_menu_weights(path, net, ActionConfig(types='compound'), names, 16, {'seed': 0})
    policy = load_policy(path, ActionSpace(ActionConfig()))
    assert isinstance(policy, MenuPolicy) and policy.menu.names == names
    s = state()
    a = policy.act(s)
    x = torch.as_tensor(s.network_input(2.0, 'v2')[None], dtype=torch.float32)
    k = int(net(x).argmax())
    assert policy.last_entry == k and a == policy.menu.action(k, s)
    with pytest.raises(WeightsError, match='durations'):
        load_policy(path, ActionSpace(ActionConfig(durations=(0.5, 1.0))))
    blob = torch.load(path, weights_only=True)
    blob['menu'] = ['rule_compound', 'size_0.18', 'gone']
    torch.save(blob, tmp_path / 'bad.pt')
    with pytest.raises(WeightsError, match='unknown rule menu entries'):
        load_policy(tmp_path / 'bad.pt', ActionSpace(ActionConfig()))
    blob['menu'] = ['rule_compound', 'hold']
    torch.save(blob, tmp_path / 'short.pt')
    with pytest.raises(WeightsError, match='3 outputs, the rule menu 2 entries'):
        load_policy(tmp_path / 'short.pt', ActionSpace(ActionConfig()))
    assert np.isfinite(a.duration)


def test_menu_random_is_a_seeded_baseline_over_the_entries():
    space = ActionSpace(ActionConfig())
    p = make_policy('menu_random', space)
    s = state(x=0.11, area=0.02)
    first = [p.act(s) for _ in range(30)]
    p.reset()                                  # every task: the same draws
    assert [p.act(s) for _ in range(30)] == first
    assert len({(int(a.type), a.duration) for a in first}) >= 4
    menu_actions = {(int(a.type), a.duration) for a in RuleMenu(space).actions(s)}
    assert {(int(a.type), a.duration) for a in first} <= menu_actions
