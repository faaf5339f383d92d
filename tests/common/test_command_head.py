"""ptz_common: the one command validation, head limits and head state."""
import math

import pytest

from ptz_common import defaults as D
from ptz_common.command import (MODE_NAMES, CommandError, HeadCommand, command_problem,
                                validate_command)
from ptz_common.head import HeadLimits, HeadState, Mount


@pytest.mark.parametrize('cmd', [
    HeadCommand.velocity(0.1, -0.1, 0.5, duration=0.3),
    HeadCommand.absolute(1.0, -0.2, 10.0, pan_rate=0.1),
    HeadCommand.absolute(0.0, 0.0, 0.0),            # zoom 0 = keep
    HeadCommand.relative(-0.1, 0.05, -2.0),
    HeadCommand.stop(),
    HeadCommand.preset_goto(1), HeadCommand.preset_set(255), HeadCommand.preset_clear(17),
])
def test_valid_commands_pass(cmd):
    validate_command(cmd)
    assert command_problem(cmd) is None


@pytest.mark.parametrize('cmd, field', [
    (HeadCommand(mode=7), 'mode'),
    (HeadCommand(mode=True), 'mode'),
    (HeadCommand.velocity(math.nan, 0, 0, 1.0), 'pan_rate'),
    (HeadCommand.velocity(0, 0, 0, math.inf), 'duration'),
    (HeadCommand.velocity(0.1, 0, 0, 0.0), 'duration'),
    (HeadCommand.velocity(0.1, 0, 0, -1.0), 'duration'),
    (HeadCommand.absolute(0, 0, -1.0), 'zoom'),
    (HeadCommand.absolute(0, 0, 2.0, tilt_rate=-0.1), 'tilt_rate'),
    (HeadCommand(mode=HeadCommand.RELATIVE, pan=0.1, zoom_rate=-0.5), 'zoom_rate'),
    (HeadCommand.preset_goto(0), 'preset'),
    (HeadCommand.preset_set(256), 'preset'),
    (HeadCommand(mode=HeadCommand.PRESET_CLEAR, preset=1.5), 'preset'),
    (HeadCommand(mode=HeadCommand.ABSOLUTE, pan='1'), 'pan'),
])
def test_invalid_commands_name_the_field(cmd, field):
    with pytest.raises(CommandError, match=rf'^{field}:'):
        validate_command(cmd)
    assert command_problem(cmd).startswith(field)


def test_mode_constants_match_the_message_definition():
    from harness import ROOT
    text = (ROOT / 'src/ptz_interfaces/msg/PtzCommand.msg').read_text()
    for value, name in MODE_NAMES.items():
        assert f'uint8 MODE_{name} = {value}' in text


def test_the_message_states_the_deadman_and_re_send_period_in_use():
    """PtzCommand.msg's numbers are the receivers' command_timeout and lea_node's re-send period."""
    from harness import ROOT
    from ptz_lea_node.config import LeaNodeConfig
    from ptz_pelco_driver.onvif_controller import OnvifControllerConfig
    from ptz_pelco_driver.pelco_controller import ControllerConfig
    from ptz_sim_node.sim_node import SimNodeConfig
    text = ' '.join((ROOT / 'src/ptz_interfaces/msg/PtzCommand.msg').read_text().replace('#', ' ').split())
    timeouts = {ControllerConfig().command_timeout, OnvifControllerConfig().command_timeout,
                SimNodeConfig().command_timeout}
    assert timeouts == {0.5} and 'lasts at most 0.5 s after the newest command' in text
    assert LeaNodeConfig().keepalive_period < 0.5
    assert f'lea_node every {LeaNodeConfig().keepalive_period} s' in text


def test_limits_validate_and_clamp():
    lim = HeadLimits()
    assert lim.pan_limits == D.PAN_LIMITS and lim.zoom_limits == D.ZOOM_LIMITS
    assert lim.clamp_pan(4.0) == D.PAN_LIMITS[1] and lim.clamp_zoom(0.5) == 1.0
    with pytest.raises(ValueError, match='pan_min'):
        HeadLimits(pan_min=0.5, pan_max=0.1)
    with pytest.raises(ValueError, match='tilt_max'):
        HeadLimits(tilt_max=math.nan)
    with pytest.raises(ValueError, match='max_pan_rate'):
        HeadLimits(max_pan_rate=0.0)
    with pytest.raises(ValueError, match='pan_min/pan_max'):
        HeadLimits(pan_min=-4.0)
    with pytest.raises(ValueError, match='mount: z'):
        Mount(z=math.inf)


def test_state_of_limits_and_mount_and_aim():
    lim, mount = HeadLimits(pan_min=-1.0, pan_max=1.0), Mount(10.0, -5.0, 7.0, math.pi / 2)
    s = HeadState.of(lim, mount, pan=0.3, camera_id='cam3')
    assert s.limits == lim and s.mount == mount and s.mount_position == (10.0, -5.0, 7.0)
    assert s.yaw == pytest.approx(math.pi / 2 + 0.3)
    # bearing pi/2 + 0.2 -> pan 0.2; far outside the pan range -> clamped to the limit
    assert s.aim(math.pi / 2 + 0.2, 0.1) == pytest.approx((0.2, 0.1))
    assert s.aim(-math.pi / 2, 0.0)[0] == pytest.approx(-1.0)
    assert s.aim(0.0, 1.5)[1] == pytest.approx(D.TILT_LIMITS[1])
    s.validate()
    with pytest.raises(ValueError, match='hfov'):
        HeadState(hfov=0.0).validate()
    with pytest.raises(ValueError, match='pan is not finite'):
        HeadState(pan=math.nan).validate()
    # Its limits and rates as well: a state is what planners divide by.
    with pytest.raises(ValueError, match='zoom_min .* must be < zoom_max'):
        HeadState(zoom_min=30.0).validate()
    with pytest.raises(ValueError, match='pan_max must be a finite number'):
        HeadState(pan_max=math.inf).validate()
    with pytest.raises(ValueError, match='max_pan_rate and max_tilt_rate must be > 0'):
        HeadState(max_tilt_rate=0.0).validate()
    with pytest.raises(ValueError, match='zoom_rate is not finite'):
        HeadState(zoom_rate=math.nan).validate()


def test_default_state_vfov_follows_the_sensor_aspect():
    s = HeadState()
    assert math.tan(s.vfov / 2) / math.tan(s.hfov / 2) == pytest.approx(
        D.SENSOR_SIZE[1] / D.SENSOR_SIZE[0])


@pytest.mark.parametrize('value, default, want', [
    (1, 2.0, 1.0), (2.5, 1.0, 2.5), (3, 1, 3), (True, False, True), ('a', 'b', 'a'),
    ([1, 2.5], [0.2, 0.5], [1.0, 2.5]), ([1, 2], (0.0,), (1.0, 2.0)), (['x'], ('y',), ('x',)),
    ([640, 480], [640, 640], [640, 480]),
])
def test_parameters_coerce_to_the_default_type(value, default, want):
    from ptz_common.params import coerce
    got = coerce('p', value, default)
    assert got == want and type(got) is type(want)


@pytest.mark.parametrize('value, default, match', [
    ('x', 1.0, 'parameter p: expected float'), (True, 1.0, 'expected float'),
    (1.5, 1, 'parameter p: expected int'), (True, 1, 'expected int'),
    (1, False, 'expected true or false'), (3, 'a', 'expected str'),
    (1.0, [1.0], 'expected a list'), ([1.5], [1], 'expected a list of int'),
    (['a'], [1.0], 'expected a list of float'),
])
def test_bad_parameters_name_the_parameter(value, default, match):
    from ptz_common.params import ParameterError, coerce
    with pytest.raises(ParameterError, match=match):
        coerce('p', value, default)
