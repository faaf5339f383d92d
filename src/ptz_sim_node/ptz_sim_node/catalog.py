"""Where scenarios come from by name: the shipped YAML files, the seeded suites, a path or YAML
text. ``resolve`` is what sim_node's ``scenario`` parameter, /sim/load_scenario's ``path``, the
launcher and the demo accept.

It sits above both :mod:`ptz_sim_node.scenario` (loading files) and :mod:`ptz_sim_node.suites`
(drawing seeded scenarios), so neither of those imports the other's user.
"""
from __future__ import annotations

from pathlib import Path

from .scenario import Scenario, ScenarioError, load_scenario
from .suites import SIZES, generate

SUITES = tuple(SIZES)   # names accepted in suite:<name>:<seed>:<index>


def shipped_dir() -> Path:
    """Directory of the shipped scenario files: share/ptz_sim_node/scenarios of the install space
    this module runs from, else the source tree's scenarios/ (running from src/)."""
    here = Path(__file__).resolve()
    candidates = [here.parents[1] / 'scenarios']
    if len(here.parents) > 4:
        candidates.insert(0, here.parents[4] / 'share' / 'ptz_sim_node' / 'scenarios')
    for d in candidates:
        if d.is_dir():
            return d
    return candidates[-1]


def shipped_names() -> list[str]:
    return sorted(p.stem for p in shipped_dir().glob('*.yaml'))


def resolve(spec: str) -> Scenario:
    """A scenario from a shipped name (``demo``), ``suite:<name>:<seed>:<index>``, a YAML file
    path or YAML text. Raises ScenarioError naming what was wrong with ``spec``."""
    if spec and '/' not in spec and '\n' not in spec and not spec.startswith('suite:'):
        name = spec[:-5] if spec.endswith('.yaml') else spec
        shipped = shipped_dir() / f'{name}.yaml'
        if shipped.exists():
            return load_scenario(shipped)
        if not spec.endswith(('.yaml', '.yml')) and ':' not in spec:
            raise ScenarioError(f'scenario: {spec!r} is not a shipped scenario ({", ".join(shipped_names())}), '
                                'a .yaml path or suite:<name>:<seed>:<index>')
    if spec.startswith('suite:'):
        parts = spec.split(':')
        if len(parts) != 4 or parts[1] not in SUITES:
            raise ScenarioError(f'scenario: {spec!r} must be suite:<{"|".join(SUITES)}>:<seed>:<index>')
        try:
            s, i = int(parts[2]), int(parts[3])
        except ValueError:
            raise ScenarioError(f'scenario: {spec!r}: seed and index must be integers') from None
        return generate(parts[1], s, i)
    return load_scenario(spec)
