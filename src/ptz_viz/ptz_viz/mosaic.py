"""All camera views of a moment side by side, annotated as the paper's figures 9-13. ROS-free.

Each tile is one camera's image (re-rendered by ``scene.Scene``, or a live image_raw) scaled
to the tile size, with
- every detection's box, labelled with its global id (``G``, the planner's fused target it was
  matched to), track id (``t``, where the detector gives one) and confidence;
- the LEA's target (``CameraFrame.lea_box``) in the highlight colour, with the paper's offset
  arrow from the image centre to the box centre (eq. 2: x_offset, y_offset);
- a caption bar above it: camera, pan/tilt (deg), zoom, the planner's target for it, the LEA's
  state and confidence.
Below each tile an inset shows the LEA's target cropped from the view at a resolution where it
can be read (``Scene.crop``: up to the sensor's), so a target a few pixels tall in a wide view
is still visible. Colours are RGB and exact (no anti-aliasing on boxes): tests find them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
import cv2
import numpy as np

from .frames import NO_ID, Box, CameraFrame, EpisodeFrame

BOX = (255, 230, 0)          # RGB: a detection
LEA_BOX = (255, 0, 255)      # RGB: the LEA's target, its arrow and its inset frame
TEXT = (255, 255, 255)
PANEL = (24, 24, 24)
FONT = cv2.FONT_HERSHEY_SIMPLEX
CAPTION = 20                 # px of the mosaic's top line (time, decision, enhanced)


@dataclass(frozen=True)
class MosaicStyle:
    tile: tuple[int, int] = (480, 270)   # px (w, h) of one camera's view
    inset_height: int = 120              # px of the strip under each tile; 0: no insets
    columns: int = 0                     # tiles per row; 0: all cameras in one row
    font_scale: float = 0.4
    header: int = 16                     # px of the caption bar above each tile

    def validate(self) -> None:
        if self.tile[0] < 64 or self.tile[1] < 36:
            raise ValueError(f'mosaic: tile must be at least 64x36 px (got {self.tile})')
        if self.inset_height and self.inset_height < 32:
            raise ValueError(f'mosaic: inset_height must be 0 or >= 32 px (got {self.inset_height})')
        if self.columns < 0:
            raise ValueError(f'mosaic: columns must be >= 0 (got {self.columns})')


def tile_box(box: Box, cam: CameraFrame, tile: tuple[int, int]) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) px of the box's outline in a tile of size ``tile``, clamped inside."""
    sx, sy = tile[0] / cam.image_size[0], tile[1] / cam.image_size[1]
    x0, y0, x1, y1 = box.corners
    xs = [min(max(int(round(v * sx)), 0), tile[0] - 1) for v in (x0, x1)]
    ys = [min(max(int(round(v * sy)), 0), tile[1] - 1) for v in (y0, y1)]
    return xs[0], ys[0], max(xs[1], xs[0] + 1), max(ys[1], ys[0] + 1)


def label(box: Box) -> str:
    parts = []
    if box.global_id != NO_ID:
        parts.append(f'G{box.global_id}')
    if box.track_id != NO_ID:
        parts.append(f't{box.track_id}')
    parts.append(f'{box.confidence:.2f}')
    return ' '.join(parts)


def _text(img, text, org, scale, colour=TEXT, bg=PANEL):
    """Text on a dark plate whose bottom edge is at ``org``'s y (kept inside the image)."""
    (w, h), base = cv2.getTextSize(text, FONT, scale, 1)
    x = min(max(int(org[0]), 0), max(img.shape[1] - w - 2, 0))
    bottom = min(max(int(org[1]), h + base + 2), img.shape[0])
    cv2.rectangle(img, (x, bottom - h - base - 2), (x + w + 2, bottom - 1), bg, -1)
    cv2.putText(img, text, (x + 1, bottom - base - 1), FONT, scale, colour, 1, cv2.LINE_AA)


def camera_tile(image: np.ndarray | None, cam: CameraFrame, style: MosaicStyle = MosaicStyle()) -> np.ndarray:
    """One camera's annotated view under its caption bar, (header + tile h, tile w, 3) uint8
    RGB; ``image`` of any size, or None (no picture: a grey tile, boxes still drawn)."""
    tw, th = style.tile
    if image is None:
        tile = np.full((th, tw, 3), 70, np.uint8)
    elif image.shape[:2] != (th, tw):
        tile = cv2.resize(image, (tw, th), interpolation=cv2.INTER_AREA)
    else:
        tile = image.copy()
    lea = cam.lea_box()
    c = (tw // 2, th // 2)
    cv2.drawMarker(tile, c, TEXT, cv2.MARKER_CROSS, 10, 1)
    others = [b for b in cam.boxes or () if b is not lea]
    # Labels first and outlines over them, so that no label hides a box edge.
    for box in others:
        x0, y0, _, _ = tile_box(box, cam, style.tile)
        _text(tile, label(box), (x0, y0 - 1), style.font_scale * 0.9)
    if lea is not None:
        x0, y0, _, _ = tile_box(lea, cam, style.tile)
        _text(tile, label(lea), (x0, y0 - 2), style.font_scale, colour=LEA_BOX)
    for box in others:
        x0, y0, x1, y1 = tile_box(box, cam, style.tile)
        cv2.rectangle(tile, (x0, y0), (x1, y1), BOX, 1, cv2.LINE_8)
    if lea is not None:
        x0, y0, x1, y1 = tile_box(lea, cam, style.tile)
        # The offset arrow (paper eq. 2) under the outline, which stays whole.
        cv2.arrowedLine(tile, c, ((x0 + x1) // 2, (y0 + y1) // 2), LEA_BOX, 1, cv2.LINE_AA, tipLength=0.15)
        cv2.rectangle(tile, (x0, y0), (x1, y1), LEA_BOX, 2, cv2.LINE_8)
    head = f'{cam.camera_id} {math.degrees(cam.pan):+.1f}/{math.degrees(cam.tilt):+.1f} deg {cam.zoom:.1f}x'
    if cam.assigned_id != NO_ID:
        head += f' | G{cam.assigned_id}'
    if cam.lea_state:
        head += f' {cam.lea_state.lower()} {cam.lea_confidence:.2f}'
    if cam.boxes is None:
        head += ' | no detections'
    bar = np.full((style.header, tw, 3), PANEL, np.uint8)
    cv2.putText(bar, head, (4, style.header - 4), FONT, style.font_scale, TEXT, 1, cv2.LINE_AA)
    return np.concatenate([bar, tile], 0)


def inset_region(box: Box, cam: CameraFrame, aspect: float, margin: float = 0.4):
    """(x0, y0, x1, y1) px of the camera image around ``box``, of aspect w/h ``aspect``, the
    box filling 1 / (1 + margin) of it."""
    h = max(box.height, box.width / aspect, 2.0) * (1 + margin)
    w = h * aspect
    return box.cx - w / 2, box.cy - h / 2, box.cx + w / 2, box.cy + h / 2


def inset_panel(crop: np.ndarray | None, cam: CameraFrame, style: MosaicStyle) -> np.ndarray:
    """The strip under a tile: the LEA target's crop (left) and what the LEA is doing."""
    tw, ih = style.tile[0], style.inset_height
    panel = np.full((ih, tw, 3), PANEL, np.uint8)
    lea = cam.lea_box()
    if crop is not None:
        panel[:, :crop.shape[1]] = crop
        cv2.rectangle(panel, (0, 0), (crop.shape[1] - 1, ih - 1), LEA_BOX, 1, cv2.LINE_8)
    x = (crop.shape[1] if crop is not None else 0) + 6
    lines = [f'LEA {cam.lea_state.lower() or "-"}',
             f'target G{cam.assigned_id}' if cam.assigned_id != NO_ID else 'no assignment']
    if lea is not None:
        lines.append(f'conf {lea.confidence:.2f}')
        lines.append(f'offset {lea.cx / cam.image_size[0] - 0.5:+.2f}, {lea.cy / cam.image_size[1] - 0.5:+.2f}')
    elif cam.assigned_id != NO_ID:
        lines.append('target not in view' if cam.boxes is not None else 'no boxes of this frame')
    if cam.box_source:
        lines.append('boxes: ' + {'lea': 'LEA', 'sim': 'simulator detector'}.get(cam.box_source, cam.box_source))
    for k, line in enumerate(lines):
        cv2.putText(panel, line, (x, 18 + 18 * k), FONT, style.font_scale, TEXT, 1, cv2.LINE_AA)
    return panel


def inset_size(style: MosaicStyle) -> tuple[int, int]:
    """(w, h) px of the crop in an inset strip: 4:3, as tall as the strip."""
    return int(round(style.inset_height * 4 / 3)), style.inset_height


def tile_origin(index: int, style: MosaicStyle = MosaicStyle()) -> tuple[int, int]:
    """(x, y) px in the mosaic of the top-left pixel of camera ``index``'s view (below its
    caption bar); ``columns`` wraps as ``mosaic`` does (0: one row)."""
    row, col = divmod(index, style.columns) if style.columns else (0, index)
    return col * style.tile[0], CAPTION + row * (style.header + style.tile[1] + style.inset_height) + style.header


def mosaic(frame: EpisodeFrame, views: dict, crops: dict | None = None,
           style: MosaicStyle = MosaicStyle(), caption: str = '') -> np.ndarray:
    """The frame's mosaic: ``views`` {camera id: RGB image or None}, ``crops`` {camera id:
    inset crop of ``inset_size`` or None}; cameras in frame order, wrapped at ``columns``."""
    style.validate()
    panels = []
    for cam in frame.cameras:
        tile = camera_tile(views.get(cam.camera_id), cam, style)
        if style.inset_height:
            tile = np.concatenate([tile, inset_panel((crops or {}).get(cam.camera_id), cam, style)], 0)
        panels.append(tile)
    if not panels:
        raise ValueError('mosaic: the frame has no cameras')
    cols = style.columns or len(panels)
    blank = np.zeros_like(panels[0])
    rows = [np.concatenate((panels[i:i + cols] + [blank] * cols)[:cols], 1) for i in range(0, len(panels), cols)]
    out = np.concatenate(rows, 0)
    bar = np.full((CAPTION, out.shape[1], 3), PANEL, np.uint8)
    text = f't = {frame.time:.1f} s   decision {frame.decision_step}'
    if frame.targets:
        text += f'   enhanced {sum(t.enhanced for t in frame.targets)}/{len(frame.targets)}'
    cv2.putText(bar, text + (f'   {caption}' if caption else ''), (6, 14), FONT, 0.45, TEXT, 1, cv2.LINE_AA)
    return np.concatenate([bar, out], 0)


def scene_mosaic(frame: EpisodeFrame, scene, style: MosaicStyle = MosaicStyle(),
                 caption: str = '') -> np.ndarray:
    """``mosaic`` of a frame whose views and insets ``scene`` (a ``scene.Scene``) re-renders."""
    views, crops = {}, {}
    for cam in frame.cameras:
        views[cam.camera_id] = scene.view(frame, cam.camera_id, style.tile)
        lea = cam.lea_box()
        if style.inset_height and lea is not None:
            size = inset_size(style)
            region = inset_region(lea, cam, size[0] / size[1])
            crops[cam.camera_id] = scene.crop(frame, cam.camera_id, region, cam.image_size, size)
    return mosaic(frame, views, crops, style, caption)
