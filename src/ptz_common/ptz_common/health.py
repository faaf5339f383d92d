"""One verdict for the whole graph from every node's /diagnostics, ROS-free.

Each node publishes ``diagnostic_msgs/DiagnosticArray`` about once a second, one status per thing
it watches (``gpa_node: planner``, ``cam0.lea_node: cam0``, a driver's head, the simulator).
``GraphHealth`` keeps the latest of each status by name and says:

- per status: its level, or STALE once it was not heard for ``stale_after`` s (5 s: five missed
  reports at 1 Hz; a node that died or lost the network);
- for the graph: the worst of them (OK < WARN < ERROR < STALE, the diagnostic_msgs order), STALE
  when nothing was heard at all, or when a status named in ``expect`` never came;
- one line naming every status that is not OK, worst first.

``health_node`` publishes it on /diagnostics_agg, ``graph_eval`` and the demo print it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = ('OK', 'WARN', 'ERROR', 'STALE')


def level_value(level) -> int:
    """A DiagnosticStatus level as an int: rclpy gives the ``byte`` field as bytes (b'\\x01')."""
    return int.from_bytes(level, 'little') if isinstance(level, (bytes, bytearray)) else int(level)


@dataclass(frozen=True)
class Entry:
    name: str
    level: int
    message: str
    heard: float          # clock time of the last report; -inf: never


@dataclass(frozen=True)
class Summary:
    level: int
    entries: tuple[Entry, ...]      # every status, its level STALE where it went quiet

    @property
    def level_name(self) -> str:
        return LEVEL_NAMES[self.level]

    def line(self, width: int = 400) -> str:
        """``LEVEL: n statuses; the ones not OK: name LEVEL (message); ...``"""
        bad = sorted((e for e in self.entries if e.level != OK), key=lambda e: (-e.level, e.name))
        head = f'{self.level_name}: {len(self.entries)} statuses'
        if not self.entries:
            return f'{head} (no /diagnostics heard)'
        if not bad:
            return f'{head}, all OK'
        text = head + '; ' + '; '.join(f'{e.name} {LEVEL_NAMES[e.level]}'
                                       + (f' ({e.message})' if e.message else '') for e in bad)
        return text if len(text) <= width else text[:width - 3] + '...'


@dataclass
class GraphHealth:
    stale_after: float = 5.0              # s without a report before a status is STALE
    expect: tuple[str, ...] = ()          # status names that must report (never heard: STALE)
    _latest: dict = field(default_factory=dict)

    def __post_init__(self):
        if not (math.isfinite(self.stale_after) and self.stale_after > 0):
            raise ValueError(f'stale_after must be a finite number > 0 s, got {self.stale_after}')

    def update(self, name: str, level: int, message: str, now: float) -> None:
        """One status of a DiagnosticArray; an unknown level counts as ERROR."""
        level = int(level) if 0 <= int(level) <= STALE else ERROR
        self._latest[name] = Entry(name, level, message, now)

    def summary(self, now: float) -> Summary:
        entries = []
        for name in sorted(set(self._latest) | set(self.expect)):
            e = self._latest.get(name)
            if e is None:
                entries.append(Entry(name, STALE, 'never heard', -math.inf))
            elif now - e.heard > self.stale_after:
                entries.append(Entry(name, STALE, f'not heard for {now - e.heard:.1f} s', e.heard))
            else:
                entries.append(e)
        level = max((e.level for e in entries), default=STALE)
        return Summary(level=level, entries=tuple(entries))
