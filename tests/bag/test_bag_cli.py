"""The installed record and play: built and installed, --help for every option, and bad input
answered with exit code 2 and exactly one line (never a traceback), before DDS starts."""
from __future__ import annotations

import ast
import os
import subprocess

import pytest
from rclpy.serialization import serialize_message
from rosbags.typesys import get_types_from_msg
from std_msgs.msg import String

from harness import INSTALL, ROOT, executable
from ptz_bag.bag_io import BagWriter
from ptz_bag.options import play_parser, record_parser
from ptz_bag.qos import make_qos
from ptz_bag.typestore import build_typestore

PKG = ROOT / 'src' / 'ptz_bag'


def run(exe, *args, timeout=60):
    proc = subprocess.run([str(executable('ptz_bag', exe)), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=dict(os.environ),
                          stdin=subprocess.DEVNULL)
    return proc.returncode, proc.stdout + proc.stderr


def test_package_is_installed_with_both_executables():
    assert (INSTALL / 'ptz_bag' / 'share' / 'ptz_bag' / 'package.xml').exists()
    for exe in ('record', 'play'):
        assert executable('ptz_bag', exe).exists()


def test_core_modules_import_no_ros():
    """Only *_node.py and ros/ may import rclpy or message packages (the workspace rule)."""
    for path in sorted((PKG / 'ptz_bag').rglob('*.py')):
        if path.name.endswith('_node.py') or path.parent.name == 'ros':
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ''] if isinstance(node, ast.ImportFrom) and not node.level else []
            for name in names:
                top = name.split('.')[0]
                assert top not in ('rclpy', 'rosidl_runtime_py', 'ptz_interfaces') and \
                    not top.endswith('_msgs'), f'{path.name} imports {name}'
            if isinstance(node, ast.ImportFrom) and node.level and node.module:
                assert not node.module.startswith('ros'), f'{path.name} imports .{node.module}'


@pytest.mark.parametrize('exe, parser', [('record', record_parser), ('play', play_parser)])
def test_help_documents_every_option(exe, parser):
    code, out = run(exe, '--help')
    assert code == 0, out
    for action in parser()._actions:
        for flag in action.option_strings:
            assert flag in out, f'{exe} --help does not mention {flag}'
    assert 'Example:' in out


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('bags')
    with BagWriter(root / 'good') as bag:
        bag.add_topic('/chatter', 'std_msgs/msg/String', [make_qos()])
        bag.write('/chatter', 1, serialize_message(String(data='x')))
    foreign = build_typestore()
    foreign.register(get_types_from_msg('int32 value', 'other_msgs/msg/Thing'))
    with BagWriter(root / 'foreign', foreign) as bag:
        bag.add_topic('/thing', 'other_msgs/msg/Thing', [])
    with BagWriter(root / 'with_clock') as bag:
        bag.add_topic('/clock', 'rosgraph_msgs/msg/Clock', [make_qos()])
    (root / 'not_a_bag').mkdir()
    (root / 'exists').mkdir()
    return root


CASES = [
    ('play', ['{root}/missing'], 'no bag at'),
    ('play', ['{root}/not_a_bag'], 'not a rosbag2 bag'),
    ('play', ['{root}/good', '--topics', '/nope'], 'topic /nope is not in the bag'),
    ('play', ['{root}/good', '--topics', 'chatter'], 'not an absolute topic name'),
    ('play', ['{root}/good', '--remap', '/chatter=/x'], 'malformed remap'),
    ('play', ['{root}/good', '--remap', '/other:=/x'], 'remap of /other: not a played topic'),
    ('play', ['{root}/good', '--remap', '/chatter:=/x//y'], "invalid topic name '/x//y'"),
    ('play', ['{root}/foreign'], 'other_msgs/msg/Thing of /thing'),
    ('play', ['{root}/good', '--rate', '0'], 'must be > 0'),
    ('play', ['{root}/good', '--bogus'], 'unrecognized arguments: --bogus'),
    ('play', [], 'the following arguments are required: BAG'),
    ('play', ['{root}/with_clock', '--clock'], "--clock and the bag's /clock topic"),
    ('record', ['-o', '{root}/exists', '--topics', '/a'], 'exists already'),
    ('record', ['-o', '{root}/new'], 'nothing to record'),
    ('record', ['-o', '{root}/new', '--topics', 'a'], 'not an absolute topic name'),
    ('record', ['-o', '{root}/new', '--all', '--duration', '-1'], 'must be > 0'),
    ('record', ['--topics', '/a'], 'required: -o/--output'),
]


@pytest.mark.parametrize('exe, args, message', CASES,
                         ids=[f'{c[0]}-{c[2][:28]}' for c in CASES])
def test_bad_input_exits_2_with_one_line(ros_domain, bags, exe, args, message):
    code, out = run(exe, *[a.format(root=bags) for a in args])
    lines = out.strip().splitlines()
    assert code == 2, out
    assert len(lines) == 1 and lines[0].startswith(f'{exe}: error: '), out
    assert message in lines[0], out
    assert not (bags / 'new').exists()
