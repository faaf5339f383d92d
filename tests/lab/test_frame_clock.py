"""One frame clock everywhere: a held view is confirmed at the same simulated time by the World,
the LEA training env, the option env (planner on top) and ``lea_only``, and the LEA's DONE
counts the same frames as the World."""
import numpy as np
import pytest

from ptz_common.assignment import NO_TARGET
from ptz_gpa_node.assignments import make_assignments
from ptz_gpa_node.tracks import GlobalTarget
from ptz_lab.lea_env import LeaEnv, LeaEnvConfig
from ptz_lab.lea_only import LeaOnlyRunner
from ptz_lab.option_env import OptionEnv, OptionEnvConfig
from ptz_lea_node.task import TaskState
from ptz_sim_node.scenario import CameraSpec, Scenario, TargetSpec
from ptz_sim_node.world import World

CONFIRMED_AT = 0.2     # frames 0, 0.1 and 0.2 s at 10 Hz: the third frame >= 0.9


def held_scene() -> Scenario:
    """One camera that starts zoomed in on a static person it scores ~0.97."""
    target = TargetSpec(id=0, class_name='person', position=(100.0, 0.0), difficulty=0.0)
    probe = World(Scenario(name='probe', cameras=(CameraSpec(id='cam0', height=6.0),),
                           targets=(target,)), seed=0)
    pan, tilt = probe.pan_tilt_towards(0, probe.target_center(0))
    cam = CameraSpec(id='cam0', height=6.0, pan=pan, tilt=tilt, zoom=12.0)
    return Scenario(name='held', cameras=(cam,), targets=(target,))


def test_the_scene_is_held_from_frame_0():
    w = World(held_scene(), seed=0)
    assert w.expected_confidence(0)[0] > 0.93
    w.advance(1.0)
    assert w.enhanced_at()[0] == pytest.approx(CONFIRMED_AT)


def test_lea_env_confirms_at_the_worlds_frame():
    env = LeaEnv([held_scene()], LeaEnvConfig(random_start_probability=0.0), focus='any')
    env.reset(seed=0)
    assert env.space.action(0).type == 0                      # STAY, the shortest duration
    _, _, term, trunc, info = env.step(0)
    w = env.sim.world
    assert term and info['success'] and not trunc
    assert w.time == pytest.approx(CONFIRMED_AT) and w.enhanced_at()[0] == pytest.approx(CONFIRMED_AT)


def test_option_env_and_lea_done_count_the_worlds_frames():
    env = OptionEnv(OptionEnvConfig(scenarios=(held_scene(),)))
    obs, _ = env.reset(seed=0, options={'world_seed': 0})
    (det,) = obs.cameras[0].detections
    g = GlobalTarget(id=5, class_name='person', position_known=True, position=det.ground[:2],
                     feature=det.feature)
    obs, _, _, _, info = env.step(make_assignments(obs, [g], {'cam0': 5}, 1))
    w = env.world
    assert info['finished'] == ('cam0',)
    assert env.runtimes[0].lea.state == TaskState.DONE
    assert info['sim_time'] == pytest.approx(CONFIRMED_AT)
    assert w.enhanced_at()[0] == pytest.approx(CONFIRMED_AT)


def test_lea_only_sees_the_same_clock():
    rec = LeaOnlyRunner(max_episode_time=5.0).play(held_scene(), 0)
    # The episode ends on the frame the World confirms the target (the standalone LEA has
    # nothing to do: the target is already >= 0.9).
    assert rec.enhanced_count() == 1 and rec.all_enhanced_time() == pytest.approx(CONFIRMED_AT)
    assert rec.frame_coverage == 1.0


def _frames_of(planner_name: str, monkeypatch) -> dict:
    """Play one episode with a planner; per frame index: head poses, whether each head moved,
    the observed scores and the noise."""
    from ptz_lab.baselines import make_planner
    from ptz_lab.episode import play
    frames = {}
    take = World._take_frame

    def spy(self, due, first=False):
        take(self, due, first)
        k = int(self.frame_index(0))
        frames[k] = (self.head.pos.copy(), np.count_nonzero(self.head.current, axis=1) == 0,
                     self.observed_confidence(), self._noise.copy())
    monkeypatch.setattr(World, '_take_frame', spy)
    env = OptionEnv(OptionEnvConfig(suite='base'))
    play(make_planner(planner_name), env, seed=0, options={'scenario': 120, 'world_seed': 7})
    monkeypatch.undo()
    return frames


def test_two_planners_face_the_same_noise_on_their_shared_frames(monkeypatch):
    """Common random numbers across methods: Hungarian and greedy drive the cameras apart, yet
    at every frame both ran the noise is the same, and wherever a camera stood still at the same
    pose in both, it observed the same scores."""
    a = _frames_of('hungarian', monkeypatch)
    b = _frames_of('greedy', monkeypatch)
    shared = sorted(set(a) & set(b))
    assert len(shared) > 30
    same_pose = differ = 0
    for k in shared:
        pa, sa, oa, na = a[k]
        pb, sb, ob, nb = b[k]
        assert np.array_equal(na, nb)
        for c in range(pa.shape[0]):
            if np.array_equal(pa[c], pb[c]) and sa[c] and sb[c]:
                same_pose += 1
                assert np.array_equal(oa[c], ob[c])
            else:
                differ += 1
    assert same_pose > 0 and differ > 0     # both cases happen: the check is not vacuous
