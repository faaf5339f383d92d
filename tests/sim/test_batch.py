"""BatchSim runs the same physics and confidence model as World."""
import numpy as np
import pytest

from ptz_sim_node.batch import BatchSim
from ptz_common.command import HeadCommand
from ptz_sim_node.suites import generate, suite
from ptz_sim_node.world import World


def test_batch_agrees_with_world_step_for_step():
    scenarios = suite('complex', seed=0)[::12] + suite('base', seed=0)[::30]   # moving, occluded, padded
    b = BatchSim(scenarios, seed=0)
    worlds = [World(s, seed=0) for s in scenarios]
    rng = np.random.default_rng(1)
    for step in range(12):
        a = rng.uniform(-1, 1, (len(scenarios), 3, 4))
        a[..., 3] = rng.uniform(0.2, 2.0, (len(scenarios), 3))
        b.step(a)
        for n, w in enumerate(worlds):
            for c in range(3):
                w.command(c, HeadCommand.velocity(pan_rate=a[n, c, 0] * w.cam.max_rate[c, 0],
                                                  tilt_rate=a[n, c, 1] * w.cam.max_rate[c, 1],
                                                  zoom_rate=a[n, c, 2], duration=a[n, c, 3]))
            w.advance(float(a[n, :, 3].max()))
            k = w.num_targets
            np.testing.assert_allclose(b.head.pos[n], w.head.pos, atol=1e-9)
            np.testing.assert_allclose(b.xy[n, :k], w.xy, atol=1e-9)
            np.testing.assert_allclose(b.expected_confidence()[n, :, :k], w.view().expected, atol=1e-9)
            np.testing.assert_array_equal(b.view().in_view[n, :, :k], w.view().in_view)
            assert not b.view().in_view[n, :, k:].any()


def test_absolute_commands_agree_and_clamp():
    s = generate('base', 0, 120)
    b = BatchSim([s, s], seed=0)
    w = World(s, seed=0)
    b.command_absolute(np.full((2, 3), 3.2), np.full((2, 3), -0.2), np.full((2, 3), 50.0))
    for c in range(3):
        w.command(c, HeadCommand.absolute(3.2, -0.2, 50.0))
    for _ in range(5):
        b.advance(2.0)
        w.advance(2.0)
        np.testing.assert_allclose(b.head.pos[0], w.head.pos, atol=1e-12)
    pan, tilt, zoom = b.head_positions()
    assert np.all(zoom <= 30.0 + 1e-9) and np.all(np.abs(pan) <= np.radians(175) + 1e-12)


def test_observe_shapes_and_bad_inputs():
    b = BatchSim([generate('base', 0, i) for i in (0, 60, 120)], seed=0)
    o = b.observe()
    assert o['confidence'].shape == (3, 3, 4) and o['pan'].shape == (3, 3)
    assert not o['detected'][0, :, 2:].any()                        # padding targets
    with pytest.raises(ValueError, match='actions: shape'):
        b.step(np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match='durations: must be > 0'):
        b.command_velocity(np.zeros((3, 3, 3)), 0.0)
    with pytest.raises(ValueError, match='same number of cameras'):
        BatchSim([generate('base', 0, 0), generate('scale', 0, 0)])
