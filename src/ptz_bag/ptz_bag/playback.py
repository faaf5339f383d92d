"""Playback, ROS-free: which topics go where with which QoS, and when each message is due.

Timing is anchored once per pass (bag start -> wall start) rather than message to message, so
sleep overshoot and publish time do not accumulate over a long bag: a message late by some
milliseconds does not delay the ones after it.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rosbags.interfaces import QosDurability, QosReliability
from rosbags.typesys.store import Typestore

from .bag_io import TopicInfo
from .options import UsageError
from .qos import agree, offer_for_playback
from .typestore import require_known


class Pacer:
    """Maps bag timestamps (ns) to monotonic wall-clock deadlines.

    ``rate`` scales time (2.0 plays twice as fast); ``fast`` ignores timestamps entirely.
    """

    def __init__(self, rate: float = 1.0, fast: bool = False,
                 clock: Callable[[], float] = time.monotonic):
        if not fast and not rate > 0.0:
            raise ValueError(f'rate must be > 0, got {rate}')
        self.rate = float(rate)
        self.fast = fast
        self._clock = clock
        self._bag_start: int | None = None
        self._wall_start = 0.0

    def start(self, first_timestamp_ns: int) -> None:
        """Begin a pass: the message at ``first_timestamp_ns`` is due now."""
        self._bag_start = int(first_timestamp_ns)
        self._wall_start = self._clock()

    def due(self, timestamp_ns: int) -> float:
        """Monotonic time at which the message stamped ``timestamp_ns`` is due."""
        if self._bag_start is None:
            raise RuntimeError('Pacer.start() first')
        if self.fast:
            return self._wall_start
        return self._wall_start + (int(timestamp_ns) - self._bag_start) * 1e-9 / self.rate

    def bag_time_ns(self, wall: float | None = None) -> int:
        """The bag time that wall-clock ``wall`` (default: now) stands for, for /clock."""
        if self._bag_start is None:
            raise RuntimeError('Pacer.start() first')
        if self.fast:
            return self._bag_start
        elapsed = (self._clock() if wall is None else wall) - self._wall_start
        return self._bag_start + int(round(elapsed * self.rate * 1e9))

    def wait_s(self, timestamp_ns: int) -> float:
        """Seconds still to wait before publishing it (0 when due or overdue)."""
        return max(0.0, self.due(timestamp_ns) - self._clock())


def sleep_until(deadline: float, keep_going: Callable[[], bool], slice_s: float = 0.05,
                clock: Callable[[], float] = time.monotonic,
                sleep: Callable[[float], None] = time.sleep,
                tick: Callable[[], None] | None = None) -> bool:
    """Sleep until ``deadline`` in slices of ``slice_s``, calling ``tick()`` after each (the
    /clock publisher); False as soon as ``keep_going()`` turns False (a shutdown must not wait
    out a long gap in the bag)."""
    while True:
        if not keep_going():
            return False
        left = deadline - clock()
        if left <= 0:
            return True
        sleep(min(slice_s, left))
        if tick is not None:
            tick()


@dataclass(frozen=True)
class PlayTopic:
    """One bag topic as it will be played: where, with which type and QoS."""
    source: str          # topic name in the bag
    target: str          # topic name published on (after --remap)
    msgtype: str
    reliability: QosReliability
    durability: QosDurability
    count: int
    qos_agreed: bool     # False: the recorded publishers offered different QoS


def plan_topics(bag_topics: dict[str, TopicInfo], store: Typestore,
                only: Sequence[str] | None = None,
                remaps: dict[str, str] | None = None) -> list[PlayTopic]:
    """What to publish for ``bag_topics``; UsageError / UnknownTypeError on bad input.

    Refused: a --topics or --remap name the bag does not have (a typo would otherwise play
    nothing silently), two topics remapped onto one name, a type the typestore does not know,
    and a type whose recorded hash differs from the installed definition (subscribers would
    misread its bytes).
    """
    remaps = dict(remaps or {})
    names = list(bag_topics) if only is None else list(dict.fromkeys(only))
    listing = ', '.join(sorted(bag_topics)) or 'no topics'
    for name in names:
        if name not in bag_topics:
            raise UsageError(f'topic {name} is not in the bag (it has {listing})')
    for src in remaps:
        if src not in names:
            raise UsageError(f'remap of {src}: not a played topic of the bag (it has {listing})')
    plan = []
    for name in names:
        info = bag_topics[name]
        require_known(store, info.msgtype, f' of {name} (leave it out with --topics)')
        ours = store.hash_rihs01(info.msgtype)
        if info.type_hash.startswith('RIHS01_') and info.type_hash != ours:
            raise UsageError(f'{name}: the bag\'s {info.msgtype} ({info.type_hash[:19]}...) is not '
                             f'the definition installed here ({ours[:19]}...)')
        reliability, durability = offer_for_playback(info.qos)
        plan.append(PlayTopic(name, remaps.get(name, name), info.msgtype, reliability,
                              durability, info.count, agree(info.qos)))
    targets: dict[str, str] = {}
    for topic in plan:
        if topic.target in targets:
            raise UsageError(f'{targets[topic.target]} and {topic.source} would both be '
                             f'published on {topic.target}')
        targets[topic.target] = topic.source
    return plan
