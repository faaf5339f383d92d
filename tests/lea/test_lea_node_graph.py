"""lea_node driven by sim_node over topics, in separate processes: an assigned enhancement in view
completes and is reported DONE with the confidence reached; an out-of-view assignment slews to
the bearing first; with no GPA the node enhances by itself; bad parameters fail clearly."""
import math
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ptz_interfaces.msg import Assignment, AssignmentArray, DetectionArray, LeaStatus, PtzCommand

# The shipped single_camera scenario: cam0 at (0, 0, 6 m) facing +y; a person (id 0) in view at
# (15, 120) and a vehicle (id 1) out of view at (-140, 60).
PERSON = (15.0, 120.0, 0.85)
VEHICLE = (-140.0, 60.0, 0.75)


def assignment(target_id, point, step=1):
    a = Assignment(camera_id='cam0', global_target_id=target_id, has_bearing=True,
                   position_known=True)
    a.bearing = math.atan2(point[1], point[0])
    a.elevation = math.atan2(point[2] - 6.0, math.hypot(point[0], point[1]))
    a.world_position.x, a.world_position.y, a.world_position.z = point
    a.distance = math.hypot(point[0], point[1])   # cam0's mount is at the origin
    return AssignmentArray(decision_step=step, target_ids=[target_id], assignments=[a])


def start_graph(launch, ros, policy, **lea_params):
    sim = launch('ptz_sim_node', 'sim_node', params={'scenario': 'single_camera', 'seed': 3})
    params = {'policy': policy, 'standalone': False}
    params.update(lea_params)
    lea = launch('ptz_lea_node', 'lea_node', namespace='/cam0', params=params)
    status = ros.collect(LeaStatus, '/cam0/lea/status')
    # lea_node is up and hears the sim once it reports an idle status.
    assert ros.spin_until(lambda: any(s.state == LeaStatus.STATE_IDLE for s in status), 30.0), \
        lea.log() + sim.log()
    return sim, lea, status


def publish_until_heard(ros, msg, status, timeout=20.0):
    pub = ros.node.create_publisher(AssignmentArray, '/gpa/assignments', 10)
    ros.wait_for_subscribers(pub, timeout=15.0)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pub.publish(msg)  # the GPA repeats its decision; the LEA keeps the running task
        if ros.spin_until(lambda: any(s.global_target_id == msg.assignments[0].global_target_id
                                      and s.state != LeaStatus.STATE_IDLE for s in status), 1.0):
            return pub
    raise AssertionError('lea_node never took the assignment')


def wait_terminal(ros, status, timeout):
    final = {LeaStatus.STATE_DONE, LeaStatus.STATE_LOST, LeaStatus.STATE_FAILED}
    assert ros.spin_until(lambda: any(s.state in final for s in status), timeout), \
        [(s.state, s.confidence, s.message) for s in status[-5:]]
    return next(s for s in status if s.state in final)


@pytest.mark.slow
@pytest.mark.parametrize('policy', ['trained', 'rule'])
def test_assigned_enhancement_completes_done(ros, launch, policy):
    sim, lea, status = start_graph(launch, ros, policy)
    cmds = ros.collect(PtzCommand, '/cam0/ptz/cmd')
    dets = ros.collect(DetectionArray, '/cam0/detections')
    publish_until_heard(ros, assignment(0, PERSON), status)
    done = wait_terminal(ros, status, 90.0)
    assert done.state == LeaStatus.STATE_DONE, (done.message, lea.log()[-2000:])
    assert done.global_target_id == 0 and done.decision_step == 1
    assert done.confidence >= 0.9 and done.best_confidence >= done.confidence - 1e-6
    assert done.start_confidence < 0.9 and done.steps >= 1
    assert 'confidence' in done.message
    assert any(c.mode == PtzCommand.MODE_VELOCITY and c.duration > 0 for c in cmds)
    # Moves longer than the receivers' 0.5 s deadman are kept alive by re-sends with the
    # remaining duration (PtzCommand.msg): the same rates, shorter and shorter.
    vel = [c for c in cmds if c.mode == PtzCommand.MODE_VELOCITY]
    resends = [(a, b) for a, b in zip(vel, vel[1:])
               if (a.pan_rate, a.tilt_rate, a.zoom_rate) == (b.pan_rate, b.tilt_rate, b.zoom_rate)
               and any((a.pan_rate, a.tilt_rate, a.zoom_rate)) and b.duration < a.duration]
    if any(c.duration > 0.5 and any((c.pan_rate, c.tilt_rate, c.zoom_rate)) for c in vel):
        assert resends, [(c.pan_rate, c.zoom_rate, c.duration) for c in vel]
    assert 'deadman' not in sim.log()
    # Published detections carry appearance features and world rays.
    assert ros.spin_until(lambda: any(d.detections for d in dets), 5.0)
    d = next(d for d in dets if d.detections).detections[0]
    assert len(d.feature) == 128 and abs(d.bearing - math.atan2(120, 15)) < 0.2


@pytest.mark.slow
def test_out_of_view_assignment_slews_first(ros, launch):
    sim, lea, status = start_graph(launch, ros, 'rule')
    cmds = ros.collect(PtzCommand, '/cam0/ptz/cmd')
    publish_until_heard(ros, assignment(1, VEHICLE), status)
    done = wait_terminal(ros, status, 120.0)
    assert any(s.state == LeaStatus.STATE_SLEWING for s in status)
    assert cmds[0].mode == PtzCommand.MODE_ABSOLUTE
    # The slew goes towards the vehicle's bearing (pan relative to the +y mount heading).
    assert cmds[0].pan == pytest.approx(math.atan2(60, -140) - math.pi / 2, abs=0.01)
    assert done.state == LeaStatus.STATE_DONE and done.confidence >= 0.9, done.message


@pytest.mark.slow
def test_standalone_enhances_without_gpa(ros, launch):
    diags = ros.collect(DiagnosticArray, '/diagnostics')
    sim, lea, status = start_graph(launch, ros, 'rule', standalone=True, standalone_timeout=1.0)
    done = wait_terminal(ros, status, 90.0)
    assert done.state == LeaStatus.STATE_DONE and done.global_target_id == -1
    assert done.message.startswith('[standalone]') and done.confidence >= 0.9
    # Its diagnostics say standalone too: an LEA that no planner reaches must not read 'gpa'.
    def mode():
        mine = [d.status[0] for d in diags if d.status and d.status[0].name == 'lea_node: cam0']
        return mine and (mine[-1].message, {kv.key: kv.value for kv in mine[-1].values}['mode'])
    assert ros.spin_until(lambda: mode() and mode()[1] == 'standalone', 5.0), mode()
    assert '(standalone)' in mode()[0]


def test_bad_parameters_fail_clearly(launch):
    proc = launch('ptz_lea_node', 'lea_node', namespace='/cam0',
                  params={'detector_backend': 'yolo9000'})
    assert proc.popen.wait(timeout=30) == 2
    assert "detector_backend 'yolo9000' is not one of" in proc.log()
    assert 'Traceback' not in proc.log()
    proc = launch('ptz_lea_node', 'lea_node', namespace='/cam1',
                  params={'detector_backend': 'onnx', 'onnx_weights': '/nonexistent.onnx'})
    assert proc.popen.wait(timeout=30) == 2
    assert 'does not exist' in proc.log() and 'Traceback' not in proc.log()
    proc = launch('ptz_lea_node', 'lea_node', namespace='/cam2', params={'max_steps': 'many'})
    assert proc.popen.wait(timeout=30) == 2
    assert 'parameter max_steps: expected int' in proc.log() and 'Traceback' not in proc.log()
    proc = launch('ptz_lea_node', 'lea_node', namespace='/cam3',
                  params={'durations': [0.5, 0.2], 'policy': 'rule'})
    assert proc.popen.wait(timeout=30) == 2
    assert 'strictly increasing' in proc.log() and 'Traceback' not in proc.log()


@pytest.mark.slow
def test_image_detector_backends_on_sim_images(ros, launch, tmp_path):
    """onnx (a tiny graph built here) and hog run on sim_node's image_raw inside lea_node."""
    import numpy as np
    from lea.tiny_onnx import gated_model, yolov8_const
    model = gated_model(tmp_path / 'tiny80.onnx', yolov8_const(classes=80), slice(4, None), 1)
    launch('ptz_sim_node', 'sim_node', params={'scenario': 'single_camera', 'seed': 3})
    launch('ptz_lea_node', 'lea_node', namespace='/cam0', name='lea_onnx',
           params={'detector_backend': 'onnx', 'onnx_weights': model, 'onnx_input_size': [64, 96],
                   'policy': 'rule', 'standalone': False})
    msg = ros.wait_for_message(DetectionArray, '/cam0/detections', timeout=30.0,
                               predicate=lambda m: len(m.detections) > 0)
    # The tiny model's person box sits at the network input's centre: 640x360 letterboxed to
    # 96x64 maps it to the image centre, on the optical axis (cam0 looks along +y at pan 0).
    d = msg.detections[0]
    assert d.class_name == 'person' and d.truth_id == -1
    assert (d.cx, d.cy) == pytest.approx((320.0, 180.0), abs=1.0)
    assert len(d.feature) == 128 and abs(np.linalg.norm(d.feature) - 1) < 1e-3
    assert d.bearing == pytest.approx(math.pi / 2, abs=0.01)
    assert msg.header.frame_id == 'cam0_optical_frame' and msg.image_width == 640

    launch('ptz_lea_node', 'lea_node', namespace='/cam1', name='lea_hog',
           params={'detector_backend': 'hog', 'camera_id': 'cam0', 'policy': 'rule',
                   'standalone': False},
           remaps={'image_raw': '/cam0/image_raw', 'ptz/state': '/cam0/ptz/state'})
    # HOG finds no people in the sim's few-pixel targets, but it runs on every image.
    hog = ros.wait_for_message(DetectionArray, '/cam1/detections', timeout=30.0)
    assert hog.camera_id == 'cam0' and hog.image_width == 640
