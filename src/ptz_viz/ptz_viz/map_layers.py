"""What the map of a moment shows, as world-frame primitives. ROS-free.

One list of wedges, dots and lines per frame, drawn three ways: the top-down PNG
(``topdown``), RViz markers (``ros.convert.markers_msg``) and Foxglove's 3-D scene
(``foxglove_server``), so the three cannot disagree about where a camera looks.

- a *wedge* per camera: its horizontal field of view on the ground, from the mount along
  mount_yaw + pan, ``range_m`` long (a picture cannot show an infinite cone);
- a *dot* per ground-truth target, coloured by whether the success rule has enhanced it;
- a *ring* per fused target of the planner (its estimate, where the position is known);
- a *line* per camera with an assignment, from the mount to the planner's fused position of
  the assigned target (to the truth of the LEA's matched target where only that is known).
Colours are RGB 0..255.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .frames import NO_ID, EpisodeFrame

CAMERA = (60, 140, 255)
WEDGE = (60, 140, 255)
ENHANCED = (40, 200, 60)
NOT_ENHANCED = (255, 140, 0)
FUSED = (200, 200, 200)
ASSIGNMENT = (255, 0, 255)


@dataclass(frozen=True)
class Wedge:
    camera_id: str
    apex: tuple[float, float]
    points: tuple[tuple[float, float], ...]   # apex, then the far arc, counter-clockwise
    colour: tuple[int, int, int] = WEDGE


@dataclass(frozen=True)
class Dot:
    id: int
    position: tuple[float, float]
    colour: tuple[int, int, int]
    label: str
    kind: str                                 # 'truth' or 'fused'


@dataclass(frozen=True)
class Line:
    camera_id: str
    start: tuple[float, float]
    end: tuple[float, float]
    target_id: int
    colour: tuple[int, int, int] = ASSIGNMENT


@dataclass(frozen=True)
class MapLayers:
    wedges: tuple[Wedge, ...]
    dots: tuple[Dot, ...]
    lines: tuple[Line, ...]
    cameras: tuple[tuple[str, tuple[float, float]], ...]   # (id, mount x, y)


def wedge_points(apex, bearing: float, hfov: float, range_m: float, arc: int = 8):
    """Apex then ``arc + 1`` points on the far arc of a field of view on the ground."""
    pts = [tuple(apex)]
    for k in range(arc + 1):
        a = bearing - hfov / 2 + hfov * k / arc
        pts.append((apex[0] + range_m * math.cos(a), apex[1] + range_m * math.sin(a)))
    return tuple(pts)


def layers(frame: EpisodeFrame, range_m: float = 150.0) -> MapLayers:
    if not range_m > 0:
        raise ValueError(f'map layers: range_m must be > 0 (got {range_m})')
    wedges, cams, lines = [], [], []
    truth = {t.id: t for t in frame.targets}
    for c in frame.cameras:
        apex = (c.mount[0], c.mount[1])
        cams.append((c.camera_id, apex))
        wedges.append(Wedge(c.camera_id, apex, wedge_points(apex, c.bearing, c.hfov, range_m)))
        if c.assigned_id == NO_ID:
            continue
        end = c.assigned_position
        if end is None and c.lea_truth_id in truth:
            end = (truth[c.lea_truth_id].x, truth[c.lea_truth_id].y)
        if end is not None:
            lines.append(Line(c.camera_id, apex, tuple(end), c.assigned_id))
    dots = [Dot(t.id, (t.x, t.y), ENHANCED if t.enhanced else NOT_ENHANCED, f'#{t.id}', 'truth')
            for t in frame.targets]
    dots += [Dot(t.id, (t.x, t.y), ENHANCED if t.enhanced else FUSED, f'G{t.id}', 'fused')
             for t in frame.fused if t.position_known]
    return MapLayers(tuple(wedges), tuple(dots), tuple(lines), tuple(cams))


def extent(frames, margin: float = 25.0) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) m holding every camera and target of ``frames``, plus ``margin``:
    one extent for a whole episode, so an animation's map does not jump. Fused targets count
    only where there is no truth: one wild estimate should not shrink the scene to a dot."""
    xs, ys = [], []
    for f in frames:
        for c in f.cameras:
            xs.append(c.mount[0]), ys.append(c.mount[1])
        for t in f.targets:
            xs.append(t.x), ys.append(t.y)
        for t in () if f.targets else f.fused:
            if t.position_known:
                xs.append(t.x), ys.append(t.y)
    if not xs:
        raise ValueError('map extent: no camera or target in the frames')
    return min(xs) - margin, min(ys) - margin, max(xs) + margin, max(ys) + margin
