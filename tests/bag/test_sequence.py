"""ptz_bag.sequence: gaps in a publisher's sequence numbers are messages published and not
recorded; those before the first recorded are counted apart; repeated numbers (several
publishers) claim no loss; the first and last latencies show a growing queue."""
from ptz_bag.sequence import LATENCY_SAMPLES, SequenceCheck


def test_gaps_between_the_first_and_last_recorded_are_missing():
    c = SequenceCheck()
    for seq in (5, 6, 7, 9, 10, 13):
        c.add(seq, 1_000_000_000, 1_002_000_000)
    s = c.summary()
    assert (s['recorded'], s['first_sequence'], s['last_sequence']) == (6, 5, 13)
    assert s['missing'] == 3 and s['before_first'] == 4 and not s['several_publishers']
    assert s['latency_ms_first'] == 2.0


def test_complete_and_several_publisher_topics():
    c = SequenceCheck()
    for seq in range(1, 101):
        c.add(seq, None, 0)
    assert c.missing == 0 and c.summary()['before_first'] == 0
    two = SequenceCheck()
    for seq in (1, 1, 2, 2, 4):
        two.add(seq, None, 0)
    assert two.several_publishers and two.missing == 0


def test_latency_at_the_start_and_at_the_end():
    c = SequenceCheck()
    for k in range(3 * LATENCY_SAMPLES):
        c.add(k + 1, 1, 1 + (1 + k // LATENCY_SAMPLES) * 1_000_000)   # 1, 2, then 3 ms
    s = c.summary()
    assert s['latency_ms_first'] == 1.0 and s['latency_ms_last'] == 3.0
