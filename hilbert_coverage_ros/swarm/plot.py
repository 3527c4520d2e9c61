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

"""The run's picture: each robot's ground-truth and odometry paths over the final coverage map."""

from pathlib import Path

from hilbert_coverage_ros.graph import robot_namespace
from hilbert_coverage_ros.runtime import conversions
from hilbert_coverage_ros.swarm.observer import SwarmObserver
import numpy as np


def write_plot(observer: SwarmObserver, path: Path) -> None:
    """Write a PNG of the robots' ground-truth paths over the final coverage map."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6))
    if observer.coverage_map is not None:
        grid = conversions.grid_from_occupancy(observer.coverage_map)
        h, w = grid.data.shape
        extent = (grid.origin[0], grid.origin[0] + w * grid.resolution,
                  grid.origin[1], grid.origin[1] + h * grid.resolution)
        ax.imshow(grid.data, origin='lower', extent=extent, cmap='Greys', vmin=0, vmax=100)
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
    ax.set_title('Paths over the coverage map: ground truth (solid), odometry (dotted)',
                 fontsize=9)
    if len(observer.tracks) <= 16:
        ax.legend(fontsize=7, loc='upper right')
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches='tight')
    plt.close(fig)
