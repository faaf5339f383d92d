"""Training curves of the planners' trainers (train_gpa, train_maddpg): per-episode values,
their moving mean and the greedy validation points, one panel per quantity, saved as PNG."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_training_curve(log: dict, path: Path, panels, title: str, window: int = 50) -> None:
    """``panels``: (episode key, panel title, validation key or None) per panel, read from
    ``log['episodes']`` and ``log['validation']``."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    eps = log['episodes']
    x = np.array([e['episode'] for e in eps])
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.8), squeeze=False)
    for a, (key, panel_title, val_key) in zip(axes[0], panels):
        y = np.array([e[key] for e in eps], dtype=float)
        a.plot(x, y, alpha=0.25, lw=0.8)
        k = min(window, len(y))
        if k:
            a.plot(x[k - 1:], np.convolve(y, np.ones(k) / k, mode='valid'), lw=1.8,
                   label=f'moving mean of {k}')
        v = log.get('validation') or []
        if v and val_key:
            a.plot([e['episode'] for e in v], [e[val_key] for e in v], 'o-', color='k', ms=4,
                   label='greedy validation')
        a.set(title=panel_title, xlabel='episode')
        a.grid(alpha=0.3)
        a.legend(loc='best', fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
