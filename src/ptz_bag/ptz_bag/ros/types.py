"""Python message classes of ROS type names (``pkg/msg/Name``), with one-line errors."""
from __future__ import annotations

import importlib

from ..typestore import UnknownTypeError


def message_class(msgtype: str, where: str = ''):
    """The generated class of ``msgtype``; UnknownTypeError when it is not installed."""
    parts = msgtype.split('/')
    if len(parts) != 3 or not all(parts):
        raise UnknownTypeError(msgtype, where)
    package, kind, name = parts
    try:
        cls = getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError):
        raise LookupError(f'message type {msgtype}{where} is not installed in this ROS '
                          'environment (source install/setup.bash)') from None
    return cls
