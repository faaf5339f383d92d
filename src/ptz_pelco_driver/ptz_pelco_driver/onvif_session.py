"""A worker thread that owns one ONVIF camera connection: it runs queued operations in order
(a new motion operation replaces queued ones: only the latest matters), polls GetStatus at a
fixed period, reconnects with exponential backoff when the camera is unreachable, and reports
through callbacks (all called from the worker thread)::

    on_link(connected: bool, message: str)
    on_status(status: PtzStatus, monotonic_time)
    on_fault(op_name: str, kind: str, message: str)

SOAP calls block for up to the client's timeout, which is why they live here and not in a ROS
callback."""
from __future__ import annotations

import collections
import sys
import threading
import time
import traceback
from typing import Callable

from .onvif_client import OnvifClient, OnvifFault, OnvifLinkError
from .onvif_controller import Op


def _guarded(fn, *args) -> None:
    try:
        fn(*args)
    except Exception:
        traceback.print_exc(file=sys.stderr)


class OnvifSession:
    def __init__(self, make_client: Callable[[], OnvifClient], poll_period: float,
                 on_link=None, on_status=None, on_fault=None,
                 reconnect_min: float = 0.5, reconnect_max: float = 10.0,
                 unsupported_status_period: float = 5.0):
        self._make_client = make_client
        self.poll_period = poll_period
        self.unsupported_status_period = unsupported_status_period
        self.on_link = on_link or (lambda up, msg: None)
        self.on_status = on_status or (lambda st, t: None)
        self.on_fault = on_fault or (lambda op, kind, msg: None)
        self.reconnect_min, self.reconnect_max = reconnect_min, reconnect_max
        self.client: OnvifClient | None = None
        self.connected = False
        self.link_message = 'not connected yet'
        self._cond = threading.Condition()
        self._queue: collections.deque[Op] = collections.deque()
        self._closing = False
        self._idle = threading.Event()
        self._thread: threading.Thread | None = None
        self._next_status = 0.0
        # every key exists from the start: the node copies this dict from another thread
        self.counts = collections.Counter({k: 0 for k in (
            'connects', 'link_errors', 'status', 'faults', 'superseded', 'dropped_offline',
            'continuous', 'absolute', 'relative', 'stop', 'goto_preset', 'set_preset', 'clear_preset')})

    def start(self) -> 'OnvifSession':
        self._thread = threading.Thread(target=self._run, name='onvif-session', daemon=True)
        self._thread.start()
        return self

    def submit(self, ops) -> None:
        with self._cond:
            for op in ops:
                if not self.connected and not self._closing:
                    self.counts['dropped_offline'] += 1   # stale motion must not replay later
                    continue
                if op.motion:
                    kept = [q for q in self._queue if not q.motion]
                    self.counts['superseded'] += len(self._queue) - len(kept)
                    self._queue = collections.deque(kept)
                self._queue.append(op)
            self._idle.clear()
            self._cond.notify_all()

    def close(self, final_ops=(), timeout: float = 2.0) -> None:
        """Run ``final_ops`` (e.g. Stop) ahead of anything queued, then end the worker."""
        with self._cond:
            self._queue.clear()
            if self.connected:
                self._queue.extend(final_ops)
            self._closing = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=timeout)

    def _set_link(self, up: bool, message: str) -> None:
        self.connected = up
        self.link_message = message
        _guarded(self.on_link, up, message)

    def _run(self) -> None:
        backoff = self.reconnect_min
        while True:
            with self._cond:
                if self._closing and (not self._queue or not self.connected):
                    return
            if self.client is None or not self.connected:
                try:
                    client = self._make_client()
                    summary = client.connect()
                except (OnvifLinkError, OnvifFault) as err:
                    msg = f'camera unreachable or refusing: {err}'
                    if msg != self.link_message or self.connected:
                        self._set_link(False, msg)
                    with self._cond:
                        if self._closing:
                            return
                        self._cond.wait(timeout=backoff)
                    backoff = min(backoff * 2.0, self.reconnect_max)
                    continue
                self.client = client
                backoff = self.reconnect_min
                self.counts['connects'] += 1
                self._next_status = 0.0
                self._set_link(True, f'connected to {client.host}:{client.port} ({summary})')
                continue
            op = None
            with self._cond:
                if self._queue:
                    op = self._queue.popleft()
                else:
                    wait = max(0.0, self._next_status - time.monotonic())
                    if wait > 0 and not self._closing:
                        self._cond.wait(timeout=wait)
                        continue
            try:
                if op is not None:
                    self._execute(op)
                if time.monotonic() >= self._next_status and not self._closing:
                    self._poll_status()
            except OnvifLinkError as err:
                self.counts['link_errors'] += 1
                with self._cond:
                    self._queue.clear()
                self._set_link(False, f'link lost: {err}; reconnecting')

    def _poll_status(self) -> None:
        client = self.client
        period = self.poll_period
        if 'GetStatus' in client.unsupported:
            period = self.unsupported_status_period
        self._next_status = time.monotonic() + period
        try:
            st = client.get_status()
        except OnvifFault as err:
            self.counts['faults'] += 1
            _guarded(self.on_fault, 'GetStatus', err.kind, err.message)
            return
        self.counts['status'] += 1
        _guarded(self.on_status, st, time.monotonic())

    def _execute(self, op: Op) -> None:
        client = self.client
        a = op.args
        try:
            if op.name == 'relative' and 'RelativeMove' in client.unsupported and op.fallback:
                return self._execute(op.fallback)
            if op.name == 'continuous':
                client.continuous_move(a['vx'], a['vy'], a['vz'], a['timeout'])
            elif op.name == 'absolute':
                client.absolute_move(a['x'], a['y'], a['z'], a['speed_x'], a['speed_y'])
            elif op.name == 'relative':
                client.relative_move(a['dx'], a['dy'], a['dz'])
            elif op.name == 'stop':
                client.stop()
            elif op.name == 'goto_preset':
                client.goto_preset(a['n'])
            elif op.name == 'set_preset':
                client.set_preset(a['n'])
            elif op.name == 'clear_preset':
                client.remove_preset(a['n'])
            else:
                raise ValueError(f'unknown operation {op.name}')
            self.counts[op.name] += 1
        except OnvifFault as err:
            self.counts['faults'] += 1
            if err.kind == 'unsupported' and op.fallback is not None:
                return self._execute(op.fallback)
            _guarded(self.on_fault, err.op, err.kind, err.message)
