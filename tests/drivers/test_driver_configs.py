"""Every parameter the driver nodes declare is documented in their installed config YAML, and
the YAML holds nothing they do not declare (a typo there would be silently ignored by ROS)."""
import yaml

import pytest

from harness import INSTALL
from ptz_pelco_driver import onvif_driver_node, pelco_driver_node

NODES = {
    'pelco_driver_node': pelco_driver_node.BUS_SPECS + pelco_driver_node.NODE_SPECS + pelco_driver_node.HEAD_SPECS,
    'onvif_driver_node': onvif_driver_node.CONNECTION_SPECS + onvif_driver_node.NODE_SPECS + onvif_driver_node.HEAD_SPECS,
}


@pytest.mark.parametrize('node', sorted(NODES))
def test_config_yaml_documents_exactly_the_declared_parameters(node):
    path = INSTALL / 'ptz_pelco_driver' / 'share' / 'ptz_pelco_driver' / 'config' / f'{node}.yaml'
    params = yaml.safe_load(path.read_text())['/**']['ros__parameters']
    declared = {s.name: s.default for s in NODES[node]}
    assert set(params) == set(declared)
    for name, default in declared.items():
        value = params[name]
        if isinstance(default, tuple):
            assert tuple(value) == pytest.approx(default), name
        elif isinstance(default, float):
            assert value == pytest.approx(default), name
        else:
            assert value == default, name
    text = path.read_text()
    for name in declared:        # and each one carries a comment
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(f'{name}:'))
        assert '#' in line, f'{name} has no comment in {path.name}'
