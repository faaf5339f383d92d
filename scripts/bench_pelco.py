#!/usr/bin/env python3
"""Pelco-D transport benchmark: sustained command frames per second on a pseudo-terminal at
2400 and 9600 baud against the wire limit (7 bytes x 10 bits per frame), and command-to-wire
latency. Prints JSON.

    source scripts/env.sh && python scripts/bench_pelco.py [--seconds 3] [--repeat 3]

The emulator runs as its own process (``python -m ptz_pelco_driver.pelco_emulator``) and logs
the monotonic arrival time of every frame; the bus records when each frame was queued and
when its write began and returned. ``time.monotonic`` is one clock for both processes.

* sustained: N frames queued at once (no coalescing), rate = (N - 1) / (first to last write
  start) on the host and (N - 1) / (first to last arrival) at the emulator; ``min_gap_ratio``
  is the smallest gap between write starts over the frame time (>= 1: the wire was never
  overrun); ``device_early_frames`` counts arrivals the emulator saw more than 2 ms early.
* latency: one frame every 50 ms on an idle bus; queue -> write returned (command to wire) and
  queue -> emulator arrival (command to device), median / p95 / max in ms.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

try:
    from ptz_common import supervisor
    from ptz_pelco_driver import pelco_d as pd
    from ptz_pelco_driver.serial_bus import BusConfig, PelcoBus
except ImportError:
    sys.exit('bench_pelco: ptz_pelco_driver is not importable; run scripts/bootstrap.sh and '
             'source scripts/env.sh first')


def start_emulator(baud: int, workdir: Path):
    link, log = workdir / f'tty{baud}', workdir / f'frames{baud}.log'
    for p in (link, log):
        if p.exists() or p.is_symlink():
            p.unlink()
    proc = subprocess.Popen([sys.executable, '-m', 'ptz_pelco_driver.pelco_emulator',
                             '--baud', str(baud), '--link', str(link), '--frame-log', str(log),
                             '--status-rate', '20'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    line = proc.stdout.readline()
    if 'pelco_emulator: heads' not in line:
        proc.kill()
        raise RuntimeError(f'emulator did not start: {line!r}')
    return proc, link, log


def stop_emulator(proc) -> None:
    supervisor.stop(proc, supervisor.StopPolicy(interrupt_s=5.0))


def read_arrivals(log: Path, expect: int, timeout: float = 3.0) -> list[tuple[float, str]]:
    end = time.monotonic() + timeout
    rows: list[tuple[float, str]] = []
    while time.monotonic() < end:
        rows = []
        if log.exists():
            for line in log.read_text().splitlines():
                t, hexframe = line.split()
                rows.append((float(t), hexframe))
        if len(rows) >= expect:
            break
        time.sleep(0.05)
    return rows


def unique_frames(n: int) -> list[bytes]:
    """n distinct command frames (pan speed x tilt speed x address) so arrivals can be matched."""
    out = []
    for i in range(n):
        out.append(pd.move(1 + (i // 3969) % 255, 1 + i % 63, -(1 + (i // 63) % 63)))
    return out


def sustained(baud: int, seconds: float, workdir: Path) -> dict:
    proc, link, log = start_emulator(baud, workdir)
    cfg = BusConfig(str(link), baudrate=baud)
    bus = PelcoBus(cfg).start()
    try:
        deadline = time.monotonic() + 5
        while not bus.connected and time.monotonic() < deadline:
            time.sleep(0.01)
        limit = cfg.frame_rate_limit
        n = max(20, int(round(seconds * limit)))
        tickets = [bus.send(f) for f in unique_frames(n)]
        tickets[-1].wait(seconds * 3 + 5)
        starts = [t.started_at for t in tickets]
        host_rate = (n - 1) / (starts[-1] - starts[0])
        gaps = [b - a for a, b in zip(starts, starts[1:])]
        arrivals = read_arrivals(log, n)
        if len(arrivals) >= 2:
            dev_rate = (len(arrivals) - 1) / (arrivals[-1][0] - arrivals[0][0])
        else:
            dev_rate = float('nan')
        ft = cfg.wire_time(pd.FRAME_LEN)
        # The emulator's own check: frames that arrived more than 2 ms sooner than one frame
        # time after the previous one (pty delivery jitter alone can cause a few).
        arrival_gaps = [b[0] - a[0] for a, b in zip(arrivals, arrivals[1:])]
        early = sum(1 for g in arrival_gaps if g < ft - 0.002)
        return {'baud': baud, 'frames': n, 'wire_limit_fps': limit, 'device_early_frames': early,
                'host_fps': host_rate, 'host_ratio': host_rate / limit,
                'device_fps': dev_rate, 'device_ratio': dev_rate / limit,
                'device_frames_received': len(arrivals),
                'min_gap_ratio': min(gaps) / ft, 'median_gap_ms': statistics.median(gaps) * 1e3,
                'frame_time_ms': ft * 1e3}
    finally:
        bus.close()
        stop_emulator(proc)


def latency(baud: int, count: int, workdir: Path) -> dict:
    proc, link, log = start_emulator(baud, workdir)
    bus = PelcoBus(BusConfig(str(link), baudrate=baud)).start()
    try:
        deadline = time.monotonic() + 5
        while not bus.connected and time.monotonic() < deadline:
            time.sleep(0.01)
        frames = unique_frames(count)
        tickets = []
        for f in frames:
            tickets.append(bus.send(f))
            time.sleep(0.05)
        tickets[-1].wait(5)
        arrivals = {hexframe: t for t, hexframe in read_arrivals(log, count)}
        to_wire = [(t.written_at - t.enqueued_at) * 1e3 for t in tickets]
        to_dev = [(arrivals[t.frame.hex()] - t.enqueued_at) * 1e3 for t in tickets
                  if t.frame.hex() in arrivals]

        def summary(xs):
            xs = sorted(xs)
            return {'median_ms': statistics.median(xs), 'p95_ms': xs[int(0.95 * (len(xs) - 1))],
                    'max_ms': xs[-1], 'n': len(xs)}
        # On a real UART the frame then still takes its own transmission time to leave.
        return {'baud': baud, 'frame_time_ms': BusConfig('x', baudrate=baud).wire_time(pd.FRAME_LEN) * 1e3,
                'command_to_wire': summary(to_wire),
                'command_to_device': summary(to_dev) if to_dev else None}
    finally:
        bus.close()
        stop_emulator(proc)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=3.0, help='length of each sustained run')
    ap.add_argument('--repeat', type=int, default=3, help='runs per baud rate (medians reported)')
    ap.add_argument('--bauds', type=int, nargs='+', default=[2400, 9600])
    ap.add_argument('--latency-frames', type=int, default=60)
    args = ap.parse_args(argv)
    if args.seconds <= 0 or args.repeat < 1:
        ap.error('--seconds must be > 0 and --repeat >= 1')
    result = {'machine': {'cpus': os.cpu_count(), 'python': sys.version.split()[0]},
              'sustained': [], 'latency': []}
    with tempfile.TemporaryDirectory(prefix='bench_pelco_') as tmp:
        work = Path(tmp)
        for baud in args.bauds:
            runs = [sustained(baud, args.seconds, work) for _ in range(args.repeat)]
            med = {k: statistics.median(r[k] for r in runs)
                   for k in ('host_fps', 'host_ratio', 'device_fps', 'device_ratio', 'median_gap_ms')}
            result['sustained'].append({
                'baud': baud, 'wire_limit_fps': runs[0]['wire_limit_fps'],
                'frame_time_ms': runs[0]['frame_time_ms'], 'frames_per_run': runs[0]['frames'],
                'runs': args.repeat, **{f'median_{k}': v for k, v in med.items()},
                'worst_host_ratio': min(r['host_ratio'] for r in runs),
                'min_gap_ratio': min(r['min_gap_ratio'] for r in runs),
                'device_early_frames': sum(r['device_early_frames'] for r in runs),
                'all_frames_received': all(r['device_frames_received'] == r['frames'] for r in runs)})
            result['latency'].append(latency(baud, args.latency_frames, work))
    sustained_9600 = [s for s in result['sustained'] if s['baud'] == 9600]
    if sustained_9600:
        result['target_9600_ratio_ge_0.95'] = sustained_9600[0]['median_host_ratio'] >= 0.95
    print(json.dumps(result, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
