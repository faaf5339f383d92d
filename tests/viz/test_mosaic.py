"""Acceptance (issue 13): mosaics of a short fast-simulator episode and of the shipped replay bag,
checked by their pixels: every box drawn in its colour on its outline (not found in the view
under it), where the re-posed world projects the box's truth target, the LEA's target in the
highlight colour with its offset arrow and an inset that shows it; sizes; frames not empty;
the GIF's frame count."""
from __future__ import annotations

import json
import math
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from ptz_sim_node.render import render
from ptz_viz.animate import PictureConfig, write_pictures
from ptz_viz.mosaic import BOX, CAPTION, LEA_BOX, MosaicStyle, inset_size, scene_mosaic, tile_box, tile_origin
from ptz_viz.scene import Scene

BAG = Path(__file__).resolve().parents[1] / 'graph' / 'data' / 'replay' / 'bag'
STYLE = MosaicStyle(tile=(400, 225), inset_height=90)


def iou(a, b) -> float:
    x0, y0, x1, y1 = max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3])
    inter = max(0.0, x1 - x0) * max(0.0, y1 - y0)
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def check_frame(frame, scene, style=STYLE) -> dict:
    """Checks one frame's mosaic; returns what it counted."""
    img = scene_mosaic(frame, scene, style)
    n = len(frame.cameras)
    assert img.shape == (CAPTION + style.header + style.tile[1] + style.inset_height, n * style.tile[0], 3)
    tw, th = style.tile
    counts = {'boxes': 0, 'lea': 0, 'insets': 0}
    for k, cam in enumerate(frame.cameras):
        ox, oy = tile_origin(k, style)
        tile = img[oy:oy + th, ox:ox + tw]
        plain = scene.view(frame, cam.camera_id, style.tile)
        assert plain.std() > 3, f'{cam.camera_id}: the re-rendered view is flat'
        truth = scene.truth_boxes(frame, cam.camera_id, cam.image_size)
        lea = cam.lea_box()
        for b in cam.boxes or ():
            x0, y0, x1, y1 = tile_box(b, cam, style.tile)
            pts = [(x0, (y0 + y1) // 2), (x1, (y0 + y1) // 2), ((x0 + x1) // 2, y1)]
            colour = LEA_BOX if b is lea else BOX
            assert [tuple(tile[y, x]) for x, y in pts] == [colour] * 3, f'{cam.camera_id}: box {b} not drawn'
            assert any(tuple(plain[y, x]) != colour for x, y in pts), 'the view itself has the box colour'
            # Where truth puts it: the recorded box and the world's projection of its target.
            assert b.truth_id in truth, f'{cam.camera_id}: target {b.truth_id} not in the re-rendered view'
            assert iou(b.corners, truth[b.truth_id]) > 0.6, (b, truth[b.truth_id])
            counts['boxes'] += 1
        if lea is None:
            continue
        counts['lea'] += 1
        # The offset arrow from the image centre towards the box: magenta half-way along it.
        x0, y0, x1, y1 = tile_box(lea, cam, style.tile)
        mx, my = (tw // 2 + (x0 + x1) // 2) // 2, (th // 2 + (y0 + y1) // 2) // 2
        if math.hypot(mx - tw // 2, my - th // 2) > 12:   # longer than the centre cross
            near = tile[my - 1:my + 2, mx - 1:mx + 2].reshape(-1, 3)
            assert any(np.abs(p.astype(int) - LEA_BOX).max() < 90 for p in near), 'no offset arrow'
        # The inset shows the target: pixels of its appearance colour, centred in the crop.
        iw, ih = inset_size(style)
        crop = img[oy + th:oy + th + ih, ox:ox + iw].astype(int)
        colour = np.array(scene.scenario.targets[scene.world.target_ids.index(lea.truth_id)].appearance.color)
        ys, xs = np.nonzero(np.abs(crop - colour).max(axis=2) < 45)
        assert len(xs) > 0.01 * iw * ih, f'{cam.camera_id}: the inset does not show target {lea.truth_id}'
        assert abs(xs.mean() - iw / 2) < 0.2 * iw and abs(ys.mean() - ih / 2) < 0.25 * ih, 'target not centred'
        counts['insets'] += 1
    return counts


def check_episode(episode, frames: int):
    scene = Scene(episode.scenario)
    total = {'boxes': 0, 'lea': 0, 'insets': 0}
    for f in episode.select(frames):
        for k, v in check_frame(f, scene).items():
            total[k] += v
    return total


def test_bag_mosaic_boxes_where_truth_puts_them(bag_episode):
    ep = bag_episode
    live = json.loads((BAG.parent / 'live.json').read_text())   # what the recording counted
    assert ep.scenario.name == 'base-s0-000' and len(ep.frames) == live['frames']
    assert [c.camera_id for c in ep.frames[0].cameras] == ['cam0', 'cam1', 'cam2']
    total = check_episode(ep, 8)
    assert total['boxes'] >= 12 and total['lea'] >= 10 and total['insets'] == total['lea'], total


def test_fast_sim_mosaic_boxes_where_truth_puts_them(fast_episode):
    ep = fast_episode
    assert ep.frames[-1].time <= 6.0 + 1e-6 and len(ep.frames) >= 5
    total = check_episode(ep, 6)
    assert total['boxes'] >= 6 and total['lea'] >= 3, total


def test_bag_frames_carry_the_recorded_poses(bag_episode):
    """The frames hold what the bag recorded, field for field (read here independently)."""
    from ptz_bag.bag_io import read_messages
    states = {}
    for m in read_messages(BAG, ['/cam1/ptz/state'], deserialize=True):
        s = m.data.header.stamp
        states.setdefault(round(s.sec + s.nanosec * 1e-9, 6), m.data)
    last = list(states.values())[-1]
    cam = bag_episode.frames[-1].camera('cam1')
    assert (cam.pan, cam.tilt, cam.zoom, cam.hfov) == (last.pan, last.tilt, last.zoom, last.hfov)
    assert cam.mount == (last.mount_position.x, last.mount_position.y, last.mount_position.z)


def test_rerender_is_the_simulators_view():
    """A frame taken from a World (moving targets, heads slewing) re-renders to the image the
    World renders itself: the scene re-draws exactly what sim_node would have published."""
    from ptz_common.command import HeadCommand
    from ptz_sim_node.catalog import resolve
    from ptz_sim_node.world import World
    from ptz_viz.sim_frames import frame_from_world
    w = World(resolve('suite:complex:0:1'), seed=3)
    w.advance(2.0)
    w.command(0, HeadCommand.velocity(0.1, -0.02, 0.5, 3.0))
    w.command(2, HeadCommand.absolute(0.3, -0.05, 4.0))
    w.advance(0.5)
    assert np.any(w.head.current != 0) and np.any(w.speed > 0)
    frame = frame_from_world(w)
    scene = Scene(w.scenario)
    for c, cid in enumerate(w.camera_ids):
        assert np.array_equal(scene.view(frame, cid, (320, 180)), render(w, c, 320, 180)), cid


def test_gif_and_pngs(bag_episode, tmp_path):
    cfg = PictureConfig(frames=5, fps=5.0, style=STYLE, png_frames=True)
    result = write_pictures(bag_episode, tmp_path, cfg)
    gif = iio.imread(tmp_path / 'mosaic.gif', index=None)
    png = iio.imread(tmp_path / 'mosaic.png')
    assert result['frames'] == 5 and gif.shape[0] == 5
    assert gif.shape[1:3] == png.shape[:2] and png.shape[1] > 3 * STYLE.tile[0]   # mosaic + map
    assert len(list((tmp_path / 'frames').glob('*.png'))) == 5
    assert all(g[..., :3].std() > 10 for g in gif), 'an empty GIF frame'
    assert not np.array_equal(gif[0], gif[-1]), 'the animation does not change'
    top = iio.imread(tmp_path / 'topdown.png')
    assert top.shape[:2] == (cfg.topdown_size, cfg.topdown_size)


@pytest.mark.parametrize('frames', [1, 3, 7, 500])
def test_select_spreads_over_time(bag_episode, frames):
    pool = bag_episode.since_first_decision()
    first = next(k for k, f in enumerate(bag_episode.frames) if f.decision_step > 0)
    assert first > 0 and pool[0] is bag_episode.frames[first - 1] and pool[1].decision_step > 0
    chosen = bag_episode.select(frames)
    assert len(chosen) == min(frames, len(pool))
    assert chosen[-1] is bag_episode.frames[-1]
    if frames > 1:
        assert chosen[0] is pool[0]
        times = [f.time for f in chosen]
        assert times == sorted(times) and len(set(times)) == len(times)


def test_set_head_pose_round_trip():
    """World.set_head_pose (what the scene poses recorded heads with) gives back the PtzState
    it was set from; bad values are refused."""
    from ptz_sim_node.catalog import resolve
    from ptz_sim_node.world import World
    w = World(resolve('suite:base:0:0'), seed=0)
    w.set_head_pose('cam1', 0.4, -0.1, 7.5, (0.05, -0.01, 0.5))
    s = w.head_state('cam1')
    assert (s.pan, s.tilt, s.pan_rate, s.tilt_rate) == (0.4, -0.1, 0.05, -0.01)
    assert s.zoom == pytest.approx(7.5) and s.zoom_rate == pytest.approx(0.5) and s.moving
    w.set_head_pose('cam1', 0.4, -0.1, 7.5)
    assert not w.head_state('cam1').moving
    for bad in ((math.nan, 0.0, 1.0), (0.0, 0.0, 0.0)):
        with pytest.raises(ValueError, match='set_head_pose'):
            w.set_head_pose(0, *bad)
