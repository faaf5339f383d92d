"""Pelco-D codec against hand-computed byte vectors; the decoder fed whole, split, byte by byte,
with garbage before, between and after frames, and with bad checksums."""
import itertools
import random

import pytest

from ptz_pelco_driver import pelco_d as pd


def h(text: str) -> bytes:
    return bytes.fromhex(text)


# (frame built by the codec, expected bytes worked out by hand from the Pelco-D table)
VECTORS = [
    (pd.stop(1), 'ff 01 00 00 00 00 01'),
    (pd.move(1, 0x20, 0), 'ff 01 00 02 20 00 23'),            # right at speed 0x20
    (pd.move(1, -63, 0), 'ff 01 00 04 3f 00 44'),             # left, full speed
    (pd.move(1, 0, 0x20), 'ff 01 00 08 00 20 29'),            # up
    (pd.move(2, 0, -5), 'ff 02 00 10 00 05 17'),              # down, address 2
    (pd.move(1, 0, 0, zoom=1), 'ff 01 00 20 00 00 21'),       # tele
    (pd.move(1, 0, 0, zoom=-1), 'ff 01 00 40 00 00 41'),      # wide
    (pd.move(1, 10, -10, zoom=1), 'ff 01 00 32 0a 0a 47'),    # right + down + tele
    (pd.move(1, 1, 0, turbo=True), 'ff 01 00 02 ff 00 02'),   # right turbo, checksum wraps
    (pd.move(255, -1, 1), 'ff ff 00 0c 01 01 0d'),            # address 255
    (pd.set_preset(1, 3), 'ff 01 00 03 00 03 07'),
    (pd.clear_preset(1, 3), 'ff 01 00 05 00 03 09'),
    (pd.goto_preset(1, 1), 'ff 01 00 07 00 01 09'),
    (pd.set_zoom_speed(1, 3), 'ff 01 00 25 00 03 29'),
    (pd.set_pan_position(1, 9000), 'ff 01 00 4b 23 28 97'),   # 90.00 deg
    (pd.set_tilt_position(1, 35000), 'ff 01 00 4d 88 b8 8e'), # -10.00 deg as 36000 - 1000
    (pd.set_zoom_position(1, 0xffff), 'ff 01 00 4f ff ff 4e'),
    (pd.query_pan(1), 'ff 01 00 51 00 00 52'),
    (pd.query_tilt(1), 'ff 01 00 53 00 00 54'),
    (pd.query_zoom(1), 'ff 01 00 55 00 00 56'),
    (pd.position_reply(1, 'pan', 9000), 'ff 01 00 59 23 28 a5'),
    (pd.general_reply(1), 'ff 01 00 01'),
]


@pytest.mark.parametrize('built,expected', VECTORS, ids=[v[1] for v in VECTORS])
def test_frames_match_hand_computed_bytes(built, expected):
    assert built == h(expected)


def test_checksum_is_sum_of_address_to_data2_mod_256():
    assert pd.checksum(h('01 00 04 3f 00')) == 0x44
    assert pd.checksum(h('ff ff ff ff ff')) == (5 * 0xff) % 256
    assert pd.frame(0x10, 0x20, 0x30, 0x40, 0x50)[-1] == (0x10 + 0x20 + 0x30 + 0x40 + 0x50) % 256


@pytest.mark.parametrize('call,needle', [
    (lambda: pd.frame(0, 0, 0, 0, 0), 'address must be an integer in 1..255'),
    (lambda: pd.frame(256, 0, 0, 0, 0), 'address must be an integer in 1..255'),
    (lambda: pd.move(1, 64, 0), 'pan_speed must be an integer in -63..63'),
    (lambda: pd.move(1, 0, -64), 'tilt_speed must be an integer in -63..63'),
    (lambda: pd.move(1, 0, 0, zoom=2), 'zoom must be an integer in -1..1'),
    (lambda: pd.move(1, 0, 0, turbo=True), 'turbo needs a nonzero pan_speed'),
    (lambda: pd.move(1, 1.5, 0), 'pan_speed must be an integer'),
    (lambda: pd.set_preset(1, 0), 'preset must be an integer in 1..255'),
    (lambda: pd.goto_preset(1, 256), 'preset must be an integer in 1..255'),
    (lambda: pd.set_pan_position(1, 36000), 'pan position (centideg) must be an integer in 0..35999'),
    (lambda: pd.set_tilt_position(1, -1), 'tilt position (centideg) must be an integer in 0..35999'),
    (lambda: pd.set_zoom_position(1, 65536), 'zoom position (raw) must be an integer in 0..65535'),
    (lambda: pd.set_zoom_speed(1, 4), 'zoom speed must be an integer in 0..3'),
    (lambda: pd.query(1, 'focus'), "query kind must be one of"),
])
def test_out_of_range_arguments_raise_with_the_allowed_range(call, needle):
    with pytest.raises(ValueError) as err:
        call()
    assert needle in str(err.value)


def test_centidegree_wrapping():
    assert pd.wrap_centideg(-1000) == 35000
    assert pd.wrap_centideg(17500) == 17500
    assert pd.signed_centideg(35000) == -1000
    assert pd.signed_centideg(18000) == 18000
    assert pd.signed_centideg(18001) == -17999


REPLY_STREAM = [
    (h('ff 01 00 59 23 28 a5'), ('pan', 1, 9000)),
    (h('ff 01 00 5b 88 b8 9c'), ('tilt', 1, 35000)),
    (h('ff 02 00 5d 80 00 df'), ('zoom', 2, 0x8000)),
    (h('ff 01 00 01'), ('ack', 1, None)),                      # general response
    (h('ff 03 00 07 00 01 0b'), ('command', 3, None)),         # echo of a command frame
    (h('ff 01 00 59 00 00 5a'), ('pan', 1, 0)),
]
STREAM = b''.join(raw for raw, _ in REPLY_STREAM)
EXPECTED = [want for _, want in REPLY_STREAM]


def summary(replies):
    return [(r.kind, r.address, r.value) for r in replies]


def feed_chunks(decoder, data, cuts):
    out = []
    prev = 0
    for cut in [*cuts, len(data)]:
        out += decoder.feed(data[prev:cut])
        prev = cut
    return out


def test_decoder_whole():
    dec = pd.Decoder()
    assert summary(dec.feed(STREAM)) == EXPECTED
    assert dec.bad_checksums == 0 and dec.skipped_bytes == 0 and dec.pending == 0


def test_decoder_byte_by_byte():
    dec = pd.Decoder()
    out = []
    for b in STREAM:
        out += dec.feed(bytes([b]))
    assert summary(out) == EXPECTED
    assert dec.bad_checksums == 0 and dec.skipped_bytes == 0


def test_decoder_every_two_way_split_and_random_splits():
    for cut in range(1, len(STREAM)):
        dec = pd.Decoder()
        assert summary(feed_chunks(dec, STREAM, [cut])) == EXPECTED, cut
    rng = random.Random(7)
    for _ in range(200):
        cuts = sorted(rng.sample(range(1, len(STREAM)), rng.randint(1, 12)))
        dec = pd.Decoder()
        assert summary(feed_chunks(dec, STREAM, cuts)) == EXPECTED, cuts


def test_garbage_before_between_and_after_is_skipped_and_counted():
    before, between, after = h('00 13 37 42'), h('aa 55'), h('01 02 03')
    a, b = REPLY_STREAM[0][0], REPLY_STREAM[2][0]
    data = before + a + between + b + after
    for chunking in ('whole', 'bytes'):
        dec = pd.Decoder()
        if chunking == 'whole':
            out = dec.feed(data)
        else:
            out = list(itertools.chain.from_iterable(dec.feed(bytes([x])) for x in data))
        assert summary(out) == [('pan', 1, 9000), ('zoom', 2, 0x8000)]
        assert dec.skipped_bytes == len(before) + len(between) + len(after)
        assert dec.bad_checksums == 0


def test_sync_bytes_inside_garbage_resynchronise():
    # A stray 0xff followed by a real frame: the 7 bytes from the stray sync fail their
    # checksum, the decoder drops that one byte and finds the frame right behind it.
    good = REPLY_STREAM[0][0]
    data = h('ff') + good + h('ff ff') + REPLY_STREAM[1][0]
    for cut in range(len(data) + 1):
        dec = pd.Decoder(general_replies=False)
        out = feed_chunks(dec, data, [cut] if 0 < cut < len(data) else [])
        assert summary(out) == [('pan', 1, 9000), ('tilt', 1, 35000)], cut
        assert dec.skipped_bytes == 3
        assert dec.bad_checksums == 3


def test_bad_checksums_are_dropped_and_counted():
    bad = bytearray(REPLY_STREAM[0][0])
    bad[6] ^= 0x01
    data = bytes(bad) + REPLY_STREAM[1][0] + bytes(bad) + REPLY_STREAM[2][0]
    dec = pd.Decoder(general_replies=False)
    assert summary(dec.feed(data)) == [('tilt', 1, 35000), ('zoom', 2, 0x8000)]
    assert dec.bad_checksums == 2
    assert dec.skipped_bytes == 14
    dec = pd.Decoder(general_replies=False)
    out = [r for x in data for r in dec.feed(bytes([x]))]
    assert summary(out) == [('tilt', 1, 35000), ('zoom', 2, 0x8000)]
    assert dec.bad_checksums == 2


def test_lone_general_reply_waits_for_more_bytes_or_flush():
    dec = pd.Decoder()
    assert dec.feed(h('ff 05 00 05')) == []        # could still be the start of a 7-byte frame
    assert dec.pending == 4
    assert summary(dec.flush()) == [('ack', 5, None)]
    assert dec.pending == 0
    # flush drops an incomplete 7-byte frame but finds an ack behind a stray sync byte
    dec = pd.Decoder()
    dec.feed(h('ff 05 ff 01 00 01'))
    assert summary(dec.flush()) == [('ack', 1, None)]
    assert dec.skipped_bytes == 2
    dec = pd.Decoder()
    dec.feed(h('ff 01 00 59 23'))
    assert dec.flush() == [] and dec.skipped_bytes == 5


def test_device_side_decoder_ignores_general_reply_shapes():
    # FF 02 00 02 ... is a "move right" frame whose first four bytes also pass the 4-byte check.
    data = pd.move(2, 0x20, 0)
    assert data[:4] == h('ff 02 00 02')
    for general in (True, False):
        dec = pd.Decoder(general_replies=general)
        out = [r for x in data for r in dec.feed(bytes([x]))]
        assert summary(out) == [('command', 2, None)]


def test_address_zero_is_not_a_frame():
    dec = pd.Decoder()
    assert dec.feed(h('ff 00 00 00 00 00 00') + REPLY_STREAM[0][0])[0].value == 9000
    assert dec.bad_checksums == 1


@pytest.mark.parametrize('raw,expected', [
    (pd.stop(1), pd.Command(1, 'stop')),
    (pd.move(1, -7, 9, zoom=1), pd.Command(1, 'move', pan_speed=-7, tilt_speed=9, zoom=1)),
    (pd.move(4, -1, 0, turbo=True), pd.Command(4, 'move', turbo=-1)),
    (pd.goto_preset(1, 17), pd.Command(1, 'goto_preset', value=17)),
    (pd.set_preset(1, 2), pd.Command(1, 'set_preset', value=2)),
    (pd.clear_preset(1, 2), pd.Command(1, 'clear_preset', value=2)),
    (pd.set_zoom_speed(1, 2), pd.Command(1, 'zoom_speed', value=2)),
    (pd.set_pan_position(1, 12345), pd.Command(1, 'set_pan', value=12345)),
    (pd.set_tilt_position(1, 35999), pd.Command(1, 'set_tilt', value=35999)),
    (pd.set_zoom_position(1, 777), pd.Command(1, 'set_zoom', value=777)),
    (pd.query_tilt(9), pd.Command(9, 'query_tilt')),
    (h('ff 01 00 06 01 00 08'), pd.Command(1, 'unsupported')),   # left + right together
    (h('ff 01 02 00 00 00 03'), pd.Command(1, 'unsupported')),   # iris open
])
def test_decode_command(raw, expected):
    assert pd.decode_command(raw) == expected


def test_decode_command_rejects_corrupt_frames():
    with pytest.raises(ValueError, match='not a valid Pelco-D frame'):
        pd.decode_command(h('ff 01 00 00 00 00 02'))
