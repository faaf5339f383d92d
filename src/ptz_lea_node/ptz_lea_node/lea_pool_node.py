"""lea_pool: several cameras' Local Executor Agents in ONE process, on ONE executor.

    lea_pool CAM [CAM ...] [--camera-params CAM=FILE]... [--executor events|single] [--ros-args ...]

Each CAM gets a ``LeaNode`` named ``lea_node`` in the namespace ``/CAM``: the same topics,
parameters and behaviour as one ``lea_node`` process per camera (``lea_node --ros-args -r
__ns:=/CAM``), at the cost of one Python interpreter, one DDS participant and one executor for
all of them. The process-wide ``--ros-args`` (``--params-file``, ``-p``) reach every camera; a
parameter file's ``/CAM/lea_node:`` section reaches that camera only, and ``--camera-params
CAM=FILE`` adds a parameter file for one camera. ``scripts/launch_sim.sh --pooled`` runs it.

The executor is rclpy's events executor (``--executor events``, the default; ``single`` is
rclpy's SingleThreadedExecutor, which every other node uses): a single-threaded executor
rebuilds its wait set from all the nodes' entities every time it wakes, which cost a 16-camera
pool about half its time (``ptz_common.ros.spin.spin_node``). For the same reason one timer
ticks every LEA (``LeaNode.on_tick``, at the period each would tick alone) instead of one 50 Hz
timer per LEA.
"""
from __future__ import annotations

import argparse
import os
import re
import sys

import rclpy
from ptz_common.ros.spin import init_for_clean_shutdown, spin_node
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args

from .lea_node import TICK_PERIOD, LeaNode

_NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')


class _Parser(argparse.ArgumentParser):
    def error(self, message):   # one line, exit 2
        print(f'lea_pool: error: {message}', file=sys.stderr, flush=True)
        raise SystemExit(2)


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = _Parser(prog='lea_pool', description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('cameras', nargs='+', metavar='CAM', help='camera ids; one LEA in /CAM each')
    p.add_argument('--camera-params', action='append', default=[], metavar='CAM=FILE',
                   help='a ROS parameter file for one camera only (repeatable)')
    p.add_argument('--executor', choices=('events', 'single'), default='events',
                   help="rclpy's EventsExecutor (default: less overhead with many nodes) or "
                        'its SingleThreadedExecutor')
    ns = p.parse_args(argv)
    for cam in ns.cameras:
        if not _NAME.match(cam):
            p.error(f"camera id '{cam}' is not a ROS name (letters, digits, _; a letter first)")
    if len(set(ns.cameras)) != len(ns.cameras):
        p.error(f'camera ids repeat: {ns.cameras}')
    files: dict[str, list[str]] = {}
    for item in ns.camera_params:
        cam, sep, path = item.partition('=')
        if not sep or not path:
            p.error(f"--camera-params takes CAM=FILE, got '{item}'")
        if cam not in ns.cameras:
            p.error(f"--camera-params: '{cam}' is not one of the cameras {ns.cameras}")
        if not os.path.isfile(path):
            p.error(f"--camera-params: '{path}' is not a file")
        files.setdefault(cam, []).append(path)
    ns.files = files
    return ns


def make_nodes(cameras, files) -> list[LeaNode]:
    """One LeaNode per camera, in /<cam>; destroys the ones built so far if one fails."""
    nodes: list[LeaNode] = []
    try:
        for cam in cameras:
            cli = ['--ros-args'] + [a for f in files.get(cam, ()) for a in ('--params-file', f)]
            nodes.append(LeaNode(namespace=f'/{cam}', cli_args=cli if len(cli) > 1 else None,
                                 tick_timer=False))
    except BaseException:
        for node in nodes:
            node.destroy_node()
        raise
    return nodes


def tick_all(nodes: list[LeaNode]):
    """One timer on the first node that ticks every node, in camera order."""
    def tick():
        for node in nodes:
            node.on_tick()
    return nodes[0].create_timer(TICK_PERIOD, tick)


def main(args=None) -> None:
    argv = sys.argv if args is None else args
    opts = parse_args(remove_ros_args(argv)[1:])
    # Not rclpy.init / rclpy.spin: their signal handling races the main thread at shutdown
    # (ptz_common.ros.spin explains).
    init_for_clean_shutdown(args=argv)
    nodes: list[LeaNode] = []
    try:
        nodes = make_nodes(opts.cameras, opts.files)
        tick_all(nodes)
        nodes[0].get_logger().info(f'lea_pool: {len(nodes)} LEAs on one executor: '
                                   f'{", ".join(opts.cameras)}')
        spin_node(*nodes, events=opts.executor == 'events')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError) as exc:
        # Bad parameters or weights: one clear line, no traceback.
        print(f'lea_pool: error: {exc}', flush=True)
        raise SystemExit(2)
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
