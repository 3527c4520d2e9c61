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

from pathlib import Path

from hilbert_coverage_ros.bags.analysis import Analysis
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


def write_plots(result: Analysis, out_dir: str) -> list:
    """Write planned-vs-executed PNGs per robot and a coverage heat map; return their paths."""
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
        if world is not None:
            ax.imshow(~world.free_mask, origin='lower', extent=extent, cmap='Greys', vmin=0,
                      vmax=1.5, alpha=0.6)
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
        image = ax.imshow(counts, origin='lower', extent=extent, cmap='viridis')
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
    return written
