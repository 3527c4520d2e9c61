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
The run's picture: each robot's ground-truth and odometry paths over the final coverage map.

When the map came from a fine floor plan (a map YAML finer than its coverage cells), the plan
is drawn under the coverage cells, and a keep-out mask over them (`Backdrop`).
"""

from dataclasses import replace
from pathlib import Path
from typing import Any, Optional

from hilbert_coverage_ros.bags.report import Backdrop, draw_backdrop, image_extent
from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.graph import robot_namespace
from hilbert_coverage_ros.runtime import conversions
from hilbert_coverage_ros.swarm.observer import SwarmObserver
import numpy as np


def _draw_coverage(ax: Any, msg: Any, over_floor: bool) -> None:
    """Draw the coverage map: greys alone, or over a floor plan visited green, left red."""
    grid = conversions.grid_from_occupancy(msg)
    h, w = grid.data.shape
    extent = image_extent(grid, w, h)
    if not over_floor:
        ax.imshow(grid.data, origin='lower', extent=extent, cmap='Greys', vmin=0, vmax=100)
        return
    rgba = np.zeros((h, w, 4))
    rgba[grid.data == 50] = (0.1, 0.7, 0.2, 0.25)  # visited
    rgba[grid.data == 0] = (0.9, 0.5, 0.0, 0.45)  # coverable, never visited
    ax.imshow(rgba, origin='lower', extent=extent, interpolation='nearest')
    ax.set_xticks(np.arange(extent[0], extent[1] + 1e-9, grid.resolution), minor=True)
    ax.set_yticks(np.arange(extent[2], extent[3] + 1e-9, grid.resolution), minor=True)
    ax.grid(which='minor', color='0.6', linewidth=0.3)


def swarm_backdrop(config: Any) -> Backdrop:
    """Return the backdrop of a run: the planners' map YAML and mask (file, command line)."""
    from hilbert_coverage_ros.swarm.config import overlay_sections, planner_map_params

    params = planner_map_params(config, overlay_sections(config))
    return Backdrop(map_files.load_occupancy(params.map_yaml) if params.map_yaml else None,
                    map_files.load_occupancy(params.keep_out_mask) if params.keep_out_mask
                    else None)


def write_plot(observer: SwarmObserver, path: Path, backdrop: Optional[Backdrop] = None) -> None:
    """Write a PNG of the robots' ground-truth paths over the final coverage map (and backdrop)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6))
    backdrop = backdrop or Backdrop()
    cells = observer.coverage_map
    if backdrop.floor is not None and cells is not None and not (
            backdrop.floor.resolution < float(cells.info.resolution) - 1e-9):
        backdrop = replace(backdrop, floor=None)  # its pixels are the cells
    draw_backdrop(ax, backdrop)
    if cells is not None:
        _draw_coverage(ax, cells, backdrop.floor is not None)
    for i, (track, odom) in enumerate(zip(observer.tracks, observer.odom_tracks, strict=True)):
        if track.xy:
            xy = np.asarray(track.xy)
            ax.plot(xy[:, 0], xy[:, 1], lw=1.2, label=robot_namespace(i)[1:])
            colour = ax.lines[-1].get_color()
            ax.plot(xy[0, 0], xy[0, 1], 'o', ms=4, color=colour)
            if odom.xy:
                oxy = np.asarray(odom.xy)
                ax.plot(oxy[:, 0], oxy[:, 1], ls=':', lw=0.8, color=colour)
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_aspect('equal')
    ax.set_title('Paths over the ' + ('floor plan and its coverage cells'
                                      if backdrop.floor is not None else 'coverage map')
                 + ': ground truth (solid), odometry (dotted)', fontsize=9)
    if len(observer.tracks) <= 16:
        ax.legend(fontsize=7, loc='upper right')
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches='tight')
    plt.close(fig)
