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
Benchmark real floor plans: fine maps coarsened to 2 m cells, and a 4-robot swarm on each.

For rendered floor plans (core/floor_plan.py) of several sizes at 0.03-0.05 m: pixels,
coverable cells and the share of the free floor in them, load and coarsening time (best of 3),
the doors a robot passes and how many of them the coarse grid opens, then a 4-robot embedded
swarm's coverage, redundancy, coverage time, real-time factors (wall, and this process's CPU)
and its cell changes across closed borders; the same swarm on the default map as a reference.
Usage: python bench/floor_plans.py [--quick] [--plot DIR]; the last line is one JSON object.
"""

import argparse
import functools
import json
import math
import os
from pathlib import Path
import platform
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hilbert_coverage_ros.core import coarsen, map_files  # noqa: E402
from hilbert_coverage_ros.core.floor_plan import (  # noqa: E402
    FloorPlanSpec, render_floor_plan, write_floor_plan)
import numpy as np  # noqa: E402

CASES = (  # (label, spec): sizes incl. a 30 m x 50 m plan, resolutions 0.03-0.05 m
    ('office 20x14 @0.05', FloorPlanSpec(width_m=20.0, height_m=14.0, resolution=0.05, seed=0)),
    ('office 30x20 @0.04', FloorPlanSpec(width_m=30.0, height_m=20.0, resolution=0.04, seed=1)),
    ('depot 30x50 @0.03', FloorPlanSpec(width_m=30.0, height_m=50.0, resolution=0.03, seed=2)),
    ('depot 30x50 @0.05 off-grid', FloorPlanSpec(width_m=30.0, height_m=50.0, resolution=0.05,
                                                 seed=2, aligned_fraction=0.0)),
    ('wide 50x29 @0.03', FloorPlanSpec(width_m=50.0, height_m=29.0, resolution=0.03,
                                       margin_m=0.5, seed=3)),
)
SWARM_CASES = ('office 20x14 @0.05', 'office 30x20 @0.04', 'depot 30x50 @0.03')


def door_counts(plan, grid, radius: float) -> dict:
    """
    Count the doors a robot passes, those a cell's centre line crosses clear, and those open.

    Open: a border between the cells either side of the door's wall is open with its crossing
    line (GridMap.crossing_east / crossing_north) through the door.
    """
    c, (ox, oy) = grid.resolution, grid.origin
    passable = on_line = opened = 0
    for door in plan.doors:
        if door.width_m <= 2 * radius:
            continue
        passable += 1
        lo, hi = door.span()
        across = 0 if door.crossing == 'x' else 1
        base = (oy, ox)[across]  # the origin along the wall
        near = math.floor((door.centre[across] - (ox, oy)[across]) / c - 0.5)
        lines = range(math.floor((lo - base) / c), math.floor((hi - base) / c) + 1)
        on_line += any(min(base + (k + 0.5) * c - lo, hi - base - (k + 0.5) * c) > radius
                       for k in lines)
        borders, crossings = ((grid.borders.east, grid.crossing_east) if across == 0
                              else (grid.borders.north.T, grid.crossing_north.T))
        opened += any(0 <= k < borders.shape[0] and 0 <= near < borders.shape[1]
                      and borders[k, near]
                      and lo < base + (k + 0.5) * c + crossings[k, near] < hi for k in lines)
    return {'doors_passable': passable, 'doors_on_a_line': on_line, 'doors_open': opened}


def floor_share(image, grid) -> float:
    """Return the share of the free pixels that lie in coverable cells."""
    c, r = grid.resolution, image.resolution
    rows, cols = np.nonzero(image.free)
    cell_rows = np.floor((rows + 0.5) * r / c).astype(int)
    cell_cols = np.floor((cols + 0.5) * r / c).astype(int)
    return float(grid.free_mask[cell_rows, cell_cols].mean())


def timed(function, repeats: int = 3):
    """Return (best seconds, result) of calling function() `repeats` times."""
    best, result = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def wrong_moves(grid, observer) -> int:
    """Count the robots' cell changes (ground truth) across a closed border or off the cells."""
    from hilbert_coverage_ros.core.grid import point_to_cell

    borders, count = grid.borders, 0
    for track in observer.tracks:
        if not track.xy:
            continue
        cells = point_to_cell(np.asarray(track.xy), grid.resolution, grid.origin)
        moved = np.flatnonzero(np.any(np.diff(cells, axis=0) != 0, axis=1))
        for a, b in zip(cells[moved], cells[moved + 1], strict=True):
            (ax, ay), (bx, by) = a, b
            if not (0 <= bx < grid.width and 0 <= by < grid.height and grid.free_mask[by, bx]):
                count += 1
            elif ay == by and abs(ax - bx) == 1:
                count += not borders.east[ay, min(ax, bx)]
            elif ax == bx and abs(ay - by) == 1:
                count += not borders.north[min(ay, by), ax]
            else:
                count += 1  # a diagonal step: it cut a corner
    return count


def swarm_row(map_yaml, max_sim_time_s: float, plot=None) -> dict:
    """Run 4 robots on the map (None: the params file's; embedded, no bag); return figures."""
    from hilbert_coverage_ros.swarm import sim_run
    from hilbert_coverage_ros.swarm.config import default_params_file, SwarmConfig

    config = SwarmConfig(robots=4, params_file=default_params_file(),
                         max_sim_time_s=max_sim_time_s, bag=None,
                         map_yaml=None if map_yaml is None else str(map_yaml))
    cpu_start = time.process_time()
    result, observer = sim_run.run_sim(config)
    cpu = time.process_time() - cpu_start
    if plot is not None:
        plot(observer)
    wrong = None
    if map_yaml is not None:
        wrong = wrong_moves(coarsen.load_coverage_map(map_yaml), observer)
    return {'wrong_moves': wrong, 'covered': result.covered,
            'coverage_ratio': round(result.coverage_ratio, 4),
            'redundancy': result.redundancy, 'coverage_time_s': result.coverage_time_s,
            'sim_time_s': result.sim_time_s, 'wall_time_s': result.wall_time_s,
            'real_time_factor': result.real_time_factor,
            'cpu_real_time_factor': round(result.sim_time_s / cpu, 2)}


def write_run_plot(image, grid, observer, path: Path) -> None:
    """Draw the robots' ground-truth paths over the fine map and the coverable cells."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    r, (ox, oy) = image.resolution, image.origin
    shade = np.full(image.free.shape, 0.6)
    shade[image.free], shade[image.occupied] = 1.0, 0.0
    h, w = shade.shape
    fig, ax = plt.subplots(figsize=(7, 7 * h / w + 0.5))
    ax.imshow(shade, origin='lower', cmap='gray', vmin=0, vmax=1,
              extent=(ox, ox + w * r, oy, oy + h * r))
    c = grid.resolution
    for row, col in zip(*np.nonzero(grid.free_mask), strict=True):
        ax.add_patch(plt.Rectangle((ox + col * c, oy + row * c), c, c, fill=True, alpha=0.12,
                                   color='tab:green', lw=0))
    for i, track in enumerate(observer.tracks):
        if track.xy:
            xy = np.asarray(track.xy)
            ax.plot(xy[:, 0], xy[:, 1], lw=1.0, label=f'robot_{i}')
            ax.plot(xy[0, 0], xy[0, 1], 'o', ms=4, color=ax.lines[-1].get_color())
    ax.set_aspect('equal')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_title('4 robots over the fine map; green: coverable 2 m cells', fontsize=9)
    ax.legend(fontsize=7, loc='upper right')
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)


def main() -> None:
    """Render, coarsen and run every case; print the table and the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='no swarm runs')
    parser.add_argument('--max-sim-time', type=float, default=1800.0, help='s, per swarm run')
    parser.add_argument('--plot', type=Path, default=None,
                        help='directory: the 30 m x 50 m run over its fine map (PNG)')
    args = parser.parse_args()
    os.environ.setdefault('OMP_NUM_THREADS', '1')  # as the swarm CLI runs
    settings = coarsen.CoarsenSettings()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, spec in CASES:
            plan = render_floor_plan(spec)
            map_yaml, _ = write_floor_plan(plan, tmp, label.split()[0] + str(len(rows)))
            load_s, image = timed(functools.partial(map_files.load_occupancy, map_yaml))
            coarsen_s, grid = timed(functools.partial(coarsen.coarsen, image, settings))
            row = {'case': label, 'pixels': f'{image.free.shape[1]} x {image.free.shape[0]}',
                   'free_floor_m2': round(float(image.free.sum()) * image.resolution ** 2),
                   'coverable_cells': int(grid.free_mask.sum()),
                   'floor_share': round(floor_share(image, grid), 3),
                   'load_s': round(load_s, 3), 'coarsen_s': round(coarsen_s, 3),
                   **door_counts(plan, grid, settings.robot_radius_m)}
            if not args.quick and label in SWARM_CASES:
                plot = None
                if args.plot is not None and '30x50' in label:
                    def plot(observer, image=image, grid=grid):
                        write_run_plot(image, grid, observer, args.plot / 'floor_plan_run.png')
                row.update(swarm_row(map_yaml, args.max_sim_time, plot))
            rows.append(row)
            print(' | '.join(f'{k} {v}' for k, v in row.items()), flush=True)
    if not args.quick:  # the same swarm on the default 16 x 16 map, under the same load
        rows.append({'case': 'default 16x16 map (reference)',
                     **swarm_row(None, args.max_sim_time)})
        print(' | '.join(f'{k} {v}' for k, v in rows[-1].items()), flush=True)
    print(json.dumps({'bench': 'floor_plans', 'machine': platform.platform(),
                      'cpus': os.cpu_count(), 'rows': rows}))


if __name__ == '__main__':
    main()
