"""viz_node's parameters as one frozen dataclass, ROS-free: every field is a ROS parameter of
the same name, documented by the string under it."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from ptz_common.params import config_from_values, dataclass_defaults

from .mosaic import MosaicStyle

_CAMERA_ID = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
VIEWS = ('image_raw', 'render')


@dataclass(frozen=True)
class VizNodeConfig:
    camera_ids: list = field(default_factory=lambda: ['cam0', 'cam1', 'cam2'])
    """Cameras to show, by namespace: /<id>/ptz/state, /<id>/detections, /<id>/lea/status
    (and /<id>/image_raw with ``views`` = image_raw)."""
    rate_hz: float = 2.0
    """Markers and mosaic published per second (each mosaic costs a few ms per camera)."""
    views: str = 'image_raw'
    """Where the mosaic's pictures come from: 'image_raw' (the cameras' live images; real
    cameras too) or 'render' (re-drawn from /sim/truth and the scenario it names, as from a
    bag: for a simulated graph that publishes no images)."""
    scenario: str = ''
    """views = render: scenario spec (catalog.resolve); '' = the one /sim/truth names."""
    tile_width: int = 400
    """px, width of one camera's view in the mosaic."""
    tile_height: int = 225
    """px, height of one camera's view."""
    inset_height: int = 100
    """px of the inset strip under each view with the LEA target's crop; 0: no insets."""
    frame_id: str = 'world'
    """TF frame of the markers (the world frame sim_node and the planner use)."""
    wedge_range: float = 150.0
    """m, length of the FOV wedges on the ground."""

    @staticmethod
    def defaults() -> dict:
        return dataclass_defaults(VizNodeConfig)

    @staticmethod
    def from_values(values: dict) -> 'VizNodeConfig':
        """A validated config from parameter values; ValueError names every bad parameter."""
        return config_from_values(VizNodeConfig, values, 'viz_node')

    @property
    def style(self) -> MosaicStyle:
        return MosaicStyle(tile=(self.tile_width, self.tile_height), inset_height=self.inset_height)

    def validate(self) -> None:
        problems = []
        ids = list(self.camera_ids)
        if not ids or len(set(ids)) != len(ids) or not all(_CAMERA_ID.match(c) for c in ids):
            problems.append(f'camera_ids must be distinct namespace names, got {ids}')
        if not (math.isfinite(self.rate_hz) and 0 < self.rate_hz <= 30):
            problems.append(f'rate_hz must be in (0, 30], got {self.rate_hz}')
        if self.views not in VIEWS:
            problems.append(f'views must be one of {list(VIEWS)}, got {self.views!r}')
        if not (math.isfinite(self.wedge_range) and self.wedge_range > 0):
            problems.append(f'wedge_range must be > 0, got {self.wedge_range}')
        if not self.frame_id:
            problems.append('frame_id must not be empty')
        try:
            self.style.validate()
        except ValueError as exc:
            problems.append(str(exc))
        if problems:
            raise ValueError('viz_node parameters: ' + '; '.join(problems))
