"""record and play through DDS: a live publisher recorded, the bag played into a fresh
subscriber byte for byte, timing (--rate, --fast, --loop), remaps, clean stops, refusals.

The test publishes pre-serialised bytes: rclpy's serialiser leaves CDR padding bytes
uninitialised, so serialising the same message twice need not give the same bytes. On the wire
Fast DDS pads each payload to a multiple of 4 bytes and subscribers receive it padded, so the
bag must hold ``wire(sent)``, and a subscriber of the played bag must receive exactly the
recorded bytes. (A subscription in the publishing process itself gets the unpadded bytes, as
DDS delivers inside one participant without the wire; it cannot serve as the reference.)
"""
from __future__ import annotations

import random
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ptz_interfaces.msg import PtzState
from ptz_interfaces.srv import ResetSim
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from rosbags.interfaces import QosDurability, QosReliability
from sensor_msgs.msg import Image
from std_msgs.msg import String

import msgfill
from ptz_bag.bag_io import BagReader, BagWriter, read_messages
from ptz_bag.qos import make_qos
from ptz_bag.typestore import build_typestore, type_hash

RELIABLE_LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
DEEP = dict(depth=200)   # the test's subscribers never drop what arrives

pytestmark = pytest.mark.slow


def _image(rng):
    img = Image(height=4, width=6, encoding='rgb8', step=18)
    img.header.frame_id = f'cam0_optical_frame_{rng.randint(0, 999)}'
    img.data = bytes(rng.randrange(256) for _ in range(72))
    return img


def wire(data: bytes) -> bytes:
    """``data`` as subscribers receive it: padded with zeros to a multiple of 4 bytes."""
    return data + b'\0' * (-len(data) % 4)


def _collect(ros, cls, topic, qos):
    """Raw bytes arriving on ``topic`` with their arrival time (monotonic)."""
    got: list[tuple[float, bytes]] = []
    ros.node.create_subscription(cls, topic, lambda data: got.append((time.monotonic(), data)),
                                 qos, raw=True)
    return got


def _wait_exit(ros, proc, timeout):
    assert ros.spin_until(lambda: not proc.alive(), timeout), proc.log()
    ros.spin_for(0.2)   # whatever is still in flight to our subscriptions
    return proc.popen.returncode


def test_record_live_publishers_then_play_byte_for_byte(ros, launch, tmp_path):
    bag = tmp_path / 'live'
    state_pub = ros.node.create_publisher(PtzState, '/cam0/ptz/state', RELIABLE_LATCHED)
    diag_pub = ros.node.create_publisher(DiagnosticArray, '/diagnostics', BEST_EFFORT)
    image_pub = ros.node.create_publisher(Image, '/cam0/image_raw', RELIABLE)
    pubs = {'/cam0/ptz/state': state_pub, '/diagnostics': diag_pub, '/cam0/image_raw': image_pub}
    # --no-diagnostics: the bag must hold exactly this test's messages, byte for byte.
    rec = launch('ptz_bag', 'record', name='record',
                 args=['-o', str(bag), '--no-diagnostics', '--topics', *pubs])
    for topic, pub in pubs.items():
        assert rec.wait_for_log(f'recording {topic} ', timeout=20.0), rec.log()
        ros.wait_for_subscribers(pub, timeout=15.0)
    ros.spin_for(0.3)

    rng = random.Random(3)
    sent = {topic: [] for topic in pubs}
    states = []
    before_ns = time.time_ns()
    for i in range(30):   # ~1.5 s of traffic, interleaved
        for topic, msg in (('/cam0/ptz/state', msgfill.fill(PtzState(), rng)),
                           ('/diagnostics', msgfill.fill(DiagnosticArray(), rng)),
                           ('/cam0/image_raw', _image(rng))):
            data = serialize_message(msg)
            pubs[topic].publish(data)
            sent[topic].append(data)
            if topic == '/cam0/ptz/state':
                states.append(msg)
        ros.spin_for(0.05)
    ros.spin_for(0.5)
    after_ns = time.time_ns()
    assert rec.stop() == 0, rec.log()    # SIGINT, as a Ctrl-C
    assert 'record: wrote 90 messages on 3 topics' in rec.log(), rec.log()

    store = build_typestore()
    with BagReader(bag, store) as reader:
        topics = reader.topics
        msgs = list(reader.messages())
    for topic in pubs:
        recorded = [bytes(m.data) for m in msgs if m.topic == topic]
        assert recorded == [wire(d) for d in sent[topic]], topic
    # The padded bytes decode as published.
    decoded = [m.data for m in read_messages(bag, ['/cam0/ptz/state'], deserialize=True)]
    assert [(d.camera_id, d.pan, d.zoom) for d in decoded] == \
        [(m.camera_id, m.pan, m.zoom) for m in states]
    stamps = [m.timestamp_ns for m in msgs]
    assert stamps == sorted(stamps) and before_ns <= stamps[0] and stamps[-1] <= after_ns
    assert topics['/cam0/ptz/state'].msgtype == 'ptz_interfaces/msg/PtzState'
    assert topics['/cam0/ptz/state'].type_hash == type_hash(store, 'ptz_interfaces/msg/PtzState')
    # One offered profile per publisher, with the publishers' own reliability and durability.
    assert [(q.reliability, q.durability) for q in topics['/cam0/ptz/state'].qos] == \
        [(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL)]
    assert [q.reliability for q in topics['/diagnostics'].qos] == [QosReliability.BEST_EFFORT]
    assert [q.durability for q in topics['/cam0/image_raw'].qos] == [QosDurability.VOLATILE]
    recorded_span = (stamps[-1] - stamps[0]) * 1e-9
    assert recorded_span > 1.2

    # Play into fresh subscribers, two topics remapped, as fast as possible.
    got = {
        '/cam0/ptz/state': _collect(ros, PtzState, '/replay/state',
                                    QoSProfile(reliability=ReliabilityPolicy.RELIABLE, **DEEP)),
        '/diagnostics': _collect(ros, DiagnosticArray, '/diagnostics',
                                 QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, **DEEP)),
        '/cam0/image_raw': _collect(ros, Image, '/replay/image',
                                    QoSProfile(reliability=ReliabilityPolicy.RELIABLE, **DEEP)),
    }
    leaked = _collect(ros, PtzState, '/cam0/ptz/state',   # volatile: no history of ours
                      QoSProfile(reliability=ReliabilityPolicy.RELIABLE, **DEEP))
    play = launch('ptz_bag', 'play', name='play_fast', args=[
        str(bag), '--fast', '--wait-subscribers',
        '--remap', '/cam0/ptz/state:=/replay/state', '/cam0/image_raw:=/replay/image'])
    assert _wait_exit(ros, play, 30.0) == 0, play.log()
    assert 'published 90 messages' in play.log(), play.log()
    for topic in pubs:
        assert [data for _, data in got[topic]] == [wire(d) for d in sent[topic]], topic
    arrivals = sorted(t for items in got.values() for t, _ in items)
    assert arrivals[-1] - arrivals[0] < recorded_span / 3, 'played --fast no faster than recorded'
    assert leaked == [], 'a remapped topic was also published under its recorded name'


def _synthetic_bag(path, count=21, step_ns=100_000_000):
    """``count`` String messages on /chatter, ``step_ns`` apart (2 s for the defaults)."""
    sent = [serialize_message(String(data=f'msg {i}')) for i in range(count)]
    with BagWriter(path) as bag:
        bag.add_topic('/chatter', 'std_msgs/msg/String', [make_qos()])
        for i, data in enumerate(sent):
            bag.write('/chatter', 1_700_000_000_000_000_000 + i * step_ns, data)
    return sent


def test_play_keeps_timing_scaled_by_rate_and_loops(ros, launch, tmp_path):
    bag = tmp_path / 'synthetic'
    sent = _synthetic_bag(bag)   # 2.0 s of bag time
    reliable = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, **DEEP)

    got = _collect(ros, String, '/rate', reliable)
    play = launch('ptz_bag', 'play', name='play_rate',
                  args=[str(bag), '--rate', '2', '--wait-subscribers',
                        '--remap', '/chatter:=/rate'])
    assert _wait_exit(ros, play, 30.0) == 0, play.log()
    assert [d for _, d in got] == [wire(d) for d in sent]
    span = got[-1][0] - got[0][0]
    assert 0.85 < span < 1.6, f'2 s of bag at rate 2 took {span:.3f} s'
    gaps = [b[0] - a[0] for a, b in zip(got, got[1:])]
    assert sorted(gaps)[len(gaps) // 2] == pytest.approx(0.05, abs=0.03)  # median 100 ms / 2

    looped = _collect(ros, String, '/looped', reliable)
    loop = launch('ptz_bag', 'play', name='play_loop',
                  args=[str(bag), '--fast', '--loop', '--wait-subscribers',
                        '--remap', '/chatter:=/looped'])
    assert ros.spin_until(lambda: len(looped) >= 3 * len(sent), 30.0), loop.log()
    assert loop.alive()
    assert loop.stop() == 0, loop.log()
    assert [d for _, d in looped[:3 * len(sent)]] == [wire(d) for d in sent] * 3


def test_play_publishes_the_bag_time_on_clock(ros, launch, tmp_path):
    """--clock drives sim-time nodes: /clock follows the bag time between messages too."""
    bag = tmp_path / 'synthetic'
    _synthetic_bag(bag)   # 2.0 s of bag time, 100 ms apart
    with BagReader(bag) as reader:
        first, last = reader.start_ns, reader.end_ns
    clocks = _collect(ros, Clock, '/clock',
                      QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, **DEEP))
    got = _collect(ros, String, '/chatter',
                   QoSProfile(reliability=ReliabilityPolicy.RELIABLE, **DEEP))
    play = launch('ptz_bag', 'play', name='play_clock',
                  args=[str(bag), '--rate', '4', '--clock', '80', '--wait-subscribers'])
    assert _wait_exit(ros, play, 30.0) == 0, play.log()
    assert len(got) == 21
    times = [_ns(deserialize_message(data, Clock).clock) for _, data in clocks]
    assert times == sorted(times) and first <= times[0] and times[-1] == last
    between = [t for t in times if (t - first) % 100_000_000]
    assert len(between) >= 10, times   # 0.5 s at 80 Hz: ticks between the messages


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_record_stops_cleanly_on_sigterm_and_after_duration(ros, launch, tmp_path):
    pub = ros.node.create_publisher(String, '/chatter', RELIABLE)
    by_signal = launch('ptz_bag', 'record', name='rec_term',
                       args=['-o', str(tmp_path / 'term'), '--topics', '/chatter'])
    timed = launch('ptz_bag', 'record', name='rec_timed',
                   args=['-o', str(tmp_path / 'timed'), '--all', '--duration', '6'])
    for proc in (by_signal, timed):
        assert proc.wait_for_log('recording /chatter ', timeout=20.0), proc.log()
    ros.wait_for_subscribers(pub, count=2, timeout=15.0)
    sent = []
    for i in range(20):
        data = serialize_message(String(data=f'n{i}'))
        pub.publish(data)
        sent.append(data)
        ros.spin_for(0.02)
    ros.spin_for(0.5)
    by_signal.send_signal(15)   # SIGTERM, as a service manager stops it
    assert _wait_exit(ros, by_signal, 15.0) == 0, by_signal.log()
    assert _wait_exit(ros, timed, 20.0) == 0, timed.log()   # --duration ended it by itself
    for bag in ('term', 'timed'):
        with BagReader(tmp_path / bag) as reader:
            assert [bytes(m.data) for m in reader.messages(['/chatter'])] == \
                [wire(d) for d in sent], bag


def test_record_refuses_a_type_the_typestore_does_not_know(ros, launch, tmp_path):
    """An explicit topic of an unknown type stops record (exit 2, one line, no bag left);
    --all skips it with a warning and records the rest."""
    ros.node.create_publisher(ResetSim.Request, '/weird', RELIABLE)   # a service request type
    ok_pub = ros.node.create_publisher(String, '/ok', RELIABLE)
    explicit = launch('ptz_bag', 'record', name='rec_explicit',
                      args=['-o', str(tmp_path / 'explicit'), '--topics', '/ok', '/weird'])
    everything = launch('ptz_bag', 'record', name='rec_all',
                        args=['-o', str(tmp_path / 'all'), '--all', '--duration', '6'])
    assert _wait_exit(ros, explicit, 20.0) == 2, explicit.log()
    lines = [ln for ln in explicit.log().splitlines() if 'error' in ln.lower()]
    assert lines == ['record: error: /weird: message type ptz_interfaces/srv/ResetSim_Request is '
                     'not known to the typestore (ROS 2 Jazzy standard types and '
                     'ptz_interfaces)'], explicit.log()
    assert 'Traceback' not in explicit.log()
    assert not (tmp_path / 'explicit').exists()
    assert everything.wait_for_log('recording /ok ', timeout=20.0), everything.log()
    ros.wait_for_subscribers(ok_pub, timeout=15.0)
    ok_pub.publish(serialize_message(String(data='fine')))
    assert _wait_exit(ros, everything, 20.0) == 0, everything.log()
    assert 'skipping /weird: message type ptz_interfaces/srv/ResetSim_Request' in everything.log()
    with BagReader(tmp_path / 'all') as reader:
        assert '/weird' not in reader.topics
        assert [bytes(m.data) for m in reader.messages(['/ok'])] == \
            [wire(serialize_message(String(data='fine')))]
