"""A simulated Pelco-D bus: one or more heads (address, speed table, limits, position, presets)
that execute host frames and answer position queries, with optional line echo, general acks
and line noise. Pure and clock-driven (``receive(data, now)``, ``step(now)``, ``output(now)``);
``pty_device`` runs it on a pseudo-terminal and ``main`` is the ``pelco_emulator`` executable.

The emulated head's own conventions (what a driver's calibration has to undo): pan in degrees
grows with the "right" command (clockwise seen from above on an upright head), tilt grows with
"up", both reported as centidegrees wrapped to 0..35999; zoom raw 0 (wide) .. 65535 (tele).
"""
from __future__ import annotations

import argparse
import json
import math
import random
import signal
import sys
from dataclasses import dataclass, field

from ptz_common import defaults as D
from ptz_common.kinematics import Axis

from . import pelco_d as pd
from .tables import Table

# The emulated head is the paper's camera (ptz_common.defaults), in the head's own degrees.
# Rounded so that the status file and --help show 175.0, not 175.00000000000003.
PAN_LIMITS_DEG = tuple(round(math.degrees(v), 9) for v in D.PAN_LIMITS)     # (-175, 175)
TILT_LIMITS_DEG = tuple(round(math.degrees(v), 9) for v in D.TILT_LIMITS)   # (-35, 35)
MAX_SPEED_DEG_S = round(math.degrees(D.MAX_PAN_RATE), 9)                    # 10 deg/s


# Where the optical axis points, in REP 103 (pan counter-clockwise from the mount's heading seen
# from above, tilt up), per degree of the head's own pan and tilt: an upright head pans clockwise;
# one hung upside down pans counter-clockwise and tilts down when its counter says up.
MOUNTS = {'upright': (-1.0, 1.0), 'inverted': (1.0, -1.0)}


@dataclass(frozen=True)
class HeadConfig:
    address: int = 1                                 # Pelco-D address 1..255
    pan_limits_deg: tuple[float, float] = PAN_LIMITS_DEG     # hard stops, head's own frame
    tilt_limits_deg: tuple[float, float] = TILT_LIMITS_DEG
    speed_index_points: tuple[float, ...] = (1.0, 63.0)     # speed byte ...
    speed_deg_s_points: tuple[float, ...] = (0.1, MAX_SPEED_DEG_S)   # ... to deg/s
    turbo_deg_s: float = MAX_SPEED_DEG_S             # pan speed for data1 = 0xFF
    positioning_deg_s: float = MAX_SPEED_DEG_S       # slew speed of absolute moves and presets
    zoom_traverse_s: float = D.ZOOM_TIME             # wide to tele at the fastest zoom speed (3)
    pan_deg: float = 0.0                             # start position
    tilt_deg: float = 0.0
    zoom_raw: int = 0
    mount: str = 'upright'                           # 'inverted': hung upside down (world_*)

    def __post_init__(self):
        pd.frame(self.address, 0, 0, 0, 0)  # validates the address with the codec's message
        for name in ('turbo_deg_s', 'positioning_deg_s', 'zoom_traverse_s'):
            if not getattr(self, name) > 0:
                raise ValueError(f'head {self.address}: {name} must be > 0')
        if self.mount not in MOUNTS:
            raise ValueError(f'head {self.address}: mount must be one of {sorted(MOUNTS)}, got {self.mount!r}')


@dataclass(frozen=True)
class EmulatorConfig:
    heads: tuple[HeadConfig, ...] = (HeadConfig(),)
    baudrate: int = 2400             # line speed; replies take 7 x 10 bits / baudrate on the wire
    bits_per_char: int = 10          # 8N1: start + 8 data + stop
    turnaround_s: float = 0.002      # device think time before a reply starts
    echo: bool = False               # echo every received byte (a half-duplex adapter's echo)
    general_ack: bool = False        # answer non-query commands with the 4-byte general reply
    noise_rate: float = 0.0          # probability that garbage bytes precede a reply
    corrupt_rate: float = 0.0        # probability that a reply goes out with a bad checksum
    seed: int = 0                    # seeds the noise
    timing_tolerance_s: float = 0.002  # slack before a frame counts as arriving too early

    def __post_init__(self):
        if not self.heads:
            raise ValueError('the emulator needs at least one head')
        addresses = [h.address for h in self.heads]
        if len(set(addresses)) != len(addresses):
            raise ValueError(f'head addresses must be unique, got {addresses}')
        if self.baudrate <= 0:
            raise ValueError(f'baudrate must be > 0, got {self.baudrate}')
        for name in ('noise_rate', 'corrupt_rate'):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f'{name} must be in [0, 1], got {getattr(self, name)}')

    @property
    def frame_time(self) -> float:
        return pd.FRAME_LEN * self.bits_per_char / self.baudrate


class EmulatedHead:
    """Mechanics and memory of one head."""

    def __init__(self, cfg: HeadConfig):
        self.cfg = cfg
        self.speed = Table(cfg.speed_index_points, cfg.speed_deg_s_points,
                           name=f'head {cfg.address} speed table')
        self.pan = Axis(*cfg.pan_limits_deg, position=cfg.pan_deg)
        self.tilt = Axis(*cfg.tilt_limits_deg, position=cfg.tilt_deg)
        self.zoom = Axis(0.0, float(pd.ZOOM_RAW_MAX), position=float(cfg.zoom_raw))
        self.zoom_speed = pd.ZOOM_SPEED_MAX
        self.presets: dict[int, tuple[float, float, float]] = {}
        self.commands = 0

    def _deg_s(self, index: int) -> float:
        return self.speed(index) if index > 0 else 0.0

    def _zoom_units_s(self) -> float:
        return pd.ZOOM_RAW_MAX / self.cfg.zoom_traverse_s * (self.zoom_speed + 1) / (pd.ZOOM_SPEED_MAX + 1)

    def execute(self, cmd: pd.Command) -> None:
        self.commands += 1
        pos_speed = self.cfg.positioning_deg_s
        if cmd.name == 'stop':
            for axis in (self.pan, self.tilt, self.zoom):
                axis.stop()
        elif cmd.name == 'move':
            if cmd.turbo:
                self.pan.jog(cmd.turbo * self.cfg.turbo_deg_s)
            else:
                self.pan.jog((1 if cmd.pan_speed > 0 else -1) * self._deg_s(abs(cmd.pan_speed)))
            self.tilt.jog((1 if cmd.tilt_speed > 0 else -1) * self._deg_s(abs(cmd.tilt_speed)))
            self.zoom.jog(cmd.zoom * self._zoom_units_s())
        elif cmd.name == 'set_pan':
            self.pan.slew(pd.signed_centideg(cmd.value) / 100.0, pos_speed)
        elif cmd.name == 'set_tilt':
            self.tilt.slew(pd.signed_centideg(cmd.value) / 100.0, pos_speed)
        elif cmd.name == 'set_zoom':
            self.zoom.slew(cmd.value, pd.ZOOM_RAW_MAX / self.cfg.zoom_traverse_s)
        elif cmd.name == 'zoom_speed':
            self.zoom_speed = min(cmd.value, pd.ZOOM_SPEED_MAX)
        elif cmd.name == 'set_preset':
            self.presets[cmd.value] = (self.pan.position, self.tilt.position, self.zoom.position)
        elif cmd.name == 'clear_preset':
            self.presets.pop(cmd.value, None)
        elif cmd.name == 'goto_preset' and cmd.value in self.presets:
            pan, tilt, zoom = self.presets[cmd.value]
            self.pan.slew(pan, pos_speed)
            self.tilt.slew(tilt, pos_speed)
            self.zoom.slew(zoom, pd.ZOOM_RAW_MAX / self.cfg.zoom_traverse_s)

    def reading(self, kind: str) -> int:
        if kind == 'zoom':
            return int(round(self.zoom.position))
        axis = self.pan if kind == 'pan' else self.tilt
        return pd.wrap_centideg(int(round(axis.position * 100.0)))

    def step(self, dt: float) -> None:
        for axis in (self.pan, self.tilt, self.zoom):
            axis.step(dt)

    @property
    def moving(self) -> bool:
        return self.pan.moving or self.tilt.moving or self.zoom.moving

    def _deg_s_now(self, axis: Axis) -> float:
        """Signed speed of a pan/tilt axis: its jog velocity, or the positioning speed towards
        a slew target (every pan/tilt slew of this head runs at ``positioning_deg_s``)."""
        if axis.target is None:
            return axis.velocity
        return math.copysign(self.cfg.positioning_deg_s, axis.target - axis.position)

    def status(self) -> dict:
        pan_sign, tilt_sign = MOUNTS[self.cfg.mount]
        return {'pan_deg': self.pan.position, 'tilt_deg': self.tilt.position,
                'world_pan_deg': pan_sign * self.pan.position,
                'world_tilt_deg': tilt_sign * self.tilt.position,
                'zoom_raw': self.zoom.position,
                'pan_deg_s': self._deg_s_now(self.pan), 'tilt_deg_s': self._deg_s_now(self.tilt),
                'zoom_moving': self.zoom.moving, 'moving': self.moving,
                'zoom_speed': self.zoom_speed, 'commands': self.commands,
                'presets': {str(k): list(v) for k, v in sorted(self.presets.items())}}


@dataclass
class _Timing:
    last_arrival: float | None = None
    min_gap: float = float('inf')
    early: int = 0
    first: float | None = None
    arrivals: list = field(default_factory=list)


class PelcoEmulator:
    """The bus: decodes host bytes, runs the addressed head, schedules replies as they would
    come back over the wire (after turnaround plus their own transmission time)."""

    def __init__(self, cfg: EmulatorConfig):
        self.cfg = cfg
        self.heads = {h.address: EmulatedHead(h) for h in cfg.heads}
        self.decoder = pd.Decoder(general_replies=False)
        self._rng = random.Random(cfg.seed)
        self._out: list[tuple[float, bytes]] = []   # (due time, bytes), in time order
        self._last_step: float | None = None
        self._line_free_at = 0.0
        self.frames = 0
        self.replies = 0
        self.unknown_address = 0
        self.unsupported = 0
        self.timing = _Timing()
        self.frame_log: list[tuple[float, bytes]] | None = None   # set to a list to record

    def receive(self, data: bytes, now: float) -> None:
        self.step(now)
        if self.cfg.echo and data:
            self._out.append((now, bytes(data)))
        for reply in self.decoder.feed(data):
            self._on_frame(reply.raw, now)

    def _on_frame(self, raw: bytes, now: float) -> None:
        self.frames += 1
        t = self.timing
        if t.first is None:
            t.first = now
        if t.last_arrival is not None:
            gap = now - t.last_arrival
            t.min_gap = min(t.min_gap, gap)
            if gap < self.cfg.frame_time - self.cfg.timing_tolerance_s:
                t.early += 1
        t.last_arrival = now
        if self.frame_log is not None:
            self.frame_log.append((now, raw))
        cmd = pd.decode_command(raw)
        head = self.heads.get(cmd.address)
        if head is None:
            self.unknown_address += 1   # another device on the bus; a real head stays silent
            return
        if cmd.name == 'unsupported':
            self.unsupported += 1
            return
        if cmd.name.startswith('query_'):
            kind = cmd.name[len('query_'):]
            self._reply(pd.position_reply(cmd.address, kind, head.reading(kind)), now)
            return
        head.execute(cmd)
        if self.cfg.general_ack:
            self._reply(pd.general_reply(cmd.address), now)

    def _reply(self, raw: bytes, now: float) -> None:
        if self._rng.random() < self.cfg.corrupt_rate:
            raw = raw[:-1] + bytes(((raw[-1] + 1) & 0xFF,))
        if self._rng.random() < self.cfg.noise_rate:
            raw = bytes(self._rng.randrange(256) for _ in range(self._rng.randint(1, 5))) + raw
        start = max(now + self.cfg.turnaround_s, self._line_free_at)
        done = start + len(raw) * self.cfg.bits_per_char / self.cfg.baudrate
        self._line_free_at = done
        self.replies += 1
        self._out.append((done, raw))
        self._out.sort(key=lambda item: item[0])

    def step(self, now: float) -> None:
        if self._last_step is not None:
            dt = now - self._last_step
            for head in self.heads.values():
                head.step(dt)
        self._last_step = now

    def output(self, now: float) -> bytes:
        """Bytes whose transmission has finished by ``now``."""
        ready = b''
        while self._out and self._out[0][0] <= now:
            ready += self._out.pop(0)[1]
        return ready

    def next_due(self) -> float | None:
        return self._out[0][0] if self._out else None

    def status(self) -> dict:
        t = self.timing
        span = (t.last_arrival - t.first) if t.first is not None and t.last_arrival else 0.0
        return {'frames': self.frames, 'replies': self.replies,
                'bad_checksums': self.decoder.bad_checksums,
                'skipped_bytes': self.decoder.skipped_bytes,
                'unknown_address': self.unknown_address, 'unsupported': self.unsupported,
                'early_frames': t.early,
                'min_gap_s': None if t.min_gap == float('inf') else t.min_gap,
                'frame_time_s': self.cfg.frame_time,
                'rx_span_s': span,
                'heads': {str(a): h.status() for a, h in self.heads.items()}}


STATUS_FRAME = (
    "The status file is in the emulated head's own frame, not ROS's (REP 103): pan_deg and "
    "tilt_deg are degrees as the head counts them, pan growing clockwise seen from above (the "
    "opposite of REP 103; the driver's pan_inverted: true undoes it) and tilt growing upwards; "
    "pan_deg_s and tilt_deg_s are deg/s; zoom_raw is the lens position, 0 (wide) to 65535 "
    "(tele). world_pan_deg and world_tilt_deg are where the camera really looks, in REP 103 "
    "degrees, which depends on --mount: a head hung upside down pans counter-clockwise and "
    "tilts the other way. The driver's ptz/state gives the pose in REP 103 units (rad, "
    "magnification); with the right calibration it equals world_pan_deg and world_tilt_deg.")


def _pair(text: str, what: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{what} must be "LOW,HIGH" in degrees, got {text!r}')
    return lo, hi


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog='pelco_emulator',
        description='Emulated Pelco-D head(s) on a pseudo-terminal; point a driver at --link.',
        epilog=STATUS_FRAME)
    p.add_argument('--address', type=int, action='append', default=None,
                   help='head address (repeat for several heads on one bus; default 1)')
    p.add_argument('--baud', type=int, default=2400,
                   help='line speed (default 2400): it paces the replies, but a pseudo-terminal has '
                        'no baud rate, so a driver set to another one still works')
    p.add_argument('--link', default='', help='create this symlink to the pty (e.g. /tmp/ttyPELCO)')
    p.add_argument('--status', default='',
                   help="write a JSON status file here (the head's own frame, see below)")
    p.add_argument('--status-rate', type=float, default=50.0, help='status file updates per second')
    p.add_argument('--frame-log', default='', help='append "monotonic_time hex" per received frame')
    p.add_argument('--echo', action='store_true', help='echo received bytes (half-duplex adapter)')
    p.add_argument('--general-ack', action='store_true', help='4-byte general reply to commands')
    p.add_argument('--noise', type=float, default=0.0, help='probability of garbage before a reply')
    p.add_argument('--corrupt', type=float, default=0.0, help='probability of a bad reply checksum')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--pan-limits', type=lambda s: _pair(s, '--pan-limits'), default=PAN_LIMITS_DEG,
                   help='pan hard stops "LOW,HIGH", degrees (default %(default)s)')
    p.add_argument('--tilt-limits', type=lambda s: _pair(s, '--tilt-limits'), default=TILT_LIMITS_DEG,
                   help='tilt hard stops "LOW,HIGH", degrees (default %(default)s)')
    p.add_argument('--max-speed', type=float, default=MAX_SPEED_DEG_S,
                   help='deg/s at speed byte 0x3F (default %(default)s)')
    p.add_argument('--pan', type=float, default=0.0, help='start pan, degrees (head frame)')
    p.add_argument('--tilt', type=float, default=0.0, help='start tilt, degrees')
    p.add_argument('--mount', choices=sorted(MOUNTS), default='upright',
                   help='upright (default) or inverted: hung upside down, so it pans and tilts '
                        'the other way in the world (the driver needs pan_inverted: false, '
                        'tilt_inverted: true)')
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--ros-args' in argv:    # started by a ROS launcher: not ours to parse
        argv = argv[:argv.index('--ros-args')]
    return p.parse_args(argv)


def config_from_args(args: argparse.Namespace) -> EmulatorConfig:
    heads = tuple(HeadConfig(address=a, pan_limits_deg=args.pan_limits,
                             tilt_limits_deg=args.tilt_limits,
                             speed_deg_s_points=(min(0.1, args.max_speed), args.max_speed),
                             turbo_deg_s=args.max_speed, positioning_deg_s=args.max_speed,
                             pan_deg=args.pan, tilt_deg=args.tilt, mount=args.mount)
                  for a in (args.address or [1]))
    return EmulatorConfig(heads=heads, baudrate=args.baud, echo=args.echo,
                          general_ack=args.general_ack, noise_rate=args.noise,
                          corrupt_rate=args.corrupt, seed=args.seed)


def main(argv=None) -> int:
    from .pty_device import PtyDevice
    args = parse_args(argv)
    try:
        cfg = config_from_args(args)
        emulator = PelcoEmulator(cfg)
        device = PtyDevice(emulator, baudrate=cfg.baudrate, link=args.link or None,
                           status_path=args.status or None, status_rate=args.status_rate,
                           frame_log=args.frame_log or None)
    except (ValueError, OSError) as err:
        print(f'pelco_emulator: error: {err}', file=sys.stderr)
        return 2

    def on_term(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, on_term)
    addresses = ', '.join(str(h.address) for h in cfg.heads)
    print(f'pelco_emulator: heads {addresses} at {cfg.baudrate} baud on {device.path}'
          + (f' (link {args.link})' if args.link else ''), flush=True)
    try:
        device.run_forever()
    except KeyboardInterrupt:
        pass
    finally:
        device.close()
        print('pelco_emulator: final state ' + json.dumps(emulator.status()['heads']), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
