"""The workspace's rosbags typestore: ROS 2 Jazzy's standard types plus ptz_interfaces.

rosbags ships the Jazzy standard interfaces (std, geometry, sensor, diagnostic, ... msgs) but not
ours, so the ptz_interfaces messages are parsed from their ``.msg`` files. Those are read from
the *installed* share directory found on ``AMENT_PREFIX_PATH`` (what ``install/setup.bash``
sets), so a bag's schema and type hash describe exactly the definitions the running nodes were
generated from; a test checks that rosbags' RIHS01 hashes equal rosidl's.
"""
from __future__ import annotations

import os
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

# Interface packages of this workspace whose messages the standard store lacks.
WORKSPACE_INTERFACES = ('ptz_interfaces',)


class TypestoreError(RuntimeError):
    """The workspace's message definitions cannot be found or parsed."""


class UnknownTypeError(LookupError):
    """A message type the typestore does not know."""

    def __init__(self, msgtype: str, where: str = ''):
        self.msgtype = msgtype
        super().__init__(f'message type {msgtype}{where} is not known to the typestore '
                         f'(ROS 2 Jazzy standard types and {", ".join(WORKSPACE_INTERFACES)})')


def interface_msg_dir(package: str, prefixes: str | None = None) -> Path:
    """The installed ``share/<package>/msg`` directory on ``AMENT_PREFIX_PATH``."""
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '') if prefixes is None else prefixes
    for prefix in filter(None, prefixes.split(os.pathsep)):
        msg_dir = Path(prefix) / 'share' / package / 'msg'
        if msg_dir.is_dir():
            return msg_dir
    raise TypestoreError(f'{package} messages not found on AMENT_PREFIX_PATH; '
                         'source install/setup.bash (or scripts/env.sh) first')


def types_from_msg_dir(package: str, msg_dir: Path) -> dict:
    """rosbags type definitions of every ``<msg_dir>/*.msg`` as ``<package>/msg/<Name>``."""
    types: dict = {}
    files = sorted(Path(msg_dir).glob('*.msg'))
    if not files:
        raise TypestoreError(f'no .msg files in {msg_dir}')
    for path in files:
        try:
            types.update(get_types_from_msg(path.read_text(), f'{package}/msg/{path.stem}'))
        except Exception as exc:  # rosbags raises its own parser errors; name the file instead
            raise TypestoreError(f'cannot parse {path}: {exc}') from None
    return types


def build_typestore(msg_dirs: dict[str, Path] | None = None) -> Typestore:
    """A fresh Jazzy typestore with our interfaces registered.

    ``msg_dirs`` maps package -> directory of ``.msg`` files; by default each package of
    ``WORKSPACE_INTERFACES`` is looked up on ``AMENT_PREFIX_PATH``. Each call builds a new store
    (a few milliseconds), so a reader that registers a bag's own definitions cannot change what
    another caller's store knows.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    if msg_dirs is None:
        msg_dirs = {pkg: interface_msg_dir(pkg) for pkg in WORKSPACE_INTERFACES}
    types: dict = {}
    for package, msg_dir in msg_dirs.items():
        types.update(types_from_msg_dir(package, msg_dir))
    store.register(types)
    return store


def knows(store: Typestore, msgtype: str) -> bool:
    return msgtype in store.fielddefs


def require_known(store: Typestore, msgtype: str, where: str = '') -> None:
    if not knows(store, msgtype):
        raise UnknownTypeError(msgtype, where)


def type_hash(store: Typestore, msgtype: str) -> str:
    """The RIHS01 type hash (``RIHS01_<hex>``) ROS 2 Jazzy computes for ``msgtype``."""
    require_known(store, msgtype)
    return store.hash_rihs01(msgtype)
