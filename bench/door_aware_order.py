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
Benchmark the door-aware Hilbert order against the wall-blind one on rendered floor plans.

For offices (30 m x 20 m) and depots (30 m x 50 m) of several seeds at 0.05 m, coarsened to
2 m cells: the order's discontinuities (jumps, and steps through a wall between free cells) and
a 4-robot embedded swarm's coverage, redundancy and coverage time, once with the planners' and
the start cells' order blind to walls (as before 2026-12-22) and once door-aware, in this
process; then the ratio of the coverage times per plan and their geometric mean.
Usage: python bench/door_aware_order.py [--seeds 10-15] [--max-sim-time S]; the last line is
one JSON object.
"""

import argparse
import contextlib
import json
import math
import os
from pathlib import Path
import platform
import sys
import tempfile

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hilbert_coverage_ros.core import coarsen  # noqa: E402
from hilbert_coverage_ros.core.curve import count_jumps  # noqa: E402
from hilbert_coverage_ros.core.floor_plan import (  # noqa: E402
    FloorPlanSpec, render_floor_plan, write_floor_plan)
from hilbert_coverage_ros.core.indexer import HilbertIndexer  # noqa: E402
from hilbert_coverage_ros.nodes import planner as planner_node  # noqa: E402
from hilbert_coverage_ros.swarm import config as swarm_config  # noqa: E402
from hilbert_coverage_ros.swarm import sim_run  # noqa: E402

KINDS = (('office', 30.0, 20.0), ('depot', 30.0, 50.0))


class WallBlindIndexer(HilbertIndexer):
    """The order as it was: every border between two free cells taken as open."""

    def __init__(self, free_mask, borders=None) -> None:
        """Order `free_mask`, ignoring `borders`."""
        super().__init__(free_mask)


@contextlib.contextmanager
def wall_blind_order():
    """Give the planners and the swarm's start cells the wall-blind order inside the block."""
    saved = planner_node.HilbertIndexer, swarm_config.HilbertIndexer
    planner_node.HilbertIndexer = swarm_config.HilbertIndexer = WallBlindIndexer
    try:
        yield
    finally:
        planner_node.HilbertIndexer, swarm_config.HilbertIndexer = saved


def swarm_figures(map_yaml: Path, max_sim_time_s: float) -> dict:
    """Run 4 robots on the map (embedded, no bag); return coverage, redundancy and time."""
    config = swarm_config.SwarmConfig(
        robots=4, params_file=swarm_config.default_params_file(),
        max_sim_time_s=max_sim_time_s, bag=None, map_yaml=str(map_yaml))
    result, _ = sim_run.run_sim(config)
    return {'coverage_ratio': round(result.coverage_ratio, 4),
            'redundancy': round(result.redundancy, 3),
            'coverage_time_s': round(result.coverage_time_s, 1)}


def seed_range(text: str) -> range:
    """Parse 'A-B' (inclusive) or 'A'."""
    low, _, high = text.partition('-')
    return range(int(low), int(high or low) + 1)


def main() -> None:
    """Run every plan both ways; print one table row per plan and the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seeds', type=seed_range, default=seed_range('10-15'),
                        help='floor-plan seeds, A-B inclusive (default 10-15)')
    parser.add_argument('--max-sim-time', type=float, default=1500.0, help='s, per swarm run')
    args = parser.parse_args()
    os.environ.setdefault('OMP_NUM_THREADS', '1')  # as the swarm CLI runs
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for kind, width, height in KINDS:
            for seed in args.seeds:
                spec = FloorPlanSpec(width_m=width, height_m=height, resolution=0.05, seed=seed)
                map_yaml, _ = write_floor_plan(render_floor_plan(spec), tmp, f'{kind}{seed}')
                grid = coarsen.load_coverage_map(map_yaml)
                walls = grid.borders
                row = {'plan': f'{kind} {width:g}x{height:g} seed {seed}',
                       'coverable_cells': int(grid.free_mask.sum()),
                       'discontinuities_blind': count_jumps(
                           HilbertIndexer(grid.free_mask).cells, walls),
                       'discontinuities_aware': count_jumps(
                           HilbertIndexer(grid.free_mask, walls).cells, walls)}
                with wall_blind_order():
                    row['blind'] = swarm_figures(map_yaml, args.max_sim_time)
                row['aware'] = swarm_figures(map_yaml, args.max_sim_time)
                row['time_ratio'] = round(row['aware']['coverage_time_s']
                                          / row['blind']['coverage_time_s'], 3)
                rows.append(row)
                print(' | '.join(f'{k} {v}' for k, v in row.items()), flush=True)
    ratios = [row['time_ratio'] for row in rows]
    geomean = math.exp(sum(map(math.log, ratios)) / len(ratios))
    print(f'door-aware / wall-blind coverage time: geometric mean {geomean:.3f}, shorter on '
          f'{sum(r < 1.0 for r in ratios)} of {len(ratios)} plans', flush=True)
    print(json.dumps({'bench': 'door_aware_order', 'machine': platform.platform(),
                      'cpus': os.cpu_count(), 'geomean_time_ratio': round(geomean, 3),
                      'rows': rows}))


if __name__ == '__main__':
    main()
