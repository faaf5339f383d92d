"""Fill any rclpy message with deterministic, non-default values, and list our interface types."""
from __future__ import annotations

import dataclasses
import importlib
import random
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MSG_DIR = ROOT / 'src' / 'ptz_interfaces' / 'msg'

_INT_RANGES = {
    'int8': (-128, 127), 'uint8': (0, 255), 'int16': (-2**15, 2**15 - 1), 'uint16': (0, 2**16 - 1),
    'int32': (-2**31, 2**31 - 1), 'uint32': (0, 2**32 - 1), 'int64': (-2**63, 2**63 - 1),
    'uint64': (0, 2**64 - 1), 'byte': (0, 255), 'char': (0, 255), 'octet': (0, 255),
}


def message_names() -> list[str]:
    return sorted(p.stem for p in MSG_DIR.glob('*.msg'))


def message_class(name: str):
    return getattr(importlib.import_module('ptz_interfaces.msg'), name)


def _resolve(type_text: str):
    pkg, _, name = type_text.partition('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def _scalar(base: str, rng: random.Random):
    if base in ('float', 'double', 'float32', 'float64'):
        # Values exactly representable in float32, so both precisions compare equal.
        return float(np.float32(rng.uniform(-1e3, 1e3)))
    if base == 'boolean':
        return True
    if base in _INT_RANGES:
        lo, hi = _INT_RANGES[base]
        return rng.randint(max(lo, -10**6), min(hi, 10**6)) if base not in ('uint64', 'int64') \
            else rng.randint(max(lo, -2**40), min(hi, 2**40))
    if base in ('string', 'wstring'):
        return 'ptz-' + ''.join(rng.choice('abcxyz019') for _ in range(rng.randint(1, 12)))
    return None


def fill(msg, rng: random.Random | None = None, depth: int = 0):
    """Set every field of ``msg`` to a reproducible non-default value; arrays get 1-3 items."""
    rng = rng or random.Random(7)
    for fname, ftype in msg.get_fields_and_field_types().items():
        seq = ftype.startswith('sequence<')
        base = ftype[len('sequence<'):-1].split(',')[0] if seq else ftype
        if base.startswith('string<'):
            base = 'string'
        value = _scalar(base, rng)
        if value is None:  # nested message type
            cls = _resolve(base)
            make = lambda: fill(cls(), rng, depth + 1)  # noqa: E731
            value = [make() for _ in range(rng.randint(1, 3))] if seq else make()
        elif seq:
            value = [_scalar(base, rng) for _ in range(rng.randint(1, 3))]
        setattr(msg, fname, value)
    return msg


def as_plain(msg):
    """A nested dict/list view of an rclpy message (or rosbags dataclass), for comparison."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {f: as_plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if dataclasses.is_dataclass(msg):
        # rosbags keeps the type name and the constants as dataclass fields too.
        return {f.name: as_plain(getattr(msg, f.name)) for f in dataclasses.fields(msg)
                if not f.name.startswith('__') and not f.name.isupper()}
    if isinstance(msg, (list, tuple, np.ndarray)) or type(msg).__name__ == 'array':
        return [as_plain(v) for v in msg]
    if isinstance(msg, (np.floating, float)):
        return float(msg)
    if isinstance(msg, (np.integer, np.bool_)):
        return msg.item()
    return msg
