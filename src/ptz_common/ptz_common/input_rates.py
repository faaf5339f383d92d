"""How often each input of a node arrives, and which went silent, for its /diagnostics; ROS-free.

A node calls ``heard(name, now)`` in each subscription callback (``now``: any monotonic clock);
``values(now)`` gives the diagnostic key-value pairs: ``rate_<name>`` in Hz over the last
``window`` s, and ``stale_inputs``, the inputs ``expected`` (or heard once) that have been silent
for more than ``stale_after`` s ("none" when every one is live).
"""
from __future__ import annotations

import collections
import math


class InputRates:
    def __init__(self, expected=(), window: float = 5.0, stale_after: float = 3.0):
        if not (math.isfinite(window) and window > 0 and math.isfinite(stale_after) and stale_after > 0):
            raise ValueError(f'window and stale_after must be finite numbers > 0 s, got {window}, {stale_after}')
        self.window, self.stale_after = window, stale_after
        self._times: dict[str, collections.deque] = {n: collections.deque() for n in expected}
        self._last: dict[str, float] = {n: -math.inf for n in expected}
        self.started: float | None = None

    def heard(self, name: str, now: float) -> None:
        q = self._times.setdefault(name, collections.deque())
        q.append(now)
        self._last[name] = now
        self._trim(q, now)

    def _trim(self, q: collections.deque, now: float) -> None:
        while q and q[0] < now - self.window:
            q.popleft()

    def rate(self, name: str, now: float) -> float:
        q = self._times.get(name)
        if not q:
            return 0.0
        self._trim(q, now)
        return len(q) / self.window

    def silent(self, now: float) -> list[str]:
        if self.started is None:
            self.started = now
        # Expected inputs get stale_after from the first call before they count as silent.
        return sorted(n for n, t in self._last.items()
                      if now - max(t, self.started) > self.stale_after)

    def values(self, now: float) -> list[tuple[str, str]]:
        silent = self.silent(now)
        return [*((f'rate_{n}', f'{self.rate(n, now):.1f}') for n in sorted(self._times)),
                ('stale_inputs', ' '.join(silent) or 'none')]
