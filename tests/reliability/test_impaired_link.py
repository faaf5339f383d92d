"""The impairment core of ``graph.impaired_link`` (the user-space netem of the link-fault test),
without devices: delay, loss, order, the exempt addresses and bad settings."""
from __future__ import annotations

import socket
import struct

import pytest

from graph.impaired_link import Link, ipv4_ends, main


def frame(src: str, dst: str, payload: bytes = b'x' * 20) -> bytes:
    eth = b'\x02' * 6 + b'\x04' * 6 + struct.pack('!H', 0x0800)
    ip = struct.pack('!BBHHHBBH4s4s', 0x45, 0, 20 + len(payload), 0, 0, 64, 17, 0,
                     socket.inet_aton(src), socket.inet_aton(dst))
    return eth + ip + payload


def test_ipv4_ends_reads_addresses_and_rejects_other_frames():
    assert ipv4_ends(frame('10.0.0.1', '10.0.0.2')) == (socket.inet_aton('10.0.0.1'), socket.inet_aton('10.0.0.2'))
    arp = b'\xff' * 6 + b'\x04' * 6 + struct.pack('!H', 0x0806) + b'\x00' * 28
    assert ipv4_ends(arp) is None
    assert ipv4_ends(frame('10.0.0.1', '10.0.0.2')[:20]) is None


def test_frames_arrive_after_the_delay_on_the_other_side_in_order():
    link = Link(0.2, 0.0)
    frames = [frame('10.0.0.1', '10.0.0.2', bytes([k]) * 30) for k in range(5)]
    for k, f in enumerate(frames):
        link.push(0, f, now=10.0 + k * 0.01)
    assert link.due(10.19) == []
    assert link.wait_s(10.19) == pytest.approx(0.01)
    assert link.due(10.2) == [(1, frames[0])]
    assert link.due(11.0) == [(1, f) for f in frames[1:]]
    assert link.wait_s(11.0) is None
    link.push(1, frames[0], now=20.0)
    assert link.due(20.2) == [(0, frames[0])]


def test_about_the_loss_fraction_is_dropped_each_way_and_the_rest_is_counted():
    link = Link(0.0, 0.1, seed=3)
    for k in range(10_000):
        link.push(k % 2, frame('10.0.0.1', '10.0.0.2'), now=0.0)
    delivered = link.due(0.0)
    for side in (0, 1):
        c = link.counts[side]
        assert c['read'] == 5000 and c['dropped'] + c['delayed'] == 5000
        assert 400 <= c['dropped'] <= 600, c
    assert len(delivered) == sum(link.counts[s]['delayed'] for s in (0, 1))


def test_exempt_addresses_pass_at_once_and_are_never_dropped():
    link = Link(0.2, 1.0, exempt=['10.0.0.9'])
    link.push(0, frame('10.0.0.1', '10.0.0.9'), now=1.0)
    link.push(1, frame('10.0.0.9', '10.0.0.1'), now=1.0)
    link.push(0, frame('10.0.0.1', '10.0.0.2'), now=1.0)     # loss 1: dropped
    assert [side for side, _ in link.due(1.0)] == [1, 0]
    assert link.counts[0] == {'read': 2, 'dropped': 1, 'delayed': 0, 'exempt': 1, 'cut': 0}


def test_a_link_taken_down_drops_everything_but_the_exempt_until_it_is_back():
    link = Link(0.0, 0.0, exempt=['10.0.0.9'])
    link.down = True
    link.push(0, frame('10.0.0.1', '10.0.0.2'), now=0.0)
    link.push(1, frame('10.0.0.9', '10.0.0.1'), now=0.0)
    assert [side for side, _ in link.due(0.0)] == [0]
    assert link.counts[0]['cut'] == 1 and link.counts[1]['exempt'] == 1
    link.down = False
    link.push(0, frame('10.0.0.1', '10.0.0.2'), now=1.0)
    assert [side for side, _ in link.due(1.0)] == [1]


@pytest.mark.parametrize('args, text', [
    (['--delay', '-1'], 'delay must be >= 0 s'),
    (['--loss', '1.5'], 'loss in [0, 1]'),
    (['--exempt', '10.0.0.300'], '10.0.0.300'),
])
def test_bad_settings_are_one_line_and_status_2(args, text, capsys):
    assert main(['--inner', 'a', '--outer', 'b', *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith('impaired_link: ') and text in err and 'Traceback' not in err
