"""What the LEA adds to ptz_common's geometry (perception of a frame, the head model read from
PtzState), the eq. 1-4 state, the action grid and its head velocities, and the reward. The
pinhole model, angles and the optics law themselves are tested in tests/common."""
import math

import numpy as np
import pytest
from ptz_common import defaults as D
from ptz_common.detection import Detection
from ptz_common.head import HeadState

from ptz_lab.lea_reward import RewardConfig, lea_reward, potential
from ptz_lea_node.action import ActionConfig, ActionSpace, ActionType, LeaAction
from ptz_lea_node.features import FeatureExtractor
from ptz_lea_node.head_model import HeadModel
from ptz_lea_node.perception import annotate
from ptz_lea_node.state import NETWORK_INPUT_DIM, Observation, StateBuilder, zoom_fraction

DEG = math.pi / 180


def head(pan=0.0, tilt=0.0, hfov=60 * DEG, mount_yaw=0.0, zoom=1.0, **kw):
    vfov = 2 * math.atan(math.tan(hfov / 2) * 9 / 16)
    return HeadState(pan=pan, tilt=tilt, zoom=zoom, hfov=hfov, vfov=vfov, mount_yaw=mount_yaw,
                     mount_x=0.0, mount_y=0.0, mount_z=6.0, **kw)


def test_annotate_fills_rays_and_features():
    img = np.zeros((360, 640, 3), np.uint8)
    img[280:320, 310:330] = (40, 40, 220)
    d = Detection('person', 0.5, cx=320, cy=300, width=20, height=40, image_width=640, image_height=360)
    (out,) = annotate(head(tilt=-0.2), [d])
    assert out.bearing == pytest.approx(0.0) and out.elevation < -0.2 and out.ground is not None
    assert out.feature is None
    (out,) = annotate(head(tilt=-0.2), [d], img, FeatureExtractor())
    assert out.feature.shape == (128,) and out.has_ray
    assert annotate(head(), [], img, FeatureExtractor()) == []


def test_head_model_from_state_assumes_an_ideal_optical_zoom():
    # The paper's camera at 6x: the state's hfov/zoom give back the 60 deg wide end.
    t = math.tan(30 * DEG) / 6.0
    h = head(zoom=6.0, hfov=2 * math.atan(t), max_pan_rate=0.3, max_tilt_rate=0.2,
             zoom_min=1.0, zoom_max=20.0)
    m = HeadModel.from_state(h, zoom_time=2.0)
    assert m.hfov_wide == pytest.approx(60 * DEG)
    assert (m.zoom_limits, m.zoom_time, m.max_pan_rate, m.max_tilt_rate) == ((1.0, 20.0), 2.0, 0.3, 0.2)
    assert m.aspect == pytest.approx(16 / 9)
    zf = zoom_fraction(6.0, (1.0, 20.0))
    assert m.zoom(zf) == pytest.approx(6.0) and m.hfov(zf) == pytest.approx(h.hfov)
    assert m.vfov(zf) == pytest.approx(h.vfov)
    # Defaults: the paper's tables 6-7, written once in ptz_common.defaults.
    d = HeadModel()
    assert (d.zoom_limits, d.zoom_time, d.hfov_wide) == (D.ZOOM_LIMITS, D.ZOOM_TIME, D.HFOV_WIDE)
    assert d.hfov(1.0) == pytest.approx(D.HFOV_TELE)
    with pytest.raises(ValueError, match='zoom_time'):
        HeadModel(zoom_time=0.0)


def test_state_vector_eq_1_to_4():
    sb = StateBuilder()
    s0 = sb.build(Observation(True, 0.1, -0.2, 0.01, 0.5, zoom_fraction=0.0))
    assert list(s0.vector()) == pytest.approx([0.1, -0.2, 0.01, 0.5, 0, 0.0, 0, 0])
    sb.record(LeaAction(ActionType.RIGHT, 0.5))
    s1 = sb.build(Observation(True, 0.04, -0.15, 0.012, 0.6, zoom_fraction=0.2))
    assert list(s1.vector()) == pytest.approx([0.04, -0.15, 0.012, 0.6, 4, 0.5, -0.06, 0.05])
    x = s1.network_input(2.0)
    assert x.shape == (NETWORK_INPUT_DIM,) and x.dtype == np.float32
    assert x[5 + ActionType.RIGHT] == 1.0
    gone = sb.build(Observation(False, zoom_fraction=0.2))
    assert not gone.visible and gone.c_target == 0 and gone.x_trend == 0
    assert zoom_fraction(1.0, (1, 30)) == 0 and zoom_fraction(30, (1, 30)) == pytest.approx(1)


def test_action_space_and_velocities():
    sp = ActionSpace(ActionConfig(durations=(0.2, 0.5, 1.0, 2.0)))
    assert sp.n == 28
    for i in range(sp.n):
        assert sp.index(sp.action(i)) == i
    wide = 60 * DEG
    v = sp.velocity(LeaAction(ActionType.LEFT, 1.0), wide)
    assert (v.pan_fraction, v.tilt_fraction, v.zoom_fraction) == (1.0, 0.0, 0.0)
    v = sp.velocity(LeaAction(ActionType.RIGHT, 1.0), 0.05)        # tele: proportional speed
    assert v.pan_fraction == pytest.approx(-0.1)
    assert sp.velocity(LeaAction(ActionType.UP, 0.2), wide).tilt_fraction == 1.0
    assert sp.velocity(LeaAction(ActionType.ZOOM_OUT, 0.2), wide).zoom_fraction == -1.0
    h = HeadState(hfov=wide, vfov=0.6, max_pan_rate=0.2, max_tilt_rate=0.1)
    assert sp.velocity(LeaAction(ActionType.DOWN, 0.5), wide).rates(h) == (0.0, -0.1, 0.0)
    with pytest.raises(ValueError, match='outside'):
        sp.action(28)
    with pytest.raises(ValueError, match='increasing'):
        ActionSpace(ActionConfig(durations=(1.0, 0.5)))
    with pytest.raises(ValueError, match='positive'):
        LeaAction(ActionType.UP, 0.0)


def test_reward_pays_for_confidence_centring_and_size():
    cfg = RewardConfig()
    base = Observation(True, 0.3, 0.0, 0.001, 0.5)
    better_conf = Observation(True, 0.3, 0.0, 0.001, 0.7)
    centred = Observation(True, 0.0, 0.0, 0.001, 0.5)
    bigger = Observation(True, 0.3, 0.0, 0.004, 0.5)
    r0, _ = lea_reward(base, base, 0.5, cfg)
    for o in (better_conf, centred, bigger):
        r, term = lea_reward(base, o, 0.5, cfg)
        assert r > r0 and not term
    # One frame at 0.92 is not done: the caller's success rule says when it is.
    r_high, term = lea_reward(base, Observation(True, 0, 0, 0.02, 0.92), 0.5, cfg)
    assert not term and r_high > r0
    r_done, term = lea_reward(base, Observation(True, 0, 0, 0.02, 0.92), 0.5, cfg, done=True)
    assert term and r_done > 1.0
    # Confirmed on a distractor (known from truth, in the reward only): paid like a loss.
    r_wrong, term = lea_reward(base, Observation(True, 0, 0, 0.02, 0.92), 0.5, cfg, done=True,
                               wrong_target=True)
    assert term and r_wrong < -1.0
    r_lost, term = lea_reward(base, Observation(False), 0.5, cfg)
    assert term and r_lost < -1.0
    assert potential(Observation(False), cfg) == 0.0
    # Longer actions cost more time.
    assert lea_reward(base, base, 2.0, cfg)[0] < r0
