"""Flood an in-process node's subscriptions with malformed messages (``badmsg``), calling its
callbacks and timers directly, with numpy floating-point errors and every warning raised.

A callback that raises, a numpy warning, or a non-finite field that the node reads and accepts
is a finding; ``Report`` lists them with the variant that caused each.
"""
from __future__ import annotations

import collections
import re
import time
import traceback
import warnings
from dataclasses import dataclass, field

import numpy as np

from reliability.badmsg import NONFINITE, Mutator


def field_pattern(path: str) -> str:
    """``detections[3].bearing`` -> ``detections[].bearing``: list indices do not matter."""
    return re.sub(r'\[\d+\]', '[]', path)


@dataclass
class Report:
    sent: int = 0
    kinds: collections.Counter = field(default_factory=collections.Counter)
    rejected: int = 0                       # the node's own count went up
    must_reject: int = 0            # non-finite values in fields the node reads, and expect_reject's
    crashes: list = field(default_factory=list)          # (topic, kind, path, error)
    accepted_nonfinite: list = field(default_factory=list)  # (topic, kind, path): should have been refused
    seconds: float = 0.0

    def findings(self) -> str:
        """Each distinct crash and accepted non-finite field, with how often it happened."""
        crashes = collections.Counter((t, e) for t, _, _, e in self.crashes)
        accepted = collections.Counter((t, k, field_pattern(p)) for t, k, p in self.accepted_nonfinite)
        return '\n'.join([f'{n} x crash on {t}: {e}' for (t, e), n in crashes.most_common(20)]
                         + [f'{n} x {k} {p} accepted on {t}' for (t, k, p), n in accepted.most_common(20)])

    def summary(self) -> str:
        return (f'{self.sent} malformed messages in {self.seconds:.1f} s: {self.rejected} counted as '
                f'rejected ({self.must_reject} non-finite in fields read), {len(self.crashes)} '
                f'crashes, {len(self.accepted_nonfinite)} non-finite accepted')


def _where(exc) -> str:
    """The innermost frame of our own code in ``exc``'s traceback, as file:line function."""
    ours = [f for f in traceback.extract_tb(exc.__traceback__) if '/ptz_' in f.filename]
    f = (ours or traceback.extract_tb(exc.__traceback__))[-1]
    return f'{f.filename.rsplit("/", 2)[-2]}/{f.filename.rsplit("/", 1)[-1]}:{f.lineno} {f.name}'


def call_strict(fn, *args):
    """``fn(*args)`` with numpy floating-point errors and every warning raised."""
    with np.errstate(all='raise'), warnings.catch_warnings():
        warnings.simplefilter('error')
        return fn(*args)


def tick_timers(node) -> None:
    for timer in list(node.timers):
        call_strict(timer.callback)


def flood(node, templates: dict, n: int, rng, rejected, ignored: dict | None = None,
          timers_every: int = 25, check=None, expect_reject=None,
          report: Report | None = None) -> Report:
    """Send ``n`` variants in all, round robin over ``templates`` ({topic: template factory})
    to the callback of the node's subscription on that topic. ``rejected()`` reads the node's
    rejected-input count; ``ignored`` ({topic: {field pattern: why}}) names the fields the node
    does not read, where a NaN need not be refused. ``check(topic, variant)`` runs after each
    message (an invariant such as "heads inside their limits") and returns a problem or None;
    ``expect_reject(topic, variant)`` marks more variants the node must refuse (a camera id
    that is not the topic's camera, say)."""
    report = report or Report()
    ignored = ignored or {}
    subs = {s.topic_name: s for s in node.subscriptions}
    missing = sorted(set(templates) - set(subs))
    if missing:
        raise ValueError(f'{node.get_name()} does not subscribe {missing}; it does {sorted(subs)}')
    mutators = {t: Mutator(f, rng) for t, f in templates.items()}
    topics = list(templates)
    t0 = time.perf_counter()
    for i in range(n):
        topic = topics[i % len(topics)]
        v = mutators[topic].variant()
        before = rejected()
        try:
            call_strict(subs[topic].callback, v.msg)
            if (i + 1) % timers_every == 0:
                tick_timers(node)
        except Exception as exc:    # noqa: BLE001 - every escape is a finding
            report.crashes.append((topic, v.kind, v.path, f'{type(exc).__name__}: {exc}'[:200]
                                   + f' at {_where(exc)}'))
        counted = rejected() > before
        report.sent += 1
        report.kinds[v.kind] += 1
        report.rejected += counted
        if ((v.kind in NONFINITE and field_pattern(v.path) not in ignored.get(topic, {}))
                or (expect_reject is not None and expect_reject(topic, v))):
            report.must_reject += 1
            if not counted:
                report.accepted_nonfinite.append((topic, v.kind, v.path))
        if check is not None:
            problem = check(topic, v)
            if problem:
                report.crashes.append((topic, v.kind, v.path, problem))
    report.seconds += time.perf_counter() - t0
    return report
