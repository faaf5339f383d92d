"""The ``dispatch`` suite: scenes in which the planner decides the outcome (issue 20).

On the base and complex suites every target starts in the wide view of a camera that can
enhance it, so any planner with the LEA lands near the ceiling. Here no camera that can
enhance a target sees it at the start; the planner has to send one there, knowing the target
only from another camera's detections, and it has more targets than cameras and too little
time to waste a slew.

Cameras (3-8, on poles 90-180 m apart along the border, 5-10 m high) come in three kinds of
reach (``KINDS``):

- ``short``: a spotter, zoom 1-4x over a 70 deg wide view: sees far, enhances only up to
  about 80 m;
- ``mid``: zoom 1-12x over 60 deg, enhances up to about 200 m;
- ``long``: the paper's 1-30x over 50 deg, enhances out to the range limit.

Half the cameras (rounded down) are short, one is long, the rest mid (``kinds_of``): capable
lenses are scarce, so which target a capable camera spends its time on matters, a mid lens sent
beyond its reach is lost to the episode (the LEA does not give up within 30 s), and a spotter
sent to a target it cannot enhance stops watching for arrivals. Only
short and mid cameras spot. Mounts face the field within +-35 deg,
and each head starts wide at a random pan within +-60 deg of its mount, so the start views
cover different sectors.

Half the short cameras (rounded down: none with 3 cameras, two with 8) are *watchers*
(``watchers``), posts over an approach: no target is in their start views, and arrivals come
into them (into another spotter's view only where no watcher's can take one). A planner that
sends a watcher away, because it has nothing in view and something elsewhere is feasible, does
not see what comes in; one that keeps it watching does.

Targets (``num_targets``: 1.75x the cameras, rounded up) are of three kinds, each drawn for a
worker (a mid or long camera) that can enhance it, the least loaded first (``_targets``):

- ``spotted`` (45 %), static: in the start view of some camera that cannot enhance it (its
  detection is the planner's only cue), in none of the start views of the cameras that can
  nor of the watchers;
- ``moving`` (10 %): the same at the start, then walking or driving a piecewise path (people
  0.5-2 m/s, vehicles 3-12 m/s);
- ``arrival`` (45 %): starts outside every camera's start view and walks or drives straight
  into a watcher's view (or, failing that, another spotter's), entering it 4-15 s into the
  episode, and stops there (someone reaching the fence, a vehicle pulling up): it is found only
  by a spotter still watching its sector.

Arrivals are what a planner has to keep spotters watching for; a target moving in view mostly
tests the LEA's tracking (the complex suite's ground), and with 30 % of them the oracle lost
more of them to the LEA than to its choices, so they are few here. These shares, the 1.75x
and the one long lens were chosen on suite seeds 21-22 (oracle against random), the watchers
on suite seeds 23-24, not on the shipped seed 0 or on the fresh seeds the README reports.

"Sees" means a noise-free start-view score of at least ``SPOT`` (0.35, detected through the
frame noise), "does not see" below ``HIDDEN`` (0.15, five noise sigmas under the detector's
0.25). Reach is judged by ``best_expected``: the noise-free confidence of a still, focused head aimed
at the target's centre over a zoom grid, the target frozen. A camera "can enhance" a target
when that is >= ``CAN`` (0.93, a margin over the success threshold) and the target is within
``CAPABLE_RANGE`` (250 m) of it, "cannot" when < ``CANNOT``
(0.82): targets between the two are redrawn, so the suite's labels hold with margin.
``ptz_lab.ceiling`` is the exact bound. The labels hold where a target is worked on (an
arrival at its entry spot), and ``ceiling_motion``, which follows the true paths, was 100 % on
the shipped seed and on fresh seeds 11-13. The frozen ceiling freezes an arrival at its start,
outside every view and possibly out of reach: 100 % on the shipped seed, 99.8 % on seed 11
(one arrival starts at 0.88 from its best camera).
No occluders and clear air: what varies is reach, slew time and who sees what.
"""
from __future__ import annotations

import math

import numpy as np

from ptz_common import defaults as D
from ptz_common.angles import wrap_array
from ptz_common.kinematics import HeadArrays

from . import confidence as conf_model
from .geometry import CameraArrays, TargetArrays
from .scenario import CLASS_SIZES, DEG, CameraSpec, Scenario, TargetSpec
from .view import compute_view, pair_geometry

CAMERA_COUNTS = (3, 4, 5, 6, 7, 8)
PER_GROUP = 10                       # scenarios per camera count
SIZE = PER_GROUP * len(CAMERA_COUNTS)
KINDS = {'short': dict(zoom_limits=(1.0, 4.0), hfov_wide=70 * DEG),
         'mid': dict(zoom_limits=(D.ZOOM_LIMITS[0], 12.0), hfov_wide=D.HFOV_WIDE),   # the paper's lens, less zoom
         'long': dict(zoom_limits=D.ZOOM_LIMITS, hfov_wide=50 * DEG)}                # the paper's zoom, narrower
# m: how far from the worker drawn for it a target is placed, by the worker's kind (a mid lens
# reaches CAN to about 200 m; nearer placements also keep targets out of the other workers'
# start views less often, which the labels then reject).
PLACE_REACH = {'mid': 200.0, 'long': 250.0}
SPACING = (90.0, 180.0)              # m between neighbouring poles
HEIGHT = (5.0, 10.0)                 # m, optical centre above ground
# Layout angles, not camera values (those come from ptz_common.defaults):
MOUNT_SPREAD = math.radians(35.0)    # mount yaw within +-this of facing the field (+y)
START_PAN = math.radians(60.0)       # start pan within +-this of the mount
DEPTH = 360.0                        # m, world bounds beyond the border line
RANGE = (40.0, 330.0)                # m, target ground distance from the camera that spots it
CAN, CANNOT = 0.93, 0.82             # best_expected labels (module docstring)
CAPABLE_RANGE = 250.0                # m: a capable camera is at most this far (the planners' range is 350 m)
SPOT = 0.35                          # start-view score a spotter sees its target with (> 4 sigma over detection)
HIDDEN = 0.15                        # start-view score under which a camera does not see it (5 sigma under)
VIEW_MARGIN = 4 * DEG                # rad inside the start view's edge, for the spotter
ZOOMS = 24                           # zoom grid of best_expected
SPEEDS = {'person': (0.5, 2.0), 'vehicle': (3.0, 12.0)}   # m/s
ARRIVE_S = (4.0, 15.0)               # s into the episode an arrival enters its spotter's view
STAY_S = 600.0                       # s an arrival then stands where it came in (past any episode)
PLACE_TRIES, LAYOUT_TRIES = 200, 400   # draws per target, camera layouts per scene
KIND_SHARE = (('spotted', 0.45), ('moving', 0.1), ('arrival', 0.45))


def num_targets(num_cameras: int) -> int:
    """More targets than cameras: 1.75x, rounded up (6, 7, 9, 11, 13, 14 for 3..8 cameras)."""
    return -(-7 * num_cameras // 4)


def num_cameras(index: int) -> int:
    return CAMERA_COUNTS[index // PER_GROUP]


class Layout:
    """The cameras of one scene with their arrays, built once for the many placement draws."""

    def __init__(self, cams):
        self.specs = tuple(cams)
        self.arrays = CameraArrays.from_specs(self.specs)
        self.start = np.asarray([[c.pan, c.tilt, math.log(c.zoom)] for c in self.specs])[None]
        self.grid = np.linspace(self.arrays.lo[:, 2], self.arrays.hi[:, 2], ZOOMS)   # (Z, C)
        # The cameras that spot (short and mid): the watchers, and the others.
        self.watch = watchers(self.specs)
        self.spotters = [i for i, c in enumerate(self.specs)
                         if c.zoom_limits[1] < KINDS['long']['zoom_limits'][1] and i not in self.watch]

    def expected(self, t: TargetSpec, pos: np.ndarray) -> np.ndarray:
        """Noise-free confidence of target ``t``, frozen, in every camera for still, focused
        head poses ``pos`` (K, C, 3) = pan, tilt, ln zoom: (K, C)."""
        tgt = TargetArrays.from_specs([t])
        geo = pair_geometry(self.arrays, tgt, np.asarray([t.position], dtype=np.float64),
                            np.asarray([t.heading], dtype=np.float64))
        view = compute_view(self.arrays, HeadArrays.at(pos), tgt, geo, np.zeros((1, 2)),
                            np.zeros((len(self.specs), 1)), math.inf, conf_model.DEFAULT_PARAMS)
        return view.expected[..., 0]

    def best(self, t: TargetSpec) -> np.ndarray:
        """(C,) the best confidence each camera reaches on ``t`` aimed at its centre, over
        ``ZOOMS`` log-spaced zooms (a slight under-estimate of the exact ceiling); 0 where the
        aim is beyond the pan limits."""
        a = self.arrays
        d = np.array([t.position[0], t.position[1], 0.5 * t.size[2]])[None] - a.position
        pan = wrap_array(np.arctan2(d[:, 1], d[:, 0]) - a.mount_yaw)
        tilt = np.clip(np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])), a.lo[:, 1], a.hi[:, 1])
        pos = np.stack(np.broadcast_arrays(pan[None], tilt[None], self.grid), -1)
        best = self.expected(t, pos).max(axis=0)
        return np.where((pan >= a.lo[:, 0]) & (pan <= a.hi[:, 0]), best, 0.0)

    def start_scores(self, t: TargetSpec) -> np.ndarray:
        """(C,) confidence of ``t`` in each camera's start view (0 out of view)."""
        return self.expected(t, self.start)[0]


def best_expected(cams, t: TargetSpec) -> np.ndarray:
    """(C,) ``Layout.best`` of cameras ``cams`` (CameraSpecs) on target ``t``."""
    return Layout(cams).best(t)


def kinds_of(n: int) -> list[str]:
    """The reach of ``n`` cameras: half short (rounded down), one long, the rest mid: wide
    spotters are cheap and many, the long lens is scarce, and a mid lens reaches only part of
    the field, so which target a capable camera spends its time on, and which cameras keep
    watching, decides the outcome."""
    shorts, longs = n // 2, 1
    return ['short'] * shorts + ['long'] * longs + ['mid'] * (n - shorts - longs)


def watchers(specs) -> list[int]:
    """Indices of the cameras that watch for arrivals: the first half (rounded down) of the short
    cameras of ``specs`` (module docstring)."""
    shorts = [i for i, c in enumerate(specs) if _kind(c) == 'short']
    return shorts[:len(shorts) // 2]


def _kind(spec: CameraSpec) -> str:
    return next(k for k, v in KINDS.items() if v['zoom_limits'] == spec.zoom_limits
                and v['hfov_wide'] == spec.hfov_wide)


def _cameras(rng, n: int) -> list[CameraSpec]:
    kinds = kinds_of(n)
    kinds = [kinds[i] for i in rng.permutation(n)]
    gaps = rng.uniform(*SPACING, n - 1)
    xs = np.concatenate([[0.0], np.cumsum(gaps)])
    xs -= xs.mean()
    cams = []
    for i, (x, kind) in enumerate(zip(xs, kinds)):
        mount = 90 * DEG + rng.uniform(-1, 1) * MOUNT_SPREAD
        cams.append(CameraSpec(
            id=f'cam{i}', position=(round(float(x), 3), 0.0),
            height=round(float(rng.uniform(*HEIGHT)), 3), mount_yaw=round(float(mount), 6),
            pan=round(float(rng.uniform(-1, 1) * START_PAN), 6),
            tilt=round(float(rng.uniform(-4, -1) * DEG), 6), **KINDS[kind]))
    return cams


def _labels(lay: Layout, t: TargetSpec):
    """(can enhance [C], cannot [C], start-view score [C]) for a frozen target; "can" also
    needs the target within ``CAPABLE_RANGE`` of the camera."""
    best = lay.best(t)
    ground = np.hypot(t.position[0] - lay.arrays.position[:, 0], t.position[1] - lay.arrays.position[:, 1])
    return (best >= CAN) & (ground <= CAPABLE_RANGE), best < CANNOT, lay.start_scores(t)


def _spot(rng, lay: Layout, bounds, cls, size, difficulty, open_: np.ndarray, edge: bool = False,
          watched: bool = True):
    """A frozen target spotted only by cameras that cannot enhance it, drawn for a worker
    among ``open_`` [C] True that can: the target, the spotter's ray yaw, the side of the view
    it lies on (``edge``: within 1-5 deg of that edge, where an arrival comes in) and the
    worker's index; None if the draw failed. The spotter is a watcher for an arrival
    (``watched``; where the scene has watchers) and never one otherwise, and no watcher sees a
    target that is not an arrival."""
    watch = lay.watch
    pool = watch if edge and watched and watch else lay.spotters
    spotter = lay.specs[pool[int(rng.integers(len(pool)))]]
    w = int(rng.choice(np.flatnonzero(open_)))
    worker = lay.specs[w]
    reach = PLACE_REACH[_kind(worker)]
    side = float(rng.choice([-1.0, 1.0]))
    half = spotter.hfov_wide / 2
    inside = rng.uniform(1, 5) * DEG if edge else rng.uniform(VIEW_MARGIN, half)
    yaw = spotter.mount_yaw + spotter.pan + side * (half - inside)
    # The stretch of the spotter's ray within ``reach`` of the worker:
    # |s - w + d u|^2 <= R^2, a quadratic in the distance d along the ray.
    u = (math.cos(yaw), math.sin(yaw))
    rx, ry = spotter.position[0] - worker.position[0], spotter.position[1] - worker.position[1]
    b = rx * u[0] + ry * u[1]
    disc = b * b - (rx * rx + ry * ry - reach ** 2)
    if disc <= 0:
        return None
    lo, hi = max(-b - math.sqrt(disc), RANGE[0]), min(-b + math.sqrt(disc), RANGE[1])
    if lo >= hi:
        return None
    d = rng.uniform(lo, hi)
    x, y = spotter.position[0] + d * u[0], spotter.position[1] + d * u[1]
    if not (bounds[0] + 5 < x < bounds[2] - 5 and 20 < y < bounds[3] - 5):
        return None
    t = TargetSpec(id=0, class_name=cls, position=(x, y), heading=float(rng.uniform(-math.pi, math.pi)),
                   size=size, difficulty=difficulty)
    can, cannot, score = _labels(lay, t)
    if not (score >= SPOT).any() or not can[w] or ((score >= HIDDEN) & ~cannot).any():
        return None
    if not edge and (score[watch] >= HIDDEN).any():    # a watcher's start view stays empty
        return None
    return t, yaw, side, w


def _outside(lay: Layout, bounds, xy, cls, size, difficulty) -> bool:
    """Whether a target at ``xy`` is in the world and in no camera's start view."""
    x, y = xy
    if not (bounds[0] + 5 < x < bounds[2] - 5 and bounds[1] + 5 < y < bounds[3] - 5):
        return False
    t = TargetSpec(id=0, class_name=cls, position=(x, y), size=size, difficulty=difficulty)
    return bool((lay.start_scores(t) < HIDDEN).all())


def _inside(bounds, points) -> bool:
    return all(bounds[0] + 5 < x < bounds[2] - 5 and 20 < y < bounds[3] - 5 for x, y, *_ in points)


def _place(rng, lay: Layout, bounds, kind: str, cls: str, size, difficulty, open_: np.ndarray,
           watched: bool = True):
    """(position, heading, speed, waypoints, worker) of one target of ``kind`` (``worker``: the
    camera it was drawn for, which can enhance it at its spot), or None."""
    got = _spot(rng, lay, bounds, cls, size, difficulty, open_, edge=kind == 'arrival', watched=watched)
    if got is None:
        return None
    t, yaw, side, w = got
    x, y = t.position
    if kind == 'spotted':
        return (x, y), t.heading, 0.0, (), w
    speed = float(rng.uniform(*SPEEDS[cls]))
    if kind == 'moving':
        heading = float(rng.uniform(-math.pi, math.pi))
        leg = speed * float(rng.uniform(8.0, 20.0))
        turn = heading + rng.choice([-1.0, 1.0]) * rng.uniform(30, 150) * DEG
        wps = ((x + leg * math.cos(heading), y + leg * math.sin(heading), float(rng.uniform(0, 4))),
               (x + leg * (math.cos(heading) + math.cos(turn)), y + leg * (math.sin(heading) + math.sin(turn)), 0.0))
        return ((x, y), heading, speed, wps, w) if _inside(bounds, wps) else None
    # An arrival crosses the spotter's view edge inwards; it starts back along its heading by
    # its entry time, where no camera sees it.
    heading = yaw - side * math.pi / 2 + rng.uniform(-30, 30) * DEG
    back = speed * float(rng.uniform(*ARRIVE_S))
    start = (x - back * math.cos(heading), y - back * math.sin(heading))
    if not _outside(lay, bounds, start, cls, size, difficulty):
        return None
    wps = ((x, y, STAY_S),)
    return (start, heading, speed, wps, w) if _inside(bounds, wps) else None


def _draw_place(rng, lay: Layout, bounds, kind, cls, size, difficulty, open_, targets,
                watched: bool = True):
    """``_place`` until a draw lands more than 6 m from every target placed so far (None after
    ``PLACE_TRIES``)."""
    for _ in range(PLACE_TRIES):
        got = _place(rng, lay, bounds, kind, cls, size, difficulty, open_, watched)
        if got is not None and all(math.hypot(got[0][0] - t.position[0], got[0][1] - t.position[1]) > 6.0
                                   for t in targets):
            return got
    return None


def _targets(rng, lay: Layout, bounds, ntgt: int, apps) -> list[TargetSpec] | None:
    """Every target of one scene on these cameras, or None where one cannot be placed."""
    kinds, share = zip(*KIND_SHARE)
    # Spread the work: each target is drawn for one worker (a mid or long camera) that can
    # enhance it, the least loaded first, or any with less than one more than its even share
    # when none of those can take it; so every capable lens has work of its own, and targets do
    # not pile on one camera (a layout where that cannot be met is redrawn: its scene could
    # not be done in time).
    workers = np.array([spec.zoom_limits[1] > KINDS['short']['zoom_limits'][1] for spec in lay.specs])
    share_ = -(-ntgt // int(workers.sum())) + 1
    load = np.zeros(len(lay.specs), dtype=int)
    targets: list[TargetSpec] = []
    for k in range(ntgt):
        kind = str(rng.choice(kinds, p=share))
        cls = 'person' if rng.uniform() < 0.6 else 'vehicle'
        l, w, h = CLASS_SIZES[cls]
        scale = rng.uniform(0.9, 1.1)
        size = (round(l * scale, 3), round(w * scale, 3), round(h * scale, 3))
        difficulty = round(float(rng.uniform(0, 1)), 3)
        got = None
        tries = [(True, workers & (load == load[workers].min())), (True, workers & (load < share_))]
        if kind == 'arrival':       # into a watcher's view where one can take it, else another's
            tries.append((False, workers & (load < share_)))
        for watched, open_ in tries:
            got = _draw_place(rng, lay, bounds, kind, cls, size, difficulty, open_, targets, watched)
            if got is not None:
                break
        if got is None:
            return None
        (x, y), heading, speed, wps, worker = got
        load[worker] += 1
        targets.append(TargetSpec(
            id=k, class_name=cls, position=(round(x, 3), round(y, 3)), heading=round(heading, 6),
            speed=round(speed, 3), size=size, difficulty=difficulty, appearance=apps[k],
            waypoints=tuple((round(a, 3), round(b, 3), round(p, 3)) for a, b, p in wps)))
    return targets


def draw(rng, name: str, ncam: int, palette) -> Scenario:
    """One dispatch scene with ``ncam`` cameras (``palette(rng, n)``: the targets' looks). A
    camera layout on which some target cannot be placed (say, every spotter's view overlaps a
    long camera's) is redrawn."""
    ntgt = num_targets(ncam)
    apps = palette(rng, ntgt)
    for _ in range(LAYOUT_TRIES):
        cams = _cameras(rng, ncam)
        half = max(abs(c.position[0]) for c in cams) + 250.0
        bounds = (-half, -20.0, half, DEPTH)
        targets = _targets(rng, Layout(cams), bounds, ntgt, apps)
        if targets is not None:
            break
    else:
        raise RuntimeError(f'{name}: no camera layout of {LAYOUT_TRIES} took all {ntgt} targets')
    reach = ', '.join(f'{c.id} {c.zoom_limits[1]:g}x' for c in cams)
    return Scenario(name=name, cameras=tuple(cams), targets=tuple(targets), occluders=(),
                    visibility_km=math.inf, bounds=bounds, dt=0.1,
                    description=f'{ncam} cameras ({reach}), {ntgt} targets, dispatch')
