"""Every ptz_interfaces message survives a trip through a second process, and rclpy and rosbags
agree on the meaning of its CDR bytes in both directions."""
import random

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message, serialize_message

import harness
import msgfill

NAMES = msgfill.message_names()


def test_every_message_file_is_covered():
    assert len(NAMES) >= 12
    for name in NAMES:
        msgfill.message_class(name)  # the generated Python class exists


@pytest.mark.parametrize('name', NAMES)
def test_round_trip_across_processes(name, ros, launch):
    cls = msgfill.message_class(name)
    sent = [msgfill.fill(cls(), random.Random(seed)) for seed in (1, 2, 3)]
    relay = launch.cmd(harness.python_tool('relay.py') + [name], name=f'relay_{name}')
    got = ros.collect(cls, '/relay/out',
                      QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    pub = ros.node.create_publisher(cls, '/relay/in', 10)
    ros.wait_for_subscribers(pub, timeout=15.0)
    # The relay latches /relay/out, so a late match on that side loses nothing.
    assert ros.spin_until(lambda: ros.node.count_publishers('/relay/out') >= 1, 15.0), relay.log()
    ros.spin_for(0.3)
    for msg in sent:
        pub.publish(msg)
    assert ros.spin_until(lambda: len(got) >= len(sent), 10.0), relay.log()
    assert got == sent
    assert msgfill.as_plain(got[0]) != msgfill.as_plain(cls())  # the filler really changed fields


@pytest.fixture(scope='module')
def typestore():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for name in NAMES:
        text = (msgfill.MSG_DIR / f'{name}.msg').read_text()
        types.update(get_types_from_msg(text, f'ptz_interfaces/msg/{name}'))
    store.register(types)
    return store


@pytest.mark.parametrize('name', NAMES)
def test_rosbags_reads_rclpy_bytes(name, typestore):
    cls = msgfill.message_class(name)
    msg = msgfill.fill(cls(), random.Random(11))
    decoded = typestore.deserialize_cdr(serialize_message(msg), f'ptz_interfaces/msg/{name}')
    assert msgfill.as_plain(decoded) == msgfill.as_plain(msg)


@pytest.mark.parametrize('name', NAMES)
def test_rclpy_reads_rosbags_bytes(name, typestore):
    cls = msgfill.message_class(name)
    msg = msgfill.fill(cls(), random.Random(12))
    as_rosbags = typestore.deserialize_cdr(serialize_message(msg), f'ptz_interfaces/msg/{name}')
    data = typestore.serialize_cdr(as_rosbags, f'ptz_interfaces/msg/{name}')
    assert deserialize_message(bytes(data), cls) == msg
