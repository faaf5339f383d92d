"""gpa_node's ROS-free parts: its parameter file documents exactly its config with the same
defaults, bad parameters and weights are refused by name; the runtime decides on the paper's
trigger (a working LEA finished), re-sends the standing decision, plans without stale cameras,
and counts bad input by kind without ever stopping."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from harness import INSTALL, ROOT
from ptz_common.head import STATUS_FAULT, STATUS_STALE
from ptz_gpa_node.node_config import PACKAGE_WEIGHTS, GpaNodeConfig, load_node_planner
from ptz_gpa_node.node_runtime import BAD_KINDS, GpaRuntime
from ptz_gpa_node.observation import LEA_DONE, LEA_ENHANCING, LEA_IDLE, LeaReport

from gpa.gpa_inputs import CAMERAS, frame, head, idle, weights

CONFIG = ROOT / 'src' / 'ptz_gpa_node' / 'config' / 'gpa.yaml'
T0 = 1000.0


def test_yaml_documents_every_parameter_with_its_default():
    params = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
    defaults = GpaNodeConfig.defaults()
    assert set(params) == set(defaults)
    for name, value in defaults.items():
        assert params[name] == value, name
    text = CONFIG.read_text()
    for name in defaults:
        line = next(l for l in text.splitlines() if l.strip().startswith(name + ':'))
        assert '#' in line, name
    readme = (ROOT / 'src' / 'ptz_gpa_node' / 'README.md').read_text()
    for name in defaults:
        assert f'`{name}`' in readme, f'README.md does not document {name}'
    assert (INSTALL / 'ptz_gpa_node' / 'share' / 'ptz_gpa_node' / 'config' / 'gpa.yaml').exists()


def test_config_coerces_and_names_bad_parameters():
    cfg = GpaNodeConfig.from_values({'stale_timeout': 3, 'camera_ids': ['a', 'b'], 'max_range': 100})
    assert cfg.stale_timeout == 3.0 and isinstance(cfg.stale_timeout, float)
    pc = cfg.planner_config(hidden=32)
    assert pc.graph.max_range == 100.0 and pc.hidden == 32 and pc.tracker.max_coast == 30.0
    assert GpaNodeConfig().weights_path == PACKAGE_WEIGHTS
    with pytest.raises(ValueError, match='parameter feature_dim: expected int'):
        GpaNodeConfig.from_values({'feature_dim': 'long'})
    with pytest.raises(ValueError, match='stale_timeout must be a finite number > 0') as exc:
        GpaNodeConfig.from_values({'stale_timeout': -1.0, 'camera_ids': ['cam0', 'cam0']})
    assert 'repeat a camera' in str(exc.value)
    with pytest.raises(ValueError, match='not namespace names'):
        GpaNodeConfig.from_values({'camera_ids': ['cam 0']})
    with pytest.raises(ValueError, match='unknown'):
        GpaNodeConfig.from_values({'period': 1.0})
    assert GpaNodeConfig().planner_config(64).decode == 'per_camera'
    assert GpaNodeConfig.from_values({'decode': 'joint'}).planner_config(64).decode == 'joint'
    with pytest.raises(ValueError, match="decode must be one of"):
        GpaNodeConfig.from_values({'decode': 'greedy'})


def test_weights_refused_when_missing_or_mismatched(tmp_path):
    with pytest.raises(ValueError, match='does not exist'):
        load_node_planner(GpaNodeConfig(weights=str(tmp_path / 'none.pt')))
    text = tmp_path / 'text.pt'
    text.write_text('not weights')
    with pytest.raises(ValueError, match='not a GPA weights file'):
        load_node_planner(GpaNodeConfig(weights=str(text)))
    good = weights(tmp_path / 'gpa.pt')
    assert load_node_planner(GpaNodeConfig(weights=good)).cfg.graph.max_range == 350.0
    blob = torch.load(good, weights_only=False)
    blob['net']['tgt_dim'] += 1
    torch.save(blob, tmp_path / 'other.pt')
    with pytest.raises(ValueError, match='tgt_dim'):
        load_node_planner(GpaNodeConfig(weights=str(tmp_path / 'other.pt')))
    blob = torch.load(good, weights_only=False)
    blob['net'] = {}
    blob['state_dict'] = {k: v[:1] if v.dim() else v for k, v in blob['state_dict'].items()}
    torch.save(blob, tmp_path / 'shape.pt')
    with pytest.raises(ValueError, match='do not fit the network'):
        load_node_planner(GpaNodeConfig(weights=str(tmp_path / 'shape.pt')))


def test_a_bare_weights_name_is_one_of_the_package_weights(tmp_path):
    """gpa_s3.pt: the paper's DQN, shipped beside the default (the pair planner)."""
    assert GpaNodeConfig(weights='gpa_s3.pt').weights_path == PACKAGE_WEIGHTS.parent / 'gpa_s3.pt'
    assert GpaNodeConfig(weights='./gpa_s3.pt').weights_path == Path('./gpa_s3.pt')
    assert GpaNodeConfig(weights=str(tmp_path / 'w.pt')).weights_path == tmp_path / 'w.pt'
    if PACKAGE_WEIGHTS.is_file():
        from ptz_gpa_node.pair_net import PairNet
        assert isinstance(load_node_planner(GpaNodeConfig()).net, PairNet)   # the default
        assert not isinstance(load_node_planner(GpaNodeConfig(weights='gpa_s3.pt')).net, PairNet)
    with pytest.raises(ValueError, match=r"none\.pt does not exist \(a bare file name is one of the "
                                         r"package's weights: .*gpa\.pt.*write \./none\.pt"):
        load_node_planner(GpaNodeConfig(weights='none.pt'))


@pytest.fixture(scope='module')
def weights_file(tmp_path_factory):
    return weights(tmp_path_factory.mktemp('gpa') / 'gpa.pt')


def runtime(weights_file, **params) -> GpaRuntime:
    cfg = GpaNodeConfig.from_values({'weights': weights_file, **params})
    return GpaRuntime(cfg, load_node_planner(cfg), T0)


def feed(rt, now, cams=tuple(CAMERAS), leas=None, truth_id=-1, dets=True):
    """Every camera's three topics at ``now``."""
    for c in cams:
        assert rt.on_state(c, head(c, now), now)
        assert rt.on_lea(c, c, (leas or {}).get(c, idle(now)), now)
        assert rt.on_detections(c, c, now, frame(c, truth_id) if dets else [], [], now)


def lea(state, target, step, now):
    return LeaReport(state=state, target_id=target, decision_step=step, confidence=0.5, stamp=now)


def test_first_decision_assigns_every_camera_an_existing_target(weights_file):
    rt = runtime(weights_file)
    feed(rt, T0 + 0.1, cams=('cam0', 'cam1'))
    assert rt.tick(T0 + 0.1).decision is None          # cam2 not heard yet
    feed(rt, T0 + 0.2)
    out = rt.tick(T0 + 0.2)
    d = out.decision
    assert out.reason == 'first decision' and d.assignments.decision_step == 1
    rows = d.assignments.assignments
    assert [a.camera_id for a in rows] == list(CAMERAS)
    assert len(d.targets) == 3 and d.assignments.target_ids == tuple(t.id for t in d.targets)
    for a in rows:
        assert a.target_id in d.assignments.target_ids and not a.locked
        assert a.class_name == 'person' and a.position_known and a.distance > 0
        assert len(a.probabilities) == 3 and abs(sum(a.probabilities) - 1) < 1e-5
    assert rt.bad.total == 0


def test_truth_ids_do_not_change_the_decision(weights_file):
    a, b = runtime(weights_file), runtime(weights_file)
    feed(a, T0 + 0.1)
    feed(b, T0 + 0.1, truth_id=7)
    da, db = a.tick(T0 + 0.1).decision, b.tick(T0 + 0.1).decision
    assert [(x.camera_id, x.target_id) for x in da.assignments.assignments] == \
        [(x.camera_id, x.target_id) for x in db.assignments.assignments]
    assert all(d.truth_id == -1 for c in b.cameras.values() for d in c.detections)


def test_decides_when_a_working_lea_finishes_and_republishes_between(weights_file):
    rt = runtime(weights_file, republish_period=1.0, min_decision_interval=0.5)
    feed(rt, T0 + 0.1)
    d1 = rt.tick(T0 + 0.1).decision
    task = {a.camera_id: a.target_id for a in d1.assignments.assignments}
    # The LEAs have not heard the decision yet: an earlier DONE does not end the new task.
    old = {c: lea(LEA_DONE, task[c], 0, T0 + 0.6) for c in CAMERAS}
    feed(rt, T0 + 0.6, leas=old)
    assert rt.tick(T0 + 0.6).decision is None
    # They took it: busy, no decision; the standing one is re-sent every republish_period.
    busy = {c: lea(LEA_ENHANCING, task[c], 1, T0 + 1.0) for c in CAMERAS}
    feed(rt, T0 + 1.0, leas=busy)
    assert rt.tick(T0 + 1.0).decision is None
    out = rt.tick(T0 + 1.15)
    assert out.republish is d1.assignments and out.decision is None
    assert rt.tick(T0 + 1.5).republish is None
    # One of them finishes: a decision, in which the busy ones keep their tasks, locked.
    busy['cam1'] = lea(LEA_DONE, task['cam1'], 1, T0 + 1.6)
    feed(rt, T0 + 1.6, leas=busy)
    out = rt.tick(T0 + 1.6)
    assert out.reason == 'cam1 finished' and out.decision.assignments.decision_step == 2
    rows = {a.camera_id: a for a in out.decision.assignments.assignments}
    assert rows['cam0'].locked and rows['cam2'].locked and not rows['cam1'].locked
    assert rows['cam0'].target_id == task['cam0']
    # A locked task was taken already (its step is the LEA's); an LEA restarted (IDLE) finishes.
    assert rt.tasks['cam0'].taken and rt.tasks['cam0'].step == 1
    busy['cam0'] = LeaReport(state=LEA_IDLE, stamp=T0 + 2.5)
    feed(rt, T0 + 2.5, leas=busy)
    assert rt.tick(T0 + 2.5).reason == 'cam0 finished'


def working(rt, done: str):
    """The first decision, then at T0 + 1 every LEA on its task, ``done`` DONE, the others
    enhancing: (the tasks by camera, the LEA reports)."""
    feed(rt, T0 + 0.1)
    task = {a.camera_id: a.target_id for a in rt.tick(T0 + 0.1).decision.assignments.assignments}
    leas = {c: lea(LEA_DONE if c == done else LEA_ENHANCING, task[c], 1, T0 + 1.0) for c in CAMERAS}
    feed(rt, T0 + 1.0, leas=leas)
    return task, leas


def test_decide_on_finished_waits_for_a_subset(weights_file):
    rt = runtime(weights_file, decide_on_finished=2, max_decision_period=30.0)
    task, leas = working(rt, 'cam0')
    assert rt.tick(T0 + 1.0).decision is None
    leas['cam2'] = lea(LEA_DONE, task['cam2'], 1, T0 + 1.5)
    feed(rt, T0 + 1.5, leas=leas)
    assert rt.tick(T0 + 1.5).reason == 'cam0, cam2 finished'


def test_idle_and_max_periods(weights_file):
    rt = runtime(weights_file, idle_decision_period=1.0, max_decision_period=3.0)
    feed(rt, T0 + 0.1, dets=False)                        # nothing in view: nobody works
    d = rt.tick(T0 + 0.1).decision
    assert all(a.idle for a in d.assignments.assignments) and not d.targets
    feed(rt, T0 + 0.9, dets=False)
    assert rt.tick(T0 + 0.9).decision is None
    feed(rt, T0 + 1.2, dets=False)
    assert rt.tick(T0 + 1.2).reason == 'no camera has a task'
    feed(rt, T0 + 1.4)
    d = rt.tick(T0 + 2.2)
    assert d.reason == 'no camera has a task' and rt.tasks
    for t in (3.0, 4.0, 5.3):
        feed(rt, T0 + t, leas={c: lea(LEA_ENHANCING, rt.tasks[c].target_id, 3, T0 + t)
                                 for c in rt.tasks})
        out = rt.tick(T0 + t)
    assert out.reason.startswith('max_decision_period')


def test_stale_camera_is_planned_without(weights_file):
    rt = runtime(weights_file, stale_timeout=1.0)
    feed(rt, T0 + 0.1)
    assert rt.tick(T0 + 0.1).decision is not None
    for t in (0.6, 1.0, 1.4):
        feed(rt, T0 + t, cams=('cam0', 'cam1'))
    assert rt.live(T0 + 1.4) == ['cam0', 'cam1']
    assert rt.cameras['cam2'].missing(T0 + 1.4, 1.0) == ['ptz/state', 'detections', 'lea/status']
    out = rt.tick(T0 + 1.4)
    assert out.reason == "cameras changed: stale ['cam2']"
    assert [a.camera_id for a in out.decision.assignments.assignments] == ['cam0', 'cam1']
    feed(rt, T0 + 2.0)
    assert rt.tick(T0 + 2.0).reason == "cameras changed: back ['cam2']"


def test_a_dropped_cameras_target_goes_to_a_spare_camera(weights_file):
    """Issue 23 item 2: the camera working on a target drops out (its LEA died); the decision made
    without it hands that target to a camera that doubles up on another one, unlocked, so the
    target is not left alone until someone finishes."""
    rt = runtime(weights_file, stale_timeout=1.0)
    feed(rt, T0 + 0.1)
    first = rt.tick(T0 + 0.1).decision
    ids = list(first.assignments.target_ids)
    x = rt.tasks['cam0'].target_id if 'cam0' in rt.tasks else ids[0]
    z = next(i for i in ids if i != x)
    leas = {'cam0': lea(LEA_ENHANCING, x, 1, T0 + 0.5), 'cam1': lea(LEA_ENHANCING, z, 1, T0 + 0.5),
            'cam2': lea(LEA_ENHANCING, z, 1, T0 + 0.5)}
    feed(rt, T0 + 0.5, leas=leas)
    rt.tasks['cam0'].target_id = x            # cam0's task is x, whatever the planner chose
    for t in (1.0, 1.4):
        feed(rt, T0 + t, cams=('cam1', 'cam2'), leas={c: lea(LEA_ENHANCING, z, 1, T0 + t) for c in CAMERAS})
    out = rt.tick(T0 + 1.6)
    assert out.reason == "cameras changed: stale ['cam0']"
    rows = {a.camera_id: a for a in out.decision.assignments.assignments}
    assert sorted(rows) == ['cam1', 'cam2']
    took = [c for c, a in rows.items() if a.target_id == x]
    assert len(took) == 1 and not rows[took[0]].locked and rows[took[0]].has_bearing
    kept = [c for c in rows if c not in took]
    assert rows[kept[0]].target_id == z and rows[kept[0]].locked
    assert rt.tasks[took[0]].target_id == x and not rt.tasks[took[0]].taken
    assert ('info', f'{took[0]} takes target {x} over from a camera that dropped out') in rt.take_events()


def test_every_camera_gone_and_back_calls_for_a_decision(weights_file):
    """The simulator (or the network) gone for longer than stale_timeout: no camera is live, so
    no decision can be made; when they are back, the set of live cameras is the standing one,
    but the world went on without the plan: a new decision."""
    rt = runtime(weights_file, stale_timeout=1.0)
    feed(rt, T0 + 0.1)
    assert rt.tick(T0 + 0.1).decision is not None
    for t in (1.5, 2.5, 3.5):
        assert rt.live(T0 + t) == [] and rt.tick(T0 + t).decision is None
    feed(rt, T0 + 4.0)
    out = rt.tick(T0 + 4.0)
    assert out.reason == "cameras changed: back ['cam0', 'cam1', 'cam2']"
    feed(rt, T0 + 4.6)
    assert rt.tick(T0 + 4.6).decision is None           # once, not at every check after


@pytest.mark.parametrize('status', [STATUS_FAULT, STATUS_STALE])
def test_a_head_its_driver_reports_faulted_or_stale_is_planned_without_until_it_recovers(
        weights_file, status):
    """Issue 23 item 2: a camera whose driver reports FAULT or STALE is out of the plan at the
    next check (check_rate 10 Hz: 0.1 s), with the reason on /diagnostics, and back with its
    first OK state. Its topics keep arriving meanwhile: staleness of topics alone would not see it."""
    rt = runtime(weights_file)
    feed(rt, T0 + 0.1)
    assert rt.tick(T0 + 0.1).decision is not None
    feed(rt, T0 + 0.6)
    assert rt.tick(T0 + 0.65).decision is None          # past min_decision_interval, nothing due
    word = {STATUS_FAULT: 'FAULT', STATUS_STALE: 'STALE'}[status]
    t, first_bad, out = T0 + 0.7, None, None
    while t < T0 + 3.0:
        feed(rt, t, cams=('cam0', 'cam2'))
        bad = dataclasses.replace(head('cam1', t), status=status, status_message='link down')
        assert rt.on_state('cam1', bad, t)             # accepted: it is what the driver knows
        assert rt.on_lea('cam1', 'cam1', idle(t), t)
        assert rt.on_detections('cam1', 'cam1', t, frame('cam1', -1), [], t)
        first_bad = first_bad or t
        out = rt.tick(t + 0.05)                         # the node's check, between messages
        if out.decision is not None:
            break
        t += 0.1
    assert out.reason == "cameras changed: stale ['cam1']"
    taken_out = t + 0.05 - first_bad
    assert taken_out <= 0.15
    assert [a.camera_id for a in out.decision.assignments.assignments] == ['cam0', 'cam2']
    assert rt.cameras['cam1'].missing(t + 0.05, rt.cfg.stale_timeout) == [f'head {word}: link down']
    t += 1.0
    feed(rt, t)                                         # an OK state again
    back = rt.tick(t)
    assert back.reason == "cameras changed: back ['cam1']"
    assert [a.camera_id for a in back.decision.assignments.assignments] == ['cam0', 'cam1', 'cam2']
    print(f'head {word}: out of the plan {taken_out:.2f} s after its first {word} state, '
          f'back at its first OK state')


def test_first_decision_without_cameras_leaves_them_out_of_the_graph(weights_file):
    """Issue 23: a first decision made while two cameras had no accepted state once computed
    their features from placeholders (a log of zoom 0 in the graph: NaN features through message
    passing). Cameras without every input accepted are absent from the graph; what is in it is
    finite, with numpy's floating-point errors raised."""
    rt = runtime(weights_file, stale_timeout=1.0)
    bad = dataclasses.replace(head('cam1', T0 + 0.1), zoom=0.0)   # refused: not live
    assert not rt.on_state('cam1', bad, T0 + 0.1)
    assert rt.on_state('cam0', head('cam0', T0 + 0.1), T0 + 0.1)  # state only: not live
    for t in (0.1, 0.6, 1.1):
        feed(rt, T0 + t, cams=('cam2',))
    assert rt.tick(T0 + 0.6).decision is None        # stale_timeout not over yet
    with np.errstate(all='raise'):
        out = rt.tick(T0 + 1.1)
    assert out.reason == "first decision, without ['cam0', 'cam1']"
    g = out.decision.graph
    assert g.cam_x.shape[0] == 1 and g.tgt_x.shape[0] >= 1
    for name in ('cam_x', 'tgt_x', 'edge_attr'):
        assert torch.isfinite(getattr(g, name)).all(), name
    assert [a.camera_id for a in out.decision.assignments.assignments] == ['cam2']
    assert rt.bad.counts['invalid_value'] == 1


def test_bad_inputs_are_counted_by_kind_and_never_stop_the_planner(weights_file):
    rt = runtime(weights_file, warn_hold=5.0)
    now = T0 + 0.1
    feed(rt, now)
    assert rt.tick(now).decision is not None and not rt.warning(now)
    now = T0 + 0.6
    good = frame('cam0')
    nan_ray = dataclasses.replace(good[0], bearing=math.nan)
    short = dataclasses.replace(good[0], feature=np.ones(64, np.float32) / 8.0)
    nan_feature = dataclasses.replace(good[0], feature=np.full(128, np.nan, np.float32))
    # A frame with a NaN ray, a short feature, a NaN feature and one conversion error keeps
    # only its good detection.
    assert rt.on_detections('cam0', 'cam0', now, [nan_ray, short, nan_feature, good[0]],
                            ['detection 4: Detection: detection cx is not finite: nan'], now)
    assert len(rt.cameras['cam0'].detections) == 1
    assert not rt.on_detections('cam1', 'cam7', now, frame('cam1'), [], now)     # unknown camera
    assert not rt.on_state('cam1', head('cam2', now), now)                       # another's state
    assert not rt.on_state('cam1', dataclasses.replace(head('cam1', now), mount_x=math.inf), now)
    # A fixed lens (zoom_min == zoom_max) or a NaN limit would give the graph NaN features.
    assert not rt.on_state('cam1', dataclasses.replace(head('cam1', now), zoom_min=30.0), now)
    assert not rt.on_state('cam1', dataclasses.replace(head('cam1', now), pan_max=math.nan), now)
    assert not rt.on_detections('cam2', 'cam2', T0 + 0.05, frame('cam2'), [], now)  # out of order
    assert not rt.on_state('cam2', head('cam2', now + 5.0), now)                 # in the future
    assert not rt.on_lea('cam2', 'cam2', idle(now - 60.0), now)                  # 60 s old
    c = rt.bad.counts
    assert c['invalid_value'] == 6 and c['feature_length'] == 1 and c['unknown_camera'] == 2
    assert c['stamp'] == 3 and rt.warning(now) and set(c) <= set(BAD_KINDS)
    events = rt.take_events()
    assert len(events) == 4 and all(level == 'warn' for level, _ in events)   # one per kind
    assert "PtzState on /cam1 says camera_id 'cam2'" in rt.bad.last['unknown_camera'][0]
    # A planner input the tracker refuses (here smuggled past the checks) skips one decision
    # and drops the detections; the next decision goes ahead.
    rt.cameras['cam1'].detections = (dataclasses.replace(good[0], confidence=2.0),)
    rt.decided_at = -math.inf
    rt.tasks = {}
    assert rt.tick(now).decision is None and c['tracker_input'] == 1
    feed(rt, T0 + 2.0)
    assert rt.tick(T0 + 2.0).decision is not None
    assert not rt.warning(T0 + 5.7)


def test_a_camera_sent_back_to_the_target_it_confirmed_holds_it_and_does_not_work(weights_file):
    """The planner re-sends cam1 the target cam1's LEA reports DONE on: the LEA holds that task
    (ptz_lea_node.runtime), so it is no work and its DONE never calls for another decision;
    that would spin through decisions, one per confirmation."""
    rt = runtime(weights_file, min_decision_interval=0.1, max_decision_period=30.0)
    task, leas = working(rt, 'cam1')
    decide = rt.planner.decide

    def send_cam1_back(graph, step):
        d = decide(graph, step)
        rows = tuple(dataclasses.replace(a, target_id=task['cam1'], locked=False)
                     if a.camera_id == 'cam1' else a for a in d.assignments.assignments)
        return dataclasses.replace(d, assignments=dataclasses.replace(d.assignments, assignments=rows))

    rt.planner.decide = send_cam1_back
    out = rt.tick(T0 + 1.0)
    assert out.reason == 'cam1 finished'
    assert 'cam1' not in rt.tasks and set(rt.tasks) == {'cam0', 'cam2'}
    for t in (1.5, 2.0, 3.0):          # cam1 goes on reporting DONE on it: no decision
        feed(rt, T0 + t, leas={c: dataclasses.replace(r, stamp=T0 + t) for c, r in leas.items()})
        assert rt.tick(T0 + t).decision is None
    leas = {c: dataclasses.replace(r, stamp=T0 + 3.5) for c, r in leas.items()}
    leas['cam0'] = lea(LEA_DONE, task['cam0'], 1, T0 + 3.5)   # real work finishing still counts
    feed(rt, T0 + 3.5, leas=leas)
    assert rt.tick(T0 + 3.5).reason == 'cam0 finished'


def test_cleared_targets_are_forgotten_and_the_next_frames_decide_with_new_ids(weights_file):
    """clear_targets (gpa_node's ~/clear_targets, the soak's call after each simulator reset):
    the same-looking targets at the same places after it are new targets, not the old ones
    with their enhanced marks; ids count on; the decision waits for frames after the clear."""
    rt = runtime(weights_file, min_decision_interval=0.5)
    task, leas = working(rt, done='cam1')
    assert rt.tick(T0 + 1.0).reason == 'cam1 finished'
    old_ids = set(rt.planner.tracker.track_ids())
    assert rt.clear_targets(T0 + 1.2) == len(old_ids) == 3
    assert rt.planner.tracker.track_ids() == [] and rt.tasks == {}
    feed(rt, T0 + 1.1, leas=leas, dets=False)      # frames from before the clear: no decision
    assert rt.tick(T0 + 1.3).decision is None
    feed(rt, T0 + 1.4, leas=leas)                   # the new scene
    out = rt.tick(T0 + 1.4)
    assert out.reason == 'targets cleared'
    new_ids = {t.id for t in out.decision.targets}
    assert len(new_ids) == 3 and not new_ids & old_ids and min(new_ids) > max(old_ids)
    assert not any(t.enhanced for t in out.decision.targets)
    assert out.decision.assignments.decision_step == 3 and rt.cleared_at is None
    # Cameras whose clocks run behind the GCU's send frames stamped before the clear: the
    # decision comes stale_timeout after it.
    rt.clear_targets(T0 + 2.0)
    late = T0 + 2.0 + rt.cfg.stale_timeout
    for c in CAMERAS:
        assert rt.on_state(c, head(c, late - 0.1), late - 0.1) and rt.on_lea(c, c, idle(late - 0.1), late - 0.1)
        assert rt.on_detections(c, c, T0 + 1.95, frame(c), [], late - 0.1)
    assert rt.tick(late - 0.1).decision is None
    assert rt.tick(late).reason == 'targets cleared'
