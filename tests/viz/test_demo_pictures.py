"""The demo's pictures (scripts/graph_eval.py): per scenario folder, from the bag just recorded,
mosaic.gif with PICTURE_FRAMES frames, mosaic.png and topdown.png; a folder whose bag cannot
give them gets an error entry (the episode's metrics stand without pictures)."""
from __future__ import annotations

import importlib.util
import shutil
import time

import imageio.v3 as iio

from harness import ROOT

BAG = ROOT / 'tests' / 'graph' / 'data' / 'replay' / 'bag'


def graph_eval():
    spec = importlib.util.spec_from_file_location('graph_eval', ROOT / 'scripts' / 'graph_eval.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_graph_eval_writes_the_pictures_from_its_bag(tmp_path):
    ge = graph_eval()
    folder = tmp_path / 'base-0'
    shutil.copytree(BAG, folder / 'bag')
    t0 = time.monotonic()
    got = ge.write_pictures(folder)
    took = time.monotonic() - t0
    assert got.get('files') == ['mosaic.gif', 'mosaic.png', 'topdown.png'], got
    gif = iio.imread(folder / 'mosaic.gif', index=None)
    assert gif.shape[0] == ge.PICTURE_FRAMES
    assert gif.shape[1:3] == iio.imread(folder / 'mosaic.png').shape[:2]
    assert took < 60, f'{took:.1f} s for the pictures of one scenario'


def test_graph_eval_pictures_error_names_the_problem(tmp_path):
    got = graph_eval().write_pictures(tmp_path)
    assert 'no bag at' in got['error'], got
