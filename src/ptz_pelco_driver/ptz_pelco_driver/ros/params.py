"""Declaring parameters from a spec table and reading them back with clear errors.

Every parameter is declared with its description and dynamic typing, then coerced to its
default's type here, so an integer given for a double (``pan_max:=1``) is accepted and a string
given for a number is refused with a message that names the parameter and the expected type."""
from __future__ import annotations

from dataclasses import dataclass

from rcl_interfaces.msg import ParameterDescriptor


class ConfigError(ValueError):
    """A parameter is missing, of the wrong type or out of range; the message names it."""


@dataclass(frozen=True)
class Spec:
    name: str
    default: object          # bool, int, float, str, or a tuple of float / str
    description: str


def _coerce(name: str, value, default):
    kind = type(default)
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f'parameter {name}: expected a list, got {value!r}')
        element = type(default[0]) if default else float
        out = []
        for v in value:
            if element is float and isinstance(v, (int, float)) and not isinstance(v, bool):
                out.append(float(v))
            elif isinstance(v, element) and not isinstance(v, bool):
                out.append(v)
            else:
                raise ConfigError(f'parameter {name}: expected a list of {element.__name__}, got {value!r}')
        return tuple(out)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is bool and not isinstance(value, bool):
        raise ConfigError(f'parameter {name}: expected true or false, got {value!r}')
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise ConfigError(f'parameter {name}: expected {kind.__name__}, got {value!r}')
    return value


def declare(node, spec: Spec, prefix: str = '', default=None):
    """Declare ``prefix + spec.name`` (default: ``default`` if given, else spec.default) and
    return its coerced value."""
    name = prefix + spec.name
    value = spec.default if default is None else default
    param_default = list(value) if isinstance(value, tuple) else value
    try:
        p = node.declare_parameter(name, param_default, ParameterDescriptor(
            description=spec.description, dynamic_typing=True))
    except Exception as err:   # rclpy raises several exception types for bad overrides
        raise ConfigError(f'parameter {name}: {err}') from None
    return _coerce(name, p.value, spec.default)


def declare_all(node, specs, prefix: str = '', defaults: dict | None = None) -> dict:
    return {s.name: declare(node, s, prefix, (defaults or {}).get(s.name)) for s in specs}
