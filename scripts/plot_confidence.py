#!/usr/bin/env python3
"""Plots of the simulator's detector-confidence model (package README figure):

    source scripts/env.sh && python scripts/plot_confidence.py [--out src/ptz_sim_node/doc/confidence.png]

(a) confidence vs box height in sensor pixels, per target difficulty, with the frame-noise band;
(b) confidence vs head angular speed (pan) for a person 100 m away at several zooms;
(c) confidence vs zoom for a centred person at several distances (what enhancement buys);
(d) confidence vs zoom for a centred person at 200 m in haze (meteorological visibility): haze
raises the pixels needed, and zooming in wins the score back.
Panels (b)-(d) run the World itself (projection, blur, framing, haze), not just the formula;
(b) on an ideal head (instant speed changes) so the speed on the axis is the one plotted."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ptz_common import defaults as D  # noqa: E402
from ptz_common.command import HeadCommand  # noqa: E402
from ptz_sim_node import confidence as cm  # noqa: E402
from ptz_sim_node.scenario import CameraSpec, Scenario, TargetSpec  # noqa: E402
from ptz_sim_node.world import World  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
P = cm.DEFAULT_PARAMS


def world(distance, difficulty=0.3, ideal=False, visibility_km=math.inf):
    cam = CameraSpec(id='cam0', **(dict(max_pan_accel=math.inf, max_tilt_accel=math.inf,
                                         max_zoom_accel=math.inf, focus_time=0.0) if ideal else {}))
    s = Scenario(name='plot', cameras=(cam,), visibility_km=visibility_km,
                 targets=(TargetSpec(id=0, class_name='person', position=(distance, 0.0), difficulty=difficulty),))
    w = World(s, seed=0)
    pan, tilt = w.pan_tilt_towards(0, w.target_center(0))
    w.command(0, HeadCommand.absolute(pan, tilt))
    w.advance(30.0)
    return w


def at_zoom(w, zoom):
    w.command(0, HeadCommand.absolute(w.head_state(0).pan, w.head_state(0).tilt, zoom))
    w.advance(30.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--out', default=str(ROOT / 'src' / 'ptz_sim_node' / 'doc' / 'confidence.png'))
    args = ap.parse_args()
    fig, ax = plt.subplots(1, 4, figsize=(21, 4.6))

    sensor_h = D.SENSOR_SIZE[1]
    h = np.geomspace(3, sensor_h, 300)
    rng = np.random.default_rng(0)
    for d, colour in ((0.0, 'tab:green'), (0.5, 'tab:blue'), (1.0, 'tab:red')):
        e = cm.expected_confidence(h, h / sensor_h, 0, 0, 1, 0, 0, 100, math.inf, d)
        noisy = cm.noisy_confidence(e[:, None], rng.standard_normal((h.size, 400)))
        ax[0].plot(h, e, color=colour, label=f'difficulty {d:g}')
        ax[0].fill_between(h, *np.quantile(noisy, [0.05, 0.95], axis=1), color=colour, alpha=0.15)
    f_wide = CameraSpec(id='cam0').optics.focal_px(D.ZOOM_LIMITS[0], D.SENSOR_SIZE[0])   # px at the wide end
    for dist in (35, 100, 200):
        ax[0].axvline(f_wide * 1.7 / dist, color='grey', ls=':', lw=1)
        ax[0].text(f_wide * 1.7 / dist, 0.02, f' person\n {dist} m\n zoom 1', fontsize=7, color='grey')
    ax[0].axhline(0.9, color='k', ls='--', lw=0.8)
    ax[0].axhline(P.detect_threshold, color='k', ls=':', lw=0.8)
    ax[0].set(xscale='log', xlabel=f'box height, sensor px (of {sensor_h})', ylabel='confidence',
              title='(a) size: centred, still, clear; band = 5-95 % frame noise', ylim=(0, 1))
    ax[0].legend(loc='center right', fontsize=8)

    speeds = np.linspace(0, 10, 41)
    for zoom, colour in ((1, 'tab:green'), (5, 'tab:blue'), (15, 'tab:red')):
        w = world(100.0, ideal=True)
        at_zoom(w, zoom)
        out = []
        for sp in speeds:
            w.command(0, HeadCommand.velocity(pan_rate=math.radians(sp), duration=1.0))
            w.advance(1e-4)     # the head is now turning at `sp`; the frame is barely off centre
            out.append(float(w.expected_confidence(0)[0]))
            w.command(0, HeadCommand.velocity(pan_rate=-math.radians(sp), duration=1e-4))
            w.advance(1e-4)
        ax[1].plot(speeds, out, color=colour, label=f'zoom {zoom}')
    ax[1].axhline(0.9, color='k', ls='--', lw=0.8)
    ax[1].set(xlabel='pan speed, deg/s', ylabel='expected confidence', ylim=(0, 1),
              title=f'(b) motion blur: person at 100 m, exposure {P.exposure * 1e3:g} ms')
    ax[1].legend(fontsize=8)

    zooms = np.geomspace(1, 30, 40)
    for dist, colour in ((35, 'tab:green'), (100, 'tab:blue'), (200, 'tab:red')):
        w = world(float(dist), difficulty=0.5)
        out = []
        for z in zooms:
            at_zoom(w, float(z))
            out.append(float(w.expected_confidence(0)[0]))
        ax[2].plot(zooms, out, color=colour, label=f'{dist} m')
    ax[2].axhline(0.9, color='k', ls='--', lw=0.8)
    ax[2].set(xscale='log', xlabel='zoom (magnification)', ylabel='expected confidence', ylim=(0, 1),
              title='(c) zooming on a centred person, difficulty 0.5')
    ax[2].legend(fontsize=8)

    for vis, colour in ((1.5, 'tab:red'), (3.0, 'tab:orange'), (8.0, 'tab:blue'), (math.inf, 'tab:green')):
        w = world(200.0, difficulty=0.5, visibility_km=vis)
        out = []
        for z in zooms:
            at_zoom(w, float(z))
            out.append(float(w.expected_confidence(0)[0]))
        ax[3].plot(zooms, out, color=colour, label='clear' if math.isinf(vis) else f'visibility {vis:g} km')
    ax[3].axhline(0.9, color='k', ls='--', lw=0.8)
    ax[3].set(xscale='log', xlabel='zoom (magnification)', ylabel='expected confidence', ylim=(0, 1),
              title='(d) haze: person at 200 m, difficulty 0.5')
    ax[3].legend(fontsize=8)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(args.out)


if __name__ == '__main__':
    main()
