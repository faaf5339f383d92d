"""ptz_bag's rules, ROS-free: QoS for record and play, the play plan (selection, remaps,
refusals), playback timing, and the command lines."""
from __future__ import annotations

import pytest
from rosbags.interfaces import QosDurability as D
from rosbags.interfaces import QosReliability as R

from ptz_bag.bag_io import TopicInfo
from ptz_bag.options import (
    UsageError,
    parse_remaps,
    play_parser,
    record_parser,
    split_ros_args,
)
from ptz_bag.playback import Pacer, plan_topics, sleep_until
from ptz_bag.qos import make_qos, offer_for_playback, request_for_offers
from ptz_bag.typestore import UnknownTypeError, build_typestore, type_hash

REL_LATCHED = make_qos(R.RELIABLE, D.TRANSIENT_LOCAL)
REL = make_qos(R.RELIABLE, D.VOLATILE)
BEST = make_qos(R.BEST_EFFORT, D.VOLATILE)


def test_record_subscribes_with_what_every_publisher_satisfies():
    assert request_for_offers([REL_LATCHED]) == (R.RELIABLE, D.TRANSIENT_LOCAL)
    assert request_for_offers([REL_LATCHED, REL]) == (R.RELIABLE, D.VOLATILE)
    assert request_for_offers([REL, BEST]) == (R.BEST_EFFORT, D.VOLATILE)
    assert request_for_offers([]) == (R.RELIABLE, D.VOLATILE)


def test_play_offers_what_was_recorded_or_what_serves_everyone():
    assert offer_for_playback([REL_LATCHED, REL_LATCHED]) == (R.RELIABLE, D.TRANSIENT_LOCAL)
    assert offer_for_playback([BEST]) == (R.BEST_EFFORT, D.VOLATILE)
    assert offer_for_playback([BEST, REL_LATCHED]) == (R.RELIABLE, D.VOLATILE)
    assert offer_for_playback([]) == (R.RELIABLE, D.VOLATILE)
    unknown = make_qos(R.UNKNOWN, D.UNKNOWN)
    assert offer_for_playback([unknown]) == (R.RELIABLE, D.VOLATILE)


@pytest.fixture(scope='module')
def store():
    return build_typestore()


def _topics(store):
    state = 'ptz_interfaces/msg/PtzState'
    return {
        '/cam0/ptz/state': TopicInfo('/cam0/ptz/state', state, 5, [REL_LATCHED],
                                     type_hash(store, state)),
        '/diagnostics': TopicInfo('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 3,
                                  [BEST, REL]),
    }


def test_plan_selects_remaps_and_sets_qos(store):
    plan = plan_topics(_topics(store), store, remaps={'/cam0/ptz/state': '/replay/state'})
    by = {t.source: t for t in plan}
    assert by['/cam0/ptz/state'].target == '/replay/state'
    assert (by['/cam0/ptz/state'].reliability, by['/cam0/ptz/state'].durability) == \
        (R.RELIABLE, D.TRANSIENT_LOCAL)
    assert by['/cam0/ptz/state'].qos_agreed and not by['/diagnostics'].qos_agreed
    assert by['/diagnostics'].target == '/diagnostics'
    (only,) = plan_topics(_topics(store), store, only=['/diagnostics'])
    assert only.source == '/diagnostics' and only.count == 3


@pytest.mark.parametrize('kwargs, message', [
    ({'only': ['/nope']}, 'topic /nope is not in the bag'),
    ({'remaps': {'/nope': '/x'}}, 'remap of /nope: not a played topic'),
    ({'only': ['/diagnostics'], 'remaps': {'/cam0/ptz/state': '/x'}}, 'not a played topic'),
    ({'remaps': {'/cam0/ptz/state': '/diagnostics'}}, 'would both be published on /diagnostics'),
])
def test_plan_refuses_bad_selections(store, kwargs, message):
    with pytest.raises(UsageError, match=message):
        plan_topics(_topics(store), store, **kwargs)


def test_plan_refuses_unknown_types_and_changed_definitions(store):
    topics = _topics(store)
    topics['/x'] = TopicInfo('/x', 'foo_msgs/msg/Bar', 1, [])
    with pytest.raises(UnknownTypeError, match='foo_msgs/msg/Bar of /x'):
        plan_topics(topics, store)
    assert len(plan_topics(topics, store, only=['/diagnostics'])) == 1  # leave it out: fine
    changed = {'/s': TopicInfo('/s', 'ptz_interfaces/msg/PtzState', 1, [], 'RIHS01_' + '0' * 64)}
    with pytest.raises(UsageError, match='is not the definition installed here'):
        plan_topics(changed, store)


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        self.now += seconds


def test_pacer_scales_bag_time_and_fast_ignores_it():
    clock = FakeClock()
    pacer = Pacer(rate=2.0, clock=clock)
    pacer.start(5_000_000_000)
    assert pacer.due(5_000_000_000) == 100.0
    assert pacer.due(7_000_000_000) == pytest.approx(101.0)   # 2 s of bag at rate 2
    clock.now = 100.4
    assert pacer.wait_s(7_000_000_000) == pytest.approx(0.6)
    clock.now = 102.0
    assert pacer.wait_s(7_000_000_000) == 0.0                  # overdue: publish at once
    clock.now = 100.5
    assert pacer.bag_time_ns() == 6_000_000_000               # 0.5 s of wall = 1 s of bag
    fast = Pacer(fast=True, clock=clock)
    fast.start(0)
    assert fast.wait_s(10**12) == 0.0
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError):
            Pacer(rate=bad)


def test_sleep_until_waits_in_slices_and_stops_on_shutdown():
    clock = FakeClock()
    assert sleep_until(101.0, lambda: True, slice_s=0.3, clock=clock, sleep=clock.sleep)
    assert clock.now == pytest.approx(101.0)
    calls = []

    def keep_going():
        calls.append(clock.now)
        return len(calls) < 3
    assert not sleep_until(200.0, keep_going, slice_s=0.05, clock=clock, sleep=clock.sleep)
    assert clock.now < 101.2   # a shutdown does not wait out a long gap
    ticks = []
    assert sleep_until(clock.now + 1.0, lambda: True, slice_s=0.25, clock=clock,
                       sleep=clock.sleep, tick=lambda: ticks.append(clock.now))
    assert len(ticks) == 4     # the /clock publisher runs once per slice


def test_parse_remaps():
    assert parse_remaps(['/a:=/b', '/c:=/d/e']) == {'/a': '/b', '/c': '/d/e'}
    assert parse_remaps([]) == {}
    for bad, message in [('/a', 'malformed'), ('/a:=', 'malformed'), (':=/b', 'malformed'),
                         ('a:=/b', 'not an absolute'), ('/a:=b', 'not an absolute'),
                         ('/a:=/b:=/c', 'malformed')]:
        with pytest.raises(UsageError, match=message):
            parse_remaps([bad])
    with pytest.raises(UsageError, match='remapped twice'):
        parse_remaps(['/a:=/b', '/a:=/c'])
    with pytest.raises(UsageError, match='onto one name'):
        parse_remaps(['/a:=/c', '/b:=/c'])


def test_split_ros_args_keeps_our_remaps_away_from_rcl():
    ours, ros = split_ros_args(['bag', '--remap', '/a:=/b', '--ros-args', '-r', '__node:=p',
                                '--', '--fast'])
    assert ours == ['bag', '--remap', '/a:=/b', '--fast']
    assert ros == ['--ros-args', '-r', '__node:=p']
    assert split_ros_args(['-o', 'x']) == (['-o', 'x'], [])


@pytest.mark.parametrize('parser', [record_parser, play_parser])
def test_every_option_has_help(parser):
    p = parser()
    for action in p._actions:
        assert action.help and len(action.help) > 10, action.dest
    text = p.format_help()
    for action in p._actions:
        for flag in action.option_strings:
            assert flag in text


def test_option_values_are_checked(capsys):
    assert play_parser().parse_args(['b', '--fast']).fast
    assert play_parser().parse_args(['b']).rate == 1.0
    assert play_parser().parse_args(['b']).delay == 0.0
    assert play_parser().parse_args(['b', '--delay', '1.5']).delay == 1.5
    for argv in (['b', '--rate', '0'], ['b', '--rate', 'x'], ['b', '--fast', '--rate', '2'],
                 ['b', '--qos-depth', '0'], ['b', '--delay', '-1'], ['b', '--delay', 'inf'],
                 ['b', '--delay', 'nan']):
        with pytest.raises(SystemExit) as exc:
            play_parser().parse_args(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and err.startswith('play: error: ')
    with pytest.raises(SystemExit):
        record_parser().parse_args(['--topics', '/a'])      # -o is required
    assert capsys.readouterr().err.startswith('record: error: ')
    opts = record_parser().parse_args(['-o', 'x', '--topics', '/a', '/b', '--duration', '2.5'])
    assert (opts.output, opts.topics, opts.duration, opts.record_all) == \
        ('x', ['/a', '/b'], 2.5, False)
