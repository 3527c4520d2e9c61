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

"""
Reports from training logs and ``rl.evaluate`` JSON: T_conv over seeds, paper tables, plots.

* ``python -m hilbert_coverage_ros.rl.report tconv --run hppo='runs/hppo_s*' --run ...
  [--markdown F] [--json F]``: T_conv of every run (``metrics.t_conv`` on the eval.csv rewards
  against training steps), mean over seeds with a 95 % t-interval.
* ``... tables --json EVAL.json [...] [--markdown F]``: Table I (coverage ratio) and Table II
  (redundancy) for the given methods next to the paper's numbers.
* ``... seeds --json EVAL.json [...] --group ppo='ppo,ppo_s*' --group ... [--compare hppo:ppo]``:
  one number per training seed (its mean over episodes), then per team size the mean over seeds
  with a 95 % t-interval, and for each ``H:BASE`` pair the differences with Welch's t-test
  (``--plot F``: the same as a figure).
* ``... goal --json [LABEL=]EVAL.json [...] [--reference hilbert_sweep] [--markdown F]
  [--out-json F]``: issue 15's goal per (maps, failures, agents) cell against the reference
  (``rl.goal``); LABEL names the file's policy (several trainings of one policy name).
* ``... plots --json EVAL.json [...] --out-dir docs/img [--run label=GLOB ...]
  [--ablation METHOD ...]``: reward / coverage / redundancy vs agent count, the 8-agent ablation
  bars, and learning curves (evaluation coverage vs steps, mean over seeds).
"""

import argparse
import csv
import fnmatch
import glob
import json
import math
from pathlib import Path
import sys
from typing import Optional
import warnings

from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core import metrics
from hilbert_coverage_ros.rl import goal
import numpy as np
from scipy import stats

# Paper, Tables I and II (64x64), by method and team size.
PAPER_COVERAGE = {'DQN': (0.676, 0.729, 0.721, 0.589), 'H-DQN': (0.831, 0.882, 0.890, 0.895),
                  'PPO': (0.712, 0.760, 0.772, 0.683), 'H-PPO': (0.871, 0.904, 0.917, 0.927)}
PAPER_REDUNDANCY = {'DQN': (3.477, 2.964, 3.142, 4.173), 'H-DQN': (2.395, 2.184, 2.071, 1.948),
                    'PPO': (2.962, 2.816, 2.742, 3.354), 'H-PPO': (1.985, 1.891, 1.841, 1.768)}
PAPER_AGENTS = (4, 8, 12, 16)
PAPER_NAME = {'dqn': 'DQN', 'hdqn': 'H-DQN', 'ppo': 'PPO', 'hppo': 'H-PPO'}


def read_eval_log(path: Path) -> tuple:
    """Return (steps, reward, coverage_ratio, redundancy) arrays of one eval.csv."""
    with Path(path).open(encoding='utf-8') as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f'{path}: no evaluation rows')
    cols = [np.array([float(r[k]) for r in rows]) for k in
            ('steps', 'reward', 'coverage_ratio', 'redundancy')]
    return tuple(cols)


def parse_runs(specs: list) -> dict:
    """``label=GLOB`` strings -> {label: [eval.csv paths]} (directories or files)."""
    runs = {}
    for spec in specs:
        if '=' not in spec:
            raise ValueError(f'--run must be LABEL=GLOB, got {spec!r}')
        label, pattern = spec.split('=', 1)
        paths = []
        for match in sorted(glob.glob(pattern)):
            p = Path(match)
            p = p / 'eval.csv' if p.is_dir() else p
            if p.exists():
                paths.append(p)
        if not paths:
            raise ValueError(f'--run {label}: no eval.csv matches {pattern!r}')
        runs[label] = paths
    return runs


def tconv_table(runs: dict, metric: str = 'reward') -> list:
    """
    One row per label: per-seed T_conv (steps) and the summary over seeds.

    ``metric`` is the evaluation column the criterion watches: 'reward' (docs/design.md) or
    'coverage_ratio' (a bounded signal, reported as a supplement).
    """
    column = {'reward': 1, 'coverage_ratio': 2}
    if metric not in column:
        raise ValueError(f'metric must be one of {sorted(column)}, got {metric!r}')
    rows = []
    for label, paths in runs.items():
        values = []
        for p in paths:
            log = read_eval_log(p)
            values.append(metrics.t_conv(log[column[metric]], log[0]))
        summary = metrics.t_conv_summary(values)
        rows.append({'method': label, 'metric': metric, 'runs': [str(p.parent) for p in paths],
                     't_conv_steps': values, **summary})
    return rows


def _fmt_steps(value: float) -> str:
    return 'inf' if not math.isfinite(value) else f'{value / 1000:.0f}k'


def tconv_markdown(rows: list) -> str:
    """Markdown table of :func:`tconv_table`."""
    lines = ['| method | seeds | T_conv mean (steps) | 95 % CI | never converged | per seed |',
             '|---|---|---|---|---|---|']
    for r in rows:
        ci = ('n/a' if not math.isfinite(r['ci_low']) or math.isnan(r['ci_low'])
              else f'[{_fmt_steps(r["ci_low"])}, {_fmt_steps(r["ci_high"])}]')
        lines.append(f'| {r["method"]} | {r["n"]} | {_fmt_steps(r["mean"])} | {ci} | '
                     f'{r["never"]} | {", ".join(_fmt_steps(v) for v in r["t_conv_steps"])} |')
    return '\n'.join(lines) + '\n'


def load_results(paths: list) -> list:
    """
    Concatenate the ``results`` of several rl.evaluate JSON files.

    ValueError when they were taken under different evaluation protocols (`--protocol`; a file
    from before the flag is `ours`): their cells would not compare.
    """
    results = []
    for p in paths:
        document = json.loads(Path(p).read_text(encoding='utf-8'))
        if 'results' not in document:
            raise ValueError(f'{p}: no "results" list (not an rl.evaluate --json file)')
        results.extend(document['results'])
    check_one_protocol(results)
    return results


def load_labelled(specs: list, reference: str) -> list:
    """
    Load ``[LABEL=]PATH`` evaluation files; LABEL renames every method but `reference` in PATH.

    A file with several such methods gets ``LABEL:method`` names.
    """
    results = []
    for spec in specs:
        label, sep, path = str(spec).partition('=')
        if not sep or '/' in label or Path(spec).exists():
            label, path = '', str(spec)
        rows = [dict(r) for r in load_results([Path(path)])]
        others = {r['method'] for r in rows if r['method'] != reference}
        for r in rows:
            if label and r['method'] != reference:
                r['method'] = label if len(others) == 1 else f'{label}:{r["method"]}'
        results.extend(rows)
    check_one_protocol(results)
    return results


def check_one_protocol(results: list) -> None:
    """Raise ValueError when results mix evaluation protocols (load_results)."""
    protocols = sorted({str(r.get('protocol', 'ours')) for r in results})
    if len(protocols) > 1:
        raise ValueError(f'the files mix evaluation protocols {protocols}: report each apart')


def lookup(results: list, method: str, agents: int, grid: int) -> Optional[dict]:
    for r in results:
        if r['method'] == method and r['agents'] == agents and r['grid'] == grid:
            return r
    return None


def paper_tables(results: list, methods: list, grid: int = 64) -> str:
    """Tables I and II (ours vs paper) as Markdown; methods are rl.evaluate method names."""
    out = []
    for title, key, paper in (('Table I: coverage ratio', 'coverage_ratio', PAPER_COVERAGE),
                              ('Table II: redundancy (visits per unique cell)', 'redundancy',
                               PAPER_REDUNDANCY)):
        out.append(f'**{title}, {grid}x{grid}** (ours, mean ± std over episodes / paper)\n')
        out.append('| method | ' + ' | '.join(f'{n} agents' for n in PAPER_AGENTS) + ' |')
        out.append('|---|' + '---|' * len(PAPER_AGENTS))
        for method in methods:
            cells = []
            for i, n in enumerate(PAPER_AGENTS):
                r = lookup(results, method, n, grid)
                ours = 'n/a' if r is None else f'{r[key]:.3f} ± {r[key + "_std"]:.3f}'
                ref = paper.get(PAPER_NAME.get(method, ''), None)
                cells.append(ours + ('' if ref is None else f' / {ref[i]:.3f}'))
            out.append(f'| {method} | ' + ' | '.join(cells) + ' |')
        out.append('')
    return '\n'.join(out)


SEED_METRICS = ('coverage_ratio', 'redundancy')


def parse_groups(specs: list) -> dict:
    """``label=PATTERN[,PATTERN...]`` strings -> {label: [fnmatch patterns of method names]}."""
    groups = {}
    for spec in specs:
        label, sep, patterns = spec.partition('=')
        if not sep or not label or not patterns:
            raise ValueError(f'--group must be LABEL=PATTERN[,PATTERN...], got {spec!r}')
        groups[label] = patterns.split(',')
    return groups


def _interval(values: np.ndarray) -> tuple:
    mean = float(values.mean())
    if values.size < 2:
        return mean, None, None
    half = metrics.t_half_width(values)
    return mean, mean - half, mean + half


def seed_summary(results: list, groups: dict, grid: int = 64) -> list:
    """
    Per group and team size: the seeds' values and their mean with a 95 % t-interval.

    Each result (one policy = one training seed) contributes its episode mean; a group whose
    patterns match no result on ``grid`` is an error.
    """
    rows = []
    for label, patterns in groups.items():
        mine = [r for r in results if r['grid'] == grid
                and any(fnmatch.fnmatchcase(r['method'], p) for p in patterns)]
        if not mine:
            raise ValueError(f'--group {label}: no {grid}x{grid} result matches {patterns}')
        for agents in sorted({r['agents'] for r in mine}):
            seeds = sorted((r for r in mine if r['agents'] == agents),
                           key=lambda r: r['method'])
            row = {'group': label, 'agents': agents, 'grid': grid,
                   'methods': [r['method'] for r in seeds], 'n': len(seeds)}
            for key in SEED_METRICS:
                values = np.array([r[key] for r in seeds], dtype=np.float64)
                mean, low, high = _interval(values)
                row[key] = {'values': values.tolist(), 'mean': mean, 'ci_low': low,
                            'ci_high': high}
            rows.append(row)
    return rows


def _welch_p(a: np.ndarray, b: np.ndarray) -> Optional[float]:
    """Two-sided Welch t-test p; None under two values a side or with no spread at all."""
    if min(a.size, b.size) < 2 or (np.ptp(a) == 0.0 and np.ptp(b) == 0.0):
        return None
    with warnings.catch_warnings():  # one constant side: scipy warns, the test still holds
        warnings.simplefilter('ignore', RuntimeWarning)
        return float(stats.ttest_ind(a, b, equal_var=False).pvalue)


def compare_groups(rows: list, pairs: list) -> list:
    """
    ``H:BASE`` pairs -> per team size: differences of the seed means and Welch's t-test p.

    ``better`` is true where H has the higher coverage ratio and the lower redundancy.
    """
    by_key = {(r['group'], r['agents']): r for r in rows}
    out = []
    for pair in pairs:
        mine, sep, base = pair.partition(':')
        if not sep or not any(g == mine for g, _ in by_key) or not any(
                g == base for g, _ in by_key):
            raise ValueError(f'--compare must be H:BASE of two --group labels, got {pair!r}')
        for agents in sorted(a for g, a in by_key if g == mine):
            if (base, agents) not in by_key:
                continue
            a, b = by_key[(mine, agents)], by_key[(base, agents)]
            row = {'compare': pair, 'agents': agents}
            for key in SEED_METRICS:
                va, vb = np.array(a[key]['values']), np.array(b[key]['values'])
                p = _welch_p(va, vb)
                row[key] = {'difference': float(va.mean() - vb.mean()), 'p': p}
            row['better'] = (row['coverage_ratio']['difference'] > 0
                             and row['redundancy']['difference'] < 0)
            out.append(row)
    return out


def _fmt_interval(stat: dict) -> str:
    if stat['ci_low'] is None:
        return f'{stat["mean"]:.3f}'
    return f'{stat["mean"]:.3f} [{stat["ci_low"]:.3f}, {stat["ci_high"]:.3f}]'


def seeds_markdown(rows: list, comparisons: list) -> str:
    """Markdown of :func:`seed_summary` and :func:`compare_groups`."""
    agents = sorted({r['agents'] for r in rows})
    by_key = {(r['group'], r['agents']): r for r in rows}
    groups = list(dict.fromkeys(r['group'] for r in rows))
    out = []
    for key, title in (('coverage_ratio', 'coverage ratio'), ('redundancy', 'redundancy')):
        out.append(f'**{title}, mean over training seeds [95 % t-interval] (seeds)**\n')
        out.append('| method | ' + ' | '.join(f'{n} agents' for n in agents) + ' |')
        out.append('|---|' + '---|' * len(agents))
        for g in groups:
            cells = [f'{_fmt_interval(by_key[(g, n)][key])} ({by_key[(g, n)]["n"]})'
                     if (g, n) in by_key else 'n/a' for n in agents]
            out.append(f'| {g} | ' + ' | '.join(cells) + ' |')
        out.append('')
    if comparisons:
        out.append('| comparison | agents | Δ coverage ratio | Δ redundancy | better on both |')
        out.append('|---|---|---|---|---|')
        for c in comparisons:
            cells = [f'{c[k]["difference"]:+.3f} ('
                     + ('n/a' if c[k]['p'] is None else f'p {c[k]["p"]:.2f}') + ')'
                     for k in SEED_METRICS]
            out.append(f'| {c["compare"]} | {c["agents"]} | {cells[0]} | {cells[1]} | '
                       f'{"yes" if c["better"] else "no"} |')
        out.append('')
    return '\n'.join(out)


def build_parser() -> argparse.ArgumentParser:
    """Command-line interface."""
    p = OneLineErrorParser(prog='python -m hilbert_coverage_ros.rl.report',
                                description=__doc__.split('\n\n')[1])
    sub = p.add_subparsers(dest='command', required=True)
    t = sub.add_parser('tconv', help='T_conv over seeds from eval.csv logs')
    t.add_argument('--run', action='append', required=True, help='LABEL=GLOB of run dirs')
    t.add_argument('--metric', choices=['reward', 'coverage_ratio'], default='reward')
    t.add_argument('--markdown', type=Path)
    t.add_argument('--json', type=Path)
    tab = sub.add_parser('tables', help='Tables I and II next to the paper')
    tab.add_argument('--json', nargs='+', type=Path, required=True)
    tab.add_argument('--methods', nargs='+', default=['dqn', 'hdqn', 'ppo', 'hppo'])
    tab.add_argument('--grid', type=int, default=64)
    tab.add_argument('--markdown', type=Path)
    sd = sub.add_parser('seeds', help='mean over training seeds, H vs baseline')
    sd.add_argument('--json', nargs='+', type=Path, required=True)
    sd.add_argument('--group', action='append', required=True,
                    help='LABEL=PATTERN[,PATTERN...] of method names (fnmatch)')
    sd.add_argument('--compare', nargs='*', default=[], help='H:BASE pairs of group labels')
    sd.add_argument('--grid', type=int, default=64)
    sd.add_argument('--markdown', type=Path)
    sd.add_argument('--out-json', type=Path)
    sd.add_argument('--plot', type=Path, help='PNG: both metrics vs agents per group')
    sd.add_argument('--title', default='64x64, greedy policies, held-out maps')
    gl = sub.add_parser('goal', help="issue 15's goal per cell against the sweep")
    gl.add_argument('--json', nargs='+', required=True, help='[LABEL=]rl.evaluate JSON')
    gl.add_argument('--reference', default=goal.REFERENCE)
    gl.add_argument('--markdown', type=Path)
    gl.add_argument('--out-json', type=Path)
    pl = sub.add_parser('plots', help='PNG figures')
    pl.add_argument('--json', nargs='+', type=Path, required=True)
    pl.add_argument('--methods', nargs='+', default=['dqn', 'hdqn', 'ppo', 'hppo'])
    pl.add_argument('--ablation', nargs='*', default=[])
    pl.add_argument('--run', action='append', default=[], help='LABEL=GLOB for curves')
    pl.add_argument('--grid', type=int, default=64)
    pl.add_argument('--out-dir', type=Path, default=Path('docs/img'))
    return p


def main(argv: Optional[list] = None) -> int:
    """CLI entry point; errors print one line to stderr and exit 2."""
    from hilbert_coverage_ros.rl import figures  # matplotlib, only when a figure is drawn

    args = build_parser().parse_args(argv)
    try:
        if args.command == 'tconv':
            rows = tconv_table(parse_runs(args.run), args.metric)
            text = tconv_markdown(rows)
            if args.markdown:
                args.markdown.write_text(text, encoding='utf-8')
            if args.json:
                args.json.write_text(json.dumps({'t_conv': rows}, indent=2) + '\n',
                                     encoding='utf-8')
            print(text, end='')
        elif args.command == 'tables':
            text = paper_tables(load_results(args.json), args.methods, args.grid)
            if args.markdown:
                args.markdown.write_text(text, encoding='utf-8')
            print(text, end='')
        elif args.command == 'seeds':
            rows = seed_summary(load_results(args.json), parse_groups(args.group), args.grid)
            comparisons = compare_groups(rows, args.compare)
            text = seeds_markdown(rows, comparisons)
            if args.plot:
                figures.plot_seed_summary(rows, args.plot, args.title)
            if args.markdown:
                args.markdown.write_text(text, encoding='utf-8')
            if args.out_json:
                args.out_json.write_text(json.dumps(
                    {'seeds': rows, 'comparisons': comparisons}, indent=2) + '\n',
                    encoding='utf-8')
            print(text, end='')
        elif args.command == 'goal':
            rows = goal.goal_rows(load_labelled(args.json, args.reference), args.reference)
            summary = goal.goal_summary(rows)
            text = goal.goal_markdown(rows, summary, args.reference)
            if args.markdown:
                args.markdown.write_text(text, encoding='utf-8')
            if args.out_json:
                args.out_json.write_text(json.dumps(
                    {'reference': args.reference, 'goal_coverage': goal.GOAL_COVERAGE,
                     'cells': rows, 'summary': summary}, indent=2) + '\n', encoding='utf-8')
            print(text, end='')
        else:
            results = load_results(args.json)
            out = args.out_dir
            written = [figures.plot_vs_agents(results, args.methods, args.grid,
                                              out / f'methods_vs_agents_{args.grid}.png')]
            if args.ablation:
                written.append(figures.plot_ablation(results, args.ablation, args.grid, 8,
                                                     out / f'ablation_8_agents_{args.grid}.png'))
            if args.run:
                written.append(figures.plot_learning_curves(parse_runs(args.run),
                                                            out / 'learning_curves.png'))
            print('\n'.join(str(w) for w in written))
    except (ValueError, OSError) as err:
        print(f'rl.report: error: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
