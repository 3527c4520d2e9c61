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
Benchmark keeping robots apart: the closest approach of any two robots over a whole run.

Runs the orchestrator's sim runtime (`run_sim`, with a bag) on 4 robots on the params file's
default map and on 16 robots on a 32x32 map, and reads every robot's ground truth back from the
bag: the smallest distance between any two robots (positions interpolated to common times), the
share of time some pair is closer than 1.0 / 1.2 / 1.5 m, beside coverage and coverage time.
`--no-keep-apart` runs the same cases with the planners' keep_apart and the bridges'
min_separation_m off (the behaviour before them). Usage: python bench/separation.py
[--quick] [--no-keep-apart]; the last line is one JSON object.
"""

import argparse
import json
import os
from pathlib import Path
import platform
import sys
import tempfile

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hilbert_coverage_ros.bags.analysis import ground_truth_tracks  # noqa: E402
from hilbert_coverage_ros.robots.keep_apart import min_pairwise_distance  # noqa: E402
from hilbert_coverage_ros.swarm import sim_run  # noqa: E402
from hilbert_coverage_ros.swarm.config import default_params_file, SwarmConfig  # noqa: E402
import numpy as np  # noqa: E402

THRESHOLDS_M = (1.0, 1.2, 1.5)
OFF = {'/**/planner': {'keep_apart': False}, '/**/spot_bridge': {'min_separation_m': 0.0}}


def closer_than(tracks: list, threshold_m: float, step_s: float = 0.1) -> float:
    """Return the share of the common time span during which some pair is within threshold_m."""
    start = max(t[0] for t, _ in tracks)
    end = min(t[-1] for t, _ in tracks)
    times = np.arange(start, end, step_s)
    xy = np.stack([np.column_stack([np.interp(times, t, p[:, 0]), np.interp(times, t, p[:, 1])])
                   for t, p in tracks])  # (robots, T, 2)
    gap = np.linalg.norm(xy[:, None] - xy[None, :], axis=-1)
    gap[np.arange(len(tracks)), np.arange(len(tracks))] = np.inf
    return float((gap.min(axis=(0, 1)) < threshold_m).mean()) if len(times) else 0.0


def run(label: str, tmp: Path, keep_apart: bool, **kwargs) -> dict:
    """Run one swarm with a bag; return its row."""
    config = SwarmConfig(params_file=default_params_file(), bag=tmp / label,
                         extra={} if keep_apart else OFF, **kwargs)
    result, _ = sim_run.run_sim(config)
    tracks = list(ground_truth_tracks(str(tmp / label)).values())
    distance, when, pair = min_pairwise_distance(tracks)
    row = {'case': label, 'robots': result.robots, 'keep_apart': keep_apart,
           'covered': result.covered, 'coverage_ratio': result.coverage_ratio,
           'coverage_time_s': round(result.coverage_time_s, 1), 'sim_time_s': result.sim_time_s,
           'wall_time_s': result.wall_time_s, 'min_distance_m': round(distance, 3),
           'min_distance_at_s': round(when, 1),
           'closest_pair': [f'robot_{i}' for i in pair] if pair else None}
    for threshold in THRESHOLDS_M:
        row[f'time_closer_than_{threshold}_m'] = round(closer_than(tracks, threshold), 4)
    return row


def main() -> None:
    """Run the cases, print the table and the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='only the 4-robot case')
    parser.add_argument('--no-keep-apart', action='store_true',
                        help='planner keep_apart and bridge min_separation_m off')
    parser.add_argument('--max-sim-time', type=float, default=1800.0, help='s per run')
    args = parser.parse_args()
    sim_run.prepare()
    keep = not args.no_keep_apart
    with tempfile.TemporaryDirectory(prefix='bench_separation_') as tmpdir:
        tmp = Path(tmpdir)
        rows = [run('4_robots_default_map', tmp, keep, robots=4,
                    max_sim_time_s=args.max_sim_time)]
        if not args.quick:
            rows.append(run('16_robots_32x32', tmp, keep, robots=16, grid_width=32,
                            grid_height=32, max_sim_time_s=args.max_sim_time))
    header = ('case', 'covered', 'coverage_ratio', 'coverage_time_s', 'min_distance_m',
              'min_distance_at_s') + tuple(f'time_closer_than_{t}_m' for t in THRESHOLDS_M)
    print(' '.join(f'{h[-14:]:>14}' if i else f'{h:<22}' for i, h in enumerate(header)))
    for row in rows:
        print(' '.join(f'{row[h]!s:>14}' if i else f'{row[h]:<22}'
                       for i, h in enumerate(header)))
    figures = {'machine': f'{platform.machine()} {os.cpu_count()} cpu, Python '
                          f'{platform.python_version()}', 'cases': rows}
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
