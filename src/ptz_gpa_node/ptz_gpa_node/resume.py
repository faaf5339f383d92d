"""gpa_node's checkpoint: what a restarted planner needs to go on where it stopped, ROS-free.

A planner that dies and comes back (a crash, a respawn by the launcher, a GCU reboot) would
otherwise start its tracker empty and number the targets from 0 again. The LEAs still hold
tasks by the old numbers: a camera that confirmed old target 3 and is then sent "target 3",
a different vehicle now, holds its view as done (``ptz_lea_node.runtime``), and one whose
decision step equals the restarted planner's first step ignores it. So after every decision
gpa_node writes the tracker (its tracks, filters, fused features and the next free id) and the
decision step to ``state_file``; at start it reads them back when the file is younger than
``resume_max_age`` (the tracks coast over the gap and meet their targets' next detections, so
every target seen before keeps its id) and otherwise starts fresh, saying why.

The file is a pickle that this node wrote for itself (``save``: temporary file, then an atomic
rename, so a crash mid-write leaves the previous one). It is read only from the path the node
was configured with; a file that is not such a checkpoint, or was made for other cameras or
other tracker settings, is refused with the reason and the planner starts fresh.
"""
from __future__ import annotations

import math
import os
import pickle
from dataclasses import dataclass
from pathlib import Path

FORMAT = 'ptz_gpa_node checkpoint'
VERSION = 1


@dataclass(frozen=True)
class Resumed:
    """What ``load`` restored: the decision step, the track ids and the checkpoint's age (s)."""
    step: int
    track_ids: tuple[int, ...]
    age: float

    def describe(self) -> str:
        ids = ', '.join(map(str, self.track_ids)) or 'none'
        return f'decision step {self.step}, {len(self.track_ids)} targets (ids {ids}), saved {self.age:.1f} s ago'


def save(path: Path, runtime, now: float) -> None:
    """Write ``runtime``'s decision step and tracker to ``path`` atomically (OSError if the
    directory cannot be written)."""
    path = Path(path)
    blob = {'format': FORMAT, 'version': VERSION, 'saved_at': float(now),
            'camera_ids': list(runtime.cfg.camera_ids), 'step': int(runtime.step),
            'tracker_cfg': runtime.planner.tracker.cfg, 'tracker': runtime.planner.tracker}
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    with open(tmp, 'wb') as f:
        pickle.dump(blob, f, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)


def load(path: Path, runtime, now: float, max_age: float) -> Resumed | str:
    """Restore ``runtime`` from ``path``: a ``Resumed``, or (nothing changed) the reason why not."""
    path = Path(path)
    if not path.exists():
        return f'no checkpoint at {path} yet'
    try:
        with open(path, 'rb') as f:
            blob = pickle.load(f)
    except Exception as exc:         # any unpickling failure: a truncated or foreign file
        return f'{path} is not a readable checkpoint ({type(exc).__name__}: {exc})'
    if not (isinstance(blob, dict) and blob.get('format') == FORMAT):
        return f'{path} is not a gpa_node checkpoint'
    if blob.get('version') != VERSION:
        return f'{path} is checkpoint version {blob.get("version")}, this node reads {VERSION}'
    saved_at = blob.get('saved_at')
    if not (isinstance(saved_at, float) and math.isfinite(saved_at)):
        return f'{path} has no valid save time'
    age = now - saved_at
    if age < 0:
        return f'{path} was saved {-age:.1f} s in the future of this clock (a clock reset?)'
    if age > max_age:
        return f'{path} is {age:.1f} s old, older than resume_max_age ({max_age} s)'
    if blob.get('camera_ids') != list(runtime.cfg.camera_ids):
        return (f'{path} was made for cameras {blob.get("camera_ids")}, this planner plans '
                f'{list(runtime.cfg.camera_ids)}')
    tracker = blob.get('tracker')
    if blob.get('tracker_cfg') != runtime.planner.tracker.cfg or \
            type(tracker) is not type(runtime.planner.tracker):
        return f'{path} was made with other tracker settings'
    step = blob.get('step')
    if not (isinstance(step, int) and step >= 0):
        return f'{path} has no valid decision step'
    runtime.planner.tracker = tracker
    runtime.step = step
    runtime.last_stamp = tracker.stamp
    return Resumed(step=step, track_ids=tuple(tracker.track_ids()), age=age)
