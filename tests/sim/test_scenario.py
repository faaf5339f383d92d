"""Scenario files: round trip, validation errors that name the field, seeded suites."""
import math

import pytest

from ptz_sim_node.catalog import resolve
from ptz_sim_node.scenario import ScenarioError, dump_scenario, load_scenario, scenario_to_dict
from ptz_sim_node.suites import SIZES, generate, suite
from harness import ROOT

SCENARIO_DIR = ROOT / 'src' / 'ptz_sim_node' / 'scenarios'


def base_dict():
    return scenario_to_dict(generate('complex', 0, 70))


def test_dump_then_load_gives_the_same_scenario():
    for name in SIZES:
        # The last (largest) scenario of each suite; dispatch's takes 15 s to draw (its camera
        # layouts are redrawn until every target can be placed), one from its middle 0.5 s.
        s = generate(name, 3, SIZES[name] // 2 if name == 'dispatch' else SIZES[name] - 1)
        assert load_scenario(dump_scenario(s)) == s
        assert load_scenario(scenario_to_dict(s)) == s


def test_shipped_scenario_files_load(tmp_path):
    files = sorted(SCENARIO_DIR.glob('*.yaml'))
    assert files, 'no scenario files shipped'
    for f in files:
        s = load_scenario(f)
        assert s.cameras and s.name
        assert load_scenario(str(f)) == s


def test_readme_example_loads():
    import re
    text = (ROOT / 'src' / 'ptz_sim_node' / 'README.md').read_text()
    s = load_scenario(re.search(r'```yaml\n(.*?)```', text, re.S).group(1))
    assert [t.id for t in s.targets] == [0, 1] and len(s.occluders) == 2


def test_resolve_shipped_names():
    assert resolve('demo').name == 'demo_three_cameras'
    assert resolve('single_camera.yaml').name == 'single_camera'
    with pytest.raises(ScenarioError, match="^scenario: 'nope' is not a shipped scenario"):
        resolve('nope')


def _mutate(path, value):
    d = base_dict()
    node = d
    keys = path.replace(']', '').replace('[', '.').split('.')
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = keys[-1]
    if value is KeyError:
        del node[last]
    else:
        node[int(last) if last.isdigit() else last] = value
    return d


@pytest.mark.parametrize('path, value, message', [
    ('targets[2].speed', -1.0, r'^targets\[2\]\.speed: must be >= 0'),
    ('targets[1].class_name', 'horse', r'^targets\[1\]\.class_name: .horse. is not one of'),
    ('targets[0].difficulty', 1.5, r'^targets\[0\]\.difficulty: must be <= 1'),
    ('targets[0].position', [1.0], r'^targets\[0\]\.position: must be a list of 2 numbers'),
    ('targets[0].position', [1e6, 0.0], r'^targets\[0\]\.position: .* outside bounds'),
    ('targets[3].appearance.texture', 99, r'^targets\[3\]\.appearance\.texture: must be an integer'),
    ('targets[0].colour', [1, 2, 3], r'^targets\[0\]\.colour: unknown field'),
    ('cameras[1].pan', 4.0, r'^cameras\[1\]\.pan: must be <= 3\.05'),
    ('cameras[0].zoom_limits', [5.0, 2.0], r'^cameras\[0\]\.zoom_limits: must be \[min, max\]'),
    ('cameras[0].id', '0cam', r'^cameras\[0\]\.id: .0cam. must be a ROS name'),
    ('cameras[2].height', 'tall', r'^cameras\[2\]\.height: must be a number'),
    ('cameras[0].image_size', [640.5, 360], r'^cameras\[0\]\.image_size: must be \[width, height\] integers'),
    ('occluders[0].kind', 'cloud', r'^occluders\[0\]\.kind: .cloud. is not one of'),
    ('occluders[0].height', KeyError, r'^occluders\[0\]\.height: required'),
    ('visibility_km', 0.0, r'^visibility_km: must be > 0'),
    ('visibility_km', float('-inf'), r'^visibility_km: must be finite'),
    ('dt', float('nan'), r'^dt: must be finite'),
    ('bounds', [0, 0, -1, 5], r'^bounds: must be'),
    ('cameras', [], r'^cameras: must list at least one camera'),
    ('name', KeyError, r'^name: required'),
])
def test_invalid_field_gets_an_error_naming_it(path, value, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(_mutate(path, value))


def test_old_visibility_files_load_as_the_same_haze_in_km():
    """The old ``visibility`` (0..1], contrast exp(-(1 - v) d / 200 m), is the meteorological
    visibility 3.912 * 0.2 km / (1 - v): the same contrast loss per metre."""
    d = base_dict()
    del d['visibility_km']
    d['visibility'] = 0.7
    assert load_scenario(d).visibility_km == pytest.approx(3.912 * 0.2 / 0.3)
    d['visibility'] = 1.0
    assert load_scenario(d).visibility_km == math.inf
    d['visibility'] = 0.0
    with pytest.raises(ScenarioError, match=r'^visibility: must be > 0'):
        load_scenario(d)
    d['visibility_km'] = 5.0
    with pytest.raises(ScenarioError, match=r'^visibility: give visibility_km \(km\) only'):
        load_scenario(d)
    clear = scenario_to_dict(generate('base', 0, 0))
    assert clear['visibility_km'] == math.inf and load_scenario(dump_scenario(generate('base', 0, 0))).visibility_km == math.inf


def test_duplicate_ids_and_occluder_shape_errors():
    d = base_dict()
    d['targets'][1]['id'] = d['targets'][0]['id']
    with pytest.raises(ScenarioError, match=r'^targets\[1\]\.id: duplicate'):
        load_scenario(d)
    d = base_dict()
    d['cameras'][2]['id'] = 'cam0'
    with pytest.raises(ScenarioError, match=r"^cameras\[2\]\.id: duplicate 'cam0'"):
        load_scenario(d)
    d = base_dict()
    tree = next(i for i, o in enumerate(d['occluders']) if o['kind'] != 'building')
    d['occluders'][tree]['size'] = [1, 2]
    with pytest.raises(ScenarioError, match=rf'^occluders\[{tree}\]\.size: a (tree|rock) is a cylinder'):
        load_scenario(d)


def test_bad_yaml_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match='^<yaml>: not valid YAML'):
        load_scenario('name: [unclosed\ncameras: x\n')
    with pytest.raises(ScenarioError, match='^<file>: cannot read'):
        load_scenario(str(tmp_path / 'nope.yaml'))
    with pytest.raises(ScenarioError, match='^<root>: must be a mapping'):
        load_scenario('- 1\n- 2\n')
    with pytest.raises(ScenarioError, match='^scenario: .* must be suite:'):
        resolve('suite:base:0')


def test_suites_have_the_papers_sizes_and_composition():
    base = suite('base', seed=0)
    assert len(base) == 150
    assert [len(s.targets) for s in base] == [2] * 50 + [3] * 50 + [4] * 50
    assert all(len(s.cameras) == 3 and not s.occluders and all(t.speed == 0 for t in s.targets)
               for s in base)
    cx = suite('complex', seed=0)
    assert len(cx) == 100 and {len(s.targets) for s in cx} == {2, 3, 4}
    assert all(s.occluders for s in cx)
    assert sum(t.speed > 0 for s in cx for t in s.targets) > 0.5 * sum(len(s.targets) for s in cx)
    sc = suite('scale', seed=0)
    assert [(len(s.cameras), len(s.targets)) for s in sc[::10]] == [(8, 16), (16, 32), (32, 64)]


def test_generator_is_seeded_per_index():
    assert generate('base', 5, 17) == generate('base', 5, 17)
    assert generate('base', 5, 17) != generate('base', 6, 17)
    assert generate('base', 5, 17) == suite('base', seed=5)[17]
    assert resolve('suite:complex:2:9') == generate('complex', 2, 9)
    with pytest.raises(ScenarioError, match='^index: 150 out of range'):
        generate('base', 0, 150)
    with pytest.raises(ScenarioError, match="^suite: 'hard' is not one of"):
        generate('hard', 0, 0)


def test_every_generated_target_starts_in_some_wide_view():
    from ptz_sim_node.world import World
    for name in ('base', 'complex'):
        for s in suite(name, seed=1)[::7]:
            w = World(s, seed=0)
            assert w.view().in_view.any(axis=0).all(), s.name


def test_targets_in_one_scenario_look_different():
    for s in suite('base', seed=0)[100:110]:
        colours = [t.appearance.color for t in s.targets]
        dist = min(math.dist(a, b) for i, a in enumerate(colours) for b in colours[i + 1:])
        assert dist > 20, s.name
