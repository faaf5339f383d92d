"""Which published messages a recorder never got, from the publisher's sequence numbers.

DDS numbers the samples of each writer 1, 2, 3, ... and rmw hands the number of each received
message to the subscriber (``publication_sequence_number`` in rclpy's message info). For a topic
with one publisher, the numbers between the first and the last recorded that are not in the bag
were published and lost on the way (a reader queue that overflowed, a best-effort drop); those
before the first were published before the recorder was listening and are counted apart.

Several publishers on one topic number their samples each from 1, so the numbers repeat; the
topic is then marked ``several_publishers`` and no loss is claimed. The end-to-end latency
(receive time - source time) of the first and last ``LATENCY_SAMPLES`` messages shows a queue that
grows (the last would be far slower than the first).
"""
from __future__ import annotations

import statistics

LATENCY_SAMPLES = 200


class SequenceCheck:
    def __init__(self):
        self.count = 0
        self.first: int | None = None
        self.last: int | None = None
        self.repeated = 0            # numbers seen twice (several publishers, or a restart)
        self._seen_max = 0
        self.first_latency: list[float] = []
        self.last_latency: list[float] = []

    def add(self, seq: int | None, source_ns: int | None, received_ns: int) -> None:
        self.count += 1
        if source_ns:
            ms = (received_ns - source_ns) / 1e6
            if len(self.first_latency) < LATENCY_SAMPLES:
                self.first_latency.append(ms)
            self.last_latency.append(ms)
            if len(self.last_latency) > LATENCY_SAMPLES:
                del self.last_latency[0]
        if not seq:
            return
        if self.first is None:
            self.first = seq
        if seq <= self._seen_max:
            self.repeated += 1
        self._seen_max = max(self._seen_max, seq)
        self.last = self._seen_max

    @property
    def several_publishers(self) -> bool:
        return self.repeated > 0

    @property
    def missing(self) -> int:
        """Published between the first and the last recorded, and not recorded."""
        if self.first is None or self.several_publishers:
            return 0
        return (self.last - self.first + 1) - self.count

    def summary(self) -> dict:
        med = lambda xs: round(statistics.median(xs), 2) if xs else None   # noqa: E731
        return {'recorded': self.count, 'first_sequence': self.first, 'last_sequence': self.last,
                'missing': self.missing, 'before_first': (self.first - 1) if self.first else None,
                'several_publishers': self.several_publishers,
                'latency_ms_first': med(self.first_latency), 'latency_ms_last': med(self.last_latency)}
