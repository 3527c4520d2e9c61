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
Time Hilbert encoding/decoding against the PyPI packages hilbertcurve and numpy-hilbert-curve.

All three run in the same process on the same seeded points and must agree on every result.
Our functions are timed as the median of ``--repeats`` calls (input checks included); the peers
once each (they take seconds). The obstacle-aware ``HilbertIndexer`` is timed on seeded 64 x 64
maps with 10 % obstacles, the project's own (``grid.generate_map``) and independent random
cells, with its jumps (count and total Manhattan length) before and after re-ordering.

Run: ``python bench/hilbert.py [--points 1048576] [--order 10] [--seed 0]``.
"""

import argparse
import importlib
import json
from pathlib import Path
import statistics
import sys
import time

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.curve import curve
from hilbert_coverage_ros.core.hilbert import index_to_xy, xy_to_index
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbertcurve.hilbertcurve import HilbertCurve
import numpy as np


def _numpy_hilbert_curve():
    """Import numpy-hilbert-curve's module ``hilbert``, which this script's own name shadows."""
    here = Path(__file__).resolve().parent
    saved = list(sys.path)
    sys.path[:] = [p for p in sys.path if Path(p or '.').resolve() != here]
    try:
        return importlib.import_module('hilbert')
    finally:
        sys.path[:] = saved


def _jump_length(cells: np.ndarray) -> int:
    steps = np.abs(np.diff(cells, axis=0)).sum(axis=1)
    return int(steps[steps != 1].sum())


def _timed(function, *args):
    start = time.perf_counter()
    result = function(*args)
    return time.perf_counter() - start, result


def _median_time(repeats: int, function, *args):
    times = []
    for _ in range(repeats):
        elapsed, result = _timed(function, *args)
        times.append(elapsed)
    return statistics.median(times), result


def main() -> None:
    """Run the benchmark, print a table and, last, one JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--points', type=int, default=1 << 20)
    parser.add_argument('--order', type=int, default=10)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--repeats', type=int, default=7)
    args = parser.parse_args()
    nhc = _numpy_hilbert_curve()

    rng = np.random.default_rng(args.seed)
    side = 1 << args.order
    points = rng.integers(0, side, size=(args.points, 2), dtype=np.int64)
    x, y = points[:, 0].copy(), points[:, 1].copy()
    distances = rng.integers(0, side * side, size=args.points, dtype=np.int64)

    times = {}
    times['ours_encode_s'], ours_d = _median_time(args.repeats, xy_to_index, x, y, args.order)
    times['ours_decode_s'], (ours_x, ours_y) = _median_time(
        args.repeats, index_to_xy, distances, args.order)

    times['numpy_hilbert_curve_encode_s'], nhc_d = _timed(nhc.encode, points, 2, args.order)
    times['numpy_hilbert_curve_decode_s'], nhc_xy = _timed(nhc.decode, distances, 2, args.order)

    # hilbertcurve gets Python lists, its fastest input; the conversion is not timed.
    oracle = HilbertCurve(p=args.order, n=2)
    point_list, distance_list = points.tolist(), distances.tolist()
    times['hilbertcurve_encode_s'], hc_d = _timed(oracle.distances_from_points, point_list)
    times['hilbertcurve_decode_s'], hc_xy = _timed(oracle.points_from_distances, distance_list)

    ours_xy = np.stack([ours_x, ours_y], axis=1)
    agree = (np.array_equal(ours_d, np.asarray(hc_d))
             and np.array_equal(ours_d, nhc_d.astype(np.int64))
             and np.array_equal(ours_xy, np.asarray(hc_xy))
             and np.array_equal(ours_xy, nhc_xy.astype(np.int64)))

    map_kinds = {
        'generate_map': [grid.generate_map(64, 64, 0.1, seed=args.seed + k).free_mask
                         for k in range(5)],
        'iid': [np.random.default_rng(args.seed + k).random((64, 64)) >= 0.1 for k in range(5)],
    }
    indexer_figures = {}
    for kind, maps in map_kinds.items():
        builds, cpu, before, after, length_before, length_after = [], [], [], [], [], []
        for free_mask in maps:
            cpu_start = time.process_time()
            elapsed, indexer = _timed(HilbertIndexer, free_mask)
            cpu.append(time.process_time() - cpu_start)
            full = curve(64, 64)
            builds.append(elapsed)
            before.append(indexer.jumps_before)
            after.append(indexer.jumps_after)
            length_before.append(_jump_length(full[free_mask[full[:, 1], full[:, 0]]]))
            length_after.append(_jump_length(indexer.cells))
        indexer_figures[kind] = {
            'build_first_s': builds[0], 'build_median_s': statistics.median(builds),
            'build_median_cpu_s': statistics.median(cpu),
            'jumps_before': before, 'jumps_after': after,
            'jump_reduction': 1.0 - sum(after) / sum(before),
            'jump_length_before': length_before, 'jump_length_after': length_after,
        }

    figures = {'points': args.points, 'order': args.order, 'seed': args.seed,
               'repeats': args.repeats, 'agree': bool(agree), **times}
    for direction in ('encode', 'decode'):
        ours = times[f'ours_{direction}_s']
        for peer in ('hilbertcurve', 'numpy_hilbert_curve'):
            figures[f'speedup_vs_{peer}_{direction}'] = times[f'{peer}_{direction}_s'] / ours
    figures['indexer_maps'] = '64x64, 10% obstacles, 5 seeds each'
    for kind, values in indexer_figures.items():
        figures.update({f'indexer_{kind}_{key}': value for key, value in values.items()})

    print(f'{args.points} points, order {args.order}, seed {args.seed}; '
          f'all three agree: {agree}')
    print(f'{"method":<24}{"encode s":>12}{"decode s":>12}{"enc ratio":>12}{"dec ratio":>12}')
    for label, key in (('ours (median)', 'ours'), ('hilbertcurve 2.0.5', 'hilbertcurve'),
                       ('numpy-hilbert-curve 1.0.1', 'numpy_hilbert_curve')):
        encode, decode = times[f'{key}_encode_s'], times[f'{key}_decode_s']
        encode_ratio = encode / times['ours_encode_s']
        decode_ratio = decode / times['ours_decode_s']
        print(f'{label:<24}{encode:>12.4f}{decode:>12.4f}'
              f'{encode_ratio:>11.1f}x{decode_ratio:>11.1f}x')
    for kind, values in indexer_figures.items():
        print(f'HilbertIndexer 64x64, 10% obstacles ({kind} maps): build '
              f'{values["build_first_s"] * 1e3:.1f} ms first, '
              f'{values["build_median_s"] * 1e3:.1f} ms median '
              f'({values["build_median_cpu_s"] * 1e3:.1f} ms CPU); jumps {values["jumps_before"]} '
              f'-> {values["jumps_after"]}; jump length {values["jump_length_before"]} -> '
              f'{values["jump_length_after"]}')
    print(json.dumps(figures))
    if not agree:
        sys.exit('results disagree')


if __name__ == '__main__':
    main()
