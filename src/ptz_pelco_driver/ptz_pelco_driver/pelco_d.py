"""Pelco-D codec: pure functions from commands to bytes and a stream decoder; no I/O.

Every host frame is 7 bytes::

    byte:   0       1        2       3       4       5       6
          +------+---------+-------+-------+-------+-------+----------+
          | 0xFF | address | cmd1  | cmd2  | data1 | data2 | checksum |
          +------+---------+-------+-------+-------+-------+----------+
            sync   1..255                                   (bytes 1..5) mod 256

    standard command (cmd2 bit 0 = 0): motion bits, data1 = pan speed, data2 = tilt speed
          cmd1: 0x00 (focus/iris/camera bits are not used by this driver)
          cmd2: bit6 zoom wide | bit5 zoom tele | bit4 down | bit3 up | bit2 left | bit1 right
          data1: pan speed 0x00..0x3F, 0xFF = turbo;  data2: tilt speed 0x00..0x3F
          all zero = stop

    extended command (cmd1 = 0x00, cmd2 odd):
          0x03 set preset    data2 = n          0x4B set pan position   data1:data2 = centideg
          0x05 clear preset  data2 = n          0x4D set tilt position  data1:data2 = centideg
          0x07 go to preset  data2 = n          0x4F set zoom position  data1:data2 = raw 0..65535
          0x25 set zoom speed data2 = 0..3      0x51 / 0x53 / 0x55 query pan / tilt / zoom

Device replies::

    extended response, 7 bytes:  FF addr 00 {0x59 pan | 0x5B tilt | 0x5D zoom} MSB LSB checksum
    general response, 4 bytes:   FF addr alarm checksum          checksum = (addr + alarm) mod 256

Positions are raw protocol units: pan and tilt in hundredths of a degree 0..35999 (angles below
zero wrap to 36000 - x; what zero and the direction mean is the calibration's business, see
``pelco_calibration``), zoom as the lens's raw 0..65535 position.

The general response and a 7-byte frame can share their first four bytes, so a frame is taken
only once 7 bytes are there: a valid 7-byte checksum wins; otherwise a valid 4-byte general
response is taken; otherwise the sync byte is counted as a bad checksum and dropped and the
decoder looks for the next 0xFF. A lone 4-byte general response at the end of a burst is
released by ``Decoder.flush()``, which the transport calls when the line goes idle. Fed whole,
split or byte by byte, the same bytes give the same replies.
"""
from __future__ import annotations

from dataclasses import dataclass

SYNC = 0xFF
FRAME_LEN = 7
GENERAL_REPLY_LEN = 4

# cmd2 bits of the standard command
RIGHT = 0x02
LEFT = 0x04
UP = 0x08
DOWN = 0x10
ZOOM_TELE = 0x20
ZOOM_WIDE = 0x40
TURBO = 0xFF
MAX_SPEED = 0x3F

# extended commands (cmd2, with cmd1 = 0)
SET_PRESET = 0x03
CLEAR_PRESET = 0x05
GOTO_PRESET = 0x07
SET_ZOOM_SPEED = 0x25
SET_PAN_POSITION = 0x4B
SET_TILT_POSITION = 0x4D
SET_ZOOM_POSITION = 0x4F
QUERY_PAN = 0x51
QUERY_TILT = 0x53
QUERY_ZOOM = 0x55
REPLY_PAN = 0x59
REPLY_TILT = 0x5B
REPLY_ZOOM = 0x5D

REPLY_KINDS = {REPLY_PAN: 'pan', REPLY_TILT: 'tilt', REPLY_ZOOM: 'zoom'}
QUERY_FOR_KIND = {'pan': QUERY_PAN, 'tilt': QUERY_TILT, 'zoom': QUERY_ZOOM}
REPLY_FOR_KIND = {kind: cmd for cmd, kind in REPLY_KINDS.items()}

CENTIDEG_PER_TURN = 36000
ZOOM_RAW_MAX = 0xFFFF
ZOOM_SPEED_MAX = 3


def _check(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f'{name} must be an integer in {lo}..{hi}, got {value!r}')
    return value


def checksum(body: bytes) -> int:
    """Sum of address, cmd1, cmd2, data1, data2 (the bytes after the sync byte) mod 256."""
    return sum(body) & 0xFF


def frame(address: int, cmd1: int, cmd2: int, data1: int, data2: int) -> bytes:
    """A complete 7-byte frame with sync byte and checksum."""
    body = bytes((_check('address', address, 1, 255), _check('cmd1', cmd1, 0, 255),
                  _check('cmd2', cmd2, 0, 255), _check('data1', data1, 0, 255),
                  _check('data2', data2, 0, 255)))
    return bytes((SYNC,)) + body + bytes((checksum(body),))


def move(address: int, pan_speed: int, tilt_speed: int, zoom: int = 0,
         turbo: bool = False) -> bytes:
    """Continuous motion: pan_speed -63..63 (negative = left), tilt_speed -63..63 (negative =
    down), zoom -1 wide / 0 / +1 tele; turbo runs the pan axis at the head's turbo speed in the
    direction of pan_speed. All zero is the same frame as ``stop``."""
    _check('pan_speed', pan_speed, -MAX_SPEED, MAX_SPEED)
    _check('tilt_speed', tilt_speed, -MAX_SPEED, MAX_SPEED)
    _check('zoom', zoom, -1, 1)
    if not isinstance(turbo, bool):
        raise ValueError(f'turbo must be a bool, got {turbo!r}')
    if turbo and pan_speed == 0:
        raise ValueError('turbo needs a nonzero pan_speed for its direction')
    cmd2 = 0
    if pan_speed > 0:
        cmd2 |= RIGHT
    elif pan_speed < 0:
        cmd2 |= LEFT
    if tilt_speed > 0:
        cmd2 |= UP
    elif tilt_speed < 0:
        cmd2 |= DOWN
    if zoom > 0:
        cmd2 |= ZOOM_TELE
    elif zoom < 0:
        cmd2 |= ZOOM_WIDE
    return frame(address, 0, cmd2, TURBO if turbo else abs(pan_speed), abs(tilt_speed))


def stop(address: int) -> bytes:
    return frame(address, 0, 0, 0, 0)


def set_preset(address: int, n: int) -> bytes:
    return frame(address, 0, SET_PRESET, 0, _check('preset', n, 1, 255))


def clear_preset(address: int, n: int) -> bytes:
    return frame(address, 0, CLEAR_PRESET, 0, _check('preset', n, 1, 255))


def goto_preset(address: int, n: int) -> bytes:
    return frame(address, 0, GOTO_PRESET, 0, _check('preset', n, 1, 255))


def set_zoom_speed(address: int, speed: int) -> bytes:
    """Zoom speed for subsequent tele/wide motion: 0 slowest .. 3 fastest."""
    return frame(address, 0, SET_ZOOM_SPEED, 0, _check('zoom speed', speed, 0, ZOOM_SPEED_MAX))


def _position(address: int, cmd2: int, name: str, value: int, hi: int) -> bytes:
    _check(name, value, 0, hi)
    return frame(address, 0, cmd2, value >> 8, value & 0xFF)


def set_pan_position(address: int, centideg: int) -> bytes:
    return _position(address, SET_PAN_POSITION, 'pan position (centideg)', centideg,
                     CENTIDEG_PER_TURN - 1)


def set_tilt_position(address: int, centideg: int) -> bytes:
    return _position(address, SET_TILT_POSITION, 'tilt position (centideg)', centideg,
                     CENTIDEG_PER_TURN - 1)


def set_zoom_position(address: int, raw: int) -> bytes:
    return _position(address, SET_ZOOM_POSITION, 'zoom position (raw)', raw, ZOOM_RAW_MAX)


def query_pan(address: int) -> bytes:
    return frame(address, 0, QUERY_PAN, 0, 0)


def query_tilt(address: int) -> bytes:
    return frame(address, 0, QUERY_TILT, 0, 0)


def query_zoom(address: int) -> bytes:
    return frame(address, 0, QUERY_ZOOM, 0, 0)


def query(address: int, kind: str) -> bytes:
    """The query frame for reply kind 'pan', 'tilt' or 'zoom'."""
    if kind not in QUERY_FOR_KIND:
        raise ValueError(f"query kind must be one of {sorted(QUERY_FOR_KIND)}, got {kind!r}")
    return frame(address, 0, QUERY_FOR_KIND[kind], 0, 0)


def position_reply(address: int, kind: str, value: int) -> bytes:
    """The device's extended response to a query (used by the emulator)."""
    if kind not in REPLY_FOR_KIND:
        raise ValueError(f"reply kind must be one of {sorted(REPLY_FOR_KIND)}, got {kind!r}")
    hi = ZOOM_RAW_MAX if kind == 'zoom' else CENTIDEG_PER_TURN - 1
    return _position(address, REPLY_FOR_KIND[kind], f'{kind} value', value, hi)


def general_reply(address: int, alarm: int = 0) -> bytes:
    """The 4-byte general response some heads send after every command."""
    _check('address', address, 1, 255)
    _check('alarm', alarm, 0, 255)
    return bytes((SYNC, address, alarm, (address + alarm) & 0xFF))


def wrap_centideg(value: int) -> int:
    """A signed angle in centidegrees to the wire's 0..35999 (below zero wraps to 36000 - x)."""
    return value % CENTIDEG_PER_TURN


def signed_centideg(value: int) -> int:
    """The wire's 0..35999 back to -17999..18000."""
    value %= CENTIDEG_PER_TURN
    return value - CENTIDEG_PER_TURN if value > CENTIDEG_PER_TURN // 2 else value


@dataclass(frozen=True)
class Reply:
    """One decoded frame. kind: 'pan' / 'tilt' (value in centidegrees 0..35999), 'zoom' (raw
    0..65535), 'ack' (4-byte general response; value None, alarm byte in raw[2]) or 'command'
    (any other valid 7-byte frame: the host's own echo on a half-duplex line, a vendor's
    echo-style acknowledgement, or, on the device side, a command to execute; value None)."""
    address: int
    kind: str
    value: int | None
    raw: bytes


@dataclass(frozen=True)
class Command:
    """A host command decoded for execution (by the emulator). name is one of 'stop', 'move',
    'set_preset', 'clear_preset', 'goto_preset', 'zoom_speed', 'set_pan', 'set_tilt',
    'set_zoom', 'query_pan', 'query_tilt', 'query_zoom' or 'unsupported'."""
    address: int
    name: str
    pan_speed: int = 0      # signed, negative = left; 0 when turbo
    tilt_speed: int = 0     # signed, negative = down
    zoom: int = 0           # -1 wide, 0, +1 tele
    turbo: int = 0          # -1 left turbo, 0, +1 right turbo
    value: int = 0          # preset number, position, or zoom speed


_EXTENDED = {SET_PRESET: 'set_preset', CLEAR_PRESET: 'clear_preset', GOTO_PRESET: 'goto_preset',
             SET_ZOOM_SPEED: 'zoom_speed', SET_PAN_POSITION: 'set_pan',
             SET_TILT_POSITION: 'set_tilt', SET_ZOOM_POSITION: 'set_zoom',
             QUERY_PAN: 'query_pan', QUERY_TILT: 'query_tilt', QUERY_ZOOM: 'query_zoom'}


def decode_command(raw: bytes) -> Command:
    """Interpret a valid 7-byte host frame (checksum already checked by the Decoder)."""
    if len(raw) != FRAME_LEN or raw[0] != SYNC or checksum(raw[1:6]) != raw[6]:
        raise ValueError(f'not a valid Pelco-D frame: {raw.hex(" ")}')
    address, cmd1, cmd2, d1, d2 = raw[1:6]
    if cmd2 & 1:
        name = _EXTENDED.get(cmd2, 'unsupported') if cmd1 == 0 else 'unsupported'
        if name in ('set_preset', 'clear_preset', 'goto_preset', 'zoom_speed'):
            return Command(address, name, value=d2)
        return Command(address, name, value=(d1 << 8) | d2)
    if cmd1 != 0 or cmd2 & 0x80 or (cmd2 & RIGHT and cmd2 & LEFT) or (cmd2 & UP and cmd2 & DOWN) \
            or (cmd2 & ZOOM_TELE and cmd2 & ZOOM_WIDE):
        return Command(address, 'unsupported')
    if cmd2 == 0:
        return Command(address, 'stop')
    pan_dir = 1 if cmd2 & RIGHT else -1 if cmd2 & LEFT else 0
    tilt_dir = 1 if cmd2 & UP else -1 if cmd2 & DOWN else 0
    zoom = 1 if cmd2 & ZOOM_TELE else -1 if cmd2 & ZOOM_WIDE else 0
    turbo = pan_dir if d1 == TURBO else 0
    pan = 0 if turbo else pan_dir * min(d1, MAX_SPEED)
    return Command(address, 'move', pan_speed=pan, tilt_speed=tilt_dir * min(d2, MAX_SPEED),
                   zoom=zoom, turbo=turbo)


class Decoder:
    """Stream decoder: ``feed`` bytes as they arrive, get the complete frames found so far.

    Garbage is skipped up to the next sync byte; a complete frame with a wrong checksum is
    dropped (counted in ``bad_checksums``; so is a frame for address 0) and scanning resumes one byte later,
    so a real frame hidden behind garbage is still found. ``skipped_bytes`` counts every byte
    that ended up in no frame. ``general_replies`` enables 4-byte general responses (host side);
    the device side turns it off, since host frames are always 7 bytes."""

    def __init__(self, general_replies: bool = True):
        self.general_replies = general_replies
        self._buf = bytearray()
        self.bad_checksums = 0
        self.skipped_bytes = 0
        self.frames = 0

    @property
    def pending(self) -> int:
        """Bytes held back waiting for the rest of a frame."""
        return len(self._buf)

    def feed(self, data: bytes) -> list[Reply]:
        self._buf.extend(data)
        return self._scan(final=False)

    def flush(self) -> list[Reply]:
        """The line went idle: release a pending 4-byte general response, drop the rest."""
        replies = self._scan(final=True)
        self.skipped_bytes += len(self._buf)
        self._buf.clear()
        return replies

    def _scan(self, final: bool) -> list[Reply]:
        out: list[Reply] = []
        buf = self._buf
        while buf:
            start = buf.find(SYNC)
            if start < 0:
                self.skipped_bytes += len(buf)
                buf.clear()
                break
            if start:
                self.skipped_bytes += start
                del buf[:start]
            if len(buf) >= FRAME_LEN and checksum(buf[1:6]) == buf[6] and buf[1] != 0:
                out.append(self._reply(bytes(buf[:FRAME_LEN])))
                del buf[:FRAME_LEN]
                continue
            if len(buf) >= FRAME_LEN or (final and len(buf) >= GENERAL_REPLY_LEN):
                if self.general_replies and buf[1] != 0 and (buf[1] + buf[2]) & 0xFF == buf[3]:
                    self.frames += 1
                    out.append(Reply(buf[1], 'ack', None, bytes(buf[:GENERAL_REPLY_LEN])))
                    del buf[:GENERAL_REPLY_LEN]
                    continue
                if len(buf) >= FRAME_LEN:
                    self.bad_checksums += 1
                self.skipped_bytes += 1
                del buf[:1]
                continue
            break
        return out

    def _reply(self, raw: bytes) -> Reply:
        self.frames += 1
        kind = REPLY_KINDS.get(raw[3]) if raw[2] == 0 else None
        if kind is None:
            return Reply(raw[1], 'command', None, raw)
        return Reply(raw[1], kind, (raw[4] << 8) | raw[5], raw)
