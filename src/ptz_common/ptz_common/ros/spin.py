"""Clean stops on SIGINT / SIGTERM for every node process of the workspace.

    init_for_clean_shutdown(args=args)     # instead of rclpy.init(args=args)
    node = None
    try:
        node = MyNode()
        spin_node(node)                    # instead of rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()

Why not rclpy's own signal handlers: in Jazzy they act from two threads at once. Python's
handler raises KeyboardInterrupt in the main thread, and rclpy's deferred signal-handling thread
triggers the executors' SIGINT guard conditions and then shuts every context down
(``rclpy::shutdown_contexts``). The main thread, woken by that trigger, may meanwhile be
publishing, building its next wait set or already destroying its node, so the two threads'
rcl/RMW calls collide. Measured on this 2-core machine under load with a minimal node (a 50 Hz
publisher and a subscription), 40 rounds of 6 processes stopped by one SIGINT each: with
rclpy's handlers 24 of 240 stops ended in a traceback (``RCLError: failed to initialize wait
set: the given context is not valid``, ``Failed to publish: publisher's context is invalid``,
or ``RuntimeError: Unable to convert call argument``, a KeyboardInterrupt raised inside
pybind11's argument conversion); with this module 0 of 240. The lea_node segfaults of full
fresh-clone test runs (dmesg: all at one instruction of ``__rmw_trigger_guard_condition``,
librmw_fastrtps_shared_cpp.so+0x62a24, off the main thread, on a garbage guard-condition
pointer) fit the same concurrency at shutdown; they were not reproduced in isolation.

Here rclpy installs no signal handlers. SIGINT and SIGTERM only set a flag (pure Python, nothing
can fail in between); ``spin`` sees it within ``poll`` seconds, at a callback boundary, and
returns; the executor, the nodes and the context are then shut down by the main thread alone,
in order. A second signal while stopping changes nothing.
"""
from __future__ import annotations

import signal
import sys

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_stop = {'signal': None}


def _on_signal(signum, frame) -> None:
    _stop['signal'] = signal.Signals(signum).name


def stop_requested() -> str | None:
    """The name of the signal that asked this process to stop, or None."""
    return _stop['signal']


def init_for_clean_shutdown(args=None, context=None) -> None:
    """``rclpy.init`` without rclpy's signal handlers; SIGINT / SIGTERM make ``spin`` return."""
    _stop['signal'] = None
    for sig in STOP_SIGNALS:
        signal.signal(sig, _on_signal)
    rclpy.init(args=args, context=context, signal_handler_options=SignalHandlerOptions.NO)


def spin(executor, poll: float = 0.1) -> None:
    """Run ``executor`` until SIGINT / SIGTERM (see ``init_for_clean_shutdown``) or until its
    context is shut down; a signal is noticed within ``poll`` s plus the running callback."""
    while executor.context.ok() and _stop['signal'] is None:
        executor.spin_once(timeout_sec=poll)


def spin_node(*nodes, poll: float = 0.1, events: bool = False) -> None:
    """``spin`` an executor holding ``nodes``: rclpy's single-threaded one, or with ``events``
    rclpy's C++ EventsExecutor (``rclpy.experimental``; callbacks still run one at a time on
    this thread). The executor is shut down before this returns, so that the caller can destroy
    the nodes next.

    Why ``events`` exists: the single-threaded executor rebuilds its wait set from every entity
    of every node (subscriptions, timers, the parameter services, QoS event handlers) each time
    it wakes. lea_pool holds sixteen or more nodes and wakes hundreds of times a second: a
    cProfile of a 16-camera pool spent about half its time there, and with the events executor
    the same pool used about 40 % less CPU and processed more frames per camera (three A/B
    pairs on the shared 2-core machine at load 12-18; scripts/bench_graph.py measures the pool)."""
    executor = None
    if events:
        try:
            from rclpy.experimental import EventsExecutor
            executor = EventsExecutor(context=nodes[0].context)
        except ImportError:   # an rclpy older than the Jazzy release that brought it
            print('spin_node: this rclpy has no rclpy.experimental.EventsExecutor; using '
                  'SingleThreadedExecutor', file=sys.stderr, flush=True)
    if executor is None:
        executor = SingleThreadedExecutor(context=nodes[0].context)
    try:
        for node in nodes:
            executor.add_node(node)
        spin(executor, poll)
    finally:
        executor.shutdown()
