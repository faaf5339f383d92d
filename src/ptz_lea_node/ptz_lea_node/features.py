"""Deterministic appearance features of image crops: colour histograms plus a spatial layout.

The paper's LEA locates its assigned target with a feature comparator over crop features
(a 4096-d CNN descriptor in [31]); here the descriptor is hand-made so it needs no weights and is
bit-for-bit reproducible: a hue x saturation histogram of the chromatic pixels, a value histogram
of all pixels, and the mean Lab colour of each cell of a rows x cols grid over the crop (which
tells a red-over-blue person from a blue-over-red one). Each block is L2-normalised and weighted,
the whole is projected to the configured dimension by a fixed seeded random matrix (which keeps
cosine similarities, Johnson-Lindenstrauss) and L2-normalised again.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

from ptz_common.detection import Detection


class FeatureError(ValueError):
    pass


@dataclass(frozen=True)
class FeatureConfig:
    dim: int = 128                # output length; 0 = the native length (no projection)
    hue_bins: int = 12            # hue x saturation histogram of chromatic pixels
    sat_bins: int = 3
    value_bins: int = 8           # brightness histogram of all pixels (greys, black, white)
    grid_rows: int = 4            # spatial layout: mean Lab per cell
    grid_cols: int = 2
    crop_height: int = 64         # px: every crop is resampled to this size first
    crop_width: int = 32
    inset: float = 0.1            # fraction of the box trimmed on each side (less background)
    min_saturation: int = 40      # 0..255: below this a pixel counts as grey (no hue)
    layout_weight: float = 1.0    # block weights before the projection
    histogram_weight: float = 1.0
    projection_seed: int = 20240607  # fixes the projection matrix across processes and runs

    def native_dim(self) -> int:
        return self.hue_bins * self.sat_bins + self.value_bins + 3 * self.grid_rows * self.grid_cols

    def validate(self) -> None:
        for name in ('hue_bins', 'sat_bins', 'value_bins', 'grid_rows', 'grid_cols'):
            if getattr(self, name) < 1:
                raise FeatureError(f'feature {name} must be >= 1, got {getattr(self, name)}')
        if self.dim != 0 and self.dim < 8:
            raise FeatureError(f'feature dim must be 0 (native) or >= 8, got {self.dim}')
        if self.crop_height < 8 or self.crop_width < 4:
            raise FeatureError(f'feature crop must be at least 4x8 px, got '
                               f'{self.crop_width}x{self.crop_height}')
        if not 0.0 <= self.inset < 0.5:
            raise FeatureError(f'feature inset must be in [0, 0.5), got {self.inset}')


class FeatureExtractor:
    def __init__(self, cfg: FeatureConfig = FeatureConfig()):
        cfg.validate()
        self.cfg = cfg

    @property
    def dim(self) -> int:
        return self.cfg.dim or self.cfg.native_dim()

    @cached_property
    def _projection(self) -> np.ndarray | None:
        if self.cfg.dim == 0:
            return None
        rng = np.random.default_rng(self.cfg.projection_seed)
        return (rng.standard_normal((self.cfg.native_dim(), self.cfg.dim)) /
                np.sqrt(self.cfg.dim)).astype(np.float64)

    def crop(self, image: np.ndarray, box_xyxy) -> np.ndarray | None:
        """The inset crop resampled to the fixed size, or None if the box has no pixels."""
        h, w = image.shape[:2]
        x1, y1, x2, y2 = (float(v) for v in box_xyxy)
        dx, dy = (x2 - x1) * self.cfg.inset, (y2 - y1) * self.cfg.inset
        x1, x2 = int(np.floor(max(0, x1 + dx))), int(np.ceil(min(w, x2 - dx)))
        y1, y2 = int(np.floor(max(0, y1 + dy))), int(np.ceil(min(h, y2 - dy)))
        if x2 - x1 < 1 or y2 - y1 < 1:
            return None
        return cv2.resize(image[y1:y2, x1:x2], (self.cfg.crop_width, self.cfg.crop_height),
                          interpolation=cv2.INTER_AREA)

    def from_crop(self, crop: np.ndarray) -> np.ndarray:
        """Feature of an already-cropped BGR uint8 patch (any size)."""
        if crop.ndim != 3 or crop.shape[2] != 3 or crop.dtype != np.uint8:
            raise FeatureError(f'feature crops must be HxWx3 uint8, got {crop.shape} {crop.dtype}')
        c = self.cfg
        if crop.shape[:2] != (c.crop_height, c.crop_width):
            crop = cv2.resize(crop, (c.crop_width, c.crop_height), interpolation=cv2.INTER_AREA)
        hsv = cv2.cvtColor(crop, cv2.COLOR_BGR2HSV).reshape(-1, 3).astype(np.int64)
        chroma = hsv[:, 1] >= c.min_saturation
        hue_idx = (hsv[chroma, 0] * c.hue_bins) // 180          # OpenCV hue is 0..179
        sat_idx = ((hsv[chroma, 1] - c.min_saturation) * c.sat_bins) // (256 - c.min_saturation)
        hs = np.bincount(hue_idx * c.sat_bins + sat_idx,
                         minlength=c.hue_bins * c.sat_bins).astype(np.float64)
        val = np.bincount((hsv[:, 2] * c.value_bins) // 256, minlength=c.value_bins).astype(np.float64)
        hist = np.concatenate([hs, val])
        lab = cv2.cvtColor(crop, cv2.COLOR_BGR2LAB).astype(np.float64)
        rows = np.array_split(np.arange(c.crop_height), c.grid_rows)
        cols = np.array_split(np.arange(c.crop_width), c.grid_cols)
        # Centre Lab on mid-grey so the layout block measures colour, not overall brightness only.
        layout = np.array([lab[r[0]:r[-1] + 1, q[0]:q[-1] + 1].reshape(-1, 3).mean(0) - 128.0
                           for r in rows for q in cols]).reshape(-1)
        raw = np.concatenate([c.histogram_weight * _unit(hist), c.layout_weight * _unit(layout)])
        if self._projection is not None:
            raw = raw @ self._projection
        return _unit(raw).astype(np.float32)

    def extract(self, image: np.ndarray, box_xyxy) -> np.ndarray | None:
        """Feature of the box in the image; None when the box lies outside the image."""
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise FeatureError(f'feature images must be HxWx3 uint8, got {image.shape} {image.dtype}')
        patch = self.crop(image, box_xyxy)
        return None if patch is None else self.from_crop(patch)

    def annotate(self, image: np.ndarray, detections: list[Detection]) -> list[Detection]:
        """The detections with ``feature`` filled from ``image`` (scaled if sizes differ)."""
        out = []
        h, w = image.shape[:2]
        for det in detections:
            sx, sy = w / det.image_width, h / det.image_height
            x1, y1, x2, y2 = det.box_xyxy
            feat = self.extract(image, (x1 * sx, y1 * sy, x2 * sx, y2 * sy))
            out.append(det.with_(feature=feat))
        return out


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else v


def similarity(a, b) -> float:
    """Cosine similarity of two features; 0 when either is missing or their lengths differ."""
    if a is None or b is None:
        return 0.0
    a, b = np.asarray(a, dtype=np.float64).reshape(-1), np.asarray(b, dtype=np.float64).reshape(-1)
    if a.size == 0 or a.size != b.size:
        return 0.0
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na < 1e-12 or nb < 1e-12:
        return 0.0
    return float(a @ b / (na * nb))
