"""A lossy, slow Ethernet link in user space: what ``tc qdisc netem delay 200ms loss 10%`` would
make, for a kernel without netem (this one has neither netem nor tc filter actions).

Two TAP devices are bridged by this process:

    host namespace                         bridge namespace
    +-----------+   frames   +---------+   frames   +-----------+
    | INNER     | ---------> |  this   | ---------> | OUTER     | -- br0 -- other hosts
    | (eth0)    | <--------- | process | <--------- | (a port)  |
    +-----------+            +---------+            +-----------+
                  each frame: dropped with probability LOSS, else
                  written to the other side DELAY s after it was read

Both devices are made here, in the namespace this process starts in (the bridge's); the caller
then moves INNER into the host's namespace and names it eth0 (a TAP device keeps its file
descriptor when it moves), and makes OUTER a port of the bridge. Delay and loss apply in both
directions, so a round trip takes 2 x DELAY and loses about 1 - (1 - LOSS)^2 of the pings.
Frames order is kept (one fixed delay). IPv4 frames from or to ``--exempt`` addresses (the
world host, which plays this host's own camera, wired to it directly on a real site) pass at
once and are never dropped.

SIGUSR1 takes the link down (100 % loss: every frame but the exempt ones dropped, counted as
"cut"), SIGUSR2 brings it back. Prints "impaired_link: ready" once both devices exist, and on
SIGINT/SIGTERM one JSON line of counts per direction ("impaired_link: {...}") before it exits."""
from __future__ import annotations

import argparse
import fcntl
import heapq
import ipaddress
import json
import os
import random
import select
import signal
import struct
import sys
import time

TUNSETIFF = 0x400454CA
IFF_TAP, IFF_NO_PI = 0x0002, 0x1000
ETH_P_IPV4 = 0x0800


def open_tap(name: str) -> int:
    fd = os.open('/dev/net/tun', os.O_RDWR | os.O_NONBLOCK)
    fcntl.ioctl(fd, TUNSETIFF, struct.pack('16sH', name.encode(), IFF_TAP | IFF_NO_PI))
    return fd


def ipv4_ends(frame: bytes) -> tuple[bytes, bytes] | None:
    """(source, destination) address of an IPv4 frame (also of each fragment), else None."""
    if len(frame) < 34 or struct.unpack_from('!H', frame, 12)[0] != ETH_P_IPV4:
        return None
    return frame[26:30], frame[30:34]


class Link:
    """The impairment, without devices: ``push`` a frame read from one side, ``due`` the frames
    to write now. Deterministic for a seed."""

    def __init__(self, delay_s: float, loss: float, exempt=(), seed: int = 0):
        if not (delay_s >= 0.0 and 0.0 <= loss <= 1.0):
            raise ValueError(f'delay must be >= 0 s and loss in [0, 1], got {delay_s}, {loss}')
        self.delay_s, self.loss = delay_s, loss
        self.exempt = {ipaddress.IPv4Address(a).packed for a in exempt}
        self.rng = random.Random(seed)
        self.queue: list[tuple[float, int, int, bytes]] = []   # (due, order, side, frame)
        self.order = 0
        self.down = False           # the link is cut: 100 % loss
        self.counts = {side: {'read': 0, 'dropped': 0, 'delayed': 0, 'exempt': 0, 'cut': 0} for side in (0, 1)}

    def push(self, side: int, frame: bytes, now: float) -> None:
        """A frame read from ``side`` (0 inner, 1 outer): queued for the other side, or dropped."""
        c = self.counts[side]
        c['read'] += 1
        ends = ipv4_ends(frame)
        if ends is not None and (ends[0] in self.exempt or ends[1] in self.exempt):
            c['exempt'] += 1
            due = now
        elif self.down:
            c['cut'] += 1
            return
        elif self.rng.random() < self.loss:
            c['dropped'] += 1
            return
        else:
            c['delayed'] += 1
            due = now + self.delay_s
        heapq.heappush(self.queue, (due, self.order, 1 - side, frame))
        self.order += 1

    def due(self, now: float) -> list[tuple[int, bytes]]:
        out = []
        while self.queue and self.queue[0][0] <= now:
            _, _, side, frame = heapq.heappop(self.queue)
            out.append((side, frame))
        return out

    def wait_s(self, now: float) -> float | None:
        return max(0.0, self.queue[0][0] - now) if self.queue else None


def run(inner: str, outer: str, link: Link) -> dict:
    fds = [open_tap(inner), open_tap(outer)]
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGUSR1, lambda *_: setattr(link, 'down', True))
    signal.signal(signal.SIGUSR2, lambda *_: setattr(link, 'down', False))
    print('impaired_link: ready', flush=True)
    while not stop:
        now = time.monotonic()
        for side, frame in link.due(now):
            try:
                os.write(fds[side], frame)
            except OSError:       # the device is down (not yet configured): the frame is lost
                pass
        wait = link.wait_s(time.monotonic())
        try:
            ready, _, _ = select.select(fds, [], [], 0.5 if wait is None else min(wait, 0.5))
        except InterruptedError:
            continue
        now = time.monotonic()
        for fd in ready:
            while True:
                try:
                    frame = os.read(fd, 65536)
                except (BlockingIOError, OSError):
                    break
                link.push(fds.index(fd), frame, now)
    for fd in fds:
        os.close(fd)
    return {'inner_to_outer': link.counts[0], 'outer_to_inner': link.counts[1]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--inner', required=True, help='TAP device for the host side (made here)')
    ap.add_argument('--outer', required=True, help='TAP device for the bridge side (made here)')
    ap.add_argument('--delay', type=float, default=0.2, help='one-way delay, s (default 0.2)')
    ap.add_argument('--loss', type=float, default=0.1, help='drop probability per frame and direction (default 0.1)')
    ap.add_argument('--exempt', default='', help='comma-separated IPv4 addresses whose frames pass unimpaired')
    ap.add_argument('--seed', type=int, default=0)
    args = ap.parse_args(argv)
    try:
        link = Link(args.delay, args.loss, [a for a in args.exempt.split(',') if a], args.seed)
    except ValueError as exc:
        print(f'impaired_link: {exc}', file=sys.stderr)
        return 2
    counts = run(args.inner, args.outer, link)
    print(f'impaired_link: {json.dumps(counts)}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
