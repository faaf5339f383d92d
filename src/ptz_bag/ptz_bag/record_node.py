"""record: subscribe to topics as they appear and write what arrives to an MCAP rosbag2 bag.

    record -o OUT_DIR --topics /a /b [--all] [--duration S] [--qos-depth N]

The node only wires the graph to a ``bag_io.BagWriter``: the type comes from the publishers
(``get_topic_names_and_types``), the subscription QoS from ``qos.request_for_offers`` over their
offered profiles (which the bag records), and each message is stored as the raw bytes the
subscription took (``raw=True``), stamped with the rmw receive time.

/diagnostics at 1 Hz (``ptz_bag_record: bag``): messages written, the rate of each topic, the
topics asked for that have not appeared (WARN while there are any) and those gone silent, and
per topic the messages its publisher sent that never arrived (``sequence.SequenceCheck``; WARN
once there are any); at exit one ``record: sequence check {json}`` line with the same.
"""
from __future__ import annotations

import functools
import json
import signal
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from ptz_common.input_rates import InputRates
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .bag_io import BagError, BagWriter
from .options import UsageError, check_topic_names, fail, record_parser, split_ros_args
from .qos import describe, request_for_offers
from .sequence import SequenceCheck
from .ros.qos import offered_qos, profile
from .ros.types import message_class
from .typestore import TypestoreError, UnknownTypeError, build_typestore, knows, type_hash

PROG = 'record'


class RecordError(RuntimeError):
    """A topic that cannot be recorded as asked (exit code 2)."""


class Recorder(Node):
    def __init__(self, writer: BagWriter, topics: list[str], record_all: bool,
                 depth: int, discovery_period: float, diagnostics: bool = True):
        super().__init__('ptz_bag_record')
        self.writer = writer
        self.wanted = list(dict.fromkeys(topics))
        self.record_all = record_all
        self.depth = depth
        self.counts: dict[str, int] = {}
        self._subs = {}
        self._skipped: set[str] = set()
        self._announced_wait = False
        self.rates = InputRates(expected=self.wanted)
        self.sequences: dict[str, SequenceCheck] = {}
        self.discover()
        self.create_timer(discovery_period, self.discover)
        if diagnostics:
            self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
            self.create_timer(1.0, self.publish_diagnostics)

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        missing = [n for n in self.wanted if n not in self._subs]
        st = DiagnosticStatus(name=f'{self.get_name()}: bag', hardware_id='ptz_bag')
        st.level = DiagnosticStatus.WARN if missing else DiagnosticStatus.OK
        st.message = (f'{self.writer.message_count} messages on {len(self._subs)} topics'
                      + (f'; waiting for {", ".join(missing)}' if missing else ''))
        missed = {t: c.missing for t, c in self.sequences.items() if c.missing}
        if missed:
            st.level = DiagnosticStatus.WARN
            st.message += '; missing: ' + ', '.join(f'{t} {n}' for t, n in sorted(missed.items()))
        st.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('messages', self.writer.message_count), ('topics', len(self._subs)),
            ('waiting_for', ' '.join(missing) or 'none'), *self.rates.values(now),
            *((f'missing_{t}', c.missing) for t, c in sorted(self.sequences.items())))]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(arr)

    def discover(self) -> None:
        graph = dict(self.get_topic_names_and_types())
        names = list(self.wanted)
        if self.record_all:
            names += sorted(n for n in graph if not _hidden(n))
        for name in dict.fromkeys(names):
            if name in self._subs or name in self._skipped or name not in graph:
                continue
            self._subscribe(name, graph[name])
        missing = [n for n in self.wanted if n not in self._subs]
        if missing and not self._announced_wait:
            self.get_logger().info(f'waiting for {", ".join(missing)} to appear')
            self._announced_wait = True

    def _subscribe(self, name: str, types: list[str]) -> None:
        # Not this node's own /diagnostics publisher: its QoS is not what others offer.
        publishers = [p for p in self.get_publishers_info_by_topic(name)
                      if (p.node_name, p.node_namespace) != (self.get_name(), self.get_namespace())]
        if not publishers:
            return  # only subscribers (or this recorder) so far: no type or QoS to match yet
        msgtype = publishers[0].topic_type
        if len(types) > 1:
            self.get_logger().warning(f'{name} has several types {types}; recording {msgtype}')
        publishers = [p for p in publishers if p.topic_type == msgtype]
        try:
            cls = self._checked_class(name, msgtype, publishers)
        except RecordError as exc:
            if name in self.wanted:
                raise
            self.get_logger().warning(f'skipping {exc}')   # --all records what it can
            self._skipped.add(name)
            return
        offers = [offered_qos(p.qos_profile) for p in publishers]
        reliability, durability = request_for_offers(offers)
        self.writer.add_topic(name, msgtype, offers)
        self.counts[name] = 0
        # A partial with two free arguments: rclpy hands the message info (receive time) only to
        # callbacks that cannot be called with the message alone.
        self._subs[name] = self.create_subscription(
            cls, name, functools.partial(self._on_message, name),
            profile(reliability, durability, self.depth), raw=True)
        qos_text = describe(reliability, durability)
        self.get_logger().info(f'recording {name} ({msgtype}, {qos_text}, '
                               f'{len(publishers)} publisher(s))')

    def _checked_class(self, name: str, msgtype: str, publishers) -> type:
        """The message class of ``msgtype``; RecordError if the bag could not describe it."""
        store = self.writer.typestore
        if not knows(store, msgtype):
            raise RecordError(f'{name}: {UnknownTypeError(msgtype)}')
        ours = type_hash(store, msgtype)
        for pub in publishers:
            theirs = str(pub.topic_type_hash)
            # An unset hash (version -1/0: an rmw that does not announce one) proves nothing.
            if theirs.startswith('RIHS01_') and theirs != ours:
                raise RecordError(f'{name}: the publisher\'s {msgtype} ({theirs[:19]}...) is not '
                                  f'the definition installed here ({ours[:19]}...); its bytes '
                                  'would be recorded under the wrong schema')
        try:
            return message_class(msgtype, f' of {name}')
        except LookupError as exc:
            raise RecordError(str(exc)) from None

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        stamp = info.get('received_timestamp') or time.time_ns()
        self.writer.write(topic, stamp, data)
        self.counts[topic] += 1
        self.rates.heard(topic, time.monotonic())
        self.sequences.setdefault(topic, SequenceCheck()).add(
            info.get('publication_sequence_number'), info.get('source_timestamp'), stamp)


def _hidden(name: str) -> bool:
    return any(part.startswith('_') for part in name.split('/'))


def main(args=None) -> None:
    ours, ros_args = split_ros_args((sys.argv if args is None else args)[1:])
    opts = record_parser().parse_args(ours)
    try:
        check_topic_names(opts.topics)
        if not opts.topics and not opts.record_all:
            raise UsageError('nothing to record: give --topics and/or --all')
        writer = BagWriter(opts.output, build_typestore()).open()
    except (UsageError, BagError, TypestoreError) as exc:
        fail(PROG, str(exc))

    # Our own handlers instead of rclpy's: Ctrl-C / SIGTERM only ask the loop to stop, so a
    # signal can never land inside a write and the bag is always closed after the last message.
    rclpy.init(args=['record', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    node = None
    error = None
    deadline = None if opts.duration is None else time.monotonic() + opts.duration
    try:
        node = Recorder(writer, opts.topics, opts.record_all, opts.qos_depth,
                        opts.discovery_period, opts.diagnostics)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop and (deadline is None or time.monotonic() < deadline):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (RecordError, BagError) as exc:
        error = str(exc)
    finally:
        counts = dict(node.counts) if node is not None else {}
        sequences = dict(node.sequences) if node is not None else {}
        if node is not None:
            node.destroy_node()
        if error is not None and writer.message_count == 0:
            writer.discard()  # an empty bag left behind would block the next try at OUT_DIR
        else:
            writer.close()
        rclpy.try_shutdown()
    if error is not None:
        fail(PROG, error)
    total = sum(counts.values())
    print(f'{PROG}: wrote {total} messages on {len(counts)} topics to {opts.output}', flush=True)
    if sequences:
        # One JSON line: per topic what the publishers' sequence numbers say was not recorded
        # (scripts/soak.py reads it).
        print(f'{PROG}: sequence check ' + json.dumps(
            {t: c.summary() for t, c in sorted(sequences.items())}, sort_keys=True), flush=True)


if __name__ == '__main__':
    main()
