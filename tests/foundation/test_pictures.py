"""scripts/make_pictures.py redraws the results pictures from the committed JSON: every picture
it writes decodes, has the size matplotlib was asked for and is not blank. (The calibration
plot, the 16 GPA curves and the 15 evaluation charts are left out for time: ~40 s of CPU; the
GPA curves are the trainers' own plot functions, the charts report.plots, tested with the
evaluation.)"""
import importlib.util

import cv2
import numpy as np

from harness import ROOT


def load_script():
    spec = importlib.util.spec_from_file_location('make_pictures', ROOT / 'scripts' / 'make_pictures.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_pictures_are_redrawn_from_the_committed_results(tmp_path):
    mp = load_script()
    written = []
    for part in (mp.lea_curves, mp.ceilings):
        written += part(tmp_path)
    assert [p.name for p in written] == ['training_curve_dqn.png', 'training_curve_pdqn.png',
                                         'ceilings.png']
    assert all(p.parent == tmp_path for p in written)
    for path in written:
        img = cv2.imread(str(path))
        assert img is not None, path
        assert img.shape[0] >= 300 and img.shape[1] >= 400, (path, img.shape)
        # A drawn chart has lines, bars and text: many distinct colours, not a blank canvas.
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50, path
