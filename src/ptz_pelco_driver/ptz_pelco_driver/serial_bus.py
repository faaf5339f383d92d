"""One Pelco-D RS-485 bus: a serial port shared by every head on it, driven by one worker thread.

RS-485 is half duplex and Pelco-D has no arbitration, so the host is the only talker except for
the one reply it asked for. The worker therefore runs one transaction at a time:

* pacing: a frame starts only once the previous one (and the reply it drew) has left the wire,
  ``len x bits_per_char / baudrate`` after it started. A real UART would queue faster writes in
  its buffer, where they would pile up latency; a pseudo-terminal would pass them on instantly.
  The wait sleeps to within ``spin_margin`` of the deadline and then spins, so a sustained
  stream runs close to the wire rate without ever exceeding it.
* order: commands go before queries, each queue first-in first-out. A frame sent with a
  ``key`` replaces a queued frame with the same key in place (the latest motion command for a
  head wins, a repeated query is not asked twice) and ``cancels`` drops queued frames, so a
  stop can never be overtaken by an older move.
* queries: after a query the worker listens for that head's reply of that kind until
  ``reply_timeout`` and hands the value (or None) to the ticket's callbacks; replies that come
  too late are counted as stray and dropped.
* echo: a half-duplex adapter hears its own transmission. Decoded 7-byte frames equal to one we
  sent within ``echo_window`` are dropped as our echo.
* reconnect: any I/O error closes the port and fails everything queued (replaying old motion
  after a reconnect would be dangerous; frames sent while the link is down fail at once); the
  port is reopened with exponential backoff between ``reconnect_min`` and ``reconnect_max``, and
  ``on_link(connected, message)`` tells the owner, from the worker thread.
"""
from __future__ import annotations

import collections
import os
import select
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field
from typing import Callable

from . import pelco_d as pd


STAT_NAMES = ('opened', 'reconnects', 'link_errors', 'frames_sent', 'bytes_sent', 'bytes_received',
              'queries', 'replies', 'timeouts', 'echoes', 'acks', 'stray_replies', 'foreign_frames',
              'superseded', 'cancelled', 'dropped_offline')


@dataclass(frozen=True)
class BusConfig:
    port: str                          # device path or pyserial URL (loop://, /dev/pts/N, ...)
    baudrate: int = 2400               # Pelco-D default; 4800 and 9600 are common
    bits_per_char: int = 10            # 8N1 on the wire: start + 8 data + stop
    reply_timeout: float = 0.15        # s to wait for a query's reply
    rs485: str = 'auto'                # kernel RS-485 mode: auto (if the port has it), on, off
    general_replies: bool = True       # decode 4-byte general responses (acks)
    echo_window: float = 0.5           # s a sent frame may take to come back as echo
    reconnect_min: float = 0.2         # s, first reopen delay after the port went away
    reconnect_max: float = 5.0         # s, backoff cap
    idle_timeout: float = 0.05         # s between link checks when nothing is queued
    spin_margin: float = 0.0015        # s of each pacing wait spent spinning instead of sleeping
    drain: bool = True                 # wait for the UART to empty after each write (tcdrain)

    def __post_init__(self):
        if not self.port:
            raise ValueError('port must name a serial device or pyserial URL')
        if self.baudrate <= 0:
            raise ValueError(f'baudrate must be > 0, got {self.baudrate}')
        if self.rs485 not in ('auto', 'on', 'off'):
            raise ValueError(f"rs485 must be 'auto', 'on' or 'off', got {self.rs485!r}")
        for name in ('reply_timeout', 'reconnect_min', 'reconnect_max', 'idle_timeout'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)}')
        if self.reconnect_max < self.reconnect_min:
            raise ValueError('reconnect_max must be >= reconnect_min')

    def wire_time(self, nbytes: int) -> float:
        return nbytes * self.bits_per_char / self.baudrate

    @property
    def frame_rate_limit(self) -> float:
        """Frames per second the wire can carry (7 bytes x bits_per_char each)."""
        return self.baudrate / (pd.FRAME_LEN * self.bits_per_char)


@dataclass(eq=False)
class Ticket:
    """One queued frame. ``done`` is set when it was written (commands), answered or timed out
    (queries), superseded by a newer frame with its key, cancelled, or lost with the link."""
    frame: bytes
    key: object = None
    query: tuple[int, str] | None = None          # (address, kind) for queries
    callbacks: list = field(default_factory=list)
    enqueued_at: float = 0.0
    started_at: float | None = None     # monotonic time the write began (wire start)
    written_at: float | None = None     # monotonic time the write returned
    value: int | None = None
    outcome: str = 'queued'   # queued, written, answered, timeout, superseded, cancelled, failed
    done: threading.Event = field(default_factory=threading.Event, repr=False)

    def wait(self, timeout: float | None = None) -> bool:
        return self.done.wait(timeout)

    def _finish(self, outcome: str) -> None:
        self.outcome = outcome
        self.done.set()
        for cb in self.callbacks:
            _guarded(cb, self)


def _guarded(fn, *args) -> None:
    """Run an owner's callback; its failure must not take the bus worker down with it."""
    try:
        fn(*args)
    except Exception:
        traceback.print_exc(file=sys.stderr)


def open_serial(cfg: BusConfig):
    import serial
    ser = serial.serial_for_url(cfg.port, baudrate=cfg.baudrate, bytesize=8, parity='N',
                                stopbits=1, timeout=0, write_timeout=2.0)
    note = ''
    if cfg.rs485 != 'off':
        try:
            import serial.rs485
            ser.rs485_mode = serial.rs485.RS485Settings(rts_level_for_tx=True,
                                                        rts_level_for_rx=False)
            note = 'kernel RS-485 mode on'
        except (ValueError, OSError, AttributeError, NotImplementedError) as err:
            if cfg.rs485 == 'on':
                ser.close()
                raise OSError(f'{cfg.port}: rs485 is on but the port refuses RS-485 mode ({err})')
            note = 'no kernel RS-485 mode (fine for adapters with automatic direction control)'
    return ser, note


class PelcoBus:
    def __init__(self, cfg: BusConfig, on_link: Callable[[bool, str], None] | None = None,
                 opener: Callable = open_serial):
        self.cfg = cfg
        self._on_link = on_link
        self._opener = opener
        self._cond = threading.Condition()
        self._commands: list[Ticket] = []
        self._queries: list[Ticket] = []
        self._keyed: dict[object, Ticket] = {}
        self._closing = False
        self._thread: threading.Thread | None = None
        self._ser = None
        self._fd: int | None = None
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        os.set_blocking(self._wake_w, False)
        self.decoder = pd.Decoder(general_replies=cfg.general_replies)
        self._sent: collections.deque = collections.deque()
        self._line_free_at = 0.0
        self._awaiting: Ticket | None = None
        self.connected = False
        self.link_message = f'{cfg.port}: not opened yet'
        self.stats = collections.Counter({name: 0 for name in STAT_NAMES})

    # ---- owner side ------------------------------------------------------------------
    def start(self) -> 'PelcoBus':
        self._thread = threading.Thread(target=self._run, name=f'pelco-bus {self.cfg.port}',
                                        daemon=True)
        self._thread.start()
        return self

    def send(self, frame: bytes, key=None, cancels=(), callback=None) -> Ticket:
        """Queue a command frame (see the module docstring for key and cancels)."""
        ticket = Ticket(frame=bytes(frame), key=key, enqueued_at=time.monotonic())
        if callback is not None:
            ticket.callbacks.append(callback)
        self._enqueue(ticket, self._commands, cancels)
        return ticket

    def query(self, address: int, kind: str, callback=None) -> Ticket:
        """Queue a position query; ``callback(ticket)`` sees ticket.value (None on timeout)."""
        ticket = Ticket(frame=pd.query(address, kind), key=('query', address, kind),
                        query=(address, kind), enqueued_at=time.monotonic())
        if callback is not None:
            ticket.callbacks.append(callback)
        with self._cond:   # an RLock: _enqueue takes it again
            queued = self._keyed.get(ticket.key)
            if queued is not None:   # already asked and not yet sent: share the answer
                if callback is not None:
                    queued.callbacks.append(callback)
                return queued
            self._enqueue(ticket, self._queries, ())
        return ticket

    def queued(self) -> int:
        with self._cond:
            return len(self._commands) + len(self._queries)

    def close(self, final_frames=(), timeout: float = 1.0) -> None:
        """Send ``final_frames`` (e.g. stops) ahead of anything queued, then close the port."""
        last = None
        with self._cond:
            for t in self._commands + self._queries:
                t._finish('cancelled')
            self._commands.clear()
            self._queries.clear()
            self._keyed.clear()
        for frame in final_frames:
            last = self.send(frame)
        if last is not None and self.connected:
            last.wait(timeout)
        with self._cond:
            self._closing = True
            self._cond.notify_all()
        self._wake()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._close_port()
        for fd in (self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass

    def snapshot(self) -> dict:
        st = dict(self.stats)
        st.update(bad_checksums=self.decoder.bad_checksums,
                  skipped_bytes=self.decoder.skipped_bytes, connected=self.connected,
                  queued=self.queued())
        return st

    def _enqueue(self, ticket: Ticket, queue: list, cancels) -> None:
        with self._cond:
            if self._closing:
                ticket._finish('cancelled')
                return
            if not self.connected:
                # Frames queued for a dead link would replay stale motion on reconnect.
                self.stats['dropped_offline'] += 1
                ticket._finish('failed')
                return
            for key in cancels:
                old = self._keyed.pop(key, None)
                if old is not None and old is not ticket:
                    self._remove(old)
                    self.stats['cancelled'] += 1
                    old._finish('cancelled')
            old = self._keyed.get(ticket.key) if ticket.key is not None else None
            if old is not None:
                idx = queue.index(old)
                queue[idx] = ticket   # takes the older frame's place in the line
                self.stats['superseded'] += 1
                old._finish('superseded')
            else:
                queue.append(ticket)
            if ticket.key is not None:
                self._keyed[ticket.key] = ticket
            self._cond.notify_all()
        self._wake()

    def _remove(self, ticket: Ticket) -> None:
        for queue in (self._commands, self._queries):
            if ticket in queue:
                queue.remove(ticket)

    def _wake(self) -> None:
        try:
            os.write(self._wake_w, b'.')
        except (BlockingIOError, OSError):
            pass

    # ---- worker side -------------------------------------------------------------------
    def _next(self) -> Ticket | None:
        with self._cond:
            for queue in (self._commands, self._queries):
                if queue:
                    ticket = queue.pop(0)
                    if ticket.key is not None and self._keyed.get(ticket.key) is ticket:
                        del self._keyed[ticket.key]
                    return ticket
        return None

    def _run(self) -> None:
        backoff = self.cfg.reconnect_min
        while not self._closing:
            if self._ser is None:
                if self._connect():
                    backoff = self.cfg.reconnect_min
                else:
                    with self._cond:
                        self._cond.wait_for(lambda: self._closing, timeout=backoff)
                    backoff = min(backoff * 2.0, self.cfg.reconnect_max)
                continue
            ticket = self._next()
            try:
                if ticket is None:
                    self._idle()
                else:
                    self._transact(ticket)
            except Exception as err:  # pyserial raises SerialException, OSError, ... on unplug
                if ticket is not None and not ticket.done.is_set():
                    ticket._finish('failed')
                self._link_lost(err)

    def _connect(self) -> bool:
        try:
            ser, note = self._opener(self.cfg)
        except Exception as err:
            msg = f'{self.cfg.port}: cannot open ({err})'
            if msg != self.link_message or self.connected:
                self._set_link(False, msg)
            return False
        self._ser = ser
        try:
            self._fd = ser.fileno()
        except Exception:
            self._fd = None        # loop:// and other URL handlers have no descriptor
        self.decoder = pd.Decoder(general_replies=self.cfg.general_replies)
        self._sent.clear()
        self._line_free_at = 0.0
        if self.stats['opened']:
            self.stats['reconnects'] += 1
        self.stats['opened'] += 1
        self._set_link(True, f'{self.cfg.port} open at {self.cfg.baudrate} baud'
                       + (f'; {note}' if note else ''))
        return True

    def _set_link(self, connected: bool, message: str) -> None:
        self.connected = connected
        self.link_message = message
        if self._on_link is not None:
            _guarded(self._on_link, connected, message)

    def _link_lost(self, err: Exception) -> None:
        self.stats['link_errors'] += 1
        self._close_port()
        with self._cond:
            self.connected = False
            stale = self._commands + self._queries
            self._commands.clear()
            self._queries.clear()
            self._keyed.clear()
        for ticket in stale:
            ticket._finish('failed')
        if not self._closing:
            self._set_link(False, f'{self.cfg.port}: link lost ({err}); reconnecting')

    def _close_port(self) -> None:
        ser, self._ser, self._fd = self._ser, None, None
        if ser is not None:
            try:
                ser.close()
            except Exception:
                pass

    def _pace(self) -> None:
        deadline = self._line_free_at
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return
            if left > self.cfg.spin_margin:
                time.sleep(left - self.cfg.spin_margin)

    def _transact(self, ticket: Ticket) -> None:
        self._pace()
        start = time.monotonic()
        ticket.started_at = start
        self._ser.write(ticket.frame)
        if self.cfg.drain and self._fd is not None:
            self._ser.flush()
        now = time.monotonic()
        ticket.written_at = now
        self._line_free_at = max(start, self._line_free_at) + self.cfg.wire_time(len(ticket.frame))
        self.stats['frames_sent'] += 1
        self.stats['bytes_sent'] += len(ticket.frame)
        self._sent.append((ticket.frame, now))
        if ticket.query is None:
            ticket._finish('written')
            self._absorb(self._read_now())
            return
        self.stats['queries'] += 1
        self._awaiting = ticket
        deadline = self._line_free_at + self.cfg.reply_timeout
        try:
            while not ticket.done.is_set():
                left = deadline - time.monotonic()
                if left <= 0:
                    self.stats['timeouts'] += 1
                    ticket._finish('timeout')
                    break
                self._absorb(self._read_wait(left))
        finally:
            self._awaiting = None
        self._line_free_at = max(self._line_free_at, time.monotonic())

    def _idle(self) -> None:
        data = self._read_wait(self.cfg.idle_timeout, wake=True)
        if data:
            self._absorb(data)
        elif self.decoder.pending:
            self._handle(self.decoder.flush())

    def _read_now(self) -> bytes:
        n = self._ser.in_waiting
        return self._ser.read(n) if n else b''

    def _read_wait(self, timeout: float, wake: bool = False) -> bytes:
        """Bytes that arrive within ``timeout`` (b'' if none); with ``wake`` a newly queued frame
        ends the wait early. A port that went away raises here."""
        if self._fd is None:
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                data = self._read_now()
                if data or (wake and self.queued()):
                    return data
                time.sleep(0.001)
            return b''
        fds = [self._fd, self._wake_r] if wake else [self._fd]
        readable, _, _ = select.select(fds, [], [], max(0.0, timeout))
        if self._wake_r in readable:
            try:
                while os.read(self._wake_r, 512):
                    pass
            except (BlockingIOError, OSError):
                pass
        if self._fd in readable:
            data = self._read_now()
            if not data:
                # Readable with nothing to read: the device behind the descriptor is gone.
                data = self._ser.read(1)
                if not data:
                    raise OSError('port readable but returned no data (device unplugged?)')
            return data
        return b''

    def _absorb(self, data: bytes) -> None:
        if data:
            self.stats['bytes_received'] += len(data)
            self._handle(self.decoder.feed(data))

    def _handle(self, replies) -> None:
        now = time.monotonic()
        while self._sent and now - self._sent[0][1] > self.cfg.echo_window:
            self._sent.popleft()
        for reply in replies:
            if reply.kind == 'command':
                for i, (raw, _) in enumerate(self._sent):
                    if raw == reply.raw:
                        del self._sent[i]
                        self.stats['echoes'] += 1
                        break
                else:
                    self.stats['foreign_frames'] += 1
            elif reply.kind == 'ack':
                self.stats['acks'] += 1
            else:
                waiting = self._awaiting
                if waiting is not None and not waiting.done.is_set() \
                        and waiting.query == (reply.address, reply.kind):
                    waiting.value = reply.value
                    self.stats['replies'] += 1
                    waiting._finish('answered')
                else:
                    self.stats['stray_replies'] += 1
