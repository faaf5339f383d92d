"""Regenerate every results picture the README shows, from the committed logs and results.

    source scripts/env.sh && python scripts/make_pictures.py [--out DIR]

Nothing is retrained or re-evaluated: each picture is drawn again from the JSON its run left in
the repository, so the pictures always match the numbers in the README.

- LEA training curves: src/ptz_lea_node/doc/training_log_{dqn,pdqn}.json -> training_curve_*.png
- GPA training curves, per variant and seed: src/ptz_gpa_node/doc/<variant>_log_s<seed>.json ->
  <variant>_curve_s<seed>.png, and gpa_seeds.png: the three GNN seeds' greedy validation on one
  chart
- evaluation bar charts: src/ptz_gpa_node/doc/eval/<suite>.json -> <suite>_<metric>.png
- the confidence-model calibration plot: scripts/plot_confidence.py -> confidence.png
- the suite ceilings: ceiling_by_count of each evaluation JSON -> src/ptz_sim_node/doc/ceilings.png
- camera mosaics and the top-down map (ptz_viz's episode_pictures): of the shipped replay bag
  (tests/graph/data/replay/bag) -> src/ptz_viz/doc/replay_mosaic.{png,gif}, and of the seeded
  fast-simulator episode suite:complex:0:0 -> fast_complex0_{mosaic,topdown}.png

Without --out each picture goes where the README links it (next to its JSON); with --out all go
into DIR. Prints the written paths as JSON.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from ptz_lab import report  # noqa: E402
from ptz_lab.train_common import plot_curve as plot_lea  # noqa: E402
from ptz_lab.train_gpa import plot_curve as plot_gpa  # noqa: E402
from ptz_lab.train_maddpg import plot_curve as plot_maddpg  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LEA_DOC = ROOT / 'src/ptz_lea_node/doc'
GPA_DOC = ROOT / 'src/ptz_gpa_node/doc'
SIM_DOC = ROOT / 'src/ptz_sim_node/doc'
LEA_TITLES = {'dqn': 'LEA double DQN (duration grid)', 'pdqn': 'LEA P-DQN (continuous duration)'}
GPA_VARIANTS = {'training': 'gnn', 'mlp': 'mlp', 'coverage_only': 'coverage_only',
                'enhance_reward': 'enhance_reward', 'maddpg': 'maddpg'}
SUITES = ('base', 'complex', 'scale')


def load(path: Path) -> dict:
    if not path.is_file():
        raise SystemExit(f'make_pictures: {path} is missing (the run that writes it: see the README)')
    return json.loads(path.read_text())


def lea_curves(out) -> list[Path]:
    written = []
    for algo, title in LEA_TITLES.items():
        path = (out or LEA_DOC) / f'training_curve_{algo}.png'
        plot_lea(load(LEA_DOC / f'training_log_{algo}.json'), path, title)
        written.append(path)
    return written


def gpa_curves(out) -> list[Path]:
    written = []
    for prefix in GPA_VARIANTS:
        for seed in (1, 2, 3):
            log = load(GPA_DOC / f'{prefix}_log_s{seed}.json')
            name = 'training_curve' if prefix == 'training' else f'{prefix}_curve'
            path = (out or GPA_DOC) / f'{name}_s{seed}.png'
            (plot_maddpg if prefix == 'maddpg' else plot_gpa)(log, path)
            written.append(path)
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
    for seed in (1, 2, 3):
        v = load(GPA_DOC / f'training_log_s{seed}.json').get('validation') or []
        x = [e['episode'] for e in v]
        ax[0].plot(x, [e['vera'] for e in v], 'o-', ms=3, label=f'seed {seed}')
        ax[1].plot(x, [e['mean_reward'] for e in v], 'o-', ms=3, label=f'seed {seed}')
    ax[0].set(title='GPA (GNN): greedy validation VERA', xlabel='episode', ylim=(0, 1.02))
    ax[1].set(title='GPA (GNN): greedy validation mean reward', xlabel='episode')
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    path = (out or GPA_DOC) / 'gpa_seeds.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return written + [path]


def eval_charts(out) -> list[Path]:
    written = []
    for suite in SUITES:
        written += report.plots(load(GPA_DOC / 'eval' / f'{suite}.json'), out or GPA_DOC / 'eval')
    return written


def calibration(out) -> list[Path]:
    path = (out or SIM_DOC) / 'confidence.png'
    subprocess.run([sys.executable, str(ROOT / 'scripts/plot_confidence.py'), '--out', str(path)],
                   check=True, stdout=subprocess.DEVNULL)
    return [path]


def ceilings(out) -> list[Path]:
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    width = 0.8 / len(SUITES)
    for k, suite in enumerate(SUITES):
        result = load(GPA_DOC / 'eval' / f'{suite}.json')
        by = result['ceiling_by_count']
        xs = [int(t) for t in by]
        bars = ax.bar([i + (k - 1) * width for i in range(len(xs))], [100 * v for v in by.values()],
                      width, label=f'{suite} ({", ".join(map(str, xs))} targets)')
        ax.bar_label(bars, fmt='%.0f', fontsize=7)
    ax.set_xticks(range(3), ['fewest targets', 'middle', 'most targets'])
    ax.set(ylabel='% of targets some camera can enhance', ylim=(0, 110),
           title='Suite ceilings (noise-free, targets frozen at start)')
    ax.grid(axis='y', alpha=0.3)
    ax.legend(fontsize=8, loc='upper center', bbox_to_anchor=(0.5, -0.12), ncol=3)
    fig.tight_layout()
    path = (out or SIM_DOC) / 'ceilings.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def mosaics(out) -> list[Path]:
    import shutil
    import tempfile

    from ptz_viz.animate import main as episode_pictures
    doc = out or ROOT / 'src/ptz_viz/doc'
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        for source, name, picks in (
                (['--bag', str(ROOT / 'tests/graph/data/replay/bag')], 'replay',
                 (('mosaic.gif', 'replay_mosaic.gif'), ('mosaic.png', 'replay_mosaic.png'))),
                (['--fast-sim', 'suite:complex:0:0'], 'complex0',
                 (('mosaic.png', 'fast_complex0_mosaic.png'),
                  ('topdown.png', 'fast_complex0_topdown.png')))):
            folder = Path(tmp) / name
            if episode_pictures([*source, '--out', str(folder), '--frames', '12']) != 0:
                raise SystemExit(f'make_pictures: episode_pictures {" ".join(source)} failed')
            for src, dst in picks:
                shutil.copy(folder / src, doc / dst)
                written.append(doc / dst)
    return written


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='\n'.join(__doc__.splitlines()[1:]))
    ap.add_argument('--out', type=Path, help='write every picture here instead of next to its data')
    args = ap.parse_args()
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
    written = []
    for part in (lea_curves, gpa_curves, eval_charts, calibration, ceilings, mosaics):
        written += part(args.out)
    print(json.dumps([str(p) for p in written], indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
