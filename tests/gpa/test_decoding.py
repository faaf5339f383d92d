"""Joint decoding (ptz_gpa_node.decoding): the Hungarian baseline's cost decoding and the
learned planner's Q decoding are one function; the optimum is the brute-force one, infeasible
pairs are never taken, leftovers double up, and a planner decoding jointly never sends two free
cameras to one target while there are targets enough."""
import itertools
import math

import numpy as np
import pytest
import torch

from ptz_gpa_node.decoding import joint_choice, optimal_choice
from ptz_gpa_node.model import NO_TARGET
from ptz_gpa_node.planner import GpaPlanner, PlannerConfig
from ptz_gpa_node.model import q_matrices


def _brute_force(cost, mask):
    """Least total cost over every one-to-one map of all cameras to feasible targets (C <= T)."""
    C, T = cost.shape
    best = math.inf
    for cols in itertools.permutations(range(T), C):
        if all(mask[c, k] for c, k in enumerate(cols)):
            best = min(best, sum(cost[c, k] for c, k in enumerate(cols)))
    return best


def test_optimal_choice_beats_row_greedy_on_a_hand_made_cost():
    # Row by row, camera 0 would take target 0 (cost 1) and leave camera 1 with 9; the optimum
    # swaps them (2 + 1 + 1 = 4 < 1 + 9 + 1).
    cost = np.array([[1.0, 2.0, 9.0], [1.0, 9.0, 9.0], [9.0, 9.0, 1.0]])
    mask = np.ones((3, 3), dtype=bool)
    choice = optimal_choice(cost, mask, np.ones(3, dtype=bool))
    assert choice.tolist() == [1, 0, 2]
    assert cost[np.arange(3), choice].sum() == _brute_force(cost, mask) == 4.0


def test_optimal_choice_matches_brute_force_and_never_takes_infeasible_pairs():
    rng = np.random.default_rng(3)
    for _ in range(40):
        C = int(rng.integers(1, 4))
        T = int(rng.integers(C, 6))
        cost = rng.uniform(0, 10, (C, T))
        mask = rng.uniform(size=(C, T)) < 0.8
        mask[np.arange(C), rng.permutation(T)[:C]] = True   # some complete feasible matching
        big = np.where(mask, cost, 1e9)
        choice = optimal_choice(big, mask, np.ones(C, dtype=bool))
        assert all(mask[c, k] for c, k in enumerate(choice))
        assert len(set(choice.tolist())) == C               # one-to-one while T >= C
        assert np.isclose(cost[np.arange(C), choice].sum(), _brute_force(cost, mask))


def test_more_cameras_than_targets_double_up_on_their_cheapest():
    cost = np.array([[1.0, 5.0], [2.0, 3.0], [4.0, 8.0], [1e9, 1e9]])
    mask = cost < 1e9
    choice = optimal_choice(cost, mask, np.ones(4, dtype=bool))
    # One-to-one part: cameras 0 and 1 (1 + 3); camera 2 doubles up on its cheapest (target 0);
    # camera 3 has nothing feasible; a camera that is not free is never chosen for.
    assert choice.tolist() == [0, 1, 0, NO_TARGET]
    assert optimal_choice(cost, mask, np.array([True, False, True, True])).tolist() == \
        [0, NO_TARGET, 1, NO_TARGET]


def test_joint_choice_maximises_the_total_value():
    # Per camera both would take target 0 (value 5 and 4); jointly camera 1 takes target 1.
    q = np.array([[5.0, 1.0], [4.0, 3.5]])
    mask = np.ones((2, 2), dtype=bool)
    assert joint_choice(q, mask, np.ones(2, dtype=bool)).tolist() == [0, 1]
    assert q.argmax(axis=1).tolist() == [0, 0]
    # Camera 1 may only take target 0: covering both targets (1 + 4) beats camera 0's best (5).
    mask[1, 1] = False
    assert joint_choice(q, mask, np.ones(2, dtype=bool)).tolist() == [1, 0]
    # A pair the mask forbids is never taken, however valuable: camera 1 doubles up instead.
    mask = np.array([[True, True], [True, False]])
    assert joint_choice(np.array([[5.0, 1.0], [9.0, 50.0]]), mask, np.array([False, True])).tolist() == [NO_TARGET, 0]


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match='do not fit'):
        optimal_choice(np.zeros((2, 3)), np.ones((3, 2), dtype=bool), np.ones(2, dtype=bool))


def test_planner_config_refuses_an_unknown_decoding():
    with pytest.raises(ValueError, match='decode'):
        PlannerConfig(decode='greedy')


def test_a_planner_decoding_jointly_takes_the_joint_optimum_of_its_own_q():
    from ptz_lab.option_env import OptionEnv, OptionEnvConfig
    torch.manual_seed(0)
    env = OptionEnv(OptionEnvConfig(suite='base', features=False))
    joint = GpaPlanner(cfg=PlannerConfig(decode='joint'))      # untrained: any Q will do
    doubled = 0
    for seed in range(6):
        inp, _ = env.reset(seed=seed)
        joint.reset()
        g = joint.observe(inp)
        d = joint.decide(g, 1)
        with torch.no_grad():
            qm = q_matrices(joint.net(g), g)[0].numpy()
        mask = g.mask_matrix().numpy()
        free = np.array([not (c.lea.busy and c.lea.target_id >= 0) for c in inp.cameras])
        want = joint_choice(qm, mask, free)
        want[~free] = NO_TARGET
        assert d.choice.tolist() == want.tolist()
        chosen = [k for k in d.choice.tolist() if k != NO_TARGET]
        if len(d.targets) >= int(free.sum()):
            assert len(chosen) == len(set(chosen))       # one target per free camera
        greedy = np.where(mask, qm, -np.inf).argmax(axis=1)
        doubled += len(set(greedy.tolist())) < len(greedy)
    assert doubled >= 1        # the per-camera argmax doubled up somewhere: the test can fail


def test_joint_choice_with_stay_stays_doubles_up_and_assigns_one_to_one():
    from ptz_gpa_node.decoding import joint_choice_with_stay
    free = np.ones(3, dtype=bool)
    mask = np.ones((3, 2), dtype=bool)
    q = np.array([[5.0, 1.0], [4.0, 3.5], [4.5, 0.0]])
    # Staying scores below every target: one-to-one (0 -> 0, 1 -> 1), camera 2 loses target 0
    # and doubles up on it (4.5 > its stay score).
    assert joint_choice_with_stay(q, np.full(3, -9.0), mask, free).tolist() == [0, 1, 0]
    # Camera 2 scores staying above its targets: it stays.
    assert joint_choice_with_stay(q, np.array([-9.0, -9.0, 6.0]), mask, free).tolist() == [0, 1, NO_TARGET]
    # Staying is worth more to camera 1 than target 1, so camera 2 stays too unless it beats it.
    assert joint_choice_with_stay(q, np.array([-9.0, 9.0, 4.6]), mask, free).tolist() == [0, NO_TARGET, NO_TARGET]
    # Not free: never chosen for; nothing feasible: stays.
    mask[2] = False
    assert joint_choice_with_stay(q, np.full(3, -9.0), mask, np.array([False, True, True])).tolist() == \
        [NO_TARGET, 0, NO_TARGET]
    with pytest.raises(ValueError, match='do not fit'):
        joint_choice_with_stay(q, np.zeros(2), mask, free)


def test_joint_choice_with_stay_is_the_brute_force_optimum():
    from ptz_gpa_node.decoding import joint_choice_with_stay
    rng = np.random.default_rng(5)
    for _ in range(40):
        C, T = int(rng.integers(1, 4)), int(rng.integers(0, 4))
        q, stay = rng.normal(size=(C, T)), rng.normal(size=C)
        mask = rng.uniform(size=(C, T)) < 0.7
        choice = joint_choice_with_stay(q, stay, mask, np.ones(C, dtype=bool))
        best = -math.inf
        for cols in itertools.product(range(-1, T), repeat=C):   # -1: stay
            taken = [k for k in cols if k >= 0]
            if len(taken) == len(set(taken)) and all(k < 0 or mask[c, k] for c, k in enumerate(cols)):
                best = max(best, sum(stay[c] if k < 0 else q[c, k] for c, k in enumerate(cols)))
        # The one-to-one part is optimal: of the cameras on one target, one holds it and the
        # others double up, which only ever replaces a lower stay score.
        total = float(stay.sum())
        for k in set(choice.tolist()) - {NO_TARGET}:
            on = [c for c in range(C) if choice[c] == k]
            assert all(mask[c, k] and q[c, k] > stay[c] for c in on[1:] + on[:1] if len(on) > 1)
            total += max(q[c, k] - stay[c] for c in on)
        assert np.isclose(total, best)
