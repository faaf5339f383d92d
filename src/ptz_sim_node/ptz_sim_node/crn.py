"""Common random numbers: frame noise that is a function of (world seed, camera, target, frame).

Two methods compared on one scenario must face the same luck where they look alike: if both
look at target t from camera c at frame k, they must see the same detector noise, whatever
either did before (how often it advanced the world, which other pairs it looked at). A
sequential random stream cannot give that: its k-th draw depends on every draw before it. So
each standard-normal value here is computed from its own coordinates by a counter-based hash
(the SplitMix64 finaliser, applied twice to a mix of the coordinates), turned into normals by
Box-Muller. Vectorised over cameras and targets; numpy only.

The simulator's AR(1) frame noise (``confidence.ar1_noise``) is then a fixed linear recursion
over these draws along one pair's frames, so it too is a function of (seed, c, t, k) alone.
"""
from __future__ import annotations

import numpy as np

MASK64 = (1 << 64) - 1
# Odd 64-bit multipliers (from the golden ratio and SplitMix64), one per coordinate, so that
# neighbouring coordinates land far apart before the finaliser mixes them.
_MUL = np.array([0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB,
                 0xD6E8FEB86659FD93, 0xA0761D6478BD642F], dtype=np.uint64)


def seed_key(seed: int) -> int:
    """A world seed (any Python int >= 0) as the 64-bit key of its noise."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f'seed: must be an integer >= 0 (got {seed!r})')
    return int(seed) & MASK64


def _finalise(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def uniform(key: int, cameras, targets: int, frames, count: int) -> np.ndarray:
    """(len(cameras), targets, count) uniforms in (0, 1): value j of the pair (camera c,
    target t) at frame k, where ``frames[i]`` is the frame index of ``cameras[i]``."""
    cams = np.asarray(cameras, dtype=np.uint64).reshape(-1, 1, 1)
    ks = np.asarray(frames, dtype=np.uint64).reshape(-1, 1, 1)
    ts = np.arange(targets, dtype=np.uint64).reshape(1, -1, 1)
    js = np.arange(count, dtype=np.uint64).reshape(1, 1, -1)
    k0 = np.uint64((int(key) * int(_MUL[0])) & MASK64)   # Python ints: numpy scalars warn on wrap
    z = k0 ^ (cams * _MUL[1]) ^ (ts * _MUL[2]) ^ (ks * _MUL[3]) ^ (js * _MUL[4])
    z = _finalise(_finalise(z))
    # The top 53 bits, offset by half a step: strictly inside (0, 1), as Box-Muller needs.
    return ((z >> np.uint64(11)).astype(np.float64) + 0.5) * (1.0 / (1 << 53))


def standard_normal(key: int, cameras, targets: int, frames, count: int) -> np.ndarray:
    """(len(cameras), targets, count) standard-normal draws, each a function of (key, camera,
    target, frame, j) alone."""
    pairs = (count + 1) // 2
    u = uniform(key, cameras, targets, frames, 2 * pairs)
    r = np.sqrt(-2.0 * np.log(u[..., :pairs]))
    a = (2.0 * np.pi) * u[..., pairs:]
    out = np.concatenate([r * np.cos(a), r * np.sin(a)], axis=-1)
    return out[..., :count]
