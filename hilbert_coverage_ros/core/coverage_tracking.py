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
Coverage-monitor logic: robots' cells over time, visits as DESIGN.md defines them, and stats.

Also fixes the coverage-map encoding that the monitor publishes and the planner reads back.
"""

from dataclasses import dataclass

from hilbert_coverage_ros.core import metrics
import numpy as np

# Coverage map cell values (nav_msgs/OccupancyGrid data, int8). Obstacles keep the map_server's
# lethal 100 and free cells not yet visited its 0, so any map consumer (RViz, nav2, fidelity) still
# reads the free space right; visited free cells are 50, an in-between value that such consumers
# treat as free and RViz draws grey.
VISITED = 50
UNVISITED = 0
OBSTACLE = 100


def encode_coverage(free_mask: np.ndarray, visited: np.ndarray) -> np.ndarray:
    """Coverage-map values, int8 [row, col], of a free mask and a visited mask."""
    free_mask = np.asarray(free_mask, dtype=bool)
    grid = np.full(free_mask.shape, OBSTACLE, dtype=np.int8)
    grid[free_mask] = UNVISITED
    grid[free_mask & np.asarray(visited, dtype=bool)] = VISITED
    return grid


def decode_coverage(grid: np.ndarray) -> np.ndarray:
    """Visited mask, bool [row, col], of coverage-map values; raises ValueError on other values."""
    grid = np.asarray(grid)
    unknown = ~np.isin(grid, (VISITED, UNVISITED, OBSTACLE))
    if unknown.any():
        raise ValueError(f'coverage map value {int(grid[unknown][0])} is not one of '
                         f'{VISITED}, {UNVISITED} or {OBSTACLE}')
    return grid == VISITED


@dataclass(frozen=True)
class CoverageStats:
    """Swarm coverage at one instant (DESIGN.md definitions)."""

    coverage_ratio: float  # free cells visited at least once / free cells
    redundancy: float  # total visits / unique cells visited (0 before any visit)
    revisits_per_cell: float  # redundancy - 1 (the paper's Spot section)
    coverage_time_s: float  # first observation to the last first entry of a cell
    covered: bool  # every free cell visited
    visits: int  # total entries into free cells
    unique_cells: int
    free_cells: int
    robot_first_visits: tuple  # per robot: cells it entered before any other robot
    robot_visits: tuple  # per robot: its entries into free cells


class CoverageTracker:
    """Counts visits of several robots to the free cells of one map."""

    def __init__(self, free_mask: np.ndarray, robots: int) -> None:
        """Track `robots` robots over `free_mask` (bool [row, col])."""
        self.free_mask = np.asarray(free_mask, dtype=bool)
        if self.free_mask.ndim != 2 or not self.free_mask.any():
            raise ValueError(
                f'free_mask must be a 2-D grid with a free cell, got shape {self.free_mask.shape}')
        if robots < 1:
            raise ValueError(f'robots must be >= 1, got {robots}')
        self.visit_count = np.zeros(self.free_mask.shape, dtype=np.int64)
        self.first_visit_time_s = np.full(self.free_mask.shape, np.nan)
        self.robot_first_visits = np.zeros(robots, dtype=np.int64)
        self.robot_visits = np.zeros(robots, dtype=np.int64)
        self.last_cell: list = [None] * robots
        self.start_time_s = np.nan

    @property
    def visited(self) -> np.ndarray:
        """Return the mask of free cells visited at least once."""
        return self.visit_count > 0

    def observe(self, robot: int, cell: np.ndarray, time_s: float) -> bool:
        """
        Record that `robot` is in `cell` (x, y) at `time_s`; return True on a first entry.

        An entry is a change of cell (the first observation counts as entering the start cell);
        staying adds nothing. Cells off the map or on obstacles count no visit, but leaving them
        into a free cell does.
        """
        if not 0 <= robot < len(self.last_cell):
            raise ValueError(f'robot {robot} is not one of 0..{len(self.last_cell) - 1}')
        if not np.isfinite(time_s):
            raise ValueError(f'time_s must be finite, got {time_s}')
        if np.isnan(self.start_time_s):
            self.start_time_s = float(time_s)
        x, y = int(cell[0]), int(cell[1])
        if self.last_cell[robot] == (x, y):
            return False
        self.last_cell[robot] = (x, y)
        height, width = self.free_mask.shape
        if not (0 <= x < width and 0 <= y < height and self.free_mask[y, x]):
            return False
        self.visit_count[y, x] += 1
        self.robot_visits[robot] += 1
        if self.visit_count[y, x] > 1:
            return False
        self.first_visit_time_s[y, x] = float(time_s)
        self.robot_first_visits[robot] += 1
        return True

    def stats(self) -> CoverageStats:
        """Compute the coverage figures now (metrics.py formulas; 0.0 where they are undefined)."""
        free = int(self.free_mask.sum())
        unique = int(np.count_nonzero(self.visit_count))
        redundancy = float(metrics.redundancy(self.visit_count)) if unique else 0.0
        coverage_time = (float(metrics.coverage_time(self.first_visit_time_s, self.start_time_s))
                         if unique else 0.0)
        return CoverageStats(
            coverage_ratio=float(metrics.coverage_ratio(self.visit_count, self.free_mask)),
            redundancy=redundancy, revisits_per_cell=redundancy - 1.0 if unique else 0.0,
            coverage_time_s=coverage_time, covered=unique == free,
            visits=int(self.visit_count.sum()), unique_cells=unique, free_cells=free,
            robot_first_visits=tuple(int(v) for v in self.robot_first_visits),
            robot_visits=tuple(int(v) for v in self.robot_visits))

    def coverage_grid(self) -> np.ndarray:
        """Coverage-map values, int8 [row, col] (see encode_coverage)."""
        return encode_coverage(self.free_mask, self.visited)
