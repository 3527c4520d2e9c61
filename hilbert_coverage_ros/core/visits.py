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
Visits as docs/design.md defines them: which samples enter a cell (`entries`), and their counts.

A visit is an entry of an agent into a cell: its start cell counts once, staying adds none, and
leaving the map or an obstacle into a free cell is an entry. Cells are flat ``[row, col]`` keys.

Entries of robots seen through their poses count with hysteresis (`point_keys`, `entries`): a
change of cell counts once the robot is inside the new cell by the entry margin, so a robot that
stops on a border (the paper's 0.25 m steps end on the borders of 2 m cells) does not flicker
between the cells its noisy odometry falls in.
"""

import math
from typing import Optional, Union

from hilbert_coverage_ros.core import grid
import numpy as np

NO_CELL = -1  # key of a position off the map or on an obstacle, and of a robot not seen yet

# m: a change of cell counts once the pose is this far inside the new cell. The kinematic sim's
# odometry (params/spot_5x5.yaml noise) flickers up to 0.026 m into the next cell while the robot
# stands on a border (docs/results.md, "Cell entries with hysteresis"); 0.1 m is four times that.
DEFAULT_ENTRY_MARGIN_M = 0.1
MAX_MARGIN_FRACTION = 0.25  # the margin is capped at this fraction of the cell size

CellIndex = Union[int, slice, np.ndarray]
_UNSIGNED = {size: np.dtype(f'u{size}') for size in (1, 2, 4, 8)}  # key width -> view


def _check_keys(keys) -> np.ndarray:
    keys = np.asarray(keys)
    if keys.ndim != 1 or keys.dtype.kind not in 'iu':
        raise ValueError(f'keys must be a 1-D integer array, got shape {keys.shape} '
                         f'dtype {keys.dtype}')
    return keys


def cell_keys(cells: np.ndarray, free_mask: np.ndarray) -> np.ndarray:
    """Flat ``[row, col]`` keys of (N, 2) integer (x, y) cells; NO_CELL off the map or blocked."""
    cells = np.asarray(cells)
    free = np.asarray(free_mask, dtype=bool)
    if cells.dtype.kind not in 'iu' or cells.ndim != 2 or cells.shape[1] != 2:
        raise ValueError(f'cells must be an (N, 2) integer array, got shape {cells.shape} '
                         f'dtype {cells.dtype}')
    height, width = free.shape
    x, y = cells[:, 0].astype(np.int64), cells[:, 1].astype(np.int64)
    # Unsigned views check both bounds at once: negative coordinates wrap to huge ones.
    inside = (x.view(np.uint64) < width) & (y.view(np.uint64) < height)
    flat = np.where(inside, y * width + x, 0)
    return np.where(inside & free.ravel()[flat], flat, NO_CELL)


def entry_margin(entry_margin_m: float, resolution: float) -> float:
    """Return the margin that applies in cells of `resolution` m; ValueError on a bad margin."""
    margin = float(entry_margin_m)
    if not (math.isfinite(margin) and margin >= 0.0):
        raise ValueError(f'entry_margin_m must be finite and >= 0, got {entry_margin_m!r}')
    return min(margin, MAX_MARGIN_FRACTION * float(resolution))


def point_keys(xy: np.ndarray, free_mask: np.ndarray, resolution: float, origin=(0.0, 0.0),
               entry_margin_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the keys of map-frame points ((N, 2) m) and which ones are inside by the margin.

    A point is inside its cell by the margin when every border of the cell (free or not) is at
    least ``min(entry_margin_m, MAX_MARGIN_FRACTION * resolution)`` away; `entries` lets only
    such points change the cell a robot is held in. Raises ValueError on a negative or
    non-finite margin, and (grid.point_to_cell) on non-finite points.
    """
    margin = entry_margin(entry_margin_m, resolution)
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    cells = grid.point_to_cell(xy, resolution, origin)
    keys = cell_keys(cells, free_mask)
    if margin == 0.0:
        return keys, np.ones(keys.shape, dtype=bool)
    # Distance to the cell's borders, per axis: from its low border and to its high one.
    low = xy - (cells * float(resolution) + np.asarray(origin, dtype=np.float64))
    depth = np.minimum(low, float(resolution) - low).min(axis=1)
    return keys, depth >= margin


def entries(keys: np.ndarray, last_key: int = NO_CELL,
            inside: Optional[np.ndarray] = None) -> tuple[np.ndarray, int]:
    """
    Tell which of one robot's successive samples enter a cell; return (mask, key to carry).

    `keys` are the robot's cells in order (NO_CELL, or any negative key, where it is in no free
    cell) and `last_key` the key it was held in before them (NO_CELL before its first sample).
    The robot is held in a sample's cell when the sample is `inside` it by the margin
    (`point_keys`; None: every sample), else in the cell it was held in before: a sample enters
    when it moves the hold to a free cell other than the one before. Without a margin that is
    every change of cell, the first sample's cell counting as the start cell. The returned key
    (the cell the robot is held in after the last sample) is the `last_key` of the next batch.

    A sample that enters is in the cell it enters (``keys[mask]``). This is the one place the
    entry rule lives (docs/design.md, "Visits").
    """
    keys = _check_keys(keys)
    if keys.size == 0:
        return np.zeros(0, dtype=bool), int(last_key)
    if inside is not None:
        inside = np.asarray(inside, dtype=bool)
        if inside.shape != keys.shape:
            raise ValueError(f'inside must have the shape of keys {keys.shape}, got shape '
                             f'{inside.shape}')
        # Each sample is held in the cell of the latest sample inside by the margin.
        latest = np.maximum.accumulate(np.where(inside, np.arange(keys.size), -1))
        keys = np.where(latest >= 0, keys[np.maximum(latest, 0)], last_key)
    previous = np.empty(keys.shape, dtype=np.int64)
    previous[0] = last_key
    previous[1:] = keys[:-1]
    return (keys != previous) & (keys >= 0), int(keys[-1])


class VisitCounter:
    """
    Visits of several robots to flat cells: per cell, per robot, first entries.

    Attributes
    ----------
    visits
        int64 ``(cells,)``: entries into each cell.
    first_entry
        ``(cells,)`` in the time dtype: each cell's earliest entry time, `never` if none.
    robot_visits
        int64 ``(robots,)``: each robot's entries.
    robot_first_visits
        int64 ``(robots,)``: cells each robot entered first (its entry was counted first).
    never
        the `first_entry` of a cell never entered: +inf, or the largest integer of the dtype.

    A "robot" is whatever the totals are kept for (the env counts each of its envs as one).
    With `in_time_order`, the caller promises that each cell's entries are counted in time order
    (none earlier than one counted before it since the cell's reset, as in the env's steps): a
    cell's first entry is then its earliest, and only first entries write `first_entry`.

    """

    def __init__(self, cells: int, robots: int = 1, time_dtype=np.float64,
                 in_time_order: bool = False) -> None:
        """Count visits to `cells` flat cells by `robots` robots, times in `time_dtype`."""
        if isinstance(cells, bool) or int(cells) != cells or cells < 1:
            raise ValueError(f'cells must be an integer >= 1, got {cells!r}')
        if isinstance(robots, bool) or int(robots) != robots or robots < 1:
            raise ValueError(f'robots must be an integer >= 1, got {robots!r}')
        dtype = np.dtype(time_dtype)
        if dtype.kind not in 'iuf':
            raise ValueError(f'time_dtype must be a numeric dtype, got {dtype}')
        self.never = np.inf if dtype.kind == 'f' else np.iinfo(dtype).max
        self.in_time_order = bool(in_time_order)
        self.visits = np.zeros(int(cells), dtype=np.int64)
        self.first_entry = np.full(int(cells), self.never, dtype=dtype)
        self.robot_visits = np.zeros(int(robots), dtype=np.int64)
        self.robot_first_visits = np.zeros(int(robots), dtype=np.int64)

    @property
    def cells(self) -> int:
        """Return the number of cells."""
        return int(self.visits.size)

    @property
    def robots(self) -> int:
        """Return the number of robots."""
        return int(self.robot_visits.size)

    @property
    def total(self) -> int:
        """Return all entries counted (visits)."""
        return int(self.robot_visits.sum())

    @property
    def unique(self) -> int:
        """Return the cells entered at least once."""
        return int(self.robot_first_visits.sum())

    @property
    def visited(self) -> np.ndarray:
        """Return the bool ``(cells,)`` mask of cells entered at least once."""
        return self.visits > 0

    def enter(self, keys: np.ndarray, times, robots=0, check: bool = True) -> np.ndarray:
        """
        Count entries into cells `keys` at `times` by `robots`; return the first-entry flags.

        `keys` (K,) are flat cells (see `entries` for which samples enter), `times` and `robots`
        scalars or (K,). A key may repeat; the first-entry flag (K,) bool is set on the entry
        into a cell not entered before that comes first in the batch, and a cell's first-entry
        time is its earliest entry time, whatever order the batches come in. ``check=False``
        skips the argument checks, for a caller whose arguments are valid by construction (the
        env's step: in-range int64 arrays, times of the counter's dtype); bad ones then count
        wrong.
        """
        keys = _check_keys(keys) if check else keys
        count = keys.size
        if count == 0:
            return np.zeros(0, dtype=bool)
        if check:
            times, robots = self._check_batch(keys, times, robots)
        first = self.visits[keys] == 0
        np.add.at(self.visits, keys, 1)
        fresh = keys[first]
        # Each new cell now counts its entries in the batch: more entries than cells, a repeat.
        if fresh.size > 1 and int(self.visits[fresh].sum()) > fresh.size:
            self._keep_first_of_repeats(keys, first)
            fresh = keys[first]
        if self.in_time_order:
            self.first_entry[fresh] = times[first] if np.ndim(times) else times
        else:
            np.minimum.at(self.first_entry, keys, times)
        if np.ndim(robots) == 0:
            self.robot_visits[robots] += count
            self.robot_first_visits[robots] += np.count_nonzero(first)
        else:
            np.add.at(self.robot_visits, robots, 1)
            np.add.at(self.robot_first_visits, robots[first], 1)
        return first

    def _check_batch(self, keys: np.ndarray, times, robots) -> tuple:
        """Return `times` and `robots` as arrays; raise ValueError naming a bad argument."""
        # One reduction checks both bounds: negative keys wrap to huge unsigned ones.
        if int(keys.view(_UNSIGNED[keys.itemsize]).max()) >= self.cells:
            raise ValueError(f'keys must be in 0..{self.cells - 1}, got {keys.min()}..'
                             f'{keys.max()}')
        times = np.asarray(times, dtype=self.first_entry.dtype)
        robots = np.asarray(robots)
        for name, value in (('times', times), ('robots', robots)):
            if value.ndim and value.shape != keys.shape:
                raise ValueError(f'{name} must be a scalar or of shape {keys.shape}, got shape '
                                 f'{value.shape}')
        if self.first_entry.dtype.kind == 'f' and not np.isfinite(times).all():
            raise ValueError('times must be finite')
        if robots.dtype.kind not in 'iu' or int(
                robots.view(_UNSIGNED[robots.itemsize]).max()) >= self.robots:
            raise ValueError(f'robots must be integers in 0..{self.robots - 1}, got '
                             f'{robots.min()}..{robots.max()}')
        return times, robots

    def _keep_first_of_repeats(self, keys: np.ndarray, first: np.ndarray) -> None:
        """Clear `first` on all but the earliest entry of each new cell the batch enters twice."""
        new_at = np.flatnonzero(first)
        at = new_at[self.visits[keys[new_at]] > 1]
        cells, counts = keys[at], self.visits[keys[at]]
        # The cells' counts serve as scratch for each one's lowest (negative) batch position.
        positions = at - keys.size
        np.minimum.at(self.visits, cells, positions)
        first[at] = self.visits[cells] == positions
        self.visits[cells] = counts

    def reset(self, cells: CellIndex, robots: CellIndex) -> None:
        """
        Forget the entries into `cells` and the totals of `robots` (indices or slices).

        For starting over on part of the cells, such as one env's grid, when only `robots`
        enter `cells`.
        """
        self.visits[cells] = 0
        self.first_entry[cells] = self.never
        self.robot_visits[robots] = 0
        self.robot_first_visits[robots] = 0
