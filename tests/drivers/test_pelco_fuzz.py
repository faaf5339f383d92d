"""Serial garbage at volume (issue 23): 10^5 random chunks into the Pelco-D decoder (host and
device side) and through the emulated bus. Nothing raises, every byte is accounted for (in a
frame, counted skipped, or pending), only checksum-valid frames come out, the real frames hidden
in the noise are all found, and no head is driven past its limits. Each test prints its figures."""
import random

import numpy as np
from ptz_pelco_driver import pelco_d as pd
from ptz_pelco_driver.pelco_emulator import EmulatorConfig, HeadConfig, PelcoEmulator

CHUNKS = 100_000
MAX_CHUNK = 24


def _valid(raw: bytes) -> bool:
    if len(raw) == pd.FRAME_LEN:
        return raw[0] == pd.SYNC and raw[1] != 0 and pd.checksum(raw[1:6]) == raw[6]
    return (len(raw) == pd.GENERAL_REPLY_LEN and raw[0] == pd.SYNC and raw[1] != 0
            and (raw[1] + raw[2]) & 0xFF == raw[3])


def _frames(rng: random.Random) -> list[bytes]:
    return [pd.stop(1), pd.move(rng.randint(1, 255), rng.randint(-63, 63), rng.randint(-63, 63)),
            pd.set_pan_position(1, rng.randrange(36000)), pd.query_zoom(2),
            pd.position_reply(1, 'tilt', rng.randrange(36000)), pd.goto_preset(1, rng.randint(1, 9))]


def _stream(seed: int, sync_in_noise: bool = True):
    """CHUNKS random chunks of garbage (any byte, or any but the sync byte), a real 7-byte
    frame after about one chunk in ten; yields (chunk, frames planted in it)."""
    rng = random.Random(seed)
    gen = np.random.default_rng(seed)
    lengths = gen.integers(0, MAX_CHUNK + 1, CHUNKS)
    noise = gen.integers(0, 256 if sync_in_noise else pd.SYNC, int(lengths.sum()), dtype=np.uint8).tobytes()
    at = 0
    for n in lengths.tolist():
        data, at = noise[at:at + n], at + n
        planted = []
        if rng.random() < 0.1:
            f = rng.choice(_frames(rng))
            cut = rng.randint(0, len(data))
            data = data[:cut] + f + data[cut:]
            planted.append(f)
        yield data, planted


def test_random_chunks_never_break_the_decoder_and_every_byte_is_accounted_for():
    for general in (True, False):
        dec = pd.Decoder(general_replies=general)
        fed = out_bytes = replies = 0
        for data, _ in _stream(11 + general):
            fed += len(data)
            for r in dec.feed(data):
                assert _valid(r.raw), r.raw.hex(' ')
                out_bytes += len(r.raw)
                replies += 1
            assert out_bytes + dec.skipped_bytes + dec.pending == fed
            assert dec.pending < pd.FRAME_LEN
        for r in dec.flush():
            assert _valid(r.raw)
            out_bytes += len(r.raw)
            replies += 1
        assert dec.pending == 0 and out_bytes + dec.skipped_bytes == fed
        assert replies == dec.frames and dec.bad_checksums <= dec.skipped_bytes
        print(f'\ndecoder (general_replies={general}): {CHUNKS} chunks, {fed} bytes, '
              f'{replies} frames out, {dec.skipped_bytes} bytes skipped, '
              f'{dec.bad_checksums} bad checksums counted, 0 exceptions')


def test_every_frame_hidden_in_noise_without_sync_bytes_is_found_in_order():
    # Without a stray sync byte nothing can pose as a frame: exactly the planted frames come
    # out, whatever the chunking.
    dec = pd.Decoder(general_replies=False)
    planted, found, fed = [], [], 0
    for data, frames in _stream(5, sync_in_noise=False):
        planted += frames
        fed += len(data)
        found += [r.raw for r in dec.feed(data)]
    assert found == planted and dec.bad_checksums == 0
    assert dec.skipped_bytes + dec.pending == fed - sum(map(len, planted))
    print(f'\n{len(planted)} frames planted in {fed} bytes of noise: {len(found)} found, in order')


def test_random_bytes_on_the_emulated_bus_never_drive_a_head_past_its_limits():
    cfg = EmulatorConfig(heads=(HeadConfig(address=1, pan_limits_deg=(-170.0, 170.0),
                                           tilt_limits_deg=(-30.0, 20.0)),
                                HeadConfig(address=2)), general_ack=True)
    emu = PelcoEmulator(cfg)
    now, fed = 0.0, 0
    chunks = [data for data, _ in _stream(3)]
    # Ten chunks per 0.1 s read of the port (the decoder above takes them one by one).
    for k in range(0, CHUNKS, 10):
        data = b''.join(chunks[k:k + 10])
        now += 0.1
        fed += len(data)
        emu.receive(data, now)
        emu.output(now)
        for a, head in emu.heads.items():
            c = head.cfg
            for axis, (lo, hi) in ((head.pan, c.pan_limits_deg), (head.tilt, c.tilt_limits_deg),
                                   (head.zoom, (0.0, float(pd.ZOOM_RAW_MAX)))):
                assert lo <= axis.position <= hi, (a, axis.position, lo, hi)
    st = emu.status()
    assert st['frames'] == emu.decoder.frames > 0
    assert st['frames'] * pd.FRAME_LEN + st['skipped_bytes'] + emu.decoder.pending == fed
    print(f"\nemulated bus: {CHUNKS} chunks in {CHUNKS // 10} reads, {fed} bytes, {st['frames']} frames executed "
          f"({st['unknown_address']} for other addresses, {st['unsupported']} unsupported), "
          f"{st['skipped_bytes']} bytes skipped, {st['bad_checksums']} bad checksums counted; "
          f"heads inside their limits after every read")
