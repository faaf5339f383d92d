"""The workspace layout holds: nine packages built, every declared executable installed,
package manifests in format 3, configs installed; cores are ROS-free, the research lab is
ROS-free throughout, the runtime packages import none of each other, and every package reads
top-down (no import circles)."""
import ast
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from harness import INSTALL, ROOT

PYTHON_PACKAGES = ['ptz_common', 'ptz_sim_node', 'ptz_lea_node', 'ptz_gpa_node', 'ptz_pelco_driver',
                   'ptz_bag', 'ptz_viz', 'ptz_lab']
# What runs on a camera's or the planner's computer; none of them imports another (only
# ptz_common and ptz_interfaces). What needs several together lives in ptz_lab.
RUNTIME_PACKAGES = ['ptz_sim_node', 'ptz_lea_node', 'ptz_gpa_node', 'ptz_pelco_driver']


def console_scripts(package: str) -> list[str]:
    tree = ast.parse((ROOT / 'src' / package / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return [ast.literal_eval(e).split('=')[0].strip() for e in value.elts]
    return []


@pytest.mark.parametrize('package', ['ptz_interfaces', *PYTHON_PACKAGES])
def test_package_built_and_manifest_format_3(package):
    assert (INSTALL / package / 'share' / package / 'package.xml').exists()
    root = ET.parse(ROOT / 'src' / package / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    assert root.findtext('name') == package


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_every_declared_executable_is_installed(package):
    for exe in console_scripts(package):
        path = INSTALL / package / 'lib' / package / exe
        assert path.exists(), f'{package}: {exe} declared in setup.py but not installed'


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_configs_installed(package):
    for pattern in ('*.yaml', 'examples/*.yaml'):
        for cfg in (ROOT / 'src' / package / 'config').glob(pattern):
            rel = cfg.relative_to(ROOT / 'src' / package)
            assert (INSTALL / package / 'share' / package / rel).exists(), rel


# Message packages: anything ROS generates or ships as interfaces.
ROS_MODULES = ('rclpy', 'rosidl_runtime_py', 'rcl_interfaces', 'builtin_interfaces', 'ptz_interfaces')


def imported_modules(path):
    """Absolute module names imported anywhere in a file (relative imports resolved)."""
    package_dir = ROOT / 'src' / path.relative_to(ROOT / 'src').parts[0]
    owner = list(path.relative_to(package_dir).with_suffix('').parts[:-1])  # the containing package
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if not node.level:
                out.append(node.module or '')
                continue
            base = owner[:len(owner) - (node.level - 1)]
            mod = '.'.join(base + ([node.module] if node.module else []))
            out.append(mod)
            out += [f'{mod}.{a.name}' for a in node.names]   # `from . import x` may import a module
    return out


def is_ros_module(name: str) -> bool:
    top = name.split('.')[0]
    return top in ROS_MODULES or top.endswith('_msgs') or top.endswith('_srvs')


def core_files(package):
    """Every module except *_node.py files and the ros/ subpackage."""
    for path in sorted((ROOT / 'src' / package / package).rglob('*.py')):
        if path.name.endswith('_node.py') or 'ros' in path.relative_to(ROOT / 'src' / package).parts[1:-1]:
            continue
        yield path


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_core_modules_import_no_ros(package):
    """Cores stay ROS-free: only *_node.py files and ros/ subpackages import rclpy or any
    message package."""
    for path in core_files(package):
        bad = [n for n in imported_modules(path) if is_ros_module(n)]
        assert not bad, f'{path.relative_to(ROOT)} imports {bad}'
        ros_helpers = [n for n in imported_modules(path) if n.split('.')[1:2] == ['ros']]
        assert not ros_helpers, f'{path.relative_to(ROOT)} imports the ROS converters {ros_helpers}'


def package_files(package):
    """Every module of a package, *_node.py files and ros/ included."""
    return sorted((ROOT / 'src' / package / package).rglob('*.py'))


def test_lab_is_ros_free_throughout():
    """ptz_lab has no node and no ros/ converters: no module of it imports rclpy, a message
    package or another package's ros/ helpers."""
    files = package_files('ptz_lab')
    assert files, 'ptz_lab has no modules'
    for path in files:
        assert not path.name.endswith('_node.py'), f'{path.relative_to(ROOT)}: ptz_lab holds no nodes'
        mods = imported_modules(path)
        bad = [n for n in mods if is_ros_module(n) or n.split('.')[1:2] == ['ros']]
        assert not bad, f'{path.relative_to(ROOT)} imports {bad}'


def test_lab_pulls_in_no_ros_when_imported():
    """Importing every ptz_lab module (and so the cores it runs) loads no rclpy and no message
    package, transitively."""
    mods = sorted(f'ptz_lab.{p.stem}' for p in package_files('ptz_lab') if p.stem != '__init__')
    code = ('import importlib, sys\n'
            f'for m in {mods!r}: importlib.import_module(m)\n'
            'print(" ".join(sorted(m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "rosidl_runtime_py", "rcl_interfaces", "builtin_interfaces", "ptz_interfaces")'
            ' or m.split(".")[0].endswith(("_msgs", "_srvs")))))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == ''


@pytest.mark.parametrize('package', RUNTIME_PACKAGES)
def test_runtime_packages_import_none_of_each_other(package):
    """A runtime package imports only itself, ptz_common and ptz_interfaces of the workspace:
    none of the other runtime packages, nor ptz_lab, ptz_viz or ptz_bag (lazy imports, node files
    and ros/ included)."""
    workspace = {p.name for p in (ROOT / 'src').iterdir() if (p / 'package.xml').exists()}
    allowed = {package, 'ptz_common', 'ptz_interfaces'}
    for path in package_files(package):
        bad = sorted({n for n in imported_modules(path) if n.split('.')[0] in workspace - allowed})
        assert not bad, f'{path.relative_to(ROOT)} imports {bad}'


def test_common_core_imports_numpy_only():
    allowed = set(sys.stdlib_module_names) | {'numpy', 'ptz_common'}
    for path in core_files('ptz_common'):
        bad = {n.split('.')[0] for n in imported_modules(path)} - allowed
        assert not bad, f'{path.relative_to(ROOT)} imports {sorted(bad)}'


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_no_import_circles(package):
    """Every package reads top-down: its module import graph (lazy imports included) has no cycle."""
    pkg_dir = ROOT / 'src' / package / package
    mods = {}
    for path in pkg_dir.rglob('*.py'):
        name = '.'.join(path.relative_to(pkg_dir.parent).with_suffix('').parts)
        mods[name.removesuffix('.__init__')] = path
    graph = {}
    for name, path in mods.items():
        deps = set()
        for imp in imported_modules(path):
            while imp and imp not in mods:
                imp = imp.rpartition('.')[0]
            if imp and imp != name and imp != package:
                deps.add(imp)
        graph[name] = deps
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                cycle = stack[stack.index(m):] + [m]
                pytest.fail(f'{package}: import circle ' + ' -> '.join(cycle))
            if m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)
