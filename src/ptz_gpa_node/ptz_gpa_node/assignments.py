"""From a planner's choice to the AssignmentSet the LEAs run (paper eq. 6-7), ROS-free.

The planner picks one global target per camera (``choice``: camera id -> target id, or
NO_TARGET); ``make_assignments`` turns that into each camera's task: the target's fused
appearance feature (eq. 7, what the LEA's comparator looks for) and class, where to look from
*that* camera's mount, the fused ground position and its ground distance from that mount (the
LEA's search zoom and range gate come from it), the track's velocity (the LEA predicts from it
where a moving target has gone by the time its head gets there) and the camera's row of
probabilities.

Figure 4 of the paper: an LEA still working keeps its task. A camera whose LeaReport is busy
gets its running target back with ``locked=True`` whatever the planner chose, and
``LeaRuntime.on_assignments`` does not restart a locked repeat. gpa_node and the option-level
training env both build their decisions here, so the lock rule is one rule.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

from ptz_common.angles import bearing_to_point
from ptz_common.assignment import NO_TARGET, Assignment, AssignmentSet
from ptz_common.detection import NO_ID

from .observation import CameraObservation, GlobalTarget, PlannerInput

# Typical heights (m) of the classes the detector reports: prior knowledge, not simulator
# truth. The comparator matches the ray through the *box centre*, so the planner aims there,
# half a height above the fused ground position, and not at the foot (about 1 deg lower at
# 50 m from a 6 m pole, a sixth of the LEA's acquisition gate).
CLASS_HEIGHT = {'person': 1.7, 'vehicle': 1.5}
DEFAULT_HEIGHT = 1.6


def aim_from(cam: CameraObservation, target: GlobalTarget) -> tuple[float, float]:
    """(bearing, elevation), rad, from the camera's optical centre to the target: to its box
    centre above the fused ground position when that is known, else this camera's own sighting
    ray; NaN when neither exists (the LEA then searches where it points)."""
    h = cam.head
    if target.position_known:
        z = 0.5 * CLASS_HEIGHT.get(target.class_name, DEFAULT_HEIGHT)
        return bearing_to_point((h.mount_x, h.mount_y, h.mount_z),
                                (target.position[0], target.position[1], z))
    for s in target.sightings:
        if s.camera_id == cam.camera_id:
            return s.bearing, s.elevation
    return math.nan, math.nan


def locked(inp: PlannerInput) -> list[bool]:
    """Per camera: its LEA is busy on a planner task, so ``make_assignments`` repeats that task
    locked and the camera is not the planner's to choose for."""
    return [cam.lea.busy and cam.lea.target_id >= 0 for cam in inp.cameras]


def _rows(inp: PlannerInput, n_targets: int, probabilities) -> dict[str, tuple[float, ...]]:
    """Each camera's probability row as a tuple, columns in the order of ``targets``."""
    if probabilities is None:
        return {}
    if isinstance(probabilities, Mapping):
        rows = {str(k): v for k, v in probabilities.items()}
        unknown = sorted(set(rows) - set(inp.camera_ids))
        if unknown:
            raise ValueError(f'probabilities for unknown cameras {unknown}')
    else:
        seq = list(probabilities)
        if len(seq) != len(inp.cameras):
            raise ValueError(f'probabilities has {len(seq)} rows for {len(inp.cameras)} cameras')
        rows = dict(zip(inp.camera_ids, seq))
    out = {}
    for cid, row in rows.items():
        r = tuple(float(p) for p in row)
        if len(r) != n_targets:
            raise ValueError(f'probabilities row of {cid} has {len(r)} columns for {n_targets} targets')
        out[cid] = r
    return out


def make_assignments(inp: PlannerInput, targets: Sequence[GlobalTarget], choice: Mapping[str, int],
                     decision_step: int, probabilities=None) -> AssignmentSet:
    """The decision for every camera of ``inp`` (in its order).

    ``choice``: camera id -> global target id or NO_TARGET; a camera left out stays idle.
    ``probabilities``: None, a mapping camera id -> row, or rows in camera order (a
    cameras x targets array); columns are ``targets`` in order (``AssignmentSet.target_ids``).
    A busy LEA's row repeats its current target, locked; its choice is ignored. An LEA busy
    without a global target (standalone mode, which any planner message ends) is not locked.
    Raises ValueError for unknown cameras or targets and malformed probability rows."""
    by_id: dict[int, GlobalTarget] = {}
    for t in targets:
        if t.id in by_id:
            raise ValueError(f'global target id {t.id} appears twice')
        if t.id == NO_TARGET:
            raise ValueError(f'global target id {NO_TARGET} is reserved for NO_TARGET')
        by_id[t.id] = t
    unknown = sorted(set(choice) - set(inp.camera_ids))
    if unknown:
        raise ValueError(f'choice for unknown cameras {unknown} (have {list(inp.camera_ids)})')
    rows = _rows(inp, len(targets), probabilities)
    out = []
    for cam in inp.cameras:
        lea = cam.lea
        locked = lea.busy and lea.target_id != NO_ID
        tid = int(lea.target_id) if locked else int(choice.get(cam.camera_id, NO_TARGET))
        row = rows.get(cam.camera_id, ())
        if tid == NO_TARGET:
            out.append(Assignment(camera_id=cam.camera_id, probabilities=row))
            continue
        target = by_id.get(tid)
        if target is None:
            if not locked:
                raise ValueError(f'{cam.camera_id}: chosen target {tid} is not among the global '
                                 f'targets {sorted(by_id)}')
            # The tracker dropped the running target: the LEA keeps following it by itself,
            # the repeat only has to name it.
            out.append(Assignment(camera_id=cam.camera_id, target_id=tid, probabilities=row,
                                  locked=True))
            continue
        bearing, elevation = aim_from(cam, target)
        pos, distance, velocity = None, math.nan, (0.0, 0.0)
        if target.position_known:
            pos = (float(target.position[0]), float(target.position[1]), 0.0)
            distance = math.hypot(pos[0] - cam.head.mount_x, pos[1] - cam.head.mount_y)
            velocity = (float(target.velocity[0]), float(target.velocity[1]))
        out.append(Assignment(camera_id=cam.camera_id, target_id=tid, feature=target.feature,
                              bearing=bearing, elevation=elevation, world_position=pos,
                              probabilities=row, locked=locked, class_name=target.class_name,
                              distance=distance, velocity=velocity))
    return AssignmentSet(decision_step=int(decision_step),
                         target_ids=tuple(t.id for t in targets), assignments=tuple(out),
                         stamp=float(inp.stamp))
