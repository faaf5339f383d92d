"""Tables and bar charts of an ``evaluate`` result, in the paper's layout (tables 2-5).

Rates are printed in per cent. For the learned methods (several training seeds) a rate is the
mean over seeds and ``±`` the standard deviation over seeds; IAC and EAC are, as in the paper,
mean ± standard deviation over episodes (for learned methods: both averaged over the seeds).
VERA is also given against the suite's bound (``bound``): ``ceiling_motion`` where the evaluated
targets move, the frozen ``ceiling`` where they stand still (or the JSON predates the other).
"""
from __future__ import annotations

import math
from pathlib import Path

LABELS = {'gnn': 'GNN (ours)', 'gnn_joint': 'GNN, decoded jointly', 'gnn_pair': 'GNN pair head, imitation', 'gnn_residual': 'GNN residual on Hungarian, imitation',
          'gnn_finetune': 'GNN residual, imitation + fine-tuning', 'gnn_rl': 'GNN residual, fine-tuning only', 'mlp': 'MLP', 'coverage_only': 'GNN, coverage-only reward',
          'enhance_reward': 'GNN, + enhancement bonus', 'untrained': 'GNN, untrained', 'untrained_pair': 'GNN pair head, untrained',
          'maddpg': 'MADDPG', 'hungarian': 'Hungarian', 'hungarian_kf': 'Hungarian on Kalman predictions',
          'greedy': 'Greedy nearest',
          'random': 'Random feasible',
          'lea_only': 'LEA only (no planner)', 'static': 'Static (no control)',
          'oracle': 'Oracle (truth)'}
TITLES = {'base': 'Base suite: 3 cameras, static targets (paper tables 2-4)',
          'complex': 'Complex suite: moving targets, occluders, haze (paper table 5)',
          'scale': 'Scale suite: 8-32 cameras, twice as many static targets',
          'dispatch': 'Dispatch suite: 3-8 cameras of different reach, 1.75x as many targets, none '
                      'in a capable camera\'s start view'}


def _pct(cell: dict, key: str) -> str:
    v = cell.get(key)
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 'n/a'
    s = f'{100 * v:.1f}'
    sd = cell.get('seed_std', {}).get(key)
    return f'{s} ± {100 * sd:.1f}' if sd is not None else s


def _conf(cell: dict, key: str) -> str:
    m, s = cell.get(f'{key}_mean'), cell.get(f'{key}_std')
    if m is None or (isinstance(m, float) and math.isnan(m)):
        return 'n/a'
    return f'{m:.2f} ± {s:.2f}'


def _num(cell: dict, key: str, fmt: str = '{:.1f}') -> str:
    v = cell.get(key)
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 'n/a'
    sd = cell.get('seed_std', {}).get(key)
    return fmt.format(v) + (f' ± {fmt.format(sd)}' if sd is not None else '')


def bound(result: dict) -> tuple[str, dict]:
    """(name, per-count fractions) of the ceiling VERA is scored against: ``ceiling_motion``
    for moving targets (the frozen ceiling is no bound for them), else ``ceiling``."""
    if result.get('moving_targets') and 'ceiling_motion_by_count' in result:
        return 'ceiling_motion', result['ceiling_motion_by_count']
    return 'ceiling', result.get('ceiling_by_count', {})


def table(result: dict, methods: list[str], title: str) -> str:
    name, ceil = bound(result)
    rows = [f'**{title}**', '',
            f'| targets | method | ACR % | ACR_time % | VERA % | VERA / {name} % | IAC | EAC | AS | time to all, s |',
            '|---|---|---|---|---|---|---|---|---|---|']
    counts = next(iter(result['results'].values())).keys()
    for t in counts:
        for m in methods:
            cell = result['results'].get(m, {}).get(t)
            if cell is None:
                continue
            c = ceil.get(t) or 1.0
            rel = {'VERA': cell['VERA'] / c,
                   'seed_std': {'VERA': cell['seed_std']['VERA'] / c} if 'seed_std' in cell else {}}
            rows.append(f'| {t} | {LABELS.get(m, m)} | {_pct(cell, "ACR")} | {_pct(cell, "ACR_time")} | {_pct(cell, "VERA")} | '
                        f'{_pct(rel, "VERA")} | {_conf(cell, "IAC")} | {_conf(cell, "EAC")} | '
                        f'{_num(cell, "AS")} | {_num(cell, "time_to_all_s")} |')
    return '\n'.join(rows)


def _ceilings(result: dict) -> str:
    """The sentence stating the suite's ceilings and which one VERA is scored against."""
    by = lambda key: ', '.join(f'{t}: {100 * v:.1f} %' for t, v in result[key].items())
    out = (f'Ceiling (targets some camera can enhance at all, frozen at their start): '
           f'{100 * result["ceiling"]:.1f} % ({by("ceiling_by_count")}).')
    if 'ceiling_motion' in result:
        out += (f' ceiling_motion (some camera can enhance them at a frame of their true paths '
                f'within {result["protocol"]["max_episode_time_s"]:g} s, from the start poses at '
                f'the head rates): {100 * result["ceiling_motion"]:.1f} % ({by("ceiling_motion_by_count")}).')
    return out + f' VERA is scored against {bound(result)[0]}.'


def markdown(result: dict) -> str:
    suite = result['suite']
    have = [m for m in LABELS if m in result['results']]
    p = result['protocol']
    head = [f'### {TITLES.get(suite, suite)}', '',
            f'Suite seed {result["seed"] if result["seed"] is not None else "0 (shipped files)"}, '
            f'{p["per_count"]} scenarios per target count; episodes end when every target is '
            f'enhanced, after {p["max_steps"]} planner steps or {p["max_episode_time_s"]:g} s. '
            f'{_ceilings(result)} '
            f'Learned methods: mean ± std over training seeds {p["gpa_seeds"]}.', '']
    parts = ['\n'.join(head), table(result, have, 'All methods')]
    if suite == 'base':
        if 'maddpg' in have and 'gnn' in have:
            parts.append(table(result, ['maddpg', 'gnn'], 'Table 2: comparison with MADDPG'))
        if 'mlp' in have and 'gnn' in have:
            parts.append(table(result, ['mlp', 'gnn'], 'Table 3: network architecture ablation'))
        if 'coverage_only' in have and 'gnn' in have:
            rows = ['coverage_only', 'gnn'] + (['enhance_reward'] if 'enhance_reward' in have else [])
            parts.append(table(result, rows, 'Table 4: reward ablation (coverage only; coverage + '
                                             'confidence, the paper\'s; + enhancement bonus, ours)'))
    if 'command' in result:
        parts.append(f'Command: `{result["command"]}`')
    return '\n\n'.join(parts) + '\n'


def plots(result: dict, out: Path) -> list[Path]:
    """One bar chart per metric: groups = target counts, bars = methods (error bars: the std
    over training seeds for learned methods); the ceiling drawn on the VERA chart."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    out.mkdir(parents=True, exist_ok=True)
    methods = [m for m in LABELS if m in result['results']]
    counts = list(next(iter(result['results'].values())).keys())
    written = []
    for key, label, scale in (('VERA', 'VERA %', 100), ('ACR', 'ACR %', 100),
                              ('EAC_mean', 'EAC', 1), ('AS', 'AS (planner steps)', 1),
                              ('time_to_all_s', 'time until all enhanced, s', 1)):
        fig, ax = plt.subplots(figsize=(3.6 + 1.1 * len(counts) * max(1, len(methods)) / 3, 3.6))
        width = 0.8 / max(1, len(methods))
        x = np.arange(len(counts))
        for k, m in enumerate(methods):
            cells = [result['results'][m][t] for t in counts]
            v = [scale * c[key] if c.get(key) is not None else np.nan for c in cells]
            err = [scale * c.get('seed_std', {}).get(key, 0.0) for c in cells]
            ax.bar(x + (k - (len(methods) - 1) / 2) * width, v, width, yerr=err, capsize=2,
                   label=LABELS[m])
        name, ceil = bound(result)
        if key == 'VERA':
            for i, t in enumerate(counts):
                ax.hlines(100 * ceil[t], i - 0.45, i + 0.45, colors='k', linestyles='--', lw=1)
        ax.set_xticks(x, [f'{t} targets' for t in counts])
        ax.set_ylabel(label)
        ax.set_title(f'{result["suite"]} suite: {label}' + (f' (dashed: {name})' if key == 'VERA' else ''),
                     fontsize=10)
        ax.grid(axis='y', alpha=0.3)
        ax.legend(fontsize=7, loc='center left', bbox_to_anchor=(1.01, 0.5))   # beside, not on, the bars
        fig.tight_layout()
        path = out / f'{result["suite"]}_{key.lower()}.png'
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
