"""The planner's tracker and its association, ROS-free: fusion across cameras, appearance and
class gates, same-frame exclusivity, CV prediction over gaps, stable ids, position-unknown
tracks, LEA reports, truth-id blindness and input errors."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ptz_common.detection import Detection
from ptz_common.head import HeadState
from ptz_gpa_node.association import (INFEASIBLE, AssociationConfig, TrackCue, associate,
                                      pair_cost, range_gate)
from ptz_gpa_node.observation import (LEA_DONE, LEA_ENHANCING, CameraObservation, LeaReport,
                                      PlannerInput)
from ptz_gpa_node.tracks import GlobalTracker, TrackerConfig, TrackerInputError

CAMS = {'cam0': (-75.0, 0.0), 'cam1': (75.0, 0.0)}
DIM = 16


def feature(k: int, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """A unit feature of 'look' k (looks are orthogonal), optionally perturbed."""
    f = np.zeros(DIM)
    f[k] = 1.0
    if noise:
        f += noise * np.random.default_rng(seed).standard_normal(DIM)
    return f / np.linalg.norm(f)


def det(cam: str, x: float, y: float, look: int | None = 0, cls: str = 'person',
        conf: float = 0.6, ground: bool = True, truth_id: int = -1) -> Detection:
    """A detection of a target standing at (x, y), seen from ``cam``'s mount."""
    mx, my = CAMS[cam]
    bearing = math.atan2(y - my, x - mx)
    elevation = -math.atan2(6.0, math.hypot(x - mx, y - my))
    return Detection(class_name=cls, confidence=conf, cx=320.0, cy=180.0, width=10.0, height=20.0,
                     image_width=640, image_height=360, truth_id=truth_id,
                     feature=None if look is None else feature(look),
                     bearing=bearing, elevation=elevation,
                     ground=(x, y, 0.0) if ground else None)


def frame(stamp: float, per_cam: dict[str, list[Detection]], lea: dict | None = None,
          det_stamp: float | None = None) -> PlannerInput:
    cams = []
    for cid, (mx, my) in CAMS.items():
        head = HeadState(mount_x=mx, mount_y=my, mount_yaw=math.pi / 2, camera_id=cid, stamp=stamp)
        cams.append(CameraObservation(camera_id=cid, head=head, detections=tuple(per_cam.get(cid, ())),
                                      detections_stamp=stamp if det_stamp is None else det_stamp,
                                      lea=(lea or {}).get(cid, LeaReport())))
    return PlannerInput(stamp=stamp, cameras=tuple(cams))


# ---------------------------------------------------------------------- association


def test_gate_grows_with_range_and_class_and_appearance_gate():
    cfg = AssociationConfig()
    assert range_gate(cfg, 0.0) == cfg.gate_floor
    assert range_gate(cfg, 200.0) > range_gate(cfg, 50.0) > cfg.gate_floor
    track = TrackCue(class_name='person', position=(0.0, 100.0), feature=feature(0))
    near_far = det('cam0', 0.0, 100.0 + 0.8 * range_gate(cfg, 125.0))
    assert pair_cost(cfg, near_far, 'cam0', CAMS['cam0'], track) < 1.0
    assert pair_cost(cfg, det('cam0', 0.0, 100.0 + 1.2 * range_gate(cfg, 125.0)), 'cam0',
                     CAMS['cam0'], track) == INFEASIBLE
    assert pair_cost(cfg, det('cam0', 0.0, 100.0, cls='vehicle'), 'cam0', CAMS['cam0'],
                     track) == INFEASIBLE
    assert pair_cost(cfg, det('cam0', 0.0, 100.0, look=1), 'cam0', CAMS['cam0'], track) == INFEASIBLE
    # A missing feature is neutral: the pair rests on position.
    assert pair_cost(cfg, det('cam0', 0.0, 100.0, look=None), 'cam0', CAMS['cam0'], track) < 1.0


def test_assignment_is_one_to_one_within_a_frame():
    cfg = AssociationConfig()
    track = TrackCue(class_name='person', position=(0.0, 100.0), feature=feature(0))
    a = associate(cfg, [det('cam0', 0.0, 100.0), det('cam0', 0.5, 100.0)], 'cam0', CAMS['cam0'], [track])
    assert len(a.matches) == 1 and len(a.unmatched) == 1


# ---------------------------------------------------------------------- tracker


def test_two_cameras_seeing_one_target_fuse_to_one_track():
    tr = GlobalTracker()
    out = tr.update(frame(0.0, {'cam0': [det('cam0', 1.0, 120.0)], 'cam1': [det('cam1', 2.5, 121.0)]}))
    assert len(out) == 1
    t = out[0]
    assert t.observing_cameras == ('cam0', 'cam1')
    assert t.position_known and 1.0 < t.position[0] < 2.5 and 120.0 <= t.position[1] <= 121.0
    assert np.isclose(np.linalg.norm(t.feature), 1.0)


def test_two_nearby_targets_of_different_appearance_stay_apart():
    tr = GlobalTracker()
    ids = None
    for k in range(10):
        # 2.5 m apart at 150 m (inside each other's position gate), walking side by side.
        a = det('cam0', 0.0 + 0.2 * k, 150.0, look=0)
        b = det('cam0', 2.5 + 0.2 * k, 150.0, look=1)
        c = det('cam1', 2.5 + 0.2 * k, 150.0, look=1)
        out = tr.update(frame(0.5 * k, {'cam0': [b, a] if k % 2 else [a, b], 'cam1': [c]}))
        by_look = {int(np.argmax(t.feature)): t.id for t in out}
        assert len(out) == 2 and set(by_look) == {0, 1}
        ids = ids or by_look
        assert by_look == ids
    assert next(t for t in out if t.id == ids[1]).observing_cameras == ('cam0', 'cam1')


def test_moving_target_keeps_its_id_through_a_gap():
    # No features: the constant-velocity prediction alone has to bridge the gap.
    tr = GlobalTracker()
    vx = 1.8                      # m/s, a jogging person; 6 s unseen = 10.8 m, beyond the gate
    seen = []
    for k in range(30):
        t = 0.5 * k
        dets = [] if 12 <= k < 24 else [det('cam0', -20.0 + vx * t, 110.0, look=None)]
        out = tr.update(frame(t, {'cam0': dets}))
        assert len(out) == 1
        seen.append(out[0].id)
        if k == 11:
            assert out[0].velocity[0] == pytest.approx(vx, abs=0.3)
        if 12 <= k < 24:
            assert out[0].sightings == ()            # coasting, predicted on
            assert out[0].position[0] == pytest.approx(-20.0 + vx * t, abs=2.0)
    assert set(seen) == {seen[0]}
    # Without the velocity the gap would not be bridged: a static model loses the target.
    static = GlobalTracker(TrackerConfig(initial_speed_sigma=1e-3, accel_sigma=(('person', 1e-3),)))
    for k in range(30):
        dets = [] if 12 <= k < 24 else [det('cam0', -20.0 + vx * 0.5 * k, 110.0, look=None)]
        out = static.update(frame(0.5 * k, {'cam0': dets}))
    assert max(t.id for t in out) > 0


def test_a_lost_track_is_found_again_by_its_look():
    tr = GlobalTracker()
    for k in range(6):        # a car driving +x at 10 m/s, then unseen for 4 s
        out = tr.update(frame(0.5 * k, {'cam0': [det('cam0', -40.0 + 5.0 * k, 150.0, cls='vehicle')]}))
    tid = out[0].id
    tr.update(frame(5.0, {}))
    # It turned while unseen: 25 m from its prediction, beyond the gate, within reach.
    out = tr.update(frame(7.0, {'cam0': [det('cam0', 0.0, 175.0, cls='vehicle')]}))
    assert [t.id for t in out] == [tid]
    assert out[0].velocity == (0.0, 0.0)          # its filter restarted where it was found
    # Another look at the same spot is another car.
    out = tr.update(frame(9.5, {'cam0': [det('cam0', 40.0, 175.0, look=2, cls='vehicle')]}))
    assert len(out) == 2


def test_same_frame_detections_never_share_a_track():
    tr = GlobalTracker()
    tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0)]}))
    # Two identical-looking boxes of one image at the same spot: two targets.
    out = tr.update(frame(0.5, {'cam0': [det('cam0', 0.0, 100.0), det('cam0', 0.3, 100.0)]}))
    assert len(out) == 2
    assert all(len(t.sightings) == 1 for t in out)
    out = tr.update(frame(1.0, {'cam0': [det('cam0', 0.0, 100.0), det('cam0', 0.3, 100.0)]}))
    assert len(out) == 2 and all(len(t.sightings) == 1 for t in out)


def test_class_mismatch_never_joins():
    tr = GlobalTracker()
    out = tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0, cls='person')],
                                'cam1': [det('cam1', 0.0, 100.0, cls='vehicle')]}))
    assert sorted(t.class_name for t in out) == ['person', 'vehicle']
    assert all(len(t.sightings) == 1 for t in out)


def test_ids_are_never_reused_and_reset_restarts_them():
    cfg = TrackerConfig(max_coast=2.0)
    tr = GlobalTracker(cfg)
    assert [t.id for t in tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0)]}))] == [0]
    assert tr.update(frame(3.0, {})) == []          # unseen past max_coast: deleted
    assert [t.id for t in tr.update(frame(3.5, {'cam0': [det('cam0', 0.0, 100.0)]}))] == [1]
    tr.reset()
    assert [t.id for t in tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0)]}))] == [0]


def test_confidences_and_enhanced_from_lea_reports():
    tr = GlobalTracker()
    out = tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0, conf=0.5)],
                                'cam1': [det('cam1', 0.0, 100.0, conf=0.55)]}))
    tid = out[0].id
    assert out[0].initial_confidence == pytest.approx(0.55) and not out[0].enhanced
    lea = {'cam0': LeaReport(state=LEA_ENHANCING, target_id=tid, best_confidence=0.8)}
    out = tr.update(frame(0.5, {'cam0': [det('cam0', 0.0, 100.0, conf=0.7)]}, lea=lea))
    assert out[0].best_confidence == pytest.approx(0.8) and not out[0].enhanced
    assert out[0].initial_confidence == pytest.approx(0.55) and out[0].last_seen == 0.5
    out = tr.update(frame(1.0, {}, lea={'cam0': LeaReport(state=LEA_DONE, target_id=tid)}))
    assert out[0].enhanced
    assert tr.update(frame(1.5, {}))[0].enhanced     # stays enhanced


def test_detection_without_ground_point_joins_by_bearing_and_appearance():
    tr = GlobalTracker()
    tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0, look=0)]}))
    # Foot cut by the image border: only the ray and the look.
    out = tr.update(frame(0.5, {'cam1': [det('cam1', 0.0, 100.0, look=0, ground=False)]}))
    assert len(out) == 1 and out[0].observing_cameras == ('cam1',)
    # Same ray, another look: a new target whose position is unknown.
    out = tr.update(frame(1.0, {'cam1': [det('cam1', 0.0, 100.0, look=1, ground=False)]}))
    assert len(out) == 2
    unknown = next(t for t in out if not t.position_known)
    # It keeps its id from the same bearing, and gets a position from a foot point later.
    out = tr.update(frame(1.5, {'cam1': [det('cam1', 0.0, 100.0, look=1, ground=False)]}))
    assert unknown.id in [t.id for t in out if not t.position_known]
    out = tr.update(frame(2.0, {'cam0': [det('cam0', 5.0, 140.0, look=1)]}))
    placed = next(t for t in out if t.id == unknown.id)
    # At the foot point moved a person's half depth (0.3 m) along the line of sight.
    assert placed.position_known and placed.position == pytest.approx((5.0, 140.0), abs=0.35)


def test_a_repeated_frame_is_reported_not_measured_again():
    tr = GlobalTracker()
    tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0)]}))
    out1 = tr.update(frame(0.5, {'cam0': [det('cam0', 1.0, 100.0)]}))
    p = tr._tracks[out1[0].id].kf.P.copy()
    out2 = tr.update(frame(0.7, {'cam0': [det('cam0', 1.0, 100.0)]}, det_stamp=0.5))
    assert out2[0].sightings == out1[0].sightings
    assert np.array_equal(tr._tracks[out1[0].id].kf.P, p)


def test_truth_ids_are_never_read():
    def run(scramble: bool):
        tr = GlobalTracker()
        rng = np.random.default_rng(3)
        outs = []
        for k in range(12):
            dets = {'cam0': [det('cam0', 0.0, 100.0 + k * 0.3, look=0, truth_id=7),
                             det('cam0', 30.0, 150.0, look=1, truth_id=8)],
                    'cam1': [det('cam1', 0.5, 100.0 + k * 0.3, look=0, truth_id=7)]}
            if scramble:
                dets = {c: [d.with_(truth_id=int(rng.integers(-1, 1000))) for d in v]
                        for c, v in dets.items()}
            outs.append(tr.update(frame(0.5 * k, dets)))
        return outs

    def canon(outs):
        return [[{**dataclasses.asdict(t), 'feature': t.feature.tolist()} for t in o] for o in outs]

    assert canon(run(False)) == canon(run(True))


# ---------------------------------------------------------------------- bad input


def _nan_field(d: Detection, name: str, value) -> Detection:
    d = d.with_()
    setattr(d, name, value)     # Detection checks itself when built; a message may not be
    return d


@pytest.mark.parametrize('bad, words', [
    (lambda: _nan_field(det('cam0', 0, 100), 'confidence', math.nan), 'confidence'),
    (lambda: _nan_field(det('cam0', 0, 100), 'ground', (math.nan, 100.0, 0.0)), 'ground'),
    (lambda: _nan_field(det('cam0', 0, 100), 'bearing', math.nan), 'bearing'),
    (lambda: det('cam0', 0, 100).with_(feature=np.ones(DIM + 3)), 'feature length'),
    (lambda: det('cam0', 0, 100).with_(feature=np.full(DIM, math.nan)), 'non-finite'),
    (lambda: det('cam0', 0, 100).with_(feature=np.zeros(DIM)), 'zero length'),
])
def test_bad_detections_raise_a_named_error_and_change_nothing(bad, words):
    tr = GlobalTracker()
    good = tr.update(frame(0.0, {'cam0': [det('cam0', 0.0, 100.0)]}))
    with pytest.raises(TrackerInputError, match=words) as err:
        tr.update(frame(0.5, {'cam1': [det('cam1', 30.0, 100.0)], 'cam0': [bad()]}))
    assert "camera 'cam0' detection 0" in str(err.value)
    assert isinstance(err.value, ValueError)
    after = tr.update(frame(0.5, {'cam0': [det('cam0', 0.0, 100.0)]}))
    assert [t.id for t in after] == [t.id for t in good] and after[0].sightings


def test_stamps_going_backwards_raise():
    tr = GlobalTracker()
    tr.update(frame(1.0, {'cam0': [det('cam0', 0.0, 100.0)]}))
    with pytest.raises(TrackerInputError, match='stamp went backwards'):
        tr.update(frame(0.5, {}))
    with pytest.raises(TrackerInputError, match='detections stamp went backwards'):
        tr.update(frame(1.5, {'cam0': [det('cam0', 0.0, 100.0)]}, det_stamp=0.9))
    with pytest.raises(TrackerInputError, match='after the planner input stamp'):
        tr.update(frame(1.5, {'cam0': [det('cam0', 0.0, 100.0)]}, det_stamp=1.6))
    with pytest.raises(TrackerInputError, match='not finite'):
        tr.update(frame(math.nan, {}))
    dup = frame(2.0, {})
    with pytest.raises(TrackerInputError, match='twice'):
        tr.update(dataclasses.replace(dup, cameras=dup.cameras + dup.cameras[:1]))
    assert tr.stamp == 1.0


def test_config_is_frozen_and_validated():
    with pytest.raises(dataclasses.FrozenInstanceError):
        TrackerConfig().max_coast = 1.0
    with pytest.raises(ValueError, match='max_coast'):
        GlobalTracker(TrackerConfig(max_coast=0.0))
    with pytest.raises(ValueError, match='min_similarity'):
        GlobalTracker(TrackerConfig(association=AssociationConfig(min_similarity=1.5)))
