"""The option-level env the Global Planner trains on: the reset/step contract, seeded
repeatability, LEAs running concurrently on one World, a step ending when the first LEA
finishes while a busy one keeps its (locked) task, an observation without truth, the reward of
eq. 8-10, termination and truncation. The LEAs are the real runtime with the shipped policy."""
import dataclasses
import math

import numpy as np
import pytest

from ptz_common.assignment import NO_TARGET, AssignmentSet
from ptz_common.command import MODE_VELOCITY
from ptz_common.detection import NO_ID
from ptz_gpa_node.assignments import make_assignments
from ptz_gpa_node.observation import LEA_IDLE, GlobalTarget, PlannerInput
from ptz_lab.option_env import (OptionEnv, OptionEnvConfig, camera_confidences, coverage,
                                episode_done, reward)
from ptz_lea_node.config import LeaNodeConfig
from ptz_sim_node.scenario import Appearance, CameraSpec, Scenario, TargetSpec
from ptz_sim_node.suites import generate

DEG = math.pi / 180
RED, BLUE, GREEN = (Appearance((220, 40, 40), 1), Appearance((40, 60, 220), 3),
                    Appearance((40, 200, 60), 4))


def cameras(n):
    return tuple(CameraSpec(id=f'cam{i}', position=(150.0 * i, 0.0), mount_yaw=90 * DEG,
                            tilt=-4 * DEG) for i in range(n))


# cam0 sees a person in front of it; the vehicle is in nobody's view: cam1 must slew to it.
SLEW = Scenario(name='slew', cameras=cameras(2), targets=(
    TargetSpec(id=0, position=(3.0, 60.0), appearance=RED),
    TargetSpec(id=1, class_name='vehicle', position=(70.0, 70.0), appearance=BLUE)))
# Each camera sees one person and enhances it.
PAIR = Scenario(name='pair', cameras=cameras(2), targets=(
    TargetSpec(id=0, position=(3.0, 60.0), appearance=RED),
    TargetSpec(id=1, position=(160.0, 80.0), difficulty=0.5, appearance=GREEN)))


def seen_targets(obs: PlannerInput) -> list[GlobalTarget]:
    """Every detection a target of its own (a test's stand-in for the tracker), id 100 c + k."""
    out = []
    for c, cam in enumerate(obs.cameras):
        for k, d in enumerate(cam.detections):
            out.append(GlobalTarget(id=100 * c + k, class_name=d.class_name,
                                    position_known=d.ground is not None,
                                    position=d.ground[:2] if d.ground else (0.0, 0.0),
                                    feature=d.feature))
    return out


def own_target(obs: PlannerInput, step: int) -> AssignmentSet:
    """Each camera enhances the first target it sees itself; busy LEAs stay locked."""
    targets = seen_targets(obs)
    choice = {cam.camera_id: 100 * c if cam.detections else NO_TARGET
              for c, cam in enumerate(obs.cameras)}
    return make_assignments(obs, targets, choice, step)


def idle(obs: PlannerInput, step: int) -> AssignmentSet:
    return make_assignments(obs, [], {}, step)


def fingerprint(obs: PlannerInput) -> list:
    """Everything numeric an observation holds, camera by camera."""
    out = [obs.stamp]
    for cam in obs.cameras:
        out.append((cam.camera_id, dataclasses.astuple(cam.head), dataclasses.astuple(cam.lea),
                    cam.detections_stamp))
        for d in cam.detections:
            out.append((d.class_name, d.confidence, d.cx, d.cy, d.width, d.height, d.bearing,
                        d.elevation, d.ground, d.truth_id, tuple(np.asarray(d.feature).tolist())))
    return out


@pytest.fixture(scope='module')
def base_env():
    return OptionEnv(OptionEnvConfig(suite='base'))


def test_reset_and_step_contract(base_env):
    obs, info = base_env.reset(seed=3)
    assert isinstance(obs, PlannerInput) and obs.camera_ids == ('cam0', 'cam1', 'cam2')
    assert obs.stamp == 0.0 and info['scenario'].startswith('base-s100-')
    dets = [d for cam in obs.cameras for d in cam.detections]
    assert dets and all(d.feature is not None and d.feature.shape == (128,) and d.has_ray
                        for d in dets)
    assert all(cam.lea.state == LEA_IDLE and cam.head.camera_id == cam.camera_id
               for cam in obs.cameras)
    obs2, r, terminated, truncated, info = base_env.step(own_target(obs, 1))
    assert isinstance(obs2, PlannerInput) and isinstance(r, float) and 0.0 <= r <= 1.0
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert obs2.stamp == info['sim_time'] == pytest.approx(info['step_time'])
    assert 0 < info['step_time'] <= base_env.cfg.max_step_time
    assert info['step'] == 1 and info['lea_decisions'] > 0
    assert info['finished'] and not info['timed_out']
    assert all(cam.head.stamp == obs2.stamp == cam.lea.stamp for cam in obs2.cameras)
    assert len(info['enhanced']) == len(info['target_ids']) == len(info['best_confidence'])


def test_seeded_episodes_repeat():
    def episode(env, seed):
        obs, _ = env.reset(seed=seed)
        prints = [fingerprint(obs)]
        for step in range(1, 4):
            obs, r, te, tr, info = env.step(own_target(obs, step))
            prints.append((fingerprint(obs), r, info['sim_time'], info['lea_decisions']))
            if te or tr:
                break
        return prints

    env = OptionEnv(OptionEnvConfig(suite='base'))
    first = episode(env, 11)
    assert episode(OptionEnv(OptionEnvConfig(suite='base')), 11) == first
    assert episode(env, 11) == first            # reset(seed) restarts the env's stream too
    assert episode(env, 12) != first


def test_leas_run_concurrently_on_one_world():
    # The rule controller, not the shipped policy: what is tested is the env's interleaving,
    # which needs LEAs that take a few decisions each (a faster policy ends the step sooner).
    env = OptionEnv(OptionEnvConfig(scenarios=(PAIR,),
                                    lea=LeaNodeConfig(standalone=False, policy='rule')))
    obs, _ = env.reset(seed=1)
    assert all(cam.detections for cam in obs.cameras)
    obs, r, te, tr, info = env.step(own_target(obs, 1))
    log = [e for e in info['decisions'] if e[3]]
    times = [e[0] for e in log]
    assert times == sorted(times)
    order = [e[1] for e in log]
    # Interleaved (one camera, the other, the first again), not one after the other (1 switch).
    assert sum(a != b for a, b in zip(order, order[1:])) >= 2
    settle = env.cfg.lea.settle_time
    overlaps = 0
    for t, cam, cmds, _ in log:
        for cmd in cmds:
            if cmd.mode != MODE_VELOCITY:
                continue
            # The camera's own next decision waits for the move and the settle time ...
            later = [u for u, c, _, _ in log if c == cam and u > t]
            if later:
                assert later[0] >= t + cmd.duration + settle - 1e-6
            # ... while the other camera decides during it: both heads move at once.
            overlaps += any(t < u < t + cmd.duration for u, c, _, _ in log if c != cam)
    assert overlaps >= 2


def test_step_ends_when_the_first_lea_finishes_and_a_busy_lea_keeps_its_task():
    env = OptionEnv(OptionEnvConfig(scenarios=(SLEW,)))
    obs, _ = env.reset(seed=0)
    (person,) = obs.cameras[0].detections
    a = GlobalTarget(id=10, class_name='person', position_known=True, position=person.ground[:2],
                     feature=person.feature)
    # Where the vehicle is comes from outside the observation here (no camera sees it yet).
    b = GlobalTarget(id=11, class_name='vehicle', position_known=True, position=(70.0, 70.0))
    obs, _, _, _, info = env.step(make_assignments(obs, [a, b], {'cam0': 10, 'cam1': 11}, 1))
    assert info['finished'] == ('cam0',) and not info['timed_out']
    assert obs.cameras[0].lea.state == 4 and obs.cameras[1].lea.busy     # DONE / slewing
    # On the frame cam0's success rule held: its last decision or a frame watched after it.
    assert info['sim_time'] >= max(e[0] for e in info['decisions'])
    assert env.runtimes[0].lea.machine.task.streak >= 3
    task = env.runtimes[1].lea.machine.task
    steps = task.steps
    decision = make_assignments(obs, [a, b], {'cam0': NO_TARGET, 'cam1': 10}, 2)
    (row,) = decision.for_camera('cam1')
    assert row.locked and row.target_id == 11
    t0 = obs.stamp
    obs, _, _, _, info = env.step(decision)
    first = [e for e in info['decisions'] if e[1] == 'cam1'][0]
    assert first[0] == t0 and first[2] == () and not first[3]   # took the repeat, sent nothing
    assert env.runtimes[1].lea.machine.task is task and task.steps > steps
    assert obs.cameras[1].lea.decision_step == 1 and obs.cameras[1].lea.target_id == 11
    assert obs.cameras[0].lea.state == LEA_IDLE                       # NO_TARGET stopped cam0


def test_the_observation_carries_no_truth():
    sc = generate('complex', 100, 70)
    relabelled = dataclasses.replace(sc, targets=tuple(dataclasses.replace(t, id=40 - t.id)
                                                       for t in sc.targets))

    def run(scenario):
        env = OptionEnv(OptionEnvConfig(scenarios=(scenario,)))
        obs, info = env.reset(seed=5)
        out = [(fingerprint(obs), info['detection_truth'])]
        for step in (1, 2):
            obs, r, _, _, info = env.step(own_target(obs, step))
            out.append((fingerprint(obs), info['detection_truth'], r))
        return out

    one, other = run(sc), run(relabelled)
    truth = [t for o in one for ids in o[1].values() for t in ids]
    assert truth and all(t >= 0 for t in truth)          # info has it, beside the observation
    for a, b in zip(one, other):
        assert a[0] == b[0]                              # the same world under other ids
        assert all(d[9] == NO_ID for d in a[0][1:] if len(d) == 11)
        if any(a[1].values()):                           # some camera detected something
            assert a[1] != b[1]
        assert a[2:] == b[2:]


def test_reward_terms_on_a_hand_made_case():
    observed = np.array([[0.0, 0.62, 0.0, 0.0],
                         [0.91, 0.30, 0.0, 0.0],
                         [0.0, 0.0, 0.0, 0.27]])
    assert coverage(observed) == pytest.approx(3 / 4)
    assert coverage(np.zeros((3, 0))) == 1.0
    c = camera_confidences(observed, [1, 0, None])      # cam2 has no task
    assert c.tolist() == [0.62, 0.91, 0.0]
    assert reward(0.75, c, 0.5) == pytest.approx(0.5 * 0.75 + 0.5 * (0.62 + 0.91) / 3)
    assert reward(0.75, c, 1.0) == 0.75 and reward(0.75, c, 0.0) == pytest.approx(1.53 / 3)


def test_env_reward_is_eq_10_of_its_terms():
    env = OptionEnv(OptionEnvConfig(scenarios=(SLEW,), coverage_weight=0.3))
    obs, _ = env.reset(seed=0)
    obs, r, _, _, info = env.step(own_target(obs, 1))    # cam1 sees nothing: idle, C = 0
    assert info['camera_confidence']['cam1'] == 0.0
    assert info['camera_confidence']['cam0'] > 0.9          # DONE on its person
    assert info['confidence'] == pytest.approx(info['camera_confidence']['cam0'] / 2)
    assert r == pytest.approx(0.3 * info['coverage'] + 0.7 * info['confidence'])
    mean = np.where(info['enhanced'], info['best_confidence'], info['current_confidence']).mean()
    assert info['mean_confidence'] == pytest.approx(mean)


def test_enhance_bonus_pays_for_the_targets_confirmed_in_the_step():
    plain = OptionEnv(OptionEnvConfig(scenarios=(SLEW,), coverage_weight=0.3))
    bonus = OptionEnv(OptionEnvConfig(scenarios=(SLEW,), coverage_weight=0.3, enhance_bonus=2.0))
    (o1, _), (o2, _) = plain.reset(seed=0), bonus.reset(seed=0)
    _, r1, _, _, i1 = plain.step(own_target(o1, 1))
    _, r2, _, _, i2 = bonus.step(own_target(o2, 1))
    assert i1['newly_enhanced'] == i2['newly_enhanced'] == sum(i1['enhanced']) >= 1
    assert r2 - r1 == pytest.approx(2.0 * i1['newly_enhanced'] / len(i1['target_ids']))
    # the next step confirms nothing new: no bonus again for the same target
    _, r1, _, _, i1 = plain.step(idle(o1, 2))
    _, r2, _, _, i2 = bonus.step(idle(o2, 2))
    assert i2['newly_enhanced'] == 0 and r2 == pytest.approx(r1)
    with pytest.raises(ValueError, match='enhance_bonus'):
        OptionEnvConfig(enhance_bonus=-1).validate()


def test_termination_rule():
    assert not episode_done([0.9], 0.8, 2)
    assert not episode_done([0.9, 0.7], 0.8, 2)
    assert episode_done([0.5, 0.8, 0.85], 0.8, 2)
    assert not episode_done([0.85, 0.9, 0.79], 0.8, 2)

    class Scripted(OptionEnv):
        values = [0.3, 0.85, 0.6, 0.8, 0.95, 0.95]

        @property
        def mean_confidence(self):
            return self.values[self.steps]

    env = Scripted(OptionEnvConfig(scenarios=(SLEW,)))
    obs, _ = env.reset(seed=0)
    ends = []
    for step in range(1, 5):
        obs, r, te, tr, info = env.step(idle(obs, step))
        ends.append((te, tr))
    assert ends == [(False, False), (False, False), (False, False), (True, False)]
    with pytest.raises(RuntimeError, match='over'):
        env.step(idle(obs, 5))


def test_truncation_after_ten_planner_steps(base_env):
    obs, _ = base_env.reset(seed=4)
    for step in range(1, 11):
        obs, r, te, tr, info = base_env.step(idle(obs, step))
        # Nobody works: idle_step_time passes (1 s, gpa_node's idle_decision_period), and
        # nothing finishes.
        assert info['step_time'] == pytest.approx(1.0) and info['finished'] == ()
        assert not te and tr == (step == 10)
    with pytest.raises(RuntimeError):
        base_env.step(idle(obs, 11))


def test_decision_steps_must_increase(base_env):
    obs, _ = base_env.reset(seed=4)
    obs, *_ = base_env.step(idle(obs, 3))
    with pytest.raises(ValueError, match='decision_step'):
        base_env.step(idle(obs, 3))


def test_max_step_time_bounds_a_step():
    env = OptionEnv(OptionEnvConfig(scenarios=(SLEW,), max_step_time=1.0))
    obs, _ = env.reset(seed=0)
    obs, _, _, _, info = env.step(own_target(obs, 1))
    assert info['timed_out'] and info['finished'] == () and info['step_time'] == pytest.approx(1.0)
    assert obs.cameras[0].lea.busy


@pytest.mark.parametrize('bad', [dict(suite='nope'), dict(coverage_weight=1.5),
                                 dict(max_step_time=0.0), dict(max_steps=0),
                                 dict(lea=LeaNodeConfig(standalone=True))])
def test_bad_config_is_refused(bad):
    with pytest.raises(ValueError):
        OptionEnv(OptionEnvConfig(**bad))
