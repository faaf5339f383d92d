"""ptz_bag's ROS-free core: typestore, bag write -> read (byte-identical CDR of every message type
of ours and of standard ones), the recorded QoS metadata, ordering, closing, errors."""
from __future__ import annotations

import json
import random
import struct

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import QosDurability, QosReliability
from sensor_msgs.msg import Image, JointState

import msgfill
from harness import INSTALL
from ptz_bag.bag_io import BagError, BagReader, BagWriter, read_messages
from ptz_bag.qos import INFINITE_NS, make_qos, time_ns
from ptz_bag.typestore import (
    TypestoreError,
    UnknownTypeError,
    build_typestore,
    interface_msg_dir,
    type_hash,
)

OURS = {f'ptz_interfaces/msg/{n}': msgfill.message_class(n) for n in msgfill.message_names()}
STANDARD = {'sensor_msgs/msg/Image': Image, 'sensor_msgs/msg/JointState': JointState,
            'diagnostic_msgs/msg/DiagnosticArray': DiagnosticArray}
ALL_TYPES = {**OURS, **STANDARD}


@pytest.fixture(scope='module')
def store():
    return build_typestore()


def test_typestore_has_every_workspace_message_and_the_standard_ones(store):
    assert len(OURS) >= 12
    for msgtype in ALL_TYPES:
        assert msgtype in store.fielddefs, msgtype
    with pytest.raises(UnknownTypeError, match='no_such_msgs/msg/Thing'):
        type_hash(store, 'no_such_msgs/msg/Thing')


@pytest.mark.parametrize('msgtype', sorted(OURS))
def test_type_hash_equals_rosidl(store, msgtype):
    """The schema hash a bag records for our types is the one ROS itself computed."""
    name = msgtype.rsplit('/', 1)[1]
    described = json.loads((INSTALL / 'ptz_interfaces' / 'share' / 'ptz_interfaces' / 'msg' /
                            f'{name}.json').read_text())
    assert type_hash(store, msgtype) == described['type_hashes'][0]['hash_string']


def test_typestore_needs_the_installed_messages(monkeypatch, tmp_path):
    with pytest.raises(TypestoreError, match='AMENT_PREFIX_PATH'):
        interface_msg_dir('ptz_interfaces', prefixes=str(tmp_path))
    with pytest.raises(TypestoreError, match='no .msg files'):
        build_typestore({'ptz_interfaces': tmp_path})


@pytest.mark.parametrize('msgtype', sorted(ALL_TYPES))
def test_round_trip_is_byte_identical(store, tmp_path, msgtype):
    cls = ALL_TYPES[msgtype]
    sent = [msgfill.fill(cls(), random.Random(seed)) for seed in (1, 2, 3)]
    raw = [serialize_message(m) for m in sent]
    with BagWriter(tmp_path / 'bag', store) as bag:
        bag.add_topic('/t', msgtype, [make_qos()])
        for i, data in enumerate(raw):
            bag.write('/t', 1_000 + i, data)
    got = list(read_messages(tmp_path / 'bag', typestore=store))
    assert [(m.topic, m.msgtype, m.timestamp_ns) for m in got] == \
        [('/t', msgtype, 1_000 + i) for i in range(3)]
    assert [bytes(m.data) for m in got] == raw
    assert [deserialize_message(bytes(m.data), cls) for m in got] == \
        [deserialize_message(data, cls) for data in raw]
    decoded = list(read_messages(tmp_path / 'bag', deserialize=True, typestore=store))
    # rosbags decodes the bytes to what rclpy decodes them to.
    assert [msgfill.as_plain(m.data) for m in decoded] == \
        [_bytes_as_ints(msgfill.as_plain(deserialize_message(data, cls))) for data in raw]
    assert msgfill.as_plain(sent[0]) != msgfill.as_plain(cls())  # the filler changed fields


def _two_topic_bag(path, store, version=9):
    offers = [make_qos(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, depth=1),
              make_qos(QosReliability.BEST_EFFORT, QosDurability.VOLATILE, depth=5,
                       deadline_ns=1_500_000_000)]
    with BagWriter(path, store, version=version) as bag:
        bag.add_topic('/a', 'ptz_interfaces/msg/PtzState', offers)
        bag.add_topic('/b', 'diagnostic_msgs/msg/DiagnosticArray',
                      [make_qos(QosReliability.BEST_EFFORT)])
        bag.write('/a', 10, serialize_message(msgfill.message_class('PtzState')()))
        bag.write('/b', 20, serialize_message(DiagnosticArray()))
    return offers


def test_metadata_is_rosbag2_version_9_with_parseable_qos(store, tmp_path):
    offers = _two_topic_bag(tmp_path / 'bag', store)
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['message_count'] == 2
    assert all((tmp_path / 'bag' / f).is_file() for f in info['relative_file_paths'])
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    a = topics['/a']['topic_metadata']
    assert a['type'] == 'ptz_interfaces/msg/PtzState' and a['serialization_format'] == 'cdr'
    assert a['type_description_hash'] == type_hash(store, 'ptz_interfaces/msg/PtzState')
    # Version 9 writes the profiles as a YAML list with enum names (Jazzy's layout).
    assert [(q['reliability'], q['durability'], q['depth']) for q in a['offered_qos_profiles']] \
        == [('reliable', 'transient_local', 1), ('best_effort', 'volatile', 5)]
    assert a['offered_qos_profiles'][1]['deadline'] == {'sec': 1, 'nsec': 500_000_000}
    assert a['offered_qos_profiles'][0]['lifespan'] == {'sec': 9223372036, 'nsec': 854775807}
    with BagReader(tmp_path / 'bag', store) as reader:
        assert reader.topics['/a'].qos == offers
        assert reader.topics['/b'].qos[0].reliability == QosReliability.BEST_EFFORT
        assert time_ns(reader.topics['/a'].qos[0].lifespan) == INFINITE_NS


def test_mcap_file_carries_profile_schema_and_qos(store, tmp_path):
    """Foxglove reads the .mcap alone: ros2 profile, and per channel the schema and QoS."""
    offers = _two_topic_bag(tmp_path / 'bag', store)
    (mcap,) = (tmp_path / 'bag').glob('*.mcap')
    data = mcap.read_bytes()
    assert data[:8] == b'\x89MCAP0\r\n' and data[8] == 0x01  # magic, then the header record
    (length,) = struct.unpack_from('<I', data, 17)
    assert data[21:21 + length] == b'ros2'
    # Schema records say ros2msg, channel records cdr (length-prefixed strings, as MCAP writes
    # them; the summary section repeats both uncompressed).
    for text in (b'ptz_interfaces/msg/PtzState', b'ros2msg', b'cdr', b'offered_qos_profiles'):
        assert struct.pack('<I', len(text)) + text in data, text
    with BagReader(mcap, store) as reader:  # the file on its own, without metadata.yaml
        assert reader.topics['/a'].qos == offers
        conns = {c.topic: c for c in reader._reader.connections}
        assert '\nstd_msgs/Header header\nstring camera_id\n' in conns['/a'].msgdef.data
        assert 'MSG: geometry_msgs/Point' in conns['/a'].msgdef.data


def test_version_8_is_still_readable(store, tmp_path):
    offers = _two_topic_bag(tmp_path / 'bag', store, version=8)
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 8
    a = next(t for t in info['topics_with_message_count'] if t['topic_metadata']['name'] == '/a')
    assert isinstance(a['topic_metadata']['offered_qos_profiles'], str)  # v8: YAML in a string
    assert yaml.safe_load(a['topic_metadata']['offered_qos_profiles'])[0]['reliability'] == 1
    with BagReader(tmp_path / 'bag', store) as reader:
        assert reader.topics['/a'].qos == offers


def test_messages_come_in_timestamp_order_and_filtered(store, tmp_path):
    with BagWriter(tmp_path / 'bag', store) as bag:
        bag.add_topic('/a', 'std_msgs/msg/String', [])
        bag.add_topic('/b', 'std_msgs/msg/String', [])
        for topic, stamp, text in [('/a', 30, 'a30'), ('/b', 10, 'b10'), ('/a', 20, 'a20'),
                                   ('/b', 20, 'b20')]:
            bag.write(topic, stamp, serialize_message(_string(text)))
    got = [(m.topic, m.timestamp_ns, m.data.data)
           for m in read_messages(tmp_path / 'bag', deserialize=True, typestore=store)]
    assert got == [('/b', 10, 'b10'), ('/a', 20, 'a20'), ('/b', 20, 'b20'), ('/a', 30, 'a30')]
    only_a = [m.timestamp_ns for m in read_messages(tmp_path / 'bag', ['/a'], typestore=store)]
    assert only_a == [20, 30]
    with BagReader(tmp_path / 'bag', store) as reader:
        assert (reader.start_ns, reader.end_ns, reader.message_count) == (10, 30, 4)
        assert {n: t.count for n, t in reader.topics.items()} == {'/a': 2, '/b': 2}


def test_bag_is_closed_and_readable_after_an_exception(store, tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with BagWriter(tmp_path / 'bag', store) as bag:
            bag.add_topic('/a', 'std_msgs/msg/String', [])
            for i in range(3):
                bag.write('/a', i, serialize_message(_string(str(i))))
            raise KeyboardInterrupt
    assert [m.data.data for m in read_messages(tmp_path / 'bag', deserialize=True,
                                               typestore=store)] == ['0', '1', '2']


def test_empty_bag_is_readable(store, tmp_path):
    with BagWriter(tmp_path / 'bag', store) as bag:
        bag.add_topic('/a', 'std_msgs/msg/String', [])
    with BagReader(tmp_path / 'bag', store) as reader:
        assert reader.message_count == 0 and reader.start_ns == 0
        assert list(reader.messages()) == []


def test_writer_and_reader_errors(store, tmp_path):
    with pytest.raises(BagError, match='exists already'):
        BagWriter(tmp_path, store)
    with BagWriter(tmp_path / 'bag', store) as bag:
        with pytest.raises(UnknownTypeError, match='foo_msgs/msg/Bar of /x'):
            bag.add_topic('/x', 'foo_msgs/msg/Bar', [])
        bag.add_topic('/a', 'std_msgs/msg/String', [])
        bag.add_topic('/a', 'std_msgs/msg/String', [])  # the same declaration again is fine
        with pytest.raises(BagError, match='already recorded as std_msgs/msg/String'):
            bag.add_topic('/a', 'std_msgs/msg/Header', [])
        with pytest.raises(BagError, match='/nope was not added'):
            bag.write('/nope', 0, b'')
    with pytest.raises(BagError, match='no bag at'):
        BagReader(tmp_path / 'missing', store)
    (tmp_path / 'plain').mkdir()
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        BagReader(tmp_path / 'plain', store)
    (tmp_path / 'junk.mcap').write_bytes(b'not an mcap file at all')
    with pytest.raises(BagError, match='cannot read bag'):
        BagReader(tmp_path / 'junk.mcap', store)


def test_deserialize_uses_the_bags_own_definition_for_foreign_types(store, tmp_path):
    """A bag from another workspace decodes from the schema it carries."""
    from rosbags.typesys import get_types_from_msg
    foreign = build_typestore()
    foreign.register(get_types_from_msg('string name\nint32 value', 'other_msgs/msg/Thing'))
    msg = foreign.types['other_msgs/msg/Thing'](name='x', value=7)
    with BagWriter(tmp_path / 'bag', foreign) as bag:
        bag.add_topic('/thing', 'other_msgs/msg/Thing', [])
        bag.write('/thing', 5, foreign.serialize_cdr(msg, 'other_msgs/msg/Thing'))
    (got,) = read_messages(tmp_path / 'bag', deserialize=True, typestore=store)
    assert (got.data.name, got.data.value) == ('x', 7)
    assert 'other_msgs/msg/Thing' not in store.fielddefs  # the caller's store is untouched


def _bytes_as_ints(value):
    """rclpy returns a ``byte`` field as bytes of length 1, rosbags as an int."""
    if isinstance(value, dict):
        return {k: _bytes_as_ints(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_bytes_as_ints(v) for v in value]
    if isinstance(value, bytes) and len(value) == 1:
        return value[0]
    return value


def _string(text):
    from std_msgs.msg import String
    return String(data=text)
