"""Scenario description: cameras on poles, targets, occluders, weather and world bounds.

A scenario is a tree of frozen dataclasses that maps one-to-one onto its YAML form, so
``load_scenario(dump_scenario(s)) == s``. Units follow REP 103 everywhere: metres, radians,
rad/s, pan positive counter-clockwise seen from above, tilt positive up, zoom as the optical
magnification factor. Validation names the offending field by its path
(``targets[2].speed: must be >= 0``) so a broken file is fixed in one look. Camera defaults
are the paper's camera from ``ptz_common.defaults``; a CameraSpec gives its head limits, mount
and optics as the ptz_common types every other package uses.

The package reads top-down: this module knows only scenarios, :mod:`ptz_sim_node.suites`
draws the seeded suites from it, and :mod:`ptz_sim_node.catalog` resolves a name (shipped
file, ``suite:...`` spec, path or YAML text) using both.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Mapping

import yaml

from ptz_common import defaults as D
from ptz_common.head import HeadLimits, Mount
from ptz_common.optics import Optics

DEG = D.DEG
# Head dynamics the paper does not give, chosen for a typical surveillance PTZ: 30 deg/s^2 on
# pan and tilt (10 deg/s reached in 1/3 s, so a head told to stop still turns ~1/6 deg), the
# zoom motor at full speed after 0.2 s, and a contrast autofocus that needs 0.5 s after the
# zoom stops (cameras quote 0.2-1 s).
PAN_TILT_ACCEL = math.radians(30.0)   # rad/s^2
ZOOM_ACCEL = 5.0                      # fractions of the full zoom speed per second
FOCUS_TIME = 0.5                      # s
TARGET_CLASSES = ('person', 'vehicle')
OCCLUDER_KINDS = ('tree', 'rock', 'building')
# Default footprint (length along heading, width) and height per class, metres.
CLASS_SIZES = {'person': (0.5, 0.5, 1.7), 'vehicle': (4.5, 1.8, 1.5)}
NUM_TEXTURES = 6  # texture ids understood by the renderer (see render.TEXTURES)


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message starts with the bad field's path."""


@dataclass(frozen=True)
class CameraSpec:
    """One PTZ head on a pole. Defaults are the paper's tables 6-7 camera (ptz_common.defaults)."""
    id: str                                  # namespace name, e.g. "cam0"
    position: tuple[float, float] = (0.0, 0.0)   # m, pole foot on the ground plane
    height: float = D.MOUNT_HEIGHT           # m, optical centre above ground
    mount_yaw: float = 0.0                   # rad, world yaw of pan = 0
    pan: float = 0.0                         # rad, initial pan (relative to mount_yaw)
    tilt: float = 0.0                        # rad, initial tilt
    zoom: float = D.ZOOM_LIMITS[0]           # initial magnification
    pan_limits: tuple[float, float] = D.PAN_LIMITS     # rad
    tilt_limits: tuple[float, float] = D.TILT_LIMITS   # rad
    max_pan_rate: float = D.MAX_PAN_RATE     # rad/s
    max_tilt_rate: float = D.MAX_TILT_RATE   # rad/s
    zoom_limits: tuple[float, float] = D.ZOOM_LIMITS   # magnification
    zoom_time: float = D.ZOOM_TIME           # s, full traverse zoom_min -> zoom_max at zoom_rate 1
    max_pan_accel: float = PAN_TILT_ACCEL    # rad/s^2 (inf = instant speed changes)
    max_tilt_accel: float = PAN_TILT_ACCEL   # rad/s^2
    max_zoom_accel: float = ZOOM_ACCEL       # zoom_rate per second (1 = full speed after 1 s)
    focus_time: float = FOCUS_TIME           # s the image stays out of focus after the zoom stops
    hfov_wide: float = D.HFOV_WIDE           # rad, horizontal FOV at zoom_min
    hfov_tele: float = 0.0                   # rad, at zoom_max; 0 = ideal optical zoom (tan(hfov/2) / zoom)
    sensor_size: tuple[int, int] = D.SENSOR_SIZE   # px (width, height) the detector sees
    image_size: tuple[int, int] = D.IMAGE_SIZE     # px (width, height) of published images
    frame_rate: float = 10.0                 # Hz: the camera takes its frames at k / frame_rate s

    def __post_init__(self):
        if self.hfov_tele == 0.0 and self.hfov_wide > 0 and self.zoom_limits[1] > 0:
            object.__setattr__(self, 'hfov_tele', D.ideal_hfov_tele(self.hfov_wide, self.zoom_limits))

    # Cached: the spec is frozen, and every World built from it (each env reset) asks for them.
    @cached_property
    def limits(self) -> HeadLimits:
        """The head's limits as every driver and the LEA read them (PtzState)."""
        return HeadLimits(pan_min=self.pan_limits[0], pan_max=self.pan_limits[1],
                          tilt_min=self.tilt_limits[0], tilt_max=self.tilt_limits[1],
                          zoom_min=self.zoom_limits[0], zoom_max=self.zoom_limits[1],
                          max_pan_rate=self.max_pan_rate, max_tilt_rate=self.max_tilt_rate)

    @cached_property
    def mount(self) -> Mount:
        """Where the optical centre sits: the pole foot raised by ``height``."""
        return Mount(x=self.position[0], y=self.position[1], z=self.height, yaw=self.mount_yaw)

    @cached_property
    def optics(self) -> Optics:
        """The lens as a two-point (wide, tele) table of the workspace's one zoom -> FOV law."""
        return Optics(zoom_points=self.zoom_limits, hfov_points=(self.hfov_wide, self.hfov_tele),
                      aspect_ratio=self.sensor_size[0] / self.sensor_size[1])


@dataclass(frozen=True)
class Appearance:
    """What the renderer paints and appearance features see."""
    color: tuple[int, int, int] = (200, 60, 60)  # RGB 0..255, dominant colour
    texture: int = 0                             # 0..NUM_TEXTURES-1, pattern id


@dataclass(frozen=True)
class TargetSpec:
    """A person or vehicle on the ground plane: static (speed 0), moving straight along
    ``heading`` (bouncing off the bounds), or, with ``waypoints``, walking the loop start ->
    waypoints -> start at ``speed``, pausing ``pause`` s at each waypoint (motion.py)."""
    id: int
    class_name: str = 'person'               # "person" or "vehicle"
    position: tuple[float, float] = (0.0, 0.0)   # m, footprint centre at t = 0
    heading: float = 0.0                     # rad, world yaw of travel / of the long side
    speed: float = 0.0                       # m/s; moving targets bounce off the world bounds
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m (length, width, height); 0s = class default
    difficulty: float = 0.0                  # 0 easy .. 1 hard: a hard target needs more pixels
    appearance: Appearance = field(default_factory=Appearance)
    waypoints: tuple[tuple[float, float, float], ...] = ()   # (x m, y m, pause s); YAML [x, y] or [x, y, pause]

    def __post_init__(self):
        if self.size == (0.0, 0.0, 0.0) and self.class_name in CLASS_SIZES:
            object.__setattr__(self, 'size', CLASS_SIZES[self.class_name])


@dataclass(frozen=True)
class OccluderSpec:
    """Something opaque standing on the ground. Trees and rocks are vertical cylinders
    (``radius``), buildings oriented boxes (``size`` = length, width, rotated by ``yaw``)."""
    kind: str                                # "tree", "rock" or "building"
    position: tuple[float, float]            # m, footprint centre
    height: float                            # m
    radius: float = 0.0                      # m, tree/rock
    size: tuple[float, float] = (0.0, 0.0)   # m, building (length along yaw, width)
    yaw: float = 0.0                         # rad, building orientation


@dataclass(frozen=True)
class Scenario:
    name: str
    cameras: tuple[CameraSpec, ...]
    targets: tuple[TargetSpec, ...]
    occluders: tuple[OccluderSpec, ...] = ()
    # km, meteorological visibility (contrast falls to 2 % at this range; inf = clear air). Haze
    # raises the pixel height a detector needs, so zooming in helps (confidence.py).
    visibility_km: float = math.inf
    bounds: tuple[float, float, float, float] = (-500.0, -500.0, 500.0, 500.0)  # m (xmin, ymin, xmax, ymax)
    dt: float = 0.1                          # s, simulation tick of sim_node
    description: str = ''


# ----------------------------------------------------------------------------------------------
# Loading and validation

# The former ``visibility`` (0..1] scaled contrast by exp(-(1 - v) d / 200 m): an extinction
# coefficient of (1 - v) / 200 m^-1, i.e. a meteorological visibility of 3.912 * 0.2 km / (1 - v).
LEGACY_HAZE_RANGE_KM = 0.2


def visibility_km_from_legacy(v: float) -> float:
    """The meteorological visibility (km) of a scenario written with the old ``visibility``
    (0..1]: the same contrast loss per metre (1 -> clear air, 0.7 -> 2.6 km, 0.9 -> 7.8 km)."""
    return math.inf if v >= 1.0 else 3.912 * LEGACY_HAZE_RANGE_KM / (1.0 - v)


def load_scenario(source: 'str | os.PathLike | Mapping[str, Any]') -> Scenario:
    """A Scenario from a YAML file path, YAML text, or an already parsed dict.

    Raises ScenarioError naming the bad field (``targets[2].speed: must be >= 0``)."""
    if isinstance(source, Mapping):
        data = source
    else:
        text = _read_source(source)
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ScenarioError(f'<yaml>: not valid YAML: {exc}') from None
    if not isinstance(data, Mapping):
        raise ScenarioError('<root>: must be a mapping with name, cameras, targets')
    return _parse_scenario(data)


def _read_source(source) -> str:
    if isinstance(source, os.PathLike):
        path = Path(source)
    elif isinstance(source, str) and '\n' not in source and source.strip().endswith(('.yaml', '.yml')):
        path = Path(source)
    else:
        return str(source)
    try:
        return path.read_text()
    except OSError as exc:
        raise ScenarioError(f'<file>: cannot read {path}: {exc.strerror}') from None


def _parse_scenario(d: Mapping) -> Scenario:
    d = dict(d)
    legacy = 'visibility' in d
    if legacy and 'visibility_km' in d:
        raise ScenarioError('visibility: give visibility_km (km) only; visibility (0..1) is the old form')
    legacy_value = d.pop('visibility', None)
    _check_keys(d, Scenario, '')
    name = _string(d, 'name', '', required=True)
    cams = _list(d, 'cameras', '', required=True)
    if not cams:
        raise ScenarioError('cameras: must list at least one camera')
    cameras = tuple(_parse_camera(c, f'cameras[{i}]') for i, c in enumerate(cams))
    targets = tuple(_parse_target(t, f'targets[{i}]')
                    for i, t in enumerate(_list(d, 'targets', '', required=True)))
    occluders = tuple(_parse_occluder(o, f'occluders[{i}]')
                      for i, o in enumerate(_list(d, 'occluders', '')))
    if legacy:
        v = _number({'visibility': legacy_value}, 'visibility', '', 1.0, lo=0.0, hi=1.0, lo_open=True)
        visibility_km = visibility_km_from_legacy(v)
    else:
        visibility_km = _number(d, 'visibility_km', '', math.inf, lo=0.0, lo_open=True, allow_inf=True)
    bounds = _tuple(d, 'bounds', '', 4, (-500.0, -500.0, 500.0, 500.0))
    if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
        raise ScenarioError('bounds: must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax')
    dt = _number(d, 'dt', '', 0.1, lo=0.0, lo_open=True, hi=10.0)
    description = _string(d, 'description', '', '')
    _unique([c.id for c in cameras], 'cameras', 'id')
    _unique([t.id for t in targets], 'targets', 'id')
    for i, t in enumerate(targets):
        x, y = t.position
        if not (bounds[0] <= x <= bounds[2] and bounds[1] <= y <= bounds[3]):
            raise ScenarioError(f'targets[{i}].position: {list(t.position)} lies outside bounds {list(bounds)}')
        for k, (wx, wy, _) in enumerate(t.waypoints):
            if not (bounds[0] <= wx <= bounds[2] and bounds[1] <= wy <= bounds[3]):
                raise ScenarioError(f'targets[{i}].waypoints[{k}]: [{wx:g}, {wy:g}] lies outside bounds {list(bounds)}')
    return Scenario(name=name, cameras=cameras, targets=targets, occluders=occluders,
                    visibility_km=visibility_km, bounds=bounds, dt=dt, description=description)


def _parse_camera(d, path) -> CameraSpec:
    if not isinstance(d, Mapping):
        raise ScenarioError(f'{path}: must be a mapping')
    _check_keys(d, CameraSpec, path)
    default = CameraSpec(id='x')
    cid = _string(d, 'id', path, required=True)
    if not cid.replace('_', '').isalnum() or not cid[0].isalpha():
        raise ScenarioError(f'{path}.id: {cid!r} must be a ROS name (letter, then letters/digits/_)')
    kw = dict(
        id=cid,
        position=_tuple(d, 'position', path, 2, default.position),
        height=_number(d, 'height', path, default.height, lo=0.0, lo_open=True, hi=200.0),
        mount_yaw=_number(d, 'mount_yaw', path, default.mount_yaw, lo=-2 * math.pi, hi=2 * math.pi),
        pan_limits=_limits(d, 'pan_limits', path, default.pan_limits, -math.pi, math.pi),
        tilt_limits=_limits(d, 'tilt_limits', path, default.tilt_limits, -math.pi / 2, math.pi / 2),
        max_pan_rate=_number(d, 'max_pan_rate', path, default.max_pan_rate, lo=0.0, lo_open=True, hi=10.0),
        max_tilt_rate=_number(d, 'max_tilt_rate', path, default.max_tilt_rate, lo=0.0, lo_open=True, hi=10.0),
        zoom_limits=_limits(d, 'zoom_limits', path, default.zoom_limits, 1.0, 1000.0),
        zoom_time=_number(d, 'zoom_time', path, default.zoom_time, lo=0.0, lo_open=True, hi=60.0),
        max_pan_accel=_number(d, 'max_pan_accel', path, default.max_pan_accel, lo=0.0, lo_open=True, allow_inf=True),
        max_tilt_accel=_number(d, 'max_tilt_accel', path, default.max_tilt_accel, lo=0.0, lo_open=True, allow_inf=True),
        max_zoom_accel=_number(d, 'max_zoom_accel', path, default.max_zoom_accel, lo=0.0, lo_open=True, allow_inf=True),
        focus_time=_number(d, 'focus_time', path, default.focus_time, lo=0.0, hi=10.0),
        hfov_wide=_number(d, 'hfov_wide', path, default.hfov_wide, lo=0.0, lo_open=True, hi=170 * DEG),
        hfov_tele=_number(d, 'hfov_tele', path, 0.0, lo=0.0, hi=170 * DEG),
        sensor_size=_size(d, 'sensor_size', path, default.sensor_size),
        image_size=_size(d, 'image_size', path, default.image_size),
        frame_rate=_number(d, 'frame_rate', path, default.frame_rate, lo=0.1, hi=120.0),
    )
    # Strictly narrower: a lens whose FOV does not change with zoom has no zoom -> FOV law.
    if kw['hfov_tele'] >= kw['hfov_wide']:
        raise ScenarioError(f'{path}.hfov_tele: must be < hfov_wide ({kw["hfov_wide"]:.4f} rad), '
                            'or 0 for an ideal optical zoom')
    kw['pan'] = _number(d, 'pan', path, 0.0, lo=kw['pan_limits'][0], hi=kw['pan_limits'][1])
    kw['tilt'] = _number(d, 'tilt', path, 0.0, lo=kw['tilt_limits'][0], hi=kw['tilt_limits'][1])
    kw['zoom'] = _number(d, 'zoom', path, kw['zoom_limits'][0], lo=kw['zoom_limits'][0], hi=kw['zoom_limits'][1])
    return CameraSpec(**kw)


def _parse_target(d, path) -> TargetSpec:
    if not isinstance(d, Mapping):
        raise ScenarioError(f'{path}: must be a mapping')
    _check_keys(d, TargetSpec, path)
    tid = d.get('id')
    if isinstance(tid, bool) or not isinstance(tid, int) or tid < 0:
        raise ScenarioError(f'{path}.id: must be an integer >= 0 (got {tid!r})')
    cls = _string(d, 'class_name', path, 'person')
    if cls not in TARGET_CLASSES:
        raise ScenarioError(f'{path}.class_name: {cls!r} is not one of {list(TARGET_CLASSES)}')
    size = _tuple(d, 'size', path, 3, CLASS_SIZES[cls])
    for k, v in zip(('length', 'width', 'height'), size):
        if not v > 0:
            raise ScenarioError(f'{path}.size: {k} must be > 0 (got {v})')
    app = d.get('appearance', {})
    if not isinstance(app, Mapping):
        raise ScenarioError(f'{path}.appearance: must be a mapping with color and texture')
    _check_keys(app, Appearance, f'{path}.appearance')
    color = _tuple(app, 'color', f'{path}.appearance', 3, Appearance().color)
    if not all(float(c).is_integer() and 0 <= c <= 255 for c in color):
        raise ScenarioError(f'{path}.appearance.color: must be three integers 0..255 (got {list(color)})')
    texture = app.get('texture', 0)
    if isinstance(texture, bool) or not isinstance(texture, int) or not 0 <= texture < NUM_TEXTURES:
        raise ScenarioError(f'{path}.appearance.texture: must be an integer 0..{NUM_TEXTURES - 1} (got {texture!r})')
    speed = _number(d, 'speed', path, 0.0, lo=0.0, hi=50.0)
    waypoints = []
    for k, wp in enumerate(_list(d, 'waypoints', path)):
        where = f'{path}.waypoints[{k}]'
        if not isinstance(wp, (list, tuple)) or len(wp) not in (2, 3):
            raise ScenarioError(f'{where}: must be [x, y] or [x, y, pause] (got {wp!r})')
        x, y = _tuple({'position': list(wp[:2])}, 'position', where, 2, None)
        pause = _number({'pause': wp[2]}, 'pause', where, 0.0, lo=0.0, hi=600.0) if len(wp) == 3 else 0.0
        waypoints.append((x, y, pause))
    if waypoints and not speed > 0:
        raise ScenarioError(f'{path}.speed: a target with waypoints needs speed > 0 (got {speed:g})')
    return TargetSpec(
        id=tid, class_name=cls,
        position=_tuple(d, 'position', path, 2, None),
        heading=_number(d, 'heading', path, 0.0, lo=-2 * math.pi, hi=2 * math.pi),
        speed=speed, waypoints=tuple(waypoints),
        size=size,
        difficulty=_number(d, 'difficulty', path, 0.0, lo=0.0, hi=1.0),
        appearance=Appearance(color=tuple(int(c) for c in color), texture=texture))


def _parse_occluder(d, path) -> OccluderSpec:
    if not isinstance(d, Mapping):
        raise ScenarioError(f'{path}: must be a mapping')
    _check_keys(d, OccluderSpec, path)
    kind = _string(d, 'kind', path, required=True)
    if kind not in OCCLUDER_KINDS:
        raise ScenarioError(f'{path}.kind: {kind!r} is not one of {list(OCCLUDER_KINDS)}')
    kw = dict(kind=kind, position=_tuple(d, 'position', path, 2, None),
              height=_number(d, 'height', path, None, lo=0.0, lo_open=True, hi=500.0))
    if kind == 'building':
        if 'radius' in d:
            raise ScenarioError(f'{path}.radius: buildings take size [length, width], not radius')
        kw['size'] = _tuple(d, 'size', path, 2, None)
        if not (kw['size'][0] > 0 and kw['size'][1] > 0):
            raise ScenarioError(f'{path}.size: length and width must be > 0 (got {list(kw["size"])})')
        kw['yaw'] = _number(d, 'yaw', path, 0.0, lo=-2 * math.pi, hi=2 * math.pi)
    else:
        if 'size' in d or 'yaw' in d:
            raise ScenarioError(f'{path}.{"size" if "size" in d else "yaw"}: a {kind} is a cylinder; give radius only')
        kw['radius'] = _number(d, 'radius', path, None, lo=0.0, lo_open=True, hi=100.0)
    return OccluderSpec(**kw)


def _check_keys(d: Mapping, cls, path: str) -> None:
    names = {f.name for f in dataclasses.fields(cls)}
    for key in d:
        if key not in names:
            where = f'{path}.{key}' if path else str(key)
            raise ScenarioError(f'{where}: unknown field (known: {", ".join(sorted(names))})')


def _where(path, key):
    return f'{path}.{key}' if path else key


def _number(d, key, path, default, lo=None, hi=None, lo_open=False, allow_inf=False) -> float:
    where = _where(path, key)
    if key not in d:
        if default is None:
            raise ScenarioError(f'{where}: required')
        return float(default)
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScenarioError(f'{where}: must be a number (got {v!r})')
    v = float(v)
    if not math.isfinite(v) and not (allow_inf and v == math.inf):
        raise ScenarioError(f'{where}: must be finite (got {v})')
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ScenarioError(f'{where}: must be {">" if lo_open else ">="} {lo:g} (got {v:g})')
    if hi is not None and v > hi:
        raise ScenarioError(f'{where}: must be <= {hi:g} (got {v:g})')
    return v


def _string(d, key, path, default=None, required=False) -> str:
    where = _where(path, key)
    if key not in d:
        if required:
            raise ScenarioError(f'{where}: required')
        return default
    v = d[key]
    if not isinstance(v, str) or (required and not v):
        raise ScenarioError(f'{where}: must be a non-empty string (got {v!r})')
    return v


def _list(d, key, path, required=False) -> list:
    where = _where(path, key)
    if key not in d or d[key] is None:
        if required:
            raise ScenarioError(f'{where}: required')
        return []
    v = d[key]
    if not isinstance(v, (list, tuple)):
        raise ScenarioError(f'{where}: must be a list')
    return list(v)


def _tuple(d, key, path, n, default) -> tuple:
    where = _where(path, key)
    if key not in d:
        if default is None:
            raise ScenarioError(f'{where}: required')
        return tuple(float(x) for x in default)
    v = d[key]
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ScenarioError(f'{where}: must be a list of {n} numbers (got {v!r})')
    out = []
    for i, x in enumerate(v):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ScenarioError(f'{where}[{i}]: must be a finite number (got {x!r})')
        out.append(float(x))
    return tuple(out)


def _limits(d, key, path, default, lo, hi) -> tuple[float, float]:
    a, b = _tuple(d, key, path, 2, default)
    if not (lo <= a < b <= hi):
        raise ScenarioError(f'{_where(path, key)}: must be [min, max] with {lo:g} <= min < max <= {hi:g} '
                            f'(got [{a:g}, {b:g}])')
    return (a, b)


def _size(d, key, path, default) -> tuple[int, int]:
    w, h = _tuple(d, key, path, 2, default)
    if not (w.is_integer() and h.is_integer() and 16 <= w <= 8192 and 16 <= h <= 8192):
        raise ScenarioError(f'{_where(path, key)}: must be [width, height] integers 16..8192 (got [{w:g}, {h:g}])')
    return (int(w), int(h))


def _unique(ids, path, key):
    seen = set()
    for i, x in enumerate(ids):
        if x in seen:
            raise ScenarioError(f'{path}[{i}].{key}: duplicate {x!r}')
        seen.add(x)


# ----------------------------------------------------------------------------------------------
# Dumping

def scenario_to_dict(s: Scenario) -> dict:
    """Plain-Python form of a scenario (lists instead of tuples), as written to YAML."""
    def conv(x):
        if dataclasses.is_dataclass(x):
            return {f.name: conv(getattr(x, f.name)) for f in dataclasses.fields(x)}
        if isinstance(x, (tuple, list)):
            return [conv(v) for v in x]
        return x
    d = conv(s)
    for o in d['occluders']:
        if o['kind'] == 'building':
            o.pop('radius')
        else:
            o.pop('size')
            o.pop('yaw')
    return d


def dump_scenario(s: Scenario) -> str:
    """YAML text that ``load_scenario`` reads back into an equal Scenario."""
    return yaml.safe_dump(scenario_to_dict(s), sort_keys=False, default_flow_style=None, width=100)
