"""The workspace layout holds: five packages built, every declared executable installed,
package manifests in format 3, configs installed."""
import ast
import xml.etree.ElementTree as ET

import pytest

from harness import INSTALL, ROOT

PYTHON_PACKAGES = ['ptz_sim_node', 'ptz_lea_node', 'ptz_gpa_node', 'ptz_pelco_driver']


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
    for cfg in (ROOT / 'src' / package / 'config').glob('*.yaml'):
        assert (INSTALL / package / 'share' / package / 'config' / cfg.name).exists()


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_core_modules_do_not_import_rclpy(package):
    """Cores stay ROS-free: only *_node.py files (and the package's ros/ helpers) import rclpy."""
    for path in (ROOT / 'src' / package / package).rglob('*.py'):
        if path.name.endswith('_node.py') or 'ros' in path.relative_to(ROOT / 'src' / package).parts[1:-1]:
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ''] if isinstance(node, ast.ImportFrom) else []
            assert not any(n.split('.')[0] == 'rclpy' for n in names), f'{path} imports rclpy'
