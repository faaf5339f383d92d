"""The detector-confidence model: what score a detector like YOLOX would give a target, as a pure
vectorised function of how the target appears in the image.

    conf = c_max * size * close * centre * truncation * occlusion * blur

- size: logistic in log pixel height, ``1 / (1 + (h50 / h)^k)``; a hard target (difficulty 1)
  needs ``1 + difficulty_scale`` times the pixels of an easy one for the same score, and haze
  raises the pixels needed: ``h50`` grows by ``(1 / contrast)^haze_gain`` with Koschmieder's
  contrast ``exp(-3.912 distance / visibility)`` (meteorological visibility, the distance at
  which contrast falls to 2 %). Zooming in beats haze: more pixels on the same faint target.
- close: a box taller than ``close_start`` of the frame loses up to ``close_drop`` (detectors are
  trained on whole objects with context, not frame-filling crops).
- centre: ``1 - centre_weight * ((2 x_off)^2 + (2 y_off)^2)``; lens fall-off and distortion make
  edge views worse, and it gives the agent a reason to centre.
- truncation: ``inside^trunc_power`` of the fraction of the box area inside the image.
- occlusion: ``(1 - occluded)^occlusion_power`` of the fraction of the target hidden.
- blur: ``1 / (1 + (blur_px / (blur_half * h))^2)``: the smear during the exposure relative to
  the target's size (head slew, zoom, target motion), plus defocus for the camera's
  ``focus_time`` after a zoom change (``defocus_blur`` x h at first, fading to 0).

Frame noise is Gaussian in logit space (``noise_sigma``), so noisy scores stay in (0, 1) and are
tight near the extremes; a detection whose noisy score is below ``detect_threshold`` is missed.
It is correlated in time, AR(1) per camera-target pair (:func:`ar1_noise`): a detector's score
errors come from pose, background clutter and lighting, which change over about a second, not
from frame to frame, so waiting for a lucky frame does not pay.
The calibration (``ConfidenceParams`` defaults) and plots are in the package README.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ConfidenceParams:
    c_max: float = 0.985            # score of a perfectly framed, easy, still, clear target
    h50_px: float = 15.0            # sensor px (of 1080) of box height where the size term is 0.5
    size_slope: float = 1.2         # k: steepness of the size term in log pixel height
    difficulty_scale: float = 0.6   # a difficulty-1 target needs (1 + this) x the pixels
    close_start: float = 0.75       # box height / image height beyond which the close penalty starts
    close_drop: float = 0.5         # penalty at a box as tall as the image
    centre_weight: float = 0.08     # centring loss at the middle of an image edge
    trunc_power: float = 2.0        # exponent on the fraction of the box inside the image
    occlusion_power: float = 1.5    # exponent on the visible fraction of the target
    exposure: float = 0.02          # s, exposure time that turns image speed into blur
    blur_half: float = 0.25         # blur / box height at which the blur term is 0.5
    # Defocus right after a zoom change, as blur / box height, fading to 0 over the camera's
    # focus_time: 0.2 gives a 0.61 blur term at first (a soft, hunting image), 1 once focused.
    defocus_blur: float = 0.2
    # Exponent on 1 / contrast in the pixels needed (h50): 1 = a target at half the contrast
    # needs twice the pixel height for the same score (the detector's evidence is edge energy,
    # which scales with contrast times size).
    haze_gain: float = 1.0
    noise_sigma: float = 0.12       # frame noise, standard deviation in logit space
    detect_threshold: float = 0.25  # noisy scores below this are missed detections
    box_noise: float = 0.02         # box centre and size noise, fraction of box size
    # s, correlation time of the frame noise (AR(1): rho = exp(-dt / tau) between frames dt
    # apart; 0 = independent frames). 1 s: a detector's score error follows the target's pose,
    # the clutter behind it and the light, which change over a step or a turn (~1 s), so at
    # 10 fps consecutive scores are ~0.9 correlated and three frames of one second are not three
    # independent draws.
    noise_correlation_time: float = 1.0

    def __post_init__(self):
        if not self.noise_correlation_time >= 0:
            raise ValueError(f'noise_correlation_time: must be >= 0 s (got {self.noise_correlation_time})')


DEFAULT_PARAMS = ConfidenceParams()
_clip = getattr(np, '_core', np).umath.clip   # the ufunc, without np.clip's wrapper overhead


KOSCHMIEDER = 3.912   # -ln(0.02): meteorological visibility is where contrast falls to 2 %


def haze_optical_depth(distance, visibility_km):
    """``3.912 distance / visibility``: minus the log of the contrast left after ``distance`` m
    of air of meteorological visibility ``visibility_km`` (inf = clear air, depth 0)."""
    return KOSCHMIEDER * np.asarray(distance, dtype=np.float64) / (1000.0 * np.asarray(visibility_km, dtype=np.float64))


def size_term(h_px, difficulty, p: ConfidenceParams = DEFAULT_PARAMS, haze_depth=0.0):
    """The size term; ``haze_depth`` (see :func:`haze_optical_depth`) raises the pixels needed."""
    h50 = p.h50_px * (1.0 + p.difficulty_scale * np.asarray(difficulty))
    haze_depth = np.asarray(haze_depth)
    if np.count_nonzero(haze_depth):
        h50 = h50 * np.exp(p.haze_gain * haze_depth)
    h = np.maximum(np.asarray(h_px, dtype=np.float64), 1e-6)
    return 1.0 / (1.0 + (h50 / h) ** p.size_slope)


def expected_confidence(h_px, frac_h, x_off, y_off, inside, occluded, blur_px, distance,
                        visibility_km, difficulty, p: ConfidenceParams = DEFAULT_PARAMS):
    """Noise-free detector confidence; all arguments broadcast.

    h_px: full box height in sensor pixels; frac_h: full box height / image height;
    x_off, y_off: visible box centre offset from the image centre, fraction of width/height;
    inside: fraction of the box area inside the image (0 = out of view, score 0);
    occluded: fraction of the target hidden by occluders; blur_px: smear during the exposure
    in sensor pixels; distance: m; visibility_km: meteorological visibility (inf = clear);
    difficulty: 0..1."""
    h = np.maximum(np.asarray(h_px, dtype=np.float64), 1e-6)
    visibility_km = np.asarray(visibility_km, dtype=np.float64)
    depth = haze_optical_depth(distance, visibility_km) if np.any(np.isfinite(visibility_km)) else 0.0
    conf = p.c_max * size_term(h, difficulty, p, depth)
    # Each factor is exactly 1 in the common case (clear air, nothing occluded, still head);
    # skipping it then is an exact shortcut, not an approximation.
    frac_h = np.asarray(frac_h)
    if frac_h.size and frac_h.max() > p.close_start:
        conf = conf * (1.0 - p.close_drop * _clip((frac_h - p.close_start) * (1.0 / (1.0 - p.close_start)), 0.0, 1.0))
    x_off, y_off = np.asarray(x_off), np.asarray(y_off)
    conf = conf * _clip(1.0 - (4.0 * p.centre_weight) * (x_off * x_off + y_off * y_off), 0.0, 1.0)
    inside = _clip(np.asarray(inside, dtype=np.float64), 0.0, 1.0)
    conf = conf * (inside * inside if p.trunc_power == 2.0 else inside ** p.trunc_power)
    occluded = np.asarray(occluded, dtype=np.float64)
    if np.count_nonzero(occluded):
        conf = conf * _clip(1.0 - occluded, 0.0, 1.0) ** p.occlusion_power
    blur_px = np.asarray(blur_px)
    if np.count_nonzero(blur_px):
        b = blur_px / (p.blur_half * h)
        conf = conf / (1.0 + b * b)
    return _clip(conf, 0.0, 1.0)


def ar1_noise(previous, normal, dt, tau):
    """The next frame's standard-normal noise, AR(1) with correlation ``exp(-dt / tau)`` to
    ``previous`` (``dt`` s since the previous frame; scalar or broadcastable). Stationary: a
    standard-normal ``previous`` gives a standard-normal result, so the per-frame spread is
    ``noise_sigma`` whatever the frame rate. ``tau`` 0 gives independent frames."""
    if tau <= 0:
        return normal
    rho = np.exp(-np.asarray(dt, dtype=np.float64) / tau)
    return rho * previous + np.sqrt(1.0 - rho * rho) * normal


def noisy_confidence(expected, normal, p: ConfidenceParams = DEFAULT_PARAMS):
    """One frame's score: ``expected`` perturbed by standard-normal draws ``normal`` in logit space."""
    e = np.clip(np.asarray(expected, dtype=np.float64), 1e-9, 1 - 1e-9)
    z = np.log(e / (1.0 - e)) + p.noise_sigma * np.asarray(normal)
    return np.where(np.asarray(expected) > 0, 1.0 / (1.0 + np.exp(-z)), 0.0)
