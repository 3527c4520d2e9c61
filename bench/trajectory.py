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
Benchmark time_parameterize: TOPP-RA against the forward-backward pass on Hilbert sweeps.

Paths are the first 100 / 1,000 / 4,096 cells of a 64x64 Hilbert curve (1 m cells), and
'varied' Manhattan paths of as many waypoints whose segments all differ in length (seeded,
uniform in [0.3, 3.0] m, alternating x and y moves of random sign), where no two stretches of
the speed profile repeat. The figures are wall and CPU time (best of several runs, after
toppra's import; CPU time is the steadier one on a shared machine) and the trajectory duration.
Usage: python bench/trajectory.py [--repeats N]
"""

import argparse
import itertools
import json
import time

from hilbert_coverage_ros.core.curve import curve
from hilbert_coverage_ros.core.grid import cell_to_point
from hilbert_coverage_ros.motion import sampling, speed_profile
import numpy as np

LIMITS = {'v_max': 0.8, 'a_max': 0.5, 'omega_max': 1.0}  # the paper's Spot limits
SIZES = (100, 1000, 4096)
TARGET_MS = {1000: 150.0, 4096: 1000.0}
VARIED_M = (0.3, 3.0)  # segment lengths of the varied paths
FILLET_M = {'hilbert': 0.5, 'varied': 0.15}  # half a cell, half the shortest segment


def varied_path(n: int, seed: int = 0) -> np.ndarray:
    """Return ``n`` waypoints, alternating x and y moves of random sign and varied length."""
    rng = np.random.default_rng(seed)
    step = rng.uniform(*VARIED_M, n - 1) * rng.choice([-1.0, 1.0], n - 1)
    moves = np.zeros((n - 1, 2))
    moves[0::2, 0] = step[0::2]
    moves[1::2, 1] = step[1::2]
    return np.vstack([[0.0, 0.0], np.cumsum(moves, axis=0)])


def _best_ms(points, repeats, **kwargs):
    """Return the best wall and CPU milliseconds over ``repeats`` runs, and the result."""
    wall = cpu = float('inf')
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = sampling.time_parameterize(points, **LIMITS, **kwargs)
        wall = min(wall, (time.perf_counter() - start) * 1e3)
        cpu = min(cpu, (time.process_time() - start_cpu) * 1e3)
    return wall, cpu, result


def main() -> None:
    """Print the table, then one JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeats', type=int, default=5, help='runs per case (best kept)')
    args = parser.parse_args()
    cells = curve(64, 64)
    # Warm-up: toppra's import (scipy, matplotlib) is paid once per process, not per call.
    sampling.time_parameterize(cell_to_point(cells[:4], 1.0), **LIMITS)
    rows = []
    for kind in ('hilbert', 'varied'):
        for n in SIZES:
            points = cell_to_point(cells[:n], 1.0) if kind == 'hilbert' else varied_path(n)
            for corner in speed_profile.CORNERS:
                for method in speed_profile.METHODS:
                    wall, cpu, tr = _best_ms(points, args.repeats, method=method,
                                             corner=corner, fillet_radius=FILLET_M[kind])
                    rows.append({'path': kind, 'waypoints': n, 'corner': corner,
                                 'method': tr.method, 'wall_ms': round(wall, 2),
                                 'cpu_ms': round(cpu, 2), 'duration_s': round(tr.duration, 3),
                                 'samples': int(tr.t.size)})
    print(f'{"path":>7} {"waypoints":>9} {"corner":>7} {"method":>17} {"wall ms":>9} '
          f'{"cpu ms":>9} {"duration s":>11} {"samples":>8}')
    for r in rows:
        print(f'{r["path"]:>7} {r["waypoints"]:>9} {r["corner"]:>7} {r["method"]:>17} '
              f'{r["wall_ms"]:>9.2f} {r["cpu_ms"]:>9.2f} {r["duration_s"]:>11.3f} '
              f'{r["samples"]:>8}')
    ratios = {}
    for kind, n, corner in itertools.product(('hilbert', 'varied'), SIZES, speed_profile.CORNERS):
        case = {r['method']: r for r in rows
                if (r['path'], r['waypoints'], r['corner']) == (kind, n, corner)}
        top, fb = case['toppra'], case['forward_backward']
        prefix = '' if kind == 'hilbert' else 'varied_'
        ratios[f'{prefix}{corner}_{n}'] = {
            'wall_toppra_over_fb': round(top['wall_ms'] / fb['wall_ms'], 3),
            'duration_toppra_over_fb': round(top['duration_s'] / fb['duration_s'], 5)}
    meets = {str(n): all(r['wall_ms'] <= limit for r in rows if r['waypoints'] == n)
             for n, limit in TARGET_MS.items()}
    by_path = {kind: {str(n): all(r['wall_ms'] <= limit for r in rows
                                  if (r['path'], r['waypoints']) == (kind, n))
                      for n, limit in TARGET_MS.items()}
               for kind in ('hilbert', 'varied')}
    print(json.dumps({'bench': 'trajectory', 'limits': LIMITS, 'cell_m': 1.0,
                      'varied_m': VARIED_M, 'fillet_m': FILLET_M,
                      'repeats': args.repeats, 'results': rows, 'ratios': ratios,
                      'target_ms': {str(k): v for k, v in TARGET_MS.items()},
                      'meets_target': meets, 'meets_target_by_path': by_path,
                      'max_duration_ratio': float(np.max([v['duration_toppra_over_fb']
                                                          for v in ratios.values()]))}))


if __name__ == '__main__':
    main()
