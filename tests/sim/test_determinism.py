"""Equal seeds and equal commands give equal results, whatever the caller observes in between."""
import numpy as np

from ptz_common.command import HeadCommand
from ptz_lab.sim_env import SingleCameraEnv
from ptz_sim_node.batch import BatchSim
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World


def run(seed, observe_every_step=True):
    w = World(generate('complex', 0, 80), seed=seed)
    out = []
    for k in range(15):
        w.command(k % 3, HeadCommand.velocity(pan_rate=0.05 * (-1) ** k, zoom_rate=0.3, duration=0.7))
        w.advance(0.5)
        if observe_every_step or k == 14:
            out.append([(d.truth_id, d.confidence, d.cx, d.cy) for c in range(3) for d in w.detections(c)])
    return out, w.head.pos.copy(), w.xy.copy()


def test_world_same_seed_same_detections():
    a, b = run(7), run(7)
    assert a[0] == b[0]
    np.testing.assert_array_equal(a[1], b[1])
    assert run(8)[0] != a[0]


def test_noise_does_not_depend_on_what_was_observed():
    assert run(7)[0][-1] == run(7, observe_every_step=False)[0][-1]


def test_reset_with_seed_restarts_the_stream():
    w = World(generate('base', 0, 3), seed=11)
    first = [d.confidence for d in w.detections(0)]
    w.advance(1.0)
    w.reset(seed=11)
    assert [d.confidence for d in w.detections(0)] == first


def test_env_same_seed_same_episode():
    def episode(seed):
        env = SingleCameraEnv('complex')
        obs, info = env.reset(seed=seed)
        trace = [obs.tolist(), info['focus_id'], info['scenario']]
        rng = np.random.default_rng(0)
        for _ in range(8):
            obs, r, term, trunc, info = env.step(env.action_space.sample() * 0 + rng.uniform(-1, 1, 4).clip(-1, 1) * [1, 1, 1, 0] + [0, 0, 0, 1])
            trace.append((obs.tolist(), r))
        return trace
    assert episode(3) == episode(3)
    assert episode(3) != episode(4)


def test_batch_same_seed_same_frames():
    sc = [generate('base', 0, i) for i in (100, 101, 102)]
    obs = []
    for _ in range(2):
        b = BatchSim(sc, seed=5)
        a = np.zeros((3, 3, 4))
        a[..., 0], a[..., 3] = 0.2, 0.5
        obs.append(b.step(a)['confidence'])
    np.testing.assert_array_equal(obs[0], obs[1])
