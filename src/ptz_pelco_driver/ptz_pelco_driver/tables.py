"""Piecewise-linear calibration tables (speed index -> rate, raw zoom -> magnification, ...)."""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Table:
    """y = f(x) by linear interpolation between points, clamped to the end points outside.
    ``xs`` strictly increasing; ``ys`` strictly monotonic (either way) so that ``inverse``
    is defined. ``name`` appears in error messages."""
    xs: tuple[float, ...]
    ys: tuple[float, ...]
    name: str = 'table'

    def __post_init__(self):
        xs, ys = tuple(float(x) for x in self.xs), tuple(float(y) for y in self.ys)
        object.__setattr__(self, 'xs', xs)
        object.__setattr__(self, 'ys', ys)
        if len(xs) != len(ys) or len(xs) < 2:
            raise ValueError(f'{self.name}: needs two or more points and as many x as y values '
                             f'(got {len(xs)} x, {len(ys)} y)')
        if not all(math.isfinite(v) for v in xs + ys):
            raise ValueError(f'{self.name}: values must be finite')
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise ValueError(f'{self.name}: x values must be strictly increasing, got {list(xs)}')
        rising = all(b > a for a, b in zip(ys, ys[1:]))
        falling = all(b < a for a, b in zip(ys, ys[1:]))
        if not (rising or falling):
            raise ValueError(f'{self.name}: y values must be strictly monotonic, got {list(ys)}')

    @property
    def x_range(self) -> tuple[float, float]:
        return self.xs[0], self.xs[-1]

    @property
    def y_range(self) -> tuple[float, float]:
        return min(self.ys[0], self.ys[-1]), max(self.ys[0], self.ys[-1])

    def __call__(self, x: float) -> float:
        return _interp(x, self.xs, self.ys)

    def inverse(self, y: float) -> float:
        if self.ys[0] < self.ys[-1]:
            return _interp(y, self.ys, self.xs)
        return _interp(y, self.ys[::-1], self.xs[::-1])


def _interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, x)
    x0, x1, y0, y1 = xs[i - 1], xs[i], ys[i - 1], ys[i]
    return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
