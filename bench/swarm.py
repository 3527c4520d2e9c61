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
Benchmark the simulated swarm on the embedded runtime: real-time factor and wall time.

Runs the orchestrator's sim runtime on 4 robots on the params file's default map (with and
without recording the bag, the peer that prices recording) and on 16 robots on a 32x32 map.
Real-time factors are simulated time over wall time and over this process's CPU time (the
latter does not depend on what else the machine runs).
Usage: python bench/swarm.py [--quick]; the last line is one JSON object.
"""

import argparse
import json
import os
from pathlib import Path
import platform
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hilbert_coverage_ros.swarm import sim_run  # noqa: E402
from hilbert_coverage_ros.swarm.config import default_params_file, SwarmConfig  # noqa: E402


def run(label: str, tmp: Path, record: bool, **kwargs) -> dict:
    """Run one swarm and return its summary row."""
    config = SwarmConfig(params_file=default_params_file(),
                         bag=tmp / label if record else None, **kwargs)
    cpu_start = time.process_time()
    result, _ = sim_run.run_sim(config)
    cpu = time.process_time() - cpu_start
    row = {'case': label, 'robots': result.robots, 'covered': result.covered,
           'coverage_ratio': result.coverage_ratio, 'redundancy': result.redundancy,
           'coverage_time_s': result.coverage_time_s, 'sim_time_s': result.sim_time_s,
           'wall_time_s': result.wall_time_s, 'real_time_factor': result.real_time_factor,
           'cpu_time_s': round(cpu, 3), 'cpu_real_time_factor': round(result.sim_time_s / cpu, 2),
           'bag_mb': round(sum(f.stat().st_size for f in (tmp / label).rglob('*'))
                           / 1e6, 2) if record else 0.0}
    return row


def main() -> None:
    """Run the cases, print the table and the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='only the 4-robot case, with bag')
    parser.add_argument('--max-sim-time', type=float, default=3600.0, help='s per run')
    args = parser.parse_args()
    sim_run.prepare()
    with tempfile.TemporaryDirectory(prefix='bench_swarm_') as tmpdir:
        tmp = Path(tmpdir)
        rows = [run('4_robots_default_map', tmp, True, robots=4,
                    max_sim_time_s=args.max_sim_time)]
        if not args.quick:
            rows.append(run('4_robots_default_map_no_bag', tmp, False, robots=4,
                            max_sim_time_s=args.max_sim_time))
            rows.append(run('16_robots_32x32', tmp, True, robots=16, grid_width=32,
                            grid_height=32, max_sim_time_s=args.max_sim_time))
    header = ('case', 'robots', 'covered', 'coverage_ratio', 'redundancy', 'coverage_time_s',
              'sim_time_s', 'wall_time_s', 'real_time_factor', 'cpu_time_s',
              'cpu_real_time_factor', 'bag_mb')
    print(' '.join(f'{h:>12.12}' if i else f'{h:<28}' for i, h in enumerate(header)))
    for row in rows:
        print(' '.join(f'{round(row[h], 3) if isinstance(row[h], float) else row[h]!s:>12}'
                       if i else f'{row[h]:<28}' for i, h in enumerate(header)))
    figures = {'machine': f'{platform.machine()} {os.cpu_count()} cpu, Python '
                          f'{platform.python_version()}', 'runs': rows}
    by_case = {row['case']: row for row in rows}
    if '4_robots_default_map_no_bag' in by_case:
        # CPU time, not wall time: the ratio must not depend on what else the machine runs.
        figures['recording_cpu_time_ratio'] = round(
            by_case['4_robots_default_map']['cpu_time_s']
            / by_case['4_robots_default_map_no_bag']['cpu_time_s'], 3)
    figures['min_real_time_factor'] = min(row['real_time_factor'] for row in rows)
    figures['min_cpu_real_time_factor'] = min(row['cpu_real_time_factor'] for row in rows)
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
