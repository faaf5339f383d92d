"""Common random numbers: frame noise is a function of (world seed, camera, target, frame) alone,
so two methods that look alike at a frame see the same detector noise."""
import numpy as np
import pytest

from ptz_common.command import HeadCommand
from ptz_sim_node import crn
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World


def test_draws_depend_on_their_coordinates_only():
    a = crn.standard_normal(7, [0, 1, 2], 4, [5, 5, 9], 5)
    # The same pairs asked alone, in another order, among other cameras and targets.
    b = crn.standard_normal(7, [2, 0], 6, [9, 5], 5)
    assert a.shape == (3, 4, 5)
    assert np.array_equal(a[2], b[0, :4]) and np.array_equal(a[0], b[1, :4])
    assert not np.array_equal(a[0], a[1])                       # another camera, other draws
    assert not np.array_equal(a, crn.standard_normal(8, [0, 1, 2], 4, [5, 5, 9], 5))
    with pytest.raises(ValueError, match='seed'):
        crn.seed_key(-1)


def test_draws_are_standard_normal():
    x = crn.standard_normal(3, np.arange(50), 40, np.full(50, 11), 5).ravel()
    assert abs(x.mean()) < 0.02 and abs(x.std() - 1.0) < 0.02
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.02


def _two_worlds():
    s = generate('base', 0, 120)
    return s, World(s, seed=11), World(s, seed=11)


def test_two_methods_share_noise_on_their_shared_frames():
    """Method A holds every head; method B swings camera 0 away and back and zooms camera 1,
    in other step sizes. Wherever a camera's pose at a frame is the same in both, its scores
    and detections of that frame are the same; the noise itself is shared at every frame."""
    s, a, b = _two_worlds()
    c0 = s.cameras[0]
    b.command(0, HeadCommand.absolute(c0.pan + 0.3, c0.tilt, 1.0))
    b.command(1, HeadCommand.velocity(0.0, 0.0, 1.0, 1.0))
    shared = 0
    for k in range(1, 121):
        a.advance(0.1)
        for _ in range(4):
            b.advance(0.025)
        if k == 40:
            b.command(0, HeadCommand.absolute(c0.pan, c0.tilt, 1.0))   # back to A's pose
        assert np.array_equal(a._noise, b._noise)
        for c in range(a.num_cameras):
            if np.allclose(a.head.pos[c], b.head.pos[c], atol=1e-12) and not b.head_state(c).moving:
                shared += 1
                assert np.array_equal(a.observed_confidence()[c], b.observed_confidence()[c])
                assert a.detections(c) == b.detections(c)
    assert shared > 120       # camera 2 always, camera 0 once it is back


def test_a_seed_sets_the_noise_and_none_continues_the_stream():
    s, a, b = _two_worlds()
    a.reset(seed=5)
    b.reset(seed=5)
    assert a.noise_seed == b.noise_seed == 5
    a.reset()
    b.reset()
    assert a.noise_seed == b.noise_seed != 5
