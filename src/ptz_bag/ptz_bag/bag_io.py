"""Writing and reading MCAP rosbag2 bags (rosbags underneath), ROS-free.

A bag is a directory with ``metadata.yaml`` and one ``<name>.mcap``, laid out as ``ros2 bag
record`` in Jazzy writes it (rosbag2 metadata version 9, MCAP with the ``ros2`` profile): every
channel carries its schema (the ``.msg`` text, so Foxglove decodes our types without our
workspace) and the publishers' ``offered_qos_profiles``; ``metadata.yaml`` adds the RIHS01 type
hash. Messages are CDR bytes as a subscriber received them; nothing is re-serialised on the way
in or out.
"""
from __future__ import annotations

import shutil
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.interfaces import Connection, ConnectionExtRosbag2, Qos
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.typesys import get_types_from_msg
from rosbags.typesys.store import Typestore

from .typestore import UnknownTypeError, build_typestore, require_known

# What Jazzy's rosbag2 writes; 8 on request, for tools that cannot read 9 yet.
DEFAULT_VERSION = 9


class BagError(RuntimeError):
    """A bag that cannot be written or read, with the reason in one line."""


@dataclass(frozen=True)
class TopicInfo:
    name: str
    msgtype: str
    count: int
    qos: list[Qos]
    type_hash: str = ''


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    timestamp_ns: int
    data: Any  # CDR bytes, or the rosbags message when read with deserialize=True


class BagWriter:
    """A new MCAP rosbag2 bag at ``path`` (a directory that must not exist yet).

    Use as a context manager, or ``open()`` / ``close()``. ``close()`` is what makes the bag
    readable (it writes the MCAP summary and ``metadata.yaml``), so the context manager closes
    on every exit, an exception or Ctrl-C included: what was written stays readable.
    """

    def __init__(self, path: str | Path, typestore: Typestore | None = None,
                 version: int = DEFAULT_VERSION):
        self.path = Path(path)
        self.typestore = typestore if typestore is not None else build_typestore()
        if self.path.exists():
            raise BagError(f'{self.path} exists already; a bag is always written to a new '
                           'directory')
        try:
            self._writer = Writer(self.path, version=version, storage_plugin=StoragePlugin.MCAP)
        except WriterError as exc:
            raise BagError(str(exc)) from None
        self._connections: dict[str, Connection] = {}
        self._open = False
        self.message_count = 0

    def open(self) -> BagWriter:
        try:
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f'cannot create bag {self.path}: {exc}') from None
        self._open = True
        return self

    @property
    def topics(self) -> dict[str, str]:
        return {name: conn.msgtype for name, conn in self._connections.items()}

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = ()) -> None:
        """Declare ``topic`` before writing to it; ``qos`` are the offered profiles to record."""
        if topic in self._connections:
            known = self._connections[topic].msgtype
            if known != msgtype:
                raise BagError(f'{topic} is already recorded as {known}, not {msgtype}')
            return
        require_known(self.typestore, msgtype, f' of {topic}')
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=self.typestore, offered_qos_profiles=list(qos))

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        try:
            conn = self._connections[topic]
        except KeyError:
            raise BagError(f'{topic} was not added to the bag') from None
        self._writer.write(conn, int(timestamp_ns), data)
        self.message_count += 1

    def close(self) -> None:
        if not self._open:
            return
        self._open = False
        self._writer.close()

    def discard(self) -> None:
        """Close and delete the bag (a recording that failed before it recorded anything)."""
        try:
            self.close()
        finally:
            shutil.rmtree(self.path, ignore_errors=True)

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, *exc) -> bool:
        self.close()
        return False


class BagReader:
    """A rosbag2 bag (directory with ``metadata.yaml``, or a bare ``.mcap`` file)."""

    def __init__(self, path: str | Path, typestore: Typestore | None = None):
        self.path = Path(path)
        self._typestore = typestore
        if not self.path.exists():
            raise BagError(f'no bag at {self.path}')
        if self.path.is_dir() and not (self.path / 'metadata.yaml').exists():
            raise BagError(f'{self.path} is not a rosbag2 bag (no metadata.yaml in it)')
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except (ReaderError, FileNotFoundError, OSError, KeyError, ValueError) as exc:
            raise BagError(f'cannot read bag {self.path}: {exc}') from None
        self._private: Typestore | None = None

    @property
    def typestore(self) -> Typestore:
        if self._typestore is None:
            self._typestore = build_typestore()
        return self._typestore

    @property
    def start_ns(self) -> int:
        return self._reader.start_time if self._reader.message_count else 0

    @property
    def end_ns(self) -> int:
        """Timestamp of the last message (rosbags' ``end_time`` is one past it)."""
        return self._reader.end_time - 1 if self._reader.message_count else 0

    @property
    def message_count(self) -> int:
        return self._reader.message_count

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Every topic in the bag; a topic recorded as several connections is listed once."""
        out: dict[str, TopicInfo] = {}
        for conn in self._reader.connections:
            ext = conn.ext
            qos = ext.offered_qos_profiles if isinstance(ext, ConnectionExtRosbag2) else []
            prev = out.get(conn.topic)
            if prev is not None and prev.msgtype != conn.msgtype:
                raise BagError(f'{conn.topic} has two types in {self.path}: '
                               f'{prev.msgtype} and {conn.msgtype}')
            out[conn.topic] = TopicInfo(
                name=conn.topic, msgtype=conn.msgtype,
                count=(prev.count if prev else 0) + conn.msgcount,
                qos=(prev.qos if prev else []) + list(qos), type_hash=conn.digest)
        return out

    def messages(self, topics: Iterable[str] | None = None,
                 deserialize: bool = False) -> Iterator[BagMessage]:
        """Messages in timestamp order (write order among equal timestamps).

        With ``deserialize`` each becomes a rosbags message; types the typestore does not know
        are decoded from the definitions the bag carries (bags from other workspaces).
        """
        wanted = None if topics is None else set(topics)
        conns = [c for c in self._reader.connections if wanted is None or c.topic in wanted]
        stores = self._decoders(conns) if deserialize else {}
        try:
            for conn, timestamp, raw in self._reader.messages(connections=conns):
                data = stores[conn.msgtype].deserialize_cdr(raw, conn.msgtype) if deserialize \
                    else raw
                yield BagMessage(conn.topic, conn.msgtype, timestamp, data)
        except ReaderError as exc:
            raise BagError(f'cannot read bag {self.path}: {exc}') from None

    def _decoders(self, conns: list[Connection]) -> dict[str, Typestore]:
        """msgtype -> the store that decodes it: the typestore, or for the bag's foreign types a
        private one (registering them into the caller's store would change what every other
        user of it sees)."""
        stores = {c.msgtype: self.typestore for c in conns}
        foreign = {c.msgtype: c for c in conns if c.msgtype not in self.typestore.fielddefs}
        if foreign and self._private is None:
            self._private = build_typestore()
        for msgtype, conn in foreign.items():
            if msgtype in self._private.fielddefs:
                continue
            try:
                self._private.register(get_types_from_msg(conn.msgdef.data, msgtype))
            except Exception:  # rosbags' parser errors: name the topic instead
                raise UnknownTypeError(msgtype, f' of {conn.topic} (its definition in the bag '
                                       'cannot be parsed)') from None
        stores.update(dict.fromkeys(foreign, self._private))
        return stores

    def close(self) -> None:
        self._reader.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False


def read_messages(path: str | Path, topics: Iterable[str] | None = None,
                  deserialize: bool = False,
                  typestore: Typestore | None = None) -> Iterator[BagMessage]:
    """Every message of the bag at ``path`` (optionally only ``topics``), in timestamp order."""
    with BagReader(path, typestore) as reader:
        yield from reader.messages(topics, deserialize)
