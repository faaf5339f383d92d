"""Renderer: any size, RGB uint8, targets drawn where the world projects them, in their colours."""
import math

import numpy as np
import pytest

from ptz_common.command import HeadCommand
from ptz_sim_node.render import render
from ptz_sim_node.scenario import Appearance
from ptz_sim_node.suites import generate
from ptz_sim_node.world import World
from simtools import one_camera, person, tree


@pytest.mark.parametrize('size', [(640, 360), (1920, 1080), (320, 240), (97, 61)])
def test_any_resolution(size):
    w = World(generate('complex', 0, 80), seed=0)
    img = render(w, 0, *size)
    assert img.shape == (size[1], size[0], 3) and img.dtype == np.uint8


def _zoomed(colour, texture=0, x=120.0, y=0.0):
    w = World(one_camera([person(0, x, y, appearance=Appearance(colour, texture))], image_size=(640, 360)), seed=0)
    pan, tilt = w.pan_tilt_towards(0, w.target_center(0))
    w.command(0, HeadCommand.absolute(pan + 0.004, tilt - 0.002, 12.0))
    w.advance(30.0)
    return w


def test_target_is_drawn_inside_its_projected_box():
    w = _zoomed((250, 10, 200))
    img = render(w, 0)
    mask = np.all(np.abs(img.astype(int) - [250, 10, 200]) < 8, axis=-1)
    ys, xs = np.nonzero(mask)
    assert mask.sum() > 100
    d = w.detections(0)[0]
    v = w.view()
    u0, u1 = v.u0[0, 0] / 3, v.u1[0, 0] / 3
    v0, v1 = v.v0[0, 0] / 3, v.v1[0, 0] / 3
    # The torso (target colour) spans the full box width and lies within the box.
    assert xs.min() >= math.floor(u0) - 1 and xs.max() <= math.ceil(u1) + 1
    assert ys.min() >= math.floor(v0) - 1 and ys.max() <= math.ceil(v1) + 1
    assert xs.max() - xs.min() >= (u1 - u0) - 3
    assert abs((xs.min() + xs.max()) / 2 - d.cx) < 0.1 * d.width + 2


def test_targets_are_told_apart_by_colour_histograms():
    def hist(img, w):
        v = w.view()
        crop = img[int(v.v0[0, 0] / 3):int(v.v1[0, 0] / 3), int(v.u0[0, 0] / 3):int(v.u1[0, 0] / 3)]
        h = np.histogramdd(crop.reshape(-1, 3), bins=4, range=[(0, 256)] * 3)[0].ravel()
        return h / h.sum()
    wa, wb = _zoomed((220, 40, 40), 1), _zoomed((40, 80, 220), 3)
    ha, hb = hist(render(wa, 0), wa), hist(render(wb, 0), wb)
    ha2 = hist(render(wa, 0), wa)
    assert np.minimum(ha, ha2).sum() > 0.99                  # deterministic
    assert np.minimum(ha, hb).sum() < 0.7                    # histogram intersection tells them apart


def test_occluder_is_painted_over_the_target_behind_it():
    w = World(one_camera([person(0, 120.0, 0.0, appearance=Appearance((250, 10, 200), 0))],
                         occluders=[tree(60.0, 0.0, radius=3.0, height=12.0)], image_size=(640, 360)), seed=0)
    pan, tilt = w.pan_tilt_towards(0, w.target_center(0))
    w.command(0, HeadCommand.absolute(pan, tilt, 6.0))
    w.advance(30.0)
    img = render(w, 0)
    assert not np.any(np.all(np.abs(img.astype(int) - [250, 10, 200]) < 8, axis=-1))
