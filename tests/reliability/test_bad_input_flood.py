"""10^4 malformed messages per message type into each node's subscriptions (issue 23, item 4):
the node never raises, numpy never warns, every non-finite value in a field it reads is refused
and counted, /diagnostics says WARN with the count, the heads stay inside their limits (checked
at the simulator and at the emulators), and the node still works on valid input afterwards.

The nodes run in-process and their callbacks and timers are called directly (no DDS in between:
10^4 messages take seconds, and what is tested is the node, not the middleware)."""
from __future__ import annotations

import random

import numpy as np

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.parameter import Parameter

from ptz_common.ros.detection import detections_to_msg
from ptz_common.ros.ptz import sec_to_stamp, state_to_msg
from ptz_gpa_node.observation import LeaReport
from ptz_gpa_node.ros.convert import lea_report_to_msg

from gpa.gpa_inputs import CAMERAS, frame, head, weights
from reliability.flood import call_strict, flood, tick_timers

N = 10_000   # malformed messages per message type a node subscribes (spread over its cameras)
pytestmark = pytest.mark.slow


class Captured:
    """A publisher stand-in that keeps what the node publishes."""

    def __init__(self):
        self.msgs = []

    def publish(self, msg):
        self.msgs.append(msg)


def test_gpa_node_refuses_and_counts_a_flood_and_still_decides(ros, tmp_path):
    from ptz_gpa_node.gpa_node import GpaNode
    node = GpaNode(context=ros.context, parameter_overrides=[
        Parameter('weights', value=weights(tmp_path / 'gpa.pt')),
        Parameter('camera_ids', value=list(CAMERAS))])
    try:
        now = node.now
        diags, assigned = Captured(), Captured()
        node.pub_diag, node.pub_assign = diags, assigned

        def dets(c):
            msg = detections_to_msg(frame(c), c, 640, 360)
            msg.header.stamp = sec_to_stamp(now())
            return msg
        templates = {}
        for c in CAMERAS:
            templates[f'/{c}/ptz/state'] = lambda c=c: state_to_msg(head(c, now()))
            templates[f'/{c}/detections'] = lambda c=c: dets(c)
            templates[f'/{c}/lea/status'] = lambda c=c: lea_report_to_msg(LeaReport(stamp=now()), c)
        # Fields gpa_node does not read, so a NaN there changes nothing: the offsets and area
        # are recomputed from the box, truth_id is cleared, the rest is not in LeaReport.
        ignored = {t: {'detections[].truth_id': 'cleared', 'detections[].x_offset': 'from cx',
                       'detections[].y_offset': 'from cy', 'detections[].area_ratio': 'from the box',
                       'start_confidence': 'not planned on', 'last_action_duration': 'not planned on'}
                   for t in templates}
        # A camera id other than the topic's camera is refused, on every topic.
        wrong_camera = lambda topic, v: v.path == 'camera_id'   # noqa: E731
        report = flood(node, templates, 3 * N, random.Random(1), lambda: node.runtime.bad.total,
                       ignored, expect_reject=wrong_camera)
        print(report.summary(), dict(report.kinds))
        assert not report.crashes and not report.accepted_nonfinite, report.findings()
        assert report.must_reject > 500 and report.rejected >= report.must_reject

        # The diagnostics say so, with the count.
        call_strict(node.publish_diagnostics)
        st = diags.msgs[-1].status[0]
        values = {kv.key: kv.value for kv in st.values}
        assert st.level == DiagnosticStatus.WARN and 'bad input' in st.message
        assert int(values['bad_inputs']) == node.runtime.bad.total >= report.rejected

        # Valid input afterwards: a decision over every camera, from finite inputs.
        before = len(assigned.msgs)
        for _ in range(3):
            for c in CAMERAS:
                for t in (f'/{c}/ptz/state', f'/{c}/detections', f'/{c}/lea/status'):
                    sub = next(s for s in node.subscriptions if s.topic_name == t)
                    call_strict(sub.callback, templates[t]())
            tick_timers(node)
        node.runtime.decided_at = -1e9      # no min_decision_interval wait
        node.runtime.standing_cameras = ()  # the live set "changed": decide now
        call_strict(node.on_tick)
        assert len(assigned.msgs) > before
        rows = assigned.msgs[-1].assignments
        assert sorted(a.camera_id for a in rows) == sorted(CAMERAS)
    finally:
        node.destroy_node()


def test_lea_node_refuses_and_counts_a_flood_and_still_works(ros):
    """The sim backend, with its images, the head's state and the planner's assignments."""
    import math

    from sensor_msgs.msg import Image

    from ptz_common.assignment import Assignment, AssignmentSet
    from ptz_common.detection import Detection
    from ptz_common.head import HeadState
    from ptz_common.ros.assignment import assignments_to_msg
    from ptz_lea_node.lea_node import LeaNode
    node = LeaNode(namespace='/cam0', context=ros.context, tick_timer=True, parameter_overrides=[
        Parameter('policy', value='rule'), Parameter('standalone', value=False),
        Parameter('sync_timeout', value=0.0)])
    try:
        clock = lambda: node.get_clock().now().nanoseconds * 1e-9   # noqa: E731
        cmds, diags = Captured(), Captured()
        node.pub_cmd, node.pub_diag = cmds, diags
        node.pub_dets = node.pub_status = Captured()

        def state():
            return state_to_msg(HeadState(camera_id='cam0', stamp=clock(), mount_y=-50.0,
                                          mount_yaw=math.pi / 2))

        def sim_dets():
            det = Detection(class_name='person', confidence=0.5, cx=330.0, cy=170.0, width=6.0,
                            height=14.0, image_width=640, image_height=360, truth_id=3,
                            feature=np.full(16, 0.25, dtype=np.float32))
            msg = detections_to_msg([det], 'cam0', 640, 360)
            msg.header.stamp = sec_to_stamp(clock())
            return msg

        def assignment():
            a = Assignment(camera_id='cam0', target_id=3, bearing=math.pi / 2, elevation=-0.05,
                           world_position=(0.0, 60.0, 0.0), distance=110.0, class_name='person',
                           probabilities=(1.0,), velocity=(1.0, 0.0),
                           feature=np.full(16, 0.25, dtype=np.float32))
            return assignments_to_msg(AssignmentSet(decision_step=1, target_ids=(3,),
                                                    assignments=(a,), stamp=clock()))

        def image():
            msg = Image(height=36, width=64, encoding='rgb8', step=64 * 3, data=bytes(36 * 64 * 3))
            msg.header.stamp = sec_to_stamp(clock())
            return msg
        templates = {'/cam0/ptz/state': state, '/cam0/sim/detections': sim_dets,
                     '/gpa/assignments': assignment, '/cam0/image_raw': image}
        # Fields lea_node does not read: offsets and area come from the box; the sim detector
        # recasts rays from its own head state, truth_id is the sim's evaluation id.
        # The template's detection has no ground point (has_ground_position false) and its
        # assignment a ground velocity, whose z is not read.
        ignored = {'/cam0/sim/detections': {f'detections[].{f}': '' for f in (
            'x_offset', 'y_offset', 'area_ratio', 'bearing', 'elevation', 'truth_id',
            'ground_position.x', 'ground_position.y', 'ground_position.z')},
            '/gpa/assignments': {'assignments[].world_velocity.z': ''}}
        # Another camera's head state is refused (an empty camera_id is allowed: not every
        # driver names its camera).
        wrong_camera = lambda topic, v: (topic.endswith('ptz/state') and v.path == 'camera_id'   # noqa: E731
                                         and v.msg.camera_id not in ('', 'cam0'))
        report = flood(node, templates, 4 * N, random.Random(2), lambda: node.errors, ignored,
                       check=lambda topic, v: _command_problem(cmds), expect_reject=wrong_camera)
        print(report.summary(), dict(report.kinds))
        assert not report.crashes and not report.accepted_nonfinite, report.findings()
        assert report.must_reject > 500 and report.rejected >= report.must_reject

        call_strict(node.publish_diagnostics)
        st = diags.msgs[-1].status[0]
        values = {kv.key: kv.value for kv in st.values}
        assert st.level == DiagnosticStatus.WARN and 'last error' in st.message
        assert int(values['errors']) == node.errors >= report.rejected

        # Valid input afterwards: the LEA takes the planner's task and works on it.
        subs = {s.topic_name: s for s in node.subscriptions}
        node.runtime.current_step = None
        for _ in range(5):
            for topic in ('/cam0/ptz/state', '/gpa/assignments', '/cam0/sim/detections'):
                msg = templates[topic]()
                if topic == '/gpa/assignments':
                    msg.decision_step = 10**6      # newer than anything the flood sent
                call_strict(subs[topic].callback, msg)
            tick_timers(node)
        status = node.runtime.status()
        assert status.target_id == 3 and status.state.name != 'IDLE', status
    finally:
        node.destroy_node()


def _command_problem(cmds) -> str | None:
    """A PtzCommand the LEA sent that is not finite (the head clamps to its limits itself)."""
    import math
    for msg in cmds.msgs:
        values = (msg.pan, msg.tilt, msg.zoom, msg.pan_rate, msg.tilt_rate, msg.zoom_rate, msg.duration)
        if not all(math.isfinite(v) for v in values):
            return f'non-finite PtzCommand sent: {values}'
    cmds.msgs.clear()
    return None


def _head_problem(world) -> str | None:
    """A simulated head outside its limits or with a non-finite pose, or None."""
    import math
    for c in range(world.num_cameras):
        h = world.head_state(c)
        pose = (h.pan, h.tilt, h.zoom, h.pan_rate, h.tilt_rate, h.zoom_rate)
        if not all(math.isfinite(v) for v in pose):
            return f'{h.camera_id}: non-finite pose {pose}'
        eps = 1e-9
        if not (h.pan_min - eps <= h.pan <= h.pan_max + eps and h.tilt_min - eps <= h.tilt <= h.tilt_max + eps
                and h.zoom_min - eps <= h.zoom <= h.zoom_max + eps):
            return f'{h.camera_id}: pose {pose[:3]} outside its limits'
        if abs(h.pan_rate) > h.max_pan_rate + eps or abs(h.tilt_rate) > h.max_tilt_rate + eps:
            return f'{h.camera_id}: rates {pose[3:5]} above the top rates'
    return None


def test_sim_node_refuses_and_counts_bad_commands_and_keeps_heads_in_their_limits(ros):
    from ptz_common.command import HeadCommand
    from ptz_common.ros.ptz import command_to_msg
    from ptz_sim_node.sim_node import SimNode
    node = SimNode(context=ros.context, parameter_overrides=[
        Parameter('scenario', value='demo'), Parameter('publish_images', value=False)])
    try:
        diags = Captured()
        node.diag_pub = diags
        rng = random.Random(3)

        def command():
            mode = rng.choice((0, 1, 2, 3))
            return command_to_msg(HeadCommand(mode=mode, pan=rng.uniform(-1, 1), tilt=rng.uniform(-0.5, 0.2),
                                              zoom=rng.uniform(1, 10) if mode == 1 else 0.0,
                                              pan_rate=rng.uniform(0, 0.5), tilt_rate=rng.uniform(0, 0.3),
                                              zoom_rate=rng.uniform(0, 1), duration=rng.uniform(0.1, 1.0),
                                              stamp=node.get_clock().now().nanoseconds * 1e-9))
        templates = {f'/{c}/ptz/cmd': command for c in node.world.camera_ids}
        # The stamp is not read (a command acts on arrival); every number field is, whatever
        # the mode, so a NaN anywhere else must be refused.
        report = flood(node, templates, N, random.Random(4), lambda: node.rejected,
                       check=lambda topic, v: _head_problem(node.world), timers_every=5)
        print(report.summary(), dict(report.kinds))
        assert not report.crashes and not report.accepted_nonfinite, report.findings()
        assert report.must_reject > 500 and report.rejected >= report.must_reject

        call_strict(node._publish_diagnostics)
        sim = diags.msgs[-1].status[0]
        values = {kv.key: kv.value for kv in sim.values}
        assert sim.level == DiagnosticStatus.WARN, sim.message
        assert int(values['rejected_commands']) == node.rejected >= report.rejected
    finally:
        node.destroy_node()


def flood_into_limits(node, seed, rejected, pose, bounds, phase_s, what):
    """The driver flood shared by Pelco-D and ONVIF: N malformed PtzCommands interleaved with
    velocity moves at the top rate (10 deg/s) into one limit after the other, ``phase_s`` s
    each, so that the limits are hit while the flood goes on; ``pose()`` (pan, tilt in deg) is
    checked against ``bounds`` (pan_lo, pan_hi, tilt_lo, tilt_hi) after every command and for
    1 s after, while the moves still running end. Returns the report and the largest |pan|,
    |tilt| reached."""
    import time

    from ptz_common.command import HeadCommand
    from ptz_common.ros.ptz import command_to_msg
    start = time.monotonic()

    def command():
        pan, tilt = ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1))[int((time.monotonic() - start) / phase_s) % 5]
        return command_to_msg(HeadCommand(mode=0, pan_rate=pan * 1.0, tilt_rate=tilt * 1.0,
                                          duration=0.5))
    worst = [0.0, 0.0]
    pan_lo, pan_hi, tilt_lo, tilt_hi = bounds

    def problem(topic, v):
        pan, tilt = pose()
        worst[0], worst[1] = max(worst[0], abs(pan)), max(worst[1], abs(tilt))
        if not (pan_lo <= pan <= pan_hi and tilt_lo <= tilt <= tilt_hi):
            return f'{what} at pan {pan:.3f}, tilt {tilt:.3f} deg: outside the limits'
        return None
    report = flood(node, {'/cam0/ptz/cmd': command}, N, random.Random(seed), rejected,
                   check=problem, timers_every=5)
    end = time.monotonic() + 1.0      # the moves still running end inside the limits too
    while time.monotonic() < end:
        tick_timers(node)
        found = problem('', None)
        assert found is None, found
        time.sleep(0.02)
    print(report.summary(), dict(report.kinds), '|pan|, |tilt| at most (deg):', worst)
    assert not report.crashes and not report.accepted_nonfinite, report.findings()
    assert report.must_reject > 500 and report.rejected >= report.must_reject
    return report, worst


def refusals_on_diagnostics(node, diags, refused: int, report) -> None:
    """The driver's /diagnostics: WARN with the last refusal, and every one counted."""
    call_strict(node._diagnostics)
    st = diags.msgs[-1].status[0]
    values = {kv.key: kv.value for kv in st.values}
    assert st.level >= DiagnosticStatus.WARN and 'commands refused, last:' in st.message
    assert int(values['refused_commands']) == refused >= report.rejected


def test_pelco_driver_refuses_and_counts_bad_commands_and_keeps_the_head_in_its_limits(ros, tmp_path):
    """The driver in-process against the Pelco-D emulator on a pseudo-terminal; the head's
    position is read off the emulator after every command."""
    import math

    from ptz_pelco_driver.pelco_driver_node import PelcoDriverNode
    from ptz_pelco_driver.pelco_emulator import EmulatorConfig, PelcoEmulator
    from ptz_pelco_driver.pty_device import PtyDevice
    D = math.radians
    limits = dict(pan_min=D(-20.0), pan_max=D(20.0), tilt_min=D(-10.0), tilt_max=D(15.0))
    device = PtyDevice(PelcoEmulator(EmulatorConfig(baudrate=9600)), 9600,
                       link=str(tmp_path / 'ttyPELCO')).start()
    node = None
    try:
        node = PelcoDriverNode(namespace='/cam0', context=ros.context, parameter_overrides=[
            Parameter('port', value=str(tmp_path / 'ttyPELCO')), Parameter('baudrate', value=9600),
            *(Parameter(k, value=v) for k, v in limits.items())])
        diags = Captured()
        node.diag_pub = diags

        # REP 103 pan +20 deg is the emulated head's -20 (pan_inverted, the default); 0.05 deg
        # of slack for the stop frame's wire time.
        def pose():
            h = device.status()['heads']['1']
            return h['pan_deg'], h['tilt_deg']
        report, worst = flood_into_limits(node, 6, lambda: node.heads[1].refused.count, pose,
                                          (-20.05, 20.05, -10.05, 15.05), 3.0, 'emulated head')
        # The limits were reached, less the travel limit_lookahead keeps clear of them.
        assert worst[0] > 17.0 and worst[1] > 12.0, worst

        refusals_on_diagnostics(node, diags, node.heads[1].refused.count, report)
    finally:
        if node is not None:
            node.destroy_node()
        device.close()


def test_onvif_driver_refuses_and_counts_bad_commands_and_keeps_the_camera_in_its_limits(ros):
    """The driver in-process against the fake ONVIF camera (HTTP on 127.0.0.1); the camera's
    position is read off it after every command."""
    import math
    import time

    from ptz_pelco_driver.onvif_driver_node import OnvifDriverNode
    from ptz_pelco_driver.onvif_emulator import FakeCameraConfig, FakeCameraServer
    D = math.radians
    limits = dict(pan_min=D(-30.0), pan_max=D(30.0), tilt_min=D(-10.0), tilt_max=D(20.0))
    camera = FakeCameraServer(FakeCameraConfig()).start()
    node = None
    try:
        node = OnvifDriverNode(namespace='/cam0', context=ros.context, parameter_overrides=[
            Parameter('host', value='127.0.0.1'), Parameter('port', value=camera.port),
            Parameter('credentials_env', value=''), Parameter('poll_rate', value=10.0),
            *(Parameter(k, value=v) for k, v in limits.items())])
        deadline = time.monotonic() + 30.0
        while not node.session.connected and time.monotonic() < deadline:
            time.sleep(0.05)
        assert node.session.connected, node.session.link_message
        diags = Captured()
        node.diag_pub = diags

        def pose():
            # The generic spaces: x = -1..1 is pan +180..-180 deg, y = -1..1 tilt -90..+90 deg.
            st = camera.camera.status()
            return -180.0 * st['x'], 90.0 * st['y']
        report, worst = flood_into_limits(node, 7, lambda: node.refused.count, pose,
                                          (-30.05, 30.05, -10.05, 20.05), 4.0, 'camera')
        assert worst[0] > 25.0 and worst[1] > 8.0, worst

        refusals_on_diagnostics(node, diags, node.refused.count, report)
    finally:
        if node is not None:
            node.destroy_node()
        camera.close()
