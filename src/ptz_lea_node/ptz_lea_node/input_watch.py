"""Is the detector's input arriving? ROS-free; the caller passes its monotonic clock in.

An LEA whose detector hears nothing takes no decision and never leaves IDLE, so without this it
looks healthy while it is blind: the ``sim`` backend on a camera that has no simulator, a camera
driver whose best-effort images a reliable subscription does not match, a wrong namespace.
``InputWatch`` turns that silence into one log line when it has lasted ``timeout`` and into a
description that the node's diagnostics repeat for as long as it lasts.
"""
from __future__ import annotations


class InputWatch:
    def __init__(self, topic: str, timeout: float, now: float, hint: str = ''):
        if not timeout > 0:
            raise ValueError(f'input_timeout must be > 0, got {timeout}')
        self.topic, self.timeout, self.hint = topic, timeout, hint
        self.messages = 0
        self.since = now          # start of the current silence (node start, or the last message)
        self.warned = False       # the current silence has been logged

    def heard(self, now: float) -> str | None:
        """A message arrived. Returns a line for the log when it ends a silence that was warned
        about, else None."""
        back = None
        if self.warned:
            back = f'{self.topic}: messages again after {now - self.since:.1f} s of silence'
        self.messages += 1
        self.since, self.warned = now, False
        return back

    def silent_for(self, now: float) -> float | None:
        """Seconds of silence once they reach ``timeout``, else None."""
        quiet = now - self.since
        return quiet if quiet >= self.timeout else None

    def check(self, now: float) -> str | None:
        """The warning for the log, once per silence; None otherwise."""
        if self.warned or self.silent_for(now) is None:
            return None
        self.warned = True
        return self.describe(now)

    def describe(self, now: float) -> str:
        ever = ' since start' if self.messages == 0 else ''
        text = f'blind: nothing on {self.topic} for {now - self.since:.1f} s{ever}'
        return f'{text} ({self.hint})' if self.hint else text
