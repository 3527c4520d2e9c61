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
Issue 15's goal, cell by cell on ``rl.evaluate`` JSON: coverage >= 0.99, no slower than the sweep.

A cell is one (maps, failures, agents, grid) on one set of maps; the reference method (the
Hilbert-partition sweep) must be evaluated in every cell.
"""

import numpy as np

GOAL_COVERAGE = 0.99
REFERENCE = 'hilbert_sweep'
FIELDS = ('method', 'agents', 'grid', 'coverage_ratio', 'redundancy', 'coverage_time',
          'completed')


def cell_key(result: dict) -> tuple:
    """Return (maps, failures, agents, grid, map seeds, episodes) of one rl.evaluate result."""
    missing = [name for name in FIELDS if name not in result]
    if missing:
        raise ValueError(f'an rl.evaluate result lacks {", ".join(missing)}')
    seeds = result.get('map_seeds', result.get('start_seeds', ()))
    return (str(result.get('maps', 'iid')), int(result.get('failures', 0)),
            int(result['agents']), int(result['grid']), tuple(int(s) for s in seeds),
            int(result.get('episodes', 0)))


def describe(key: tuple) -> str:
    """Return a cell key as text."""
    return (f'maps={key[0]} failures={key[1]} agents={key[2]} grid={key[3]} '
            f'map seeds {list(key[4])}')


def goal_rows(results: list, reference: str = REFERENCE) -> list:
    """
    Return one row per (method, cell) other than the reference's, with the goal check.

    ValueError when a cell has no result of the reference method, or two of one method (two
    equal ones of the reference, a deterministic baseline evaluated in several files, are one).
    """
    by_cell: dict = {}
    for r in results:
        key = cell_key(r)
        slot = by_cell.setdefault(key, {})
        if r['method'] == reference and reference in slot:
            if any(slot[reference][k] != r[k] for k in ('coverage_ratio', 'coverage_time')):
                raise ValueError(f'two different {reference} results in the cell '
                                 f'{describe(key)}')
            continue
        if r['method'] in slot:
            raise ValueError(f'two results of {r["method"]} in the cell {describe(key)}: '
                             'label the files apart (LABEL=PATH)')
        slot[r['method']] = r
    rows = []
    for key in sorted(by_cell):
        cell = by_cell[key]
        if reference not in cell:
            raise ValueError(f'no {reference} result in the cell {describe(key)}')
        ref = cell[reference]
        if not ref['coverage_time'] > 0:
            raise ValueError(f'{reference} has coverage time {ref["coverage_time"]} in the cell '
                             f'{describe(key)}')
        for method, r in cell.items():
            if method == reference:
                continue
            rows.append({
                'method': method, 'maps': key[0], 'failures': key[1], 'agents': key[2],
                'grid': key[3], 'map_seeds': list(key[4]),
                'coverage_ratio': float(r['coverage_ratio']),
                'redundancy': float(r['redundancy']), 'coverage_time': float(r['coverage_time']),
                'completed': float(r['completed']),
                'reference_coverage': float(ref['coverage_ratio']),
                'reference_time': float(ref['coverage_time']),
                'goal': bool(r['coverage_ratio'] >= GOAL_COVERAGE
                             and r['coverage_time'] <= ref['coverage_time'])})
    return rows


def goal_summary(rows: list) -> list:
    """Return per method (first-seen order): cells, coverage mean / min, completion, time ratio."""
    out = []
    for method in dict.fromkeys(row['method'] for row in rows):
        mine = [row for row in rows if row['method'] == method]
        coverage = np.array([row['coverage_ratio'] for row in mine])
        ratio = np.array([row['coverage_time'] / row['reference_time'] for row in mine])
        out.append({'method': method, 'cells': len(mine),
                    'mean_coverage': float(coverage.mean()),
                    'min_coverage': float(coverage.min()),
                    'mean_completed': float(np.mean([row['completed'] for row in mine])),
                    'mean_time_ratio': float(ratio.mean()),
                    'goal_cells': int(sum(row['goal'] for row in mine))})
    return out


def goal_markdown(rows: list, summary: list, reference: str = REFERENCE) -> str:
    """Return the per-cell table and the summary as Markdown."""
    out = [f'| method | maps | failures | agents | coverage | redundancy | coverage time | '
           f'completed | {reference} coverage, time | goal |',
           '|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        out.append(f'| {r["method"]} | {r["maps"]} | {r["failures"]} | {r["agents"]} | '
                   f'{r["coverage_ratio"]:.3f} | {r["redundancy"]:.3f} | '
                   f'{r["coverage_time"]:.1f} | {r["completed"]:.2f} | '
                   f'{r["reference_coverage"]:.3f}, {r["reference_time"]:.1f} | '
                   f'{"yes" if r["goal"] else "no"} |')
    out += ['', f'| method | cells | mean coverage | min coverage | mean completed | '
                f'mean coverage time / {reference} | goal cells |',
            '|---|---|---|---|---|---|---|']
    for s in summary:
        out.append(f'| {s["method"]} | {s["cells"]} | {s["mean_coverage"]:.3f} | '
                   f'{s["min_coverage"]:.3f} | {s["mean_completed"]:.2f} | '
                   f'{s["mean_time_ratio"]:.3f} | {s["goal_cells"]} |')
    return '\n'.join(out) + '\n'
