"""Command lines of ``record`` and ``play``, ROS-free so that --help and bad options answer
without starting DDS.

Bad input exits with code 2 and exactly one line (``<prog>: error: <why>``): argparse's own
error output (usage plus message) is cut to that line, so scripts and tests can rely on it.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


class UsageError(ValueError):
    """Bad input found after parsing (a remap, a topic name, a bag's content)."""


def fail(prog: str, message: str, code: int = 2) -> None:
    """Print one error line and exit (never a traceback)."""
    print(f'{prog}: error: {message}', file=sys.stderr, flush=True)
    raise SystemExit(code)


class _OneLineParser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse: print usage + message and exit 2
        fail(self.prog, f'{message} (see --help)')


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text}')
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not (value >= 0.0 and value < float('inf')):
        raise argparse.ArgumentTypeError(f'must be a finite number >= 0, got {text}')
    return value


def _depth(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be >= 1, got {text}')
    return value


def record_parser() -> argparse.ArgumentParser:
    p = _OneLineParser(
        prog='record',
        description='Record topics to an MCAP rosbag2 bag (what `ros2 bag record -s mcap` '
                    'writes; Foxglove and `ros2 bag info/play` open it). Each topic is '
                    'subscribed once a publisher of it appears, with the type that publisher '
                    'announces and a QoS every publisher satisfies; their offered QoS is '
                    'recorded. Messages are stored as published (CDR bytes) with their receive '
                    'time. Ctrl-C or SIGTERM stops and closes the bag.',
        epilog='Example: record -o out/run1 --topics /cam0/ptz/state /gpa/assignments '
               '--duration 60. ROS arguments go after --ros-args.')
    p.add_argument('-o', '--output', required=True, metavar='OUT_DIR',
                   help='bag directory to create; it must not exist yet')
    p.add_argument('--topics', nargs='+', default=[], metavar='TOPIC',
                   help='absolute topic names to record; recording waits for each to appear')
    p.add_argument('--all', action='store_true', dest='record_all',
                   help='also record every topic that appears (hidden /_... topics excepted); '
                        'topics of types the typestore does not know are skipped with a warning')
    p.add_argument('--duration', type=_positive, default=None, metavar='S',
                   help='stop after S seconds (default: until Ctrl-C or SIGTERM)')
    p.add_argument('--qos-depth', type=_depth, default=100, metavar='N',
                   help='keep-last depth of each subscription, the backlog a slow disk may '
                        'build before messages drop (default: 100)')
    p.add_argument('--discovery-period', type=_positive, default=0.2, metavar='S',
                   help='how often the graph is checked for new topics (default: 0.2)')
    p.add_argument('--no-diagnostics', action='store_false', dest='diagnostics',
                   help="publish no /diagnostics of the recorder's own (by default it reports, at "
                        '1 Hz, messages written, topic rates, topics waited for and messages '
                        'lost; a recording of /diagnostics then holds those reports too)')
    return p


def play_parser() -> argparse.ArgumentParser:
    p = _OneLineParser(
        prog='play',
        description='Play an MCAP (or sqlite3) rosbag2 bag back: every message is published '
                    'as its recorded bytes, with the recorded QoS (reliability and durability), '
                    'at the recorded timing scaled by --rate, or as fast as possible in order '
                    'with --fast.',
        epilog='Example: play out/run1 --fast --wait-subscribers --topics /cam0/detections '
               '--remap /cam0/detections:=/replay/detections. ROS arguments go after '
               '--ros-args.')
    p.add_argument('bag', metavar='BAG', help='bag directory (or a single .mcap file)')
    timing = p.add_mutually_exclusive_group()
    timing.add_argument('--rate', type=_positive, default=1.0, metavar='R',
                        help='time scale: 2 plays twice as fast, 0.5 half as fast (default: 1)')
    timing.add_argument('--fast', action='store_true',
                        help='ignore timestamps and publish as fast as possible, in order; each '
                             'reliable publisher waits for its subscribers to acknowledge a '
                             'queue-full of messages before sending more, so nothing is '
                             'overwritten in its queue')
    p.add_argument('--topics', nargs='+', default=None, metavar='TOPIC',
                   help='play only these topics of the bag (default: all)')
    p.add_argument('--remap', nargs='+', default=[], metavar='FROM:=TO',
                   help='publish the bag topic FROM on topic TO instead (absolute names)')
    p.add_argument('--loop', action='store_true',
                   help='start over at the end, until Ctrl-C (default: play once)')
    p.add_argument('--wait-subscribers', action='store_true',
                   help='before publishing, wait until every played topic has a subscriber '
                        '(narrow the topics with --topics)')
    p.add_argument('--wait-timeout', type=_positive, default=30.0, metavar='S',
                   help='give up on --wait-subscribers after S seconds, exit code 1 '
                        '(default: 30)')
    p.add_argument('--delay', type=_seconds, default=0.0, metavar='S',
                   help='wait S seconds before the first message, after --wait-subscribers: a '
                        'subscriber the player has matched may not yet have matched the player '
                        'and would miss the first messages (ros2 bag play --delay; default: 0)')
    p.add_argument('--qos-depth', type=_depth, default=10, metavar='N',
                   help='keep-last depth of each publisher (default: 10, ROS 2\'s default)')
    p.add_argument('--clock', type=_positive, nargs='?', const=40.0, default=None, metavar='HZ',
                   help='also publish the bag time on /clock (rosgraph_msgs/Clock), for nodes '
                        'run with use_sim_time:=true: before every message, and HZ times a '
                        'second in between (40 when no HZ is given); --wait-subscribers then '
                        'waits for a /clock subscriber too')
    return p


def parse_remaps(items: Sequence[str]) -> dict[str, str]:
    """``['/a:=/b', ...]`` -> ``{'/a': '/b'}``; UsageError on anything malformed."""
    out: dict[str, str] = {}
    for item in items:
        src, sep, dst = item.partition(':=')
        if not sep or not src or not dst or ':=' in dst:
            raise UsageError(f'malformed remap {item!r}: expected /from:=/to')
        for name in (src, dst):
            if not name.startswith('/'):
                raise UsageError(f'remap {item!r}: {name!r} is not an absolute topic name')
        if src in out and out[src] != dst:
            raise UsageError(f'{src} is remapped twice ({out[src]} and {dst})')
        out[src] = dst
    if len(set(out.values())) < len(out):
        raise UsageError('two topics remapped onto one name: ' +
                         ', '.join(f'{k}:={v}' for k, v in out.items()))
    return out


def check_topic_names(names: Sequence[str], what: str = 'topic') -> None:
    for name in names:
        if not name.startswith('/'):
            raise UsageError(f'{what} {name!r} is not an absolute topic name (start it with /)')


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(our arguments, ROS arguments) of ``argv`` without the program name.

    rcl would read a bare ``/from:=/to`` of ``--remap`` as a (deprecated) remapping rule of the
    node itself, so rcl only ever gets the ``--ros-args ... [--]`` sections.
    """
    ours: list[str] = []
    ros: list[str] = []
    in_ros = False
    for arg in argv:
        if arg == '--ros-args':
            in_ros = True
            ros.append(arg)
        elif in_ros and arg == '--':
            in_ros = False
        elif in_ros:
            ros.append(arg)
        else:
            ours.append(arg)
    return ours, ros
