"""Runs a byte-level device model (the Pelco-D emulator) on a pseudo-terminal.

The model has ``receive(data, now)``, ``step(now)``, ``output(now) -> bytes``, ``next_due()``
and ``status() -> dict``; ``now`` is ``time.monotonic()``, which is one clock for every process
on the machine, so status files and frame logs line up with the driver's own timestamps.

A pty passes bytes instantly whatever its termios speed says; the speed is set anyway so a
client that reads it sees the configured line, and the model delays its own replies by their
wire time. ``unplug()`` closes the pty (the client sees the port vanish), ``replug()`` opens a
fresh one and points the link at it, as a USB adapter pulled and put back would."""
from __future__ import annotations

import json
import os
import select
import termios
import threading
import time
import tty

_BAUD_CONSTANTS = {b: getattr(termios, f'B{b}') for b in
                   (1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200) if hasattr(termios, f'B{b}')}


class PtyDevice:
    def __init__(self, model, baudrate: int = 2400, link: str | None = None,
                 status_path: str | None = None, status_rate: float = 50.0,
                 frame_log: str | None = None):
        if baudrate not in _BAUD_CONSTANTS:
            raise ValueError(f'baudrate must be one of {sorted(_BAUD_CONSTANTS)}, got {baudrate}')
        self.model = model
        self.baudrate = baudrate
        self.link = link
        self.status_path = status_path
        self.status_period = 1.0 / status_rate if status_rate > 0 else None
        self.frame_log_path = frame_log
        if frame_log is not None:
            model.frame_log = []
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._next_status = 0.0
        self.master = self.slave = -1
        self.path = ''
        self._open()

    def _open(self) -> None:
        self.master, self.slave = os.openpty()
        # Raw on the slave side: no echo, no line editing, 8 bits; the client reconfigures it
        # anyway, but bytes sent before it opens must not be mangled.
        tty.setraw(self.slave)
        attrs = termios.tcgetattr(self.slave)
        attrs[4] = attrs[5] = _BAUD_CONSTANTS[self.baudrate]
        termios.tcsetattr(self.slave, termios.TCSANOW, attrs)
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self.slave)
        if self.link:
            tmp = f'{self.link}.{os.getpid()}.tmp'
            try:
                if os.path.lexists(tmp):
                    os.unlink(tmp)
                os.symlink(self.path, tmp)
                os.replace(tmp, self.link)
            except OSError as err:
                self._close_fds()
                raise OSError(f'cannot create the link {self.link}: {err.strerror}') from None

    def _close_fds(self) -> None:
        for fd in (self.master, self.slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.master = self.slave = -1

    def unplug(self) -> None:
        with self._lock:
            self._close_fds()

    def replug(self) -> None:
        with self._lock:
            self._close_fds()
            self._open()

    @property
    def plugged(self) -> bool:
        return self.master >= 0

    def status(self) -> dict:
        with self._lock:
            st = self.model.status()
        st.update(time=time.monotonic(), path=self.path, plugged=self.plugged)
        return st

    def poll_once(self, timeout: float = 0.005) -> None:
        with self._lock:
            fd = self.master
            due = self.model.next_due()
        if due is not None:
            timeout = max(0.0, min(timeout, due - time.monotonic()))
        if fd < 0:
            time.sleep(timeout)
            readable = []
        else:
            try:
                readable, _, _ = select.select([fd], [], [], timeout)
            except (OSError, ValueError):
                readable = []
        with self._lock:
            now = time.monotonic()
            if readable and self.master == fd:
                try:
                    data = os.read(fd, 4096)
                except (BlockingIOError, OSError):
                    data = b''
                if data:
                    self.model.receive(data, now)
            self.model.step(now)
            out = self.model.output(now)
            if out and self.master >= 0:
                try:
                    os.write(self.master, out)
                except (BlockingIOError, OSError):
                    pass   # nobody reads the other end: the bytes are lost, as on a real line
            if self.status_period is not None and now >= self._next_status:
                self._next_status = now + self.status_period
                self._write_status()

    def _write_status(self) -> None:
        if self.frame_log_path and self.model.frame_log:
            with open(self.frame_log_path, 'a') as f:
                for t, raw in self.model.frame_log:
                    f.write(f'{t:.6f} {raw.hex()}\n')
            self.model.frame_log.clear()
        if self.status_path:
            st = self.model.status()
            st.update(time=time.monotonic(), path=self.path, plugged=self.plugged)
            tmp = f'{self.status_path}.tmp'
            with open(tmp, 'w') as f:
                json.dump(st, f)
            os.replace(tmp, self.status_path)

    def run_forever(self) -> None:
        while not self._stop.is_set():
            self.poll_once()

    def start(self) -> 'PtyDevice':
        """Serve from a background thread (tests and benchmarks in one process)."""
        self._thread = threading.Thread(target=self.run_forever, name='pty-device', daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        with self._lock:
            if self.status_period is not None:
                self._write_status()
            self._close_fds()
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)
