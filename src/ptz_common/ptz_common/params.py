"""Node parameters in their declared types, with errors that name the parameter.

Every node declares its parameters with dynamic typing and coerces each value to its default's
type here, so an integer given for a double (``pan_max:=1``) is accepted and a string given for
a number is refused with ``parameter <name>: expected <type> ...``. ROS-free, so node configs
can be built and tested without rclpy."""
from __future__ import annotations


class ParameterError(ValueError):
    """A parameter of the wrong type or out of range; the message names it."""


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def coerce(name: str, value, default):
    """``value`` in the type of ``default`` (bool, int, float, str, or a list/tuple of numbers
    or strings, returned as the default's container type)."""
    if isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f'parameter {name}: expected a list like {list(default)!r}, got {value!r}')
        element = type(default[0]) if default else float
        out = []
        for v in value:
            if element is float and _number(v):
                out.append(float(v))
            elif isinstance(v, element) and not isinstance(v, bool):
                out.append(v)
            else:
                raise ParameterError(f'parameter {name}: expected a list of {element.__name__} '
                                     f'like {list(default)!r}, got {value!r}')
        return type(default)(out)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ParameterError(f'parameter {name}: expected true or false, got {value!r}')
        return value
    if isinstance(default, float):
        if not _number(value):
            raise ParameterError(f'parameter {name}: expected float like {default!r}, got {value!r}')
        return float(value)
    if isinstance(default, int):
        if not isinstance(value, int) or isinstance(value, bool):
            raise ParameterError(f'parameter {name}: expected int like {default!r}, got {value!r}')
        return value
    if not isinstance(value, type(default)):
        raise ParameterError(f'parameter {name}: expected {type(default).__name__} like '
                             f'{default!r}, got {value!r}')
    return value


def dataclass_defaults(cls) -> dict:
    """Field name -> default of a node's config dataclass (what the node declares)."""
    from dataclasses import MISSING, fields
    return {f.name: (f.default_factory() if f.default is MISSING else f.default)
            for f in fields(cls)}


def config_from_values(cls, values: dict, node: str):
    """A validated ``cls`` from parameter values (missing ones keep their defaults), each coerced
    to its default's type; ValueError names every bad or unknown parameter of ``node``."""
    defaults = dataclass_defaults(cls)
    unknown = sorted(set(values) - set(defaults))
    if unknown:
        raise ValueError(f'{node} parameters: unknown {unknown}')
    cfg = cls(**{name: coerce(name, values[name], defaults[name]) for name in values})
    cfg.validate()
    return cfg
