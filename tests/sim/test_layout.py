"""The package's layout rules: ROS-free core modules, no import circles, one copy of the camera."""
import ast
import re
import subprocess
import sys

from harness import ROOT

PKG = ROOT / 'src' / 'ptz_sim_node' / 'ptz_sim_node'
MESSAGE_PACKAGE = re.compile(r'^(rclpy|rcl_interfaces|builtin_interfaces|ptz_interfaces|\w+_msgs)(\.|$)')


def _core_modules():
    return sorted(p for p in PKG.glob('*.py') if not p.name.endswith('_node.py'))


def _imports(path):
    """(absolute module names, sibling module names) imported anywhere in ``path``."""
    absolute, local = set(), set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            absolute |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                absolute.add(node.module)
            elif node.level == 1:
                local |= {node.module} if node.module else {a.name for a in node.names}
    return absolute, local


def test_core_modules_import_no_ros_or_message_package():
    for path in _core_modules():
        absolute, _ = _imports(path)
        bad = sorted(m for m in absolute if MESSAGE_PACKAGE.match(m))
        assert not bad, f'{path.name} imports {bad}: only *_node.py files and ros/ may'
    # Importing the whole core pulls in nothing of ROS either (transitively).
    mods = [f'ptz_sim_node.{p.stem}' for p in _core_modules() if p.stem != '__init__']
    code = ('import importlib, sys\n'
            f'for m in {mods!r}: importlib.import_module(m)\n'
            'print(" ".join(sorted(m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "ptz_interfaces", "builtin_interfaces") or m.split(".")[0].endswith("_msgs"))))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ''


def test_core_reads_top_down():
    graph = {p.stem: {m.split('.')[0] for m in _imports(p)[1]} for p in _core_modules()}
    seen, done = set(), set()

    def visit(name, path):
        assert name not in seen or name in done, f'import circle: {" -> ".join(path + [name])}'
        if name in done:
            return
        seen.add(name)
        for dep in graph.get(name, ()):
            visit(dep, path + [name])
        done.add(name)
    for name in graph:
        visit(name, [])
    assert 'suites' not in graph['scenario'] and {'scenario', 'suites'} <= graph['catalog']


def test_no_copy_of_the_camera_values():
    """The paper's camera lives in ptz_common.defaults; the simulator's code never restates it
    (nor do the envs and the ceiling that moved to ptz_lab)."""
    literal = re.compile(r'(?<![\w.])(175|35|30|60|1920|1080|3\.5)(\.0)?\s*\*\s*DEG|'
                         r'\(1920, 1080\)|\(1\.0, 30\.0\)|\(640, 360\)')
    lab = ROOT / 'src' / 'ptz_lab' / 'ptz_lab'
    for path in [*sorted(PKG.rglob('*.py')), lab / 'sim_env.py', lab / 'ceiling.py']:
        for i, line in enumerate(path.read_text().splitlines(), 1):
            assert not literal.search(line), f'{path.name}:{i}: {line.strip()}'
