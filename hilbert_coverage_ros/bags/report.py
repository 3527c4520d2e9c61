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


"""The report of an analysed bag: a readable table, and planned-vs-executed and heat-map plots."""

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

from hilbert_coverage_ros.bags.analysis import Analysis
from hilbert_coverage_ros.core import map_files
import numpy as np


def format_table(result: Analysis) -> str:
    """Format a readable per-robot table with the swarm totals."""
    def num(value, spec: str) -> str:
        return 'n/a' if value is None else format(value, spec)

    head = (f'{"robot":<12} {"mean dev m":>10} {"max dev m":>10} {"cov time s":>10} '
            f'{"coverage":>8} {"redund.":>7} {"path m":>9} {"dur s":>8} {"replans":>7}')
    lines = [f'bag: {result.bag}' + ('  (PARTIAL)' if result.partial else ''),
             f'map: {result.map_source or "none (coverage not computed)"}', head,
             '-' * len(head)]
    for name, r in result.robots.items():
        lines.append(
            f'{name:<12} {num(r["mean_lateral_deviation_m"], ".4f"):>10} '
            f'{num(r["max_lateral_deviation_m"], ".4f"):>10} '
            f'{num(r["coverage_time_s"], ".2f"):>10} '
            f'{num(r["coverage_ratio"], ".3f"):>8} {num(r["redundancy"], ".3f"):>7} '
            f'{r["path_length_m"]:>9.2f} {num(r["duration_s"], ".2f"):>8} {r["replans"]:>7}')
        if 'ground_truth_mean_lateral_deviation_m' in r:
            lines.append(
                f'{"  truth":<12} {num(r["ground_truth_mean_lateral_deviation_m"], ".4f"):>10} '
                f'{num(r["ground_truth_max_lateral_deviation_m"], ".4f"):>10}')
    s = result.swarm
    lines += ['-' * len(head),
              f'{"swarm":<12} {num(s["mean_lateral_deviation_m"], ".4f"):>10} '
              f'{num(s["max_lateral_deviation_m"], ".4f"):>10} '
              f'{num(s["coverage_time_s"], ".2f"):>10} '
              f'{num(s["coverage_ratio"], ".3f"):>8} {num(s["redundancy"], ".3f"):>7}']
    lines += [f'note: {p}' for p in result.problems]
    return '\n'.join(lines)


def write_plots(result: Analysis, out_dir: str, backdrop: Optional['Backdrop'] = None) -> list:
    """
    Write planned-vs-executed PNGs per robot and a coverage heat map; return their paths.

    With a `backdrop` floor plan every figure is drawn over it, and `paths_floor_plan.png`
    shows every robot's ground truth over it (with the keep-out mask).
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    world = result.world
    extent = None
    if world is not None:
        x0, y0 = world.origin
        side = world.resolution
        extent = (x0, x0 + world.width * side, y0, y0 + world.height * side)
    written = []
    for name, (odom, truth, plans) in result.traces.items():
        fig, ax = plt.subplots(figsize=(6, 6))
        if backdrop is not None:
            draw_backdrop(ax, backdrop)
        if world is not None:
            ax.imshow(~world.free_mask, origin='lower', extent=extent, cmap='Greys', vmin=0,
                      vmax=1.5, alpha=0.6 if backdrop is None or backdrop.floor is None else 0.2)
            ax.set_xticks(np.arange(extent[0], extent[1] + 1e-9, world.resolution), minor=True)
            ax.set_yticks(np.arange(extent[2], extent[3] + 1e-9, world.resolution), minor=True)
            ax.grid(which='minor', color='0.8', linewidth=0.5)
        for i, plan in enumerate(plans):
            ax.plot(plan[:, 0], plan[:, 1], 'o--', color='tab:orange', markersize=4,
                    linewidth=1, alpha=0.5, label='planned waypoints' if i == 0 else None)
        if truth is not None and len(truth):
            ax.plot(truth[:, 0], truth[:, 1], color='tab:green', linewidth=1, label='ground truth')
        if len(odom):
            ax.plot(odom[:, 0], odom[:, 1], color='tab:blue', linewidth=1.5, label='odometry')
            ax.plot(odom[0, 0], odom[0, 1], 'k^', markersize=8, label='start')
        r = result.robots[name]
        dev = r['mean_lateral_deviation_m']
        ax.set_title(f'{name}: planned vs executed'
                     + ('' if dev is None else f' (mean lateral dev. {dev:.3f} m)'))
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        ax.set_aspect('equal')
        ax.legend(loc='best', fontsize=8)
        target = out / f'{name.replace("/", "_")}_path.png'
        fig.savefig(target, dpi=120, bbox_inches='tight')
        plt.close(fig)
        written.append(str(target))
    if world is not None and result.visit_counts is not None:
        counts = result.visit_counts.reshape(world.height, world.width).astype(float)
        counts[~world.free_mask] = np.nan
        fig, ax = plt.subplots(figsize=(6, 5))
        over = backdrop is not None and backdrop.floor is not None
        if over:
            draw_backdrop(ax, backdrop)
        image = ax.imshow(counts, origin='lower', extent=extent, cmap='viridis',
                          alpha=0.6 if over else None)
        fig.colorbar(image, ax=ax, label='visits (entries) per cell')
        s = result.swarm
        ax.set_title('coverage heat map' + ('' if s['redundancy'] is None else
                     f' (coverage {s["coverage_ratio"]:.2f}, redundancy {s["redundancy"]:.2f})'))
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        target = out / 'coverage_heatmap.png'
        fig.savefig(target, dpi=120, bbox_inches='tight')
        plt.close(fig)
        written.append(str(target))
    if backdrop is not None and backdrop.floor is not None and result.traces:
        written.append(_swarm_paths(result, out / 'paths_floor_plan.png', backdrop))
    return written


def _swarm_paths(result: Analysis, target: Path, backdrop: 'Backdrop') -> str:
    """Write every robot's ground truth (odometry where none) over the floor plan."""
    from matplotlib import pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 7))
    draw_backdrop(ax, backdrop)
    world = result.world
    if world is not None:
        x0, y0 = world.origin
        ax.set_xticks(x0 + np.arange(world.width + 1) * world.resolution, minor=True)
        ax.set_yticks(y0 + np.arange(world.height + 1) * world.resolution, minor=True)
        ax.grid(which='minor', color='0.6', linewidth=0.3)
    for name, (odom, truth, _) in result.traces.items():
        xy = truth if truth is not None and len(truth) else odom
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], linewidth=1.2, label=name)
            ax.plot(xy[0, 0], xy[0, 1], 'o', markersize=4, color=ax.lines[-1].get_color())
    ax.set_title('ground truth over the floor plan (keep-out mask red)', fontsize=9)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal')
    if len(result.traces) <= 16:
        ax.legend(loc='upper right', fontsize=7)
    fig.savefig(target, dpi=120, bbox_inches='tight')
    plt.close(fig)
    return str(target)


@dataclass(frozen=True)
class Backdrop:
    """What a plot draws under the paths besides the coverage map: a floor plan, a mask."""

    floor: Optional[map_files.OccupancyImage] = None  # the fine map
    mask: Optional[map_files.OccupancyImage] = None  # its keep-out mask (occupied = keep out)


def image_extent(image: Any, width: int, height: int) -> tuple:
    """Return imshow's extent (x0, x1, y0, y1) of a raster with `resolution` and `origin`."""
    x0, y0 = image.origin
    return (x0, x0 + width * image.resolution, y0, y0 + height * image.resolution)


def draw_backdrop(ax: Any, backdrop: Backdrop) -> None:
    """Draw the floor plan (free white, occupied black, unknown grey) and the mask (red)."""
    if backdrop.floor is not None:
        floor = backdrop.floor
        shade = np.full(floor.free.shape, 0.75)
        shade[floor.free], shade[floor.occupied] = 1.0, 0.0
        ax.imshow(shade, origin='lower', cmap='gray', vmin=0.0, vmax=1.0,
                  extent=image_extent(floor, floor.free.shape[1], floor.free.shape[0]),
                  interpolation='nearest')
    if backdrop.mask is not None:
        mask = backdrop.mask
        rgba = np.zeros(mask.occupied.shape + (4,))
        rgba[mask.occupied] = (0.85, 0.1, 0.1, 0.45)
        ax.imshow(rgba, origin='lower', interpolation='nearest',
                  extent=image_extent(mask, mask.occupied.shape[1], mask.occupied.shape[0]))
