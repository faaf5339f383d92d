"""play: publish a rosbag2 bag's messages again, as recorded or as fast as possible.

    play BAG [--rate R | --fast] [--topics ...] [--remap /from:=/to ...] [--loop]
             [--wait-subscribers [--wait-timeout S]] [--qos-depth N] [--clock [HZ]]

Everything that can be wrong with the input (the bag, topics, remaps, types) is checked before
DDS starts (``playback.plan_topics``), so bad input costs no discovery time. Messages go out as
the recorded CDR bytes (``publish(bytes)``), so they arrive byte for byte as recorded.
"""
from __future__ import annotations

import functools
import sys
import time

import rclpy
from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.exceptions import InvalidTopicNameException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.validate_full_topic_name import validate_full_topic_name
from rosbags.interfaces import QosReliability
from rosgraph_msgs.msg import Clock

from .bag_io import BagError, BagReader
from .options import (UsageError, check_topic_names, fail, parse_remaps, play_parser,
                      split_ros_args)
from .playback import Pacer, PlayTopic, plan_topics, sleep_until
from .qos import describe
from .ros.qos import profile
from .ros.types import message_class
from .typestore import TypestoreError, build_typestore

PROG = 'play'
ACK_TIMEOUT = Duration(seconds=2)   # per queue-full in --fast; a dead subscriber costs this much


class PlayTimeout(RuntimeError):
    """--wait-subscribers gave up (exit code 1: the input was fine, the graph was not)."""


class Player(Node):
    def __init__(self, plan: list[PlayTopic], classes: dict[str, type], depth: int,
                 clock: bool = False):
        super().__init__('ptz_bag_play')
        self.plan = plan
        self.depth = depth
        # Reliable keep-last 1: a sim-time node needs the latest time, never a backlog of them.
        self.clock_pub = self.create_publisher(
            Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)) \
            if clock else None
        self.pubs = {}
        for topic in plan:
            self.pubs[topic.source] = self.create_publisher(
                classes[topic.source], topic.target,
                profile(topic.reliability, topic.durability, depth))
            if not topic.qos_agreed:
                chosen = describe(topic.reliability, topic.durability)
                self.get_logger().warning(f'{topic.source}: its publishers offered different '
                                          f'QoS; playing {chosen}')
        self.sent = 0   # kept here, not returned: a Ctrl-C may end play() mid-way
        self._unacked = dict.fromkeys(self.pubs, 0)
        self._reliable = {t.source for t in plan if t.reliability == QosReliability.RELIABLE}

    def wait_for_subscribers(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while True:
            missing = [t.target for t in self.plan
                       if self.pubs[t.source].get_subscription_count() < 1]
            if self.clock_pub is not None and self.clock_pub.get_subscription_count() < 1:
                missing.append('/clock')
            if not missing:
                return
            if time.monotonic() > deadline:
                raise PlayTimeout(f'no subscriber on {", ".join(missing)} within {timeout:g} s')
            if not sleep_until(time.monotonic() + 0.05, rclpy.ok):
                return

    def publish(self, topic: str, data, throttle: bool) -> None:
        pub = self.pubs[topic]
        if throttle and topic in self._reliable:
            # Keep-last queues overwrite what is not yet acknowledged: as fast as possible
            # means as fast as the subscribers take it, a queue-full at a time.
            if self._unacked[topic] >= self.depth:
                pub.wait_for_all_acked(ACK_TIMEOUT)
                self._unacked[topic] = 0
            self._unacked[topic] += 1
        pub.publish(data if isinstance(data, bytes) else bytes(data))
        self.sent += 1

    def publish_clock(self, bag_time_ns: int) -> None:
        if self.clock_pub is not None:
            sec, nanosec = divmod(int(bag_time_ns), 1_000_000_000)
            self.clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=nanosec)))

    def flush(self) -> None:
        """Let reliable subscribers acknowledge the tail before the process goes away."""
        if not rclpy.ok():
            return  # interrupted: nothing is owed, and the context can no longer wait
        for topic in self._reliable:
            self.pubs[topic].wait_for_all_acked(ACK_TIMEOUT)


def play(node: Player, reader: BagReader, pacer: Pacer, loop: bool,
         clock_period: float | None = None) -> None:
    """Publish the plan's messages, once or until shutdown with ``loop``; with
    ``clock_period``, /clock follows the bag time (every period, and before each message)."""
    sources = [t.source for t in node.plan]
    slice_s = 0.05 if clock_period is None else min(0.05, clock_period)
    while rclpy.ok():
        started = False
        for msg in reader.messages(sources):
            if not started:
                pacer.start(msg.timestamp_ns)
                started = True
            # Capped at the next message's time: a slice that overslept must not move the
            # clock past it and then back.
            tick = None if clock_period is None else functools.partial(
                _tick, node, pacer, msg.timestamp_ns)
            if not sleep_until(pacer.due(msg.timestamp_ns), rclpy.ok, slice_s, tick=tick):
                return
            # The clock first, so a sim-time node's time has normally reached the message's
            # when the message arrives (DDS does not order deliveries across topics).
            node.publish_clock(msg.timestamp_ns)
            node.publish(msg.topic, msg.data, throttle=pacer.fast)
        if not loop or not started:
            break


def _tick(node: Player, pacer: Pacer, next_ns: int) -> None:
    node.publish_clock(min(pacer.bag_time_ns(), next_ns))


def prepare(opts) -> tuple[BagReader, list[PlayTopic], dict[str, type]]:
    """Open the bag and check every input; UsageError, BagError or LookupError if bad."""
    remaps = parse_remaps(opts.remap)
    if opts.topics is not None:
        check_topic_names(opts.topics)
    reader = BagReader(opts.bag, build_typestore())
    plan = plan_topics(reader.topics, reader.typestore, opts.topics, remaps)
    if opts.clock is not None and any(t.target == '/clock' for t in plan):
        raise UsageError('--clock and the bag\'s /clock topic would both publish /clock '
                         '(leave it out with --topics or remap it)')
    classes = {}
    for topic in plan:
        try:
            validate_full_topic_name(topic.target)
        except InvalidTopicNameException as exc:
            raise UsageError(f'invalid topic name {topic.target!r}: '
                             f'{str(exc).splitlines()[0].rstrip(": ")}') from None
        classes[topic.source] = message_class(topic.msgtype, f' of {topic.source}')
    return reader, plan, classes


def main(args=None) -> None:
    ours, ros_args = split_ros_args((sys.argv if args is None else args)[1:])
    opts = play_parser().parse_args(ours)
    try:
        reader, plan, classes = prepare(opts)
    except (UsageError, BagError, TypestoreError, LookupError) as exc:
        fail(PROG, str(exc))
    pacer = Pacer(rate=opts.rate, fast=opts.fast)
    total = sum(t.count for t in plan)
    print(f'{PROG}: {opts.bag}: {total} messages on {len(plan)} topics'
          f'{", fast" if opts.fast else f", rate {opts.rate:g}"}', flush=True)

    rclpy.init(args=['play', *ros_args])
    node = None
    code = 0
    started = time.monotonic()
    try:
        node = Player(plan, classes, opts.qos_depth, clock=opts.clock is not None)
        if opts.wait_subscribers:
            node.wait_for_subscribers(opts.wait_timeout)
        time.sleep(opts.delay)
        started = time.monotonic()
        play(node, reader, pacer, opts.loop, None if opts.clock is None else 1.0 / opts.clock)
        node.flush()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except PlayTimeout as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr, flush=True)
        code = 1
    except BagError as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr, flush=True)
        code = 2
    except Exception:
        # A Ctrl-C shuts the context down under a publish or an acknowledgement wait, which
        # then fails with rcl's "context is invalid"; that is an interruption, anything else
        # is a bug and keeps its traceback.
        if rclpy.ok():
            raise
    finally:
        sent = node.sent if node is not None else 0
        if node is not None:
            node.destroy_node()
        reader.close()
        rclpy.try_shutdown()
    if code == 0:
        print(f'{PROG}: published {sent} messages in {time.monotonic() - started:.3f} s',
              flush=True)
    raise SystemExit(code)


if __name__ == '__main__':
    main()
