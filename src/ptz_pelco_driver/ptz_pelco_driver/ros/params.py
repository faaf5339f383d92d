"""Declaring parameters from a spec table and reading them back with clear errors.

Every parameter is declared with its description and dynamic typing, then coerced to its
default's type by ``ptz_common.params.coerce``, so an integer given for a double (``pan_max:=1``) is accepted and a string
given for a number is refused with a message that names the parameter and the expected type."""
from __future__ import annotations

from dataclasses import dataclass

from ptz_common.params import ParameterError, coerce
from rcl_interfaces.msg import ParameterDescriptor


# A parameter is missing, of the wrong type or out of range; the message names it.
ConfigError = ParameterError


@dataclass(frozen=True)
class Spec:
    name: str
    default: object          # bool, int, float, str, or a tuple of float / str
    description: str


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
    return coerce(name, p.value, spec.default)


def declare_all(node, specs, prefix: str = '', defaults: dict | None = None) -> dict:
    return {s.name: declare(node, s, prefix, (defaults or {}).get(s.name)) for s in specs}
