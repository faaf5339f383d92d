"""Malformed variants of a valid ROS 2 message, to flood a node's subscriptions with.

A variant is a valid template with one thing changed, and says what (``Variant.kind`` and the
field's ``path``):

- ``nan``, ``inf``: a float field non-finite (rosidl accepts both, even in float32 fields);
- ``huge``, ``negative``: a float field at +-1e300 (+-3e38 for float32), or negated and minus 1
  (negative sizes, ranges, durations, rates);
- ``int_extreme``: an integer field at its type's minimum or maximum (ids, steps, sizes, enums);
- ``bad_enum``: a uint8 constant field (state, status, mode) outside its constants;
- ``array_nan``, ``array_length``, ``array_huge``: a float array (an appearance feature) with a
  NaN, a wrong length, or 10^4 values;
- ``oversized``: a message array (detections, assignments) repeated to 200 items;
- ``string``: a string field (camera id, frame id, class) unknown, empty, 10^4 long or not ASCII;
- ``stamp_future``, ``stamp_past``, ``stamp_bad_ns``: the header stamp 10^5 s ahead, at 0, or
  with nanoseconds >= 10^9.

Only what a ROS 2 wire can carry is made: rosidl checks integer ranges and types at assignment,
and so does the serialiser, so an int8 of 300 cannot arrive. Everything else can. Variants are
deterministic for a given ``random.Random``.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass

from rclpy.serialization import deserialize_message, serialize_message

INT_RANGES = {
    'int8': (-128, 127), 'uint8': (0, 255), 'int16': (-2**15, 2**15 - 1), 'uint16': (0, 2**16 - 1),
    'int32': (-2**31, 2**31 - 1), 'uint32': (0, 2**32 - 1), 'int64': (-2**63, 2**63 - 1),
    'uint64': (0, 2**64 - 1), 'byte': (0, 255), 'char': (0, 255), 'octet': (0, 255),
}
FLOATS = ('float', 'double', 'float32', 'float64')
FLOAT_KINDS = ('nan', 'inf', 'huge', 'negative')
NONFINITE = ('nan', 'inf', 'array_nan')
STAMP_KINDS = ('stamp_future', 'stamp_past', 'stamp_bad_ns')
OVERSIZED = 200      # items of an oversized message array (a frame of 200 boxes, 200 assignments)


@dataclass(frozen=True)
class Leaf:
    path: tuple          # attribute names and list indices from the message down to the field
    base: str            # the rosidl base type: 'double', 'uint8', 'string', a message type...
    sequence: bool       # an unbounded array of ``base``

    @property
    def name(self) -> str:
        return '.'.join(str(p) if isinstance(p, str) else f'[{p}]' for p in self.path).replace('.[', '[')


@dataclass(frozen=True)
class Variant:
    kind: str
    path: str
    msg: object


def leaves(msg, prefix: tuple = ()) -> list[Leaf]:
    """Every field of ``msg`` and of the messages in it (each element of a message array)."""
    out = []
    for fname, ftype in msg.get_fields_and_field_types().items():
        seq = ftype.startswith('sequence<')
        base = ftype[len('sequence<'):-1].split(',')[0] if seq else ftype
        base = 'string' if base.startswith('string') else base
        path = prefix + (fname,)
        value = getattr(msg, fname)
        if base == 'builtin_interfaces/Time' and not seq:
            out.append(Leaf(path, base, False))      # mutated whole (STAMP_KINDS)
        elif '/' in base:
            if seq:
                out.append(Leaf(path, base, True))
                for i, item in enumerate(value):
                    out.extend(leaves(item, path + (i,)))
            else:
                out.extend(leaves(value, path))
        else:
            out.append(Leaf(path, base, seq))
    return out


def _get(msg, path):
    for p in path:
        msg = msg[p] if isinstance(p, int) else getattr(msg, p)
    return msg


def _set(msg, path, value) -> None:
    parent = _get(msg, path[:-1])
    if isinstance(path[-1], int):
        parent[path[-1]] = value
    else:
        setattr(parent, path[-1], value)


def _kinds(leaf: Leaf, constants: set[str]) -> tuple[str, ...]:
    if leaf.path[-1] == 'stamp' and leaf.base == 'builtin_interfaces/Time':
        return STAMP_KINDS
    if leaf.sequence:
        if leaf.base in FLOATS:
            return ('array_nan', 'array_length', 'array_huge')
        return ('oversized',) if '/' in leaf.base else ()
    if leaf.base in FLOATS:
        return FLOAT_KINDS
    if leaf.base == 'uint8' and leaf.path[-1] in constants:
        return ('bad_enum', 'int_extreme')
    if leaf.base in INT_RANGES:
        return ('int_extreme',)
    if leaf.base == 'string':
        return ('string',)
    return ()


def _enum_fields(msg_class) -> set[str]:
    """uint8 fields with named constants (``STATE_IDLE`` -> ``state``), read off the class."""
    names = {n.lower() for n in dir(msg_class) if n.isupper() and not n.startswith('_')}
    return {f for f in msg_class.get_fields_and_field_types()
            if any(n.startswith(f + '_') for n in names)}


def _mutate(msg, leaf: Leaf, kind: str, rng: random.Random, constants: dict) -> None:
    value = _get(msg, leaf.path) if kind not in STAMP_KINDS else None
    if kind == 'nan':
        _set(msg, leaf.path, math.nan)
    elif kind == 'inf':
        _set(msg, leaf.path, rng.choice((math.inf, -math.inf)))
    elif kind == 'huge':
        big = 3e38 if leaf.base in ('float', 'float32') else 1e300
        _set(msg, leaf.path, rng.choice((big, -big)))
    elif kind == 'negative':
        _set(msg, leaf.path, -abs(float(value)) - 1.0)
    elif kind == 'int_extreme':
        lo, hi = INT_RANGES[leaf.base]
        _set(msg, leaf.path, rng.choice((lo, hi)))
    elif kind == 'bad_enum':
        known = constants.get(leaf.path[-1], set())
        _set(msg, leaf.path, rng.choice([v for v in range(256) if v not in known]))
    elif kind == 'array_nan':
        items = list(value) or [0.0]
        items[rng.randrange(len(items))] = math.nan
        _set(msg, leaf.path, items)
    elif kind == 'array_length':
        n = len(value)
        _set(msg, leaf.path, [0.1] * rng.choice([m for m in (0, 1, n - 1, n + 1, 2 * n + 3) if m >= 0 and m != n]))
    elif kind == 'array_huge':
        _set(msg, leaf.path, [0.01] * 10_000)
    elif kind == 'oversized':
        items = list(value)
        _set(msg, leaf.path, (items * (OVERSIZED // max(1, len(items)) + 1))[:OVERSIZED] if items else [])
    elif kind == 'string':
        _set(msg, leaf.path, rng.choice(('cam_unknown', '', 'x' * 10_000, 'c\u00e4m\u2603',
                                         '../cam0', 'cam0 ')))
    elif kind == 'stamp_future':
        stamp = _get(msg, leaf.path)
        stamp.sec = min(stamp.sec + 100_000, INT_RANGES['int32'][1])
    elif kind == 'stamp_past':
        stamp = _get(msg, leaf.path)
        stamp.sec, stamp.nanosec = 0, 0
    elif kind == 'stamp_bad_ns':
        _get(msg, leaf.path).nanosec = rng.choice((1_000_000_000, INT_RANGES['uint32'][1]))
    else:
        raise ValueError(f'unknown mutation {kind!r}')


class Mutator:
    """Malformed variants of ``template()`` (a fresh valid message each call, e.g. stamped now)."""

    def __init__(self, template, rng: random.Random):
        self.template = template
        self.rng = rng
        sample = template()
        self.msg_class = type(sample)
        self.constants: dict[str, set[int]] = {}
        classes = {type(sample)}
        for leaf in leaves(sample):
            if '/' in leaf.base:
                classes.add(type(_get(sample, leaf.path)[0]) if leaf.sequence and _get(sample, leaf.path)
                            else type(_get(sample, leaf.path)))
        for cls in classes:
            for f in _enum_fields(cls):
                self.constants.setdefault(f, set()).update(
                    getattr(cls, n) for n in dir(cls) if n.startswith(f.upper() + '_'))
        self.choices = [(leaf, kind) for leaf in leaves(sample)
                        for kind in _kinds(leaf, set(self.constants))]
        if not self.choices:
            raise ValueError(f'{self.msg_class.__name__}: nothing to mutate')

    def variant(self) -> Variant:
        leaf, kind = self.rng.choice(self.choices)
        # A wire round trip: a fresh copy of the template, and proof that the variant could
        # arrive over DDS as it is.
        msg = self.template()
        _mutate(msg, leaf, kind, self.rng, self.constants)
        msg = deserialize_message(serialize_message(msg), self.msg_class)
        return Variant(kind, leaf.name, msg)

    def variants(self, n: int):
        for _ in range(n):
            yield self.variant()
