"""sim_node driven over topics and services from another process (the test), in lock-step."""
import math

import pytest
from rclpy.qos import qos_profile_sensor_data

from ptz_interfaces.msg import DetectionArray, PtzCommand, PtzState, SimMetrics, SimTruth
from ptz_interfaces.srv import LoadScenario, ResetSim, SetSimMode, StepSim
from sensor_msgs.msg import CameraInfo, Image, JointState

pytestmark = pytest.mark.slow


class Sim:
    """The test's side of a sim_node: collects its topics and steps it."""

    def __init__(self, ros, cam='cam0'):
        self.ros = ros
        self.states = ros.collect(PtzState, f'/{cam}/ptz/state')
        self.truth = ros.collect(SimTruth, '/sim/truth')
        self.dets = ros.collect(DetectionArray, f'/{cam}/sim/detections')
        self.infos = ros.collect(CameraInfo, f'/{cam}/camera_info')
        self.joints = ros.collect(JointState, f'/{cam}/joint_states')
        self.metrics = ros.collect(SimMetrics, '/sim/metrics')
        self.images = ros.collect(Image, f'/{cam}/image_raw', qos=qos_profile_sensor_data)
        self.cmd = ros.node.create_publisher(PtzCommand, f'/{cam}/ptz/cmd', 10)

    def step(self, n=1):
        resp = self.ros.call(StepSim, '/sim/step', StepSim.Request(steps=n), timeout=20.0)
        assert resp.success, resp.message
        self._sync(resp.step)
        return resp

    def reset(self, seed):
        # Discovery may still be matching our subscriptions when the first reset publishes, and in
        # lock-step nothing is published again by itself: repeat the (idempotent) reset until the
        # whole publication has arrived.
        for _ in range(10):
            assert self.ros.call(ResetSim, '/sim/reset', ResetSim.Request(seed=seed), timeout=20.0,
                                 idempotent=True).success
            if self._complete(0, timeout=2.0):
                return
        raise AssertionError('the publication after /sim/reset never arrived complete')

    def _complete(self, step, timeout):
        topics = (self.states, self.dets, self.infos, self.joints, self.metrics)

        def done():
            return (self.truth and self.truth[-1].step == step and all(topics)
                    and all(t[-1].header.stamp == self.truth[-1].header.stamp for t in topics))
        return self.ros.spin_until(done, timeout)

    def _sync(self, step):
        # Everything of a tick is published before the service answers; wait until it is all here.
        assert self._complete(step, 10.0), f'no complete publication of step {step}'

    def send(self, **fields):
        self.ros.wait_for_subscribers(self.cmd)
        self.cmd.publish(PtzCommand(**fields))
        self.ros.spin_for(0.3)      # commands are reliable; let this one arrive before the next step


def test_sim_node_over_topics_in_lockstep(ros, launch):
    proc = launch('ptz_sim_node', 'sim_node', params={'scenario': 'single_camera', 'lockstep': True,
                                                      'seed': 1, 'diagnostics_hz': 0.0})
    sim = Sim(ros)
    sim.reset(seed=1)
    s0 = sim.states[-1]
    assert s0.camera_id == 'cam0' and not s0.moving
    assert s0.pan_max == pytest.approx(math.radians(175)) and s0.max_pan_rate == pytest.approx(math.radians(10))
    assert s0.mount_position.z == pytest.approx(6.0)
    assert list(sim.joints[-1].name) == ['cam0_pan', 'cam0_tilt']
    d0 = sim.dets[-1]
    assert d0.image_width == 640 and [d.truth_id for d in d0.detections] == [0]
    assert 0.25 <= d0.detections[0].confidence < 0.9 and d0.detections[0].has_ground_position
    t0 = sim.truth[-1]
    assert t0.scenario == 'single_camera' and [t.visible_in for t in t0.targets] == [['cam0'], []]

    # Velocity with a 1 s deadman: the head ramps up at its 30 deg/s^2 (the ramp-up costs
    # v^2 / 2a), runs, brakes from the deadline, and covers exactly 0.1 rad in all.
    accel = math.radians(30)
    sim.send(mode=PtzCommand.MODE_VELOCITY, pan_rate=0.1, duration=1.0)
    sim.step(5)
    assert sim.states[-1].moving and sim.states[-1].pan == pytest.approx(s0.pan + 0.05 - 0.1 ** 2 / (2 * accel))
    sim.step(5)
    sim.step(5)
    assert sim.states[-1].pan == pytest.approx(s0.pan + 0.1) and not sim.states[-1].moving

    # Speed limit: a request for 1 rad/s runs at 10 deg/s.
    sim.send(mode=PtzCommand.MODE_VELOCITY, pan_rate=-1.0, duration=1.0)
    sim.step(10)
    sim.step(5)
    assert sim.states[-1].pan == pytest.approx(s0.pan + 0.1 - math.radians(10))

    # Invalid commands are rejected with a logged error; the head does not move. The log takes
    # one line a second at most (a flood must not flood it; /diagnostics counts every one).
    before = sim.states[-1].pan
    sim.send(mode=PtzCommand.MODE_VELOCITY, pan_rate=0.1, duration=0.0)
    ros.spin_for(1.1)
    sim.send(mode=PtzCommand.MODE_ABSOLUTE, pan=float('nan'))
    sim.step(5)
    assert sim.states[-1].pan == pytest.approx(before)
    assert proc.wait_for_log('duration: must be > 0', 5.0) and proc.wait_for_log('pan: must be a finite', 5.0)

    # K scales with zoom; the mechanical limit holds an absolute command past it.
    k_wide = sim.infos[-1].k[0]
    sim.send(mode=PtzCommand.MODE_ABSOLUTE, pan=0.0, tilt=1.5, zoom=10.0)
    sim.step(60)
    assert sim.infos[-1].k[0] == pytest.approx(10 * k_wide, rel=1e-6)
    assert sim.states[-1].tilt == pytest.approx(math.radians(35)) and sim.states[-1].zoom == pytest.approx(10.0)
    assert sim.metrics and sim.metrics[-1].num_targets == 2

    # Lock-step is deterministic: the same seed and steps give the same detections.
    def run():
        sim.reset(seed=5)
        sim.step(3)
        return [(d.truth_id, d.confidence, d.cx) for d in sim.dets[-1].detections]
    assert run() == run()


def test_images_services_and_realtime(ros, launch, tmp_path):
    launch('ptz_sim_node', 'sim_node', params={'scenario': 'demo', 'lockstep': True,
                                               'image_width': 320, 'image_height': 180})
    sim = Sim(ros, cam='cam1')
    sim.reset(seed=0)
    assert ros.spin_until(lambda: sim.ros.node.count_publishers('/cam1/image_raw') > 0, 10.0)
    sim.step(2)
    assert ros.spin_until(lambda: bool(sim.images), 10.0)
    img = sim.images[-1]
    assert (img.width, img.height, img.encoding, len(img.data)) == (320, 180, 'rgb8', 320 * 180 * 3)
    assert sim.dets[-1].image_width == 320 and sim.infos[-1].k[2] == pytest.approx(160.0)

    bad = ros.call(LoadScenario, '/sim/load_scenario',
                   LoadScenario.Request(yaml_text='name: x\ncameras: [{id: cam0, height: -1}]\ntargets: []\n'))
    assert not bad.success and bad.message.startswith('cameras[0].height: must be > 0')
    good = ros.call(LoadScenario, '/sim/load_scenario', LoadScenario.Request(path='suite:base:0:120', seed=2),
                    timeout=20.0)
    assert good.success and list(good.camera_ids) == ['cam0', 'cam1', 'cam2'] and good.num_targets == 4
    assert ros.spin_until(lambda: sim.truth and sim.truth[-1].scenario == 'base-s0-120', 10.0)

    # Real time: the world ticks on its own; /sim/step is refused.
    assert ros.call(SetSimMode, '/sim/set_mode', SetSimMode.Request(mode=SetSimMode.Request.MODE_REALTIME)).success
    refused = ros.call(StepSim, '/sim/step', StepSim.Request(steps=1))
    assert not refused.success and 'lock-step' in refused.message
    n = sim.truth[-1].step
    assert ros.spin_until(lambda: sim.truth[-1].step >= n + 5, 10.0)
    assert ros.call(SetSimMode, '/sim/set_mode', SetSimMode.Request(mode=SetSimMode.Request.MODE_LOCKSTEP)).success


def test_bad_parameters_exit_with_a_clear_error(launch):
    proc = launch('ptz_sim_node', 'sim_node', params={'scenario': 'suite:base:0:999'})
    proc.popen.wait(timeout=20)
    assert proc.popen.returncode == 2
    assert 'sim_node: error: index: 999 out of range' in proc.log()
    assert 'Traceback' not in proc.log()


def _pan_after(ros, states, seconds):
    ros.spin_for(seconds)
    return states[-1].pan


def test_realtime_deadman_stops_a_move_whose_commander_went_quiet(ros, launch):
    """In real time, as on hardware: a velocity move lives only while it is re-sent."""
    launch('ptz_sim_node', 'sim_node', params={'scenario': 'single_camera', 'publish_images': False,
                                               'command_timeout': 0.5, 'diagnostics_hz': 0.0})
    states = ros.collect(PtzState, '/cam0/ptz/state')
    cmd = ros.node.create_publisher(PtzCommand, '/cam0/ptz/cmd', 10)
    ros.wait_for_subscribers(cmd)
    assert ros.spin_until(lambda: bool(states), 10.0)
    move = PtzCommand(mode=PtzCommand.MODE_VELOCITY, pan_rate=0.1, duration=3.0)

    # Sent once: the head stops after ~command_timeout although the duration was 3 s.
    p0 = states[-1].pan
    cmd.publish(move)
    p1 = _pan_after(ros, states, 1.5)
    p2 = _pan_after(ros, states, 0.5)
    assert 0.02 < p1 - p0 < 0.1, (p0, p1)      # moved ~0.05 rad (0.5 s at 0.1 rad/s), then stopped
    assert p2 == pytest.approx(p1, abs=1e-9) and not states[-1].moving

    # Re-sent every 0.1 s: it keeps moving well past the timeout.
    start = states[-1].pan
    for _ in range(15):
        cmd.publish(move)
        ros.spin_for(0.1)
    assert states[-1].moving and states[-1].pan - start > 0.1


HELD_YAML = """
name: held
cameras: [{{id: cam0, position: [0.0, 0.0], height: 6.0, pan: 0.0, tilt: {tilt}, zoom: 12.0}}]
targets: [{{id: 0, class_name: person, position: [100.0, 0.0], difficulty: 0.0}}]
"""


@pytest.mark.parametrize('dt', [0.1, 0.05])
def test_sim_node_confirms_a_held_view_on_the_frame_clock(ros, launch, dt):
    """The graph's face of the one frame clock: a camera held on a target it scores ~0.97 is
    enhanced on its third frame, at 0.2 s simulated, whatever the node's tick."""
    tilt = math.atan2(0.85 - 6.0, 100.0)
    launch('ptz_sim_node', 'sim_node', params={'scenario': 'single_camera', 'lockstep': True,
                                               'dt': dt, 'diagnostics_hz': 0.0,
                                               'publish_images': False})
    sim = Sim(ros)
    ok = ros.call(LoadScenario, '/sim/load_scenario',
                  LoadScenario.Request(yaml_text=HELD_YAML.format(tilt=tilt), seed=3), timeout=20.0)
    assert ok.success, ok.message
    sim.reset(seed=3)
    assert sim.dets[-1].detections[0].confidence > 0.8
    ticks = round(0.2 / dt)
    n_dets = len(sim.dets)
    for k in range(1, ticks + 1):
        resp = ros.call(StepSim, '/sim/step', StepSim.Request(steps=1), timeout=20.0)
        assert resp.success, resp.message
        assert ros.spin_until(lambda: sim.truth and sim.truth[-1].step == resp.step, 10.0)
        t = sim.truth[-1]
        assert t.targets[0].enhanced == (k == ticks), (k, t.sim_time)
    assert sim.truth[-1].sim_time == pytest.approx(0.2)
    # Detections come once per camera frame (10 Hz: frames 1 and 2), not once per tick.
    assert ros.spin_until(lambda: len(sim.dets) >= n_dets + 2, 10.0)
    ros.spin_for(0.5)
    assert len(sim.dets) == n_dets + 2
