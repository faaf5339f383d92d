"""graph.build_graph: nodes, the four edge types and their weights on a hand-built 3-camera
4-target layout, feasibility (pan, tilt, range, unknown position, faulted head), features and
batching of graphs of different sizes."""
import math

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from gpa.scenes import DEG, head, planner_input, random_scene, sighting
from ptz_common.angles import angle_between
from ptz_common.head import STATUS_FAULT
from ptz_gpa_node.graph import (CAM_CAM, CAM_TARGET, CAMERA_FEATURES, CROSS, E_DIST, E_IN_FOV,
                                E_REL_BEARING, E_SIGHTED, E_WEIGHT, EDGE_FEATURES, INTRA,
                                GraphConfig, build_graph, target_features)
from ptz_gpa_node.observation import (LEA_ENHANCING, GlobalTarget, LeaReport, Sighting)


def hand_built():
    """Poles at x = -150, 0, 150 facing +y. t0, t1 seen by cam0; t2 by cam1; t3 by cam2 with no
    position (a bearing only)."""
    heads = [head(i, x) for i, x in enumerate((-150.0, 0.0, 150.0))]
    t3_seen = Sighting('cam2', 0.4, 80 * DEG, -3 * DEG)

    def known(j, cls, xy, cam):
        return GlobalTarget(j, cls, True, xy, sightings=(sighting(heads[cam], xy),))

    targets = [known(0, 'person', (-150.0, 100.0), 0), known(1, 'vehicle', (-140.0, 120.0), 0),
               known(2, 'person', (10.0, 90.0), 1),
               GlobalTarget(3, 'person', False, sightings=(t3_seen,))]
    return heads, targets, planner_input(heads)


def edges_of(g, etype):
    """{(src, dst): attr row} of one edge type."""
    sel = (g.edge_type == etype).nonzero().flatten().tolist()
    return {(int(g.edge_index[0, k]), int(g.edge_index[1, k])): g.edge_attr[k] for k in sel}


def test_hand_built_edges_types_and_weights():
    heads, targets, inp = hand_built()
    g = build_graph(inp, targets)
    C = 3
    assert g.num_nodes == 7
    assert g.cam_node.tolist() == [0, 1, 2] and g.tgt_node.tolist() == [3, 4, 5, 6]
    assert g.target_ids.tolist() == [0, 1, 2, 3] and g.camera_ids == ('cam0', 'cam1', 'cam2')
    assert g.edge_attr.shape == (g.edge_index.shape[1], len(EDGE_FEATURES))
    assert torch.equal(g.edge_attr[:, :4].argmax(1), g.edge_type)
    assert torch.all(g.edge_attr[:, :4].sum(1) == 1)

    intra = edges_of(g, INTRA)      # t0-t1 share cam0; nobody else shares a camera
    assert set(intra) == {(C + 0, C + 1), (C + 1, C + 0)}
    assert float(intra[(C, C + 1)][E_WEIGHT]) == pytest.approx(1 / math.hypot(10, 20), rel=1e-6)
    assert float(intra[(C, C + 1)][E_DIST]) == pytest.approx(math.hypot(10, 20) / 200, rel=1e-6)

    # t0 -> t2 and t1 -> t2 (t2 is the only known target seen where t0/t1 are not); t2 -> t1
    # (152.97 m, nearer than t0 at 160.31 m); t3 has no position, so no cross link.
    cross = edges_of(g, CROSS)
    assert set(cross) == {(C + 0, C + 2), (C + 2, C + 0), (C + 1, C + 2), (C + 2, C + 1)}
    assert float(cross[(C + 1, C + 2)][E_WEIGHT]) == pytest.approx(1 / math.hypot(150, 30),
                                                                   rel=1e-6)

    cam_cam = edges_of(g, CAM_CAM)  # k = 2 of 3 cameras: all linked
    assert set(cam_cam) == {(a, b) for a in range(3) for b in range(3) if a != b}
    assert all(float(a[E_WEIGHT]) == 1.0 for a in cam_cam.values())

    # Every known target is within 350 m of every camera; t3 is feasible for cam2 only.
    assert g.mask_matrix().tolist() == [[True, True, True, False], [True, True, True, False],
                                        [True, True, True, True]]
    ct = edges_of(g, CAM_TARGET)
    assert len(ct) == 2 * 10
    # Straight ahead of cam0: the angle is the depression of t0 minus the head's 2 deg tilt.
    assert float(ct[(0, C)][E_WEIGHT]) == pytest.approx(math.atan2(6, 100) - 2 * DEG, abs=1e-6)
    assert float(ct[(0, C)][E_IN_FOV]) == 1.0 and float(ct[(0, C)][E_SIGHTED]) == 1.0
    assert float(ct[(1, C)][E_SIGHTED]) == 0.0                      # cam1 does not see t0
    expect = math.atan2(120, 10) - 90 * DEG
    assert float(ct[(0, C + 1)][E_REL_BEARING]) == pytest.approx(expect / math.pi, abs=1e-6)
    # t3 from cam2: the great-circle angle between the optical axis and the sighting ray.
    assert float(ct[(2, C + 3)][E_WEIGHT]) == pytest.approx(
        angle_between(90 * DEG, -2 * DEG, 80 * DEG, -3 * DEG), abs=1e-6)


def test_every_edge_has_its_reverse_with_the_same_weight():
    inp, targets = random_scene(6, 12, seed=3)
    g = build_graph(inp, targets)
    rows = {(int(s), int(d), int(t)): float(a[E_WEIGHT])
            for s, d, t, a in zip(*g.edge_index, g.edge_type, g.edge_attr)}
    assert len(rows) == g.edge_index.shape[1]                      # no duplicate edges
    for (s, d, t), w in rows.items():
        assert rows[(d, s, t)] == pytest.approx(w)


def test_feasibility_pan_tilt_range_unknown_and_fault():
    # cam0 pans +-60 deg about +y; cam1 is a plain head at x = 100; cam2 is faulted.
    heads = [head(0, 0.0, pan_min=-60 * DEG, pan_max=60 * DEG), head(1, 100.0),
             head(2, 200.0, status=STATUS_FAULT)]
    at = lambda deg, r: (r * math.cos((90 + deg) * DEG), r * math.sin((90 + deg) * DEG))  # noqa
    pts = [at(50, 100), at(70, 100), at(0, 3), at(0, 340), at(0, 360)]
    targets = [GlobalTarget(j, 'person', True, p) for j, p in enumerate(pts)]
    bearing_only = Sighting('cam1', 0.5, 95 * DEG, -4 * DEG)
    targets.append(GlobalTarget(9, 'person', False, sightings=(bearing_only,)))
    g = build_graph(planner_input(heads), targets)
    m = g.mask_matrix()
    # cam0: 50 deg in, 70 deg out of pan; 3 m away needs 63 deg of depression (> 35); 340 m in
    # range, 360 m beyond max_range; the bearing-only target belongs to cam1.
    assert m[0].tolist() == [True, False, False, True, False, False]
    assert m[1, 5] and not m[0, 5]
    assert not m[2].any()
    cam_tgt = {(int(s), int(d)) for s, d, t in zip(*g.edge_index, g.edge_type) if t == CAM_TARGET}
    assert cam_tgt == {(c, 3 + t) for c, t in m.nonzero().tolist()} | \
        {(3 + t, c) for c, t in m.nonzero().tolist()}
    shorter = build_graph(planner_input(heads), targets, GraphConfig(max_range=330))
    assert not shorter.mask_matrix()[0, 3]


def test_features_layout_and_values():
    heads, targets, _ = hand_built()
    leas = [LeaReport(state=LEA_ENHANCING, target_id=2, confidence=0.6), LeaReport(), LeaReport()]
    g = build_graph(planner_input(heads, leas, stamp=5.0), targets)
    cam_cols = {n: k for k, n in enumerate(CAMERA_FEATURES)}
    names = target_features(GraphConfig())
    tgt_cols = {n: k for k, n in enumerate(names)}
    assert g.cam_x.shape == (3, len(CAMERA_FEATURES)) and g.tgt_x.shape == (4, len(names))
    assert g.cam_x[:, cam_cols['lea_idle']:cam_cols['lea_failed'] + 1].sum(1).tolist() == [1, 1, 1]
    assert g.cam_x[0, cam_cols['lea_enhancing']] == 1 and g.cam_x[0, cam_cols['lea_busy']] == 1
    assert g.cam_x[0, cam_cols['lea_confidence']] == pytest.approx(0.6)
    assert g.cam_x[:, cam_cols['mount_x']].tolist() == pytest.approx([-0.75, 0.0, 0.75])
    assert g.cam_x[0, cam_cols['n_sightings']] == pytest.approx(2 / 4)
    assert g.tgt_x[:, tgt_cols['class_vehicle']].tolist() == [0, 1, 0, 0]
    assert g.tgt_x[:, tgt_cols['position_known']].tolist() == [1, 1, 1, 0]
    assert g.tgt_x[0, tgt_cols['y']] == pytest.approx(100 / 200)
    assert g.tgt_x[:, tgt_cols['n_assigned']].tolist() == [0, 0, 0.25, 0]
    assert g.tgt_x[:, tgt_cols['age']].tolist() == pytest.approx([0.5] * 4)
    assert g.tgt_x[3, tgt_cols['max_confidence']] == pytest.approx(0.4)
    # Unknown classes share the 'other' slot; the class list sets the width.
    cfg = GraphConfig(classes=('car',))
    g2 = build_graph(planner_input(heads), targets, cfg)
    cols = {n: k for k, n in enumerate(target_features(cfg))}
    assert g2.tgt_x.shape[1] == len(names) - 1
    assert g2.tgt_x[:, cols['class_other']].tolist() == [1, 1, 1, 1]


def test_neighbours_k_and_radius():
    heads = [head(i, 150.0 * i) for i in range(5)]

    def pairs(cfg):
        return set(edges_of(build_graph(planner_input(heads), [], cfg), CAM_CAM))

    k1 = pairs(GraphConfig(neighbours_k=1))
    assert k1 == {(a, b) for a in range(5) for b in range(5) if abs(a - b) == 1}
    assert pairs(GraphConfig(neighbours_k=0, neighbour_radius=310)) == \
        {(a, b) for a in range(5) for b in range(5) if 0 < abs(a - b) <= 2}


def test_batch_of_sizes_keeps_indices_global():
    graphs = [build_graph(*random_scene(c, t, seed=c)) for c, t in ((1, 0), (3, 4), (8, 16))]
    b = Batch.from_data_list(graphs)
    assert b.num_cams.tolist() == [1, 3, 8] and b.num_tgts.tolist() == [0, 4, 16]
    assert b.cam_x.shape[0] == 12 and b.tgt_x.shape[0] == 20 and b.num_nodes == 32
    assert b.pair_cam.numel() == 0 + 12 + 128
    assert b.cam_graph.tolist() == [0] + [1] * 3 + [2] * 8
    assert torch.equal(b.batch[b.cam_node], b.cam_graph)
    assert torch.equal(b.batch[b.tgt_node], b.tgt_graph)
    assert torch.all(b.node_type[b.cam_node] == 0) and torch.all(b.node_type[b.tgt_node] == 1)
    assert torch.equal(b.cam_graph[b.pair_cam], b.tgt_graph[b.pair_tgt])    # pairs stay in-graph
    assert torch.equal(b.batch[b.edge_index[0]], b.batch[b.edge_index[1]])
    assert torch.equal(b.feasible, torch.cat([g.feasible for g in graphs]))
    assert b.pair_cam[12:].unique().tolist() == list(range(4, 12))


def test_empty_and_invalid_inputs():
    g = build_graph(planner_input([head(0, 0.0)]), [])
    assert g.num_nodes == 1 and g.edge_index.shape == (2, 0) and g.tgt_x.shape[0] == 0
    assert g.mask_matrix().shape == (1, 0)
    with pytest.raises(ValueError):
        build_graph(planner_input([]), [])
    with pytest.raises(ValueError):
        GraphConfig(scene_scale=0)


def test_graph_is_float32_and_finite():
    g = build_graph(*random_scene(8, 16, seed=1, unknown=0.5))
    for t in (g.cam_x, g.tgt_x, g.edge_attr):
        assert t.dtype == torch.float32 and bool(torch.isfinite(t).all())
    assert np.isfinite(g.edge_attr.numpy()).all()


def test_cam_target_k_keeps_the_nearest_in_angle_and_the_sighted():
    inp, targets = random_scene(6, 20, seed=5)
    full = build_graph(inp, targets)
    g = build_graph(inp, targets, GraphConfig(cam_target_k=3))
    assert torch.equal(g.feasible, full.feasible)                  # Q still covers every pair
    kept, every = edges_of(g, CAM_TARGET), edges_of(full, CAM_TARGET)
    for c in range(6):
        mine = {d - 6: float(a[E_WEIGHT]) for (s, d), a in kept.items() if s == c}
        angles = sorted(float(a[E_WEIGHT]) for (s, d), a in every.items() if s == c)
        sighted = {d - 6 for (s, d), a in every.items() if s == c and a[E_SIGHTED] == 1}
        assert sighted <= set(mine) and len(mine) <= 3 + len(sighted)
        assert sorted(mine.values())[:min(3, len(angles))] == angles[:3]
    assert all((d, s) in kept for s, d in kept)


def test_enhanced_targets_are_chosen_only_when_nothing_else_is_left():
    from dataclasses import replace as _replace
    from ptz_gpa_node.graph import GraphConfig as _Cfg
    inp, targets = random_scene(3, 4, seed=1, unknown=0.0)
    base = build_graph(inp, targets, _Cfg(mask_enhanced=False)).mask_matrix()
    done = [_replace(t, enhanced=(k == 0)) for k, t in enumerate(targets)]
    m = build_graph(inp, done, _Cfg()).mask_matrix()
    assert bool(base[:, 0].any()) and bool(base[:, 1:].any())
    others = base[:, 1:].any(dim=1)
    assert not bool((m[:, 0] & others).any())          # target 0 only where nothing else is
    assert bool((m[:, 1:] == base[:, 1:]).all())
    all_done = [_replace(t, enhanced=True) for t in targets]
    assert bool((build_graph(inp, all_done, _Cfg()).mask_matrix() == base).all())
    # The edges still describe every geometrically feasible pair.
    g0, g1 = build_graph(inp, targets, _Cfg(mask_enhanced=False)), build_graph(inp, done, _Cfg())
    assert g0.edge_index.shape == g1.edge_index.shape
