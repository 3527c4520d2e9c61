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
Coverage-monitor logic: robots' cells over time counted as visits (core.visits), and stats.

Also fixes the coverage-map encoding that the monitor publishes and the planner reads back.
"""

from dataclasses import dataclass

from hilbert_coverage_ros.core import metrics
from hilbert_coverage_ros.core import visits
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
    """Swarm coverage at one instant (docs/design.md definitions)."""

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
    """
    Counts visits of several robots to the free cells of one map (see core.visits).

    `observe_position` counts from poses, with the entry margin (hysteresis, core.visits); the
    map's cells are `resolution` m squares from `origin`. `observe` counts from cells.
    """

    def __init__(self, free_mask: np.ndarray, robots: int, resolution: float = 1.0,
                 origin=(0.0, 0.0), entry_margin_m: float = 0.0) -> None:
        """Track `robots` robots over `free_mask` (bool [row, col])."""
        visits.entry_margin(entry_margin_m, resolution)
        self.resolution, self.origin = float(resolution), origin
        self.entry_margin_m = float(entry_margin_m)
        self.free_mask = np.asarray(free_mask, dtype=bool)
        if self.free_mask.ndim != 2 or not self.free_mask.any():
            raise ValueError(
                f'free_mask must be a 2-D grid with a free cell, got shape {self.free_mask.shape}')
        if robots < 1:
            raise ValueError(f'robots must be >= 1, got {robots}')
        self.counter = visits.VisitCounter(self.free_mask.size, robots)
        self.last_key = np.full(robots, visits.NO_CELL, dtype=np.int64)
        self.start_time_s = np.nan

    @property
    def visit_count(self) -> np.ndarray:
        """Return the entries into each cell, int64 [row, col] (a view)."""
        return self.counter.visits.reshape(self.free_mask.shape)

    @property
    def first_visit_time_s(self) -> np.ndarray:
        """Return each cell's first-entry time, float [row, col], NaN where never entered."""
        times = np.where(self.counter.visited, self.counter.first_entry, np.nan)
        return times.reshape(self.free_mask.shape)

    @property
    def robot_visits(self) -> np.ndarray:
        """Return each robot's entries into free cells, int64 (robots,)."""
        return self.counter.robot_visits

    @property
    def robot_first_visits(self) -> np.ndarray:
        """Return the cells each robot entered before any other robot, int64 (robots,)."""
        return self.counter.robot_first_visits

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
        key = visits.cell_keys(np.array([[int(cell[0]), int(cell[1])]]), self.free_mask)
        return self._count(robot, key, None, time_s)

    def observe_position(self, robot: int, x: float, y: float, time_s: float) -> bool:
        """
        Record that `robot` is at map-frame (`x`, `y`) m at `time_s`; return True on a first entry.

        As `observe`, but a change of cell counts only once the robot is inside the new cell by
        the entry margin (core.visits.point_keys); until then it stays in the cell it was in.
        """
        key, inside = visits.point_keys(np.array([[x, y]], dtype=np.float64), self.free_mask,
                                        self.resolution, self.origin, self.entry_margin_m)
        return self._count(robot, key, inside, time_s)

    def _count(self, robot: int, key: np.ndarray, inside, time_s: float) -> bool:
        if not 0 <= robot < self.counter.robots:
            raise ValueError(f'robot {robot} is not one of 0..{self.counter.robots - 1}')
        if not np.isfinite(time_s):
            raise ValueError(f'time_s must be finite, got {time_s}')
        if np.isnan(self.start_time_s):
            self.start_time_s = float(time_s)
        entering, self.last_key[robot] = visits.entries(key, self.last_key[robot], inside)
        return bool(self.counter.enter(key[entering], float(time_s), robot).any())

    def stats(self) -> CoverageStats:
        """Compute the coverage figures now (metrics.py formulas; 0.0 where they are undefined)."""
        free = int(self.free_mask.sum())
        unique = self.counter.unique
        counts = self.visit_count
        redundancy = float(metrics.redundancy(counts)) if unique else 0.0
        revisits = float(metrics.revisits_per_unique_cell(counts)) if unique else 0.0
        coverage_time = (float(metrics.coverage_time(self.first_visit_time_s, self.start_time_s))
                         if unique else 0.0)
        return CoverageStats(
            coverage_ratio=float(metrics.coverage_ratio(counts, self.free_mask)),
            redundancy=redundancy, revisits_per_cell=revisits,
            coverage_time_s=coverage_time, covered=unique == free,
            visits=self.counter.total, unique_cells=unique, free_cells=free,
            robot_first_visits=tuple(int(v) for v in self.robot_first_visits),
            robot_visits=tuple(int(v) for v in self.robot_visits))

    def coverage_grid(self) -> np.ndarray:
        """Coverage-map values, int8 [row, col] (see encode_coverage)."""
        return encode_coverage(self.free_mask, self.visited)


# What the monitor knows of a robot's link from its odometry's age (docs/reliability.md).
REACHABLE = 'reachable'
UNREACHABLE = 'unreachable'  # no odometry for unreachable_after_s: a cut link, a stalled host
LOST = 'lost'  # none for lost_after_s: its remaining cells are the others' to cover


def reachability(odom_age_s: float, unreachable_after_s: float, lost_after_s: float) -> str:
    """Return REACHABLE, UNREACHABLE or LOST for the age of a robot's latest odometry."""
    if odom_age_s > lost_after_s:
        return LOST
    if odom_age_s > unreachable_after_s:
        return UNREACHABLE
    return REACHABLE
