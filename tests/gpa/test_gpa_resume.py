"""gpa_node's checkpoint (``resume``): a planner restarted from it numbers its next decision on
from the old one and gives every target the id it had, where a fresh one would renumber them;
a checkpoint that is stale, from the future, for other cameras or not a checkpoint is refused
with the reason and changes nothing."""
import math
import pickle
from types import SimpleNamespace

import pytest
from rclpy.parameter import Parameter

from ptz_common.ros.detection import detections_to_msg
from ptz_common.ros.ptz import sec_to_stamp, state_to_msg
from ptz_gpa_node import resume
from ptz_gpa_node.observation import LeaReport
from ptz_gpa_node.ros.convert import lea_report_to_msg
from ptz_gpa_node.node_config import GpaNodeConfig

from gpa.gpa_inputs import CAMERAS, TARGETS, frame, head
from gpa.test_gpa_runtime import T0, feed, runtime, weights_file  # noqa: F401 (weights_file: the fixture)


def ids_by_camera(decision) -> dict[str, int]:
    """{camera whose person it is: global id}, matched by position (each person stands in front
    of one camera)."""
    out = {}
    for t in decision.targets:
        cam = min(TARGETS, key=lambda c: math.dist(TARGETS[c], t.position))
        assert math.dist(TARGETS[cam], t.position) < 5.0
        out[cam] = t.id
    return out


def history(rt) -> dict[str, int]:
    """cam2's person is seen first (id 0), the other two a decision later (ids 1 and 2): ids a
    fresh planner, seeing all three at once, would give otherwise."""
    feed(rt, T0 + 0.1, cams=('cam0', 'cam1'), dets=False)
    feed(rt, T0 + 0.1, cams=('cam2',))
    assert [t.id for t in rt.decide(T0 + 0.1, 'test').targets] == [0]
    feed(rt, T0 + 0.7)
    return ids_by_camera(rt.decide(T0 + 0.7, 'test'))


def test_a_restarted_planner_resumes_the_step_and_keeps_every_targets_id(weights_file, tmp_path):
    before = runtime(weights_file)
    ids = history(before)
    assert ids['cam2'] == 0 and sorted(ids.values()) == [0, 1, 2]
    path = tmp_path / 'gpa_state.pkl'
    resume.save(path, before, T0 + 0.7)
    assert not list(tmp_path.glob('.*.tmp'))        # written via a temporary file, renamed

    after = runtime(weights_file)                   # the restarted node, 3 s later
    got = resume.load(path, after, T0 + 3.7, max_age=30.0)
    assert isinstance(got, resume.Resumed), got
    assert got.step == 2 and got.track_ids == (0, 1, 2) and abs(got.age - 3.0) < 1e-9
    assert 'decision step 2, 3 targets (ids 0, 1, 2), saved 3.0 s ago' == got.describe()
    feed(after, T0 + 3.7)
    d = after.decide(T0 + 3.7, 'first decision')
    assert d.assignments.decision_step == 3
    assert ids_by_camera(d) == ids

    fresh = runtime(weights_file)                   # without the checkpoint: renumbered
    feed(fresh, T0 + 3.7)
    d = fresh.decide(T0 + 3.7, 'first decision')
    assert d.assignments.decision_step == 1 and ids_by_camera(d) != ids


def test_unusable_checkpoints_are_refused_with_the_reason_and_change_nothing(weights_file, tmp_path):
    before = runtime(weights_file)
    history(before)
    path = tmp_path / 'gpa_state.pkl'
    resume.save(path, before, T0 + 0.7)

    def refused(p, now=T0 + 1.0, max_age=30.0, **params):
        rt = runtime(weights_file, **params)
        got = resume.load(p, rt, now, max_age)
        assert isinstance(got, str)
        assert rt.step == 0 and rt.planner.tracker.track_ids() == [] and rt.last_stamp is None
        return got

    assert refused(tmp_path / 'none.pkl').startswith('no checkpoint at')
    assert 'older than resume_max_age (30.0 s)' in refused(path, now=T0 + 40.0)
    assert 'in the future of this clock' in refused(path, now=T0)
    assert "made for cameras ['cam0', 'cam1', 'cam2']" in refused(path, camera_ids=['cam0', 'cam1'])
    assert 'other tracker settings' in refused(path, max_coast=10.0)
    truncated = tmp_path / 'truncated.pkl'
    truncated.write_bytes(path.read_bytes()[:100])
    assert 'is not a readable checkpoint' in refused(truncated)
    text = tmp_path / 'text.pkl'
    text.write_text('camera_ids: [cam0]\n')
    assert 'is not a readable checkpoint' in refused(text)
    other = tmp_path / 'other.pkl'
    other.write_bytes(pickle.dumps({'step': 3}))
    assert 'is not a gpa_node checkpoint' in refused(other)
    blob = pickle.loads(path.read_bytes())
    blob['version'] = 99
    newer = tmp_path / 'newer.pkl'
    newer.write_bytes(pickle.dumps(blob))
    assert 'checkpoint version 99, this node reads 1' in refused(newer)


def test_a_checkpoint_that_cannot_be_written_raises_oserror(weights_file, tmp_path):
    rt = runtime(weights_file)
    with pytest.raises(OSError):
        resume.save(tmp_path / 'missing' / 'gpa_state.pkl', rt, T0)


def test_resume_parameters_are_validated():
    with pytest.raises(ValueError, match='resume_max_age must be a finite number > 0'):
        GpaNodeConfig.from_values({'resume_max_age': 0.0})
    assert GpaNodeConfig().state_file == '' and set(CAMERAS) == set(GpaNodeConfig().camera_ids)


def test_gpa_node_saves_each_decision_before_it_publishes_it(ros, weights_file, tmp_path):
    """Killed between publishing decision N and saving it, a node would come back at N - 1 and
    send a second decision N, which the LEAs holding the first ignore. Seen in the graph test
    (tests/reliability/test_process_faults.py): step 5 published twice."""
    from ptz_gpa_node.gpa_node import GpaNode
    path = tmp_path / 'gpa_state.pkl'
    node = GpaNode(context=ros.context, parameter_overrides=[
        Parameter('weights', value=weights_file), Parameter('camera_ids', value=list(CAMERAS)),
        Parameter('state_file', value=str(path))])
    saved_at_publish = []

    def check(msg):                 # the publisher of /gpa/assignments: what the file holds now
        with open(path, 'rb') as f:
            saved_at_publish.append((msg.decision_step, pickle.load(f)['step']))
    try:
        node.pub_assign = SimpleNamespace(publish=check)
        node.pub_targets = SimpleNamespace(publish=lambda msg: None)
        for step in range(2):
            now = node.now()
            for c in CAMERAS:
                node.on_state(c, state_to_msg(head(c, now)))
                msg = detections_to_msg(frame(c), c, 640, 360)
                msg.header.stamp = sec_to_stamp(now)
                node.on_detections(c, msg)
                node.on_lea(c, lea_report_to_msg(LeaReport(stamp=now), c))
            node.runtime.decided_at = -1e9      # no min_decision_interval wait
            node.runtime.standing_cameras = ()  # the live set "changed": decide now
            node.on_tick()
        assert saved_at_publish == [(1, 1), (2, 2)]
    finally:
        node.destroy_node()
