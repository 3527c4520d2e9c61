# Copyright 2026 The hilbert_coverage_ros Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The report's figures: seed summaries, metrics vs team size, ablation bars, learning curves."""

from pathlib import Path

from hilbert_coverage_ros.rl import report
import numpy as np


def _figure(width: int, panels: int) -> tuple:
    """Return a headless matplotlib figure, 4 in high, and its row of `panels` axes."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width, 4), dpi=100)
    return fig, fig.subplots(1, panels)


def _save(fig, path: Path) -> Path:
    """Lay out and write `fig` to `path` (creating its folder); return the path."""
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def plot_seed_summary(rows: list, path: Path, title: str) -> Path:
    """Coverage ratio and redundancy vs agents per group: seed means with 95 % t-intervals."""
    fig, axes = _figure(11, 2)
    groups = list(dict.fromkeys(r['group'] for r in rows))
    for ax, key in zip(axes, report.SEED_METRICS, strict=True):
        for k, g in enumerate(groups):
            mine = sorted((r for r in rows if r['group'] == g), key=lambda r: r['agents'])
            x = np.array([r['agents'] for r in mine], dtype=float) + 0.15 * (k - len(groups) / 2)
            y = np.array([r[key]['mean'] for r in mine])
            half = np.array([0.0 if r[key]['ci_low'] is None else r[key]['mean']
                             - r[key]['ci_low'] for r in mine])
            n = max(r['n'] for r in mine)
            seeds = f'{n} seed' + ('s' if n > 1 else '')
            ax.errorbar(x, y, yerr=half, marker='o', capsize=3, label=f'{g} ({seeds})')
        ax.set_xlabel('agents')
        ax.set_ylabel(key.replace('_', ' '))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title + ' (mean over training seeds, 95 % t-interval)')
    return _save(fig, path)


def plot_vs_agents(results: list, methods: list, grid: int, path: Path) -> Path:
    """Reward, coverage ratio and redundancy vs agent count (the paper's figures)."""
    fig, axes = _figure(13, 3)
    for ax, key, label in zip(axes, ('reward', 'coverage_ratio', 'redundancy'),
                              ('episode reward (team, unshaped)', 'coverage ratio',
                               'redundancy (visits / unique cell)'), strict=True):
        for method in methods:
            rows = sorted((r for r in results if r['method'] == method and r['grid'] == grid),
                          key=lambda r: r['agents'])
            if not rows:
                continue
            x = [r['agents'] for r in rows]
            y = np.array([r[key] for r in rows])
            err = np.array([r.get(key + '_std', 0.0) for r in rows])
            ax.errorbar(x, y, yerr=err, marker='o', capsize=3, label=method)
        ax.set_xlabel('agents')
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f'{grid}x{grid}, greedy policies, held-out maps (error bars: std over episodes)')
    return _save(fig, path)


def plot_ablation(results: list, methods: list, grid: int, agents: int, path: Path) -> Path:
    """Bars of coverage ratio and redundancy for the ablation variants."""
    rows = [r for m in methods for r in [report.lookup(results, m, agents, grid)] if r is not None]
    fig, axes = _figure(11, 2)
    names = [r['method'] for r in rows]
    for ax, key in zip(axes, ('coverage_ratio', 'redundancy'), strict=True):
        ax.bar(range(len(rows)), [r[key] for r in rows],
               yerr=[r.get(key + '_std', 0.0) for r in rows], capsize=3)
        ax.set_xticks(range(len(rows)), names, rotation=30, ha='right', fontsize=8)
        ax.set_ylabel(key.replace('_', ' '))
        ax.grid(axis='y', alpha=0.3)
    fig.suptitle(f'Ablation, {agents} agents, {grid}x{grid}')
    return _save(fig, path)


def plot_learning_curves(runs: dict, path: Path) -> Path:
    """Plot evaluation coverage and reward vs training steps, mean (and range) over seeds."""
    fig, axes = _figure(11, 2)
    for label, paths in runs.items():
        logs = [report.read_eval_log(p) for p in paths]
        grid_steps = np.linspace(min(log[0][0] for log in logs),
                                 min(log[0][-1] for log in logs), 30)
        for ax, col in zip(axes, (2, 1), strict=True):
            curves = np.array([np.interp(grid_steps, log[0], log[col]) for log in logs])
            ax.plot(grid_steps, curves.mean(0), label=f'{label} ({len(logs)} seeds)')
            ax.fill_between(grid_steps, curves.min(0), curves.max(0), alpha=0.15)
    axes[0].set_ylabel('evaluation coverage ratio')
    axes[1].set_ylabel('evaluation reward (team)')
    for ax in axes:
        ax.set_xlabel('training steps (agent-transitions)')
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, path)
