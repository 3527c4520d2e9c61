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
Keep-out zones on the grid map: which cells the robots may cover.

The planners and the coverage monitor call `coverable_map` on the map they load, with the
zones the bridge guards (spot.safety.parse_keep_out_zones of the same parameter string).

The rule: a cell is blocked when a zone meets the inside of its square or comes within
``margin - half a cell`` of the square (the margin holds the robot's footprint, as at the
bridge). Every point of the segment between the centres of two 4-adjacent cells lies at least
half a cell inside their two squares, so the polyline of a plan of coverable cells stays
farther than the margin from every zone, and so does a robot within ``half a cell - margin`` of
it. A zone that only touches a cell's border blocks it only when the margin is half a cell or
more. Free cells that blocking cuts off from the rest of their free component (pockets) are
blocked as well, so that coverage can complete: each component keeps its largest remaining
piece (the first in row-major order on a tie). Components and pieces are connected across the
map's open borders only (`GridMap.borders`: a wall between two free cells parts them).
"""

from collections.abc import Sequence

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.robots.safety import KeepOutZone
import numpy as np

# A zone that reaches less than this fraction of a cell side into a cell's square only touches
# it: float rounding of a zone drawn on a cell border must not block the cell beside it.
TOUCH_FRACTION = 1e-6


def _squares_hit(zone: KeepOutZone, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Return, per square low[i] .. high[i] ((n, 2) corners), whether it meets `zone`."""
    corners = np.stack([low, np.column_stack([high[:, 0], low[:, 1]]), high,
                        np.column_stack([low[:, 0], high[:, 1]])], axis=1)  # (n, 4, 2)
    edges = zone.hits_segments(corners.reshape(-1, 2),
                               np.roll(corners, -1, axis=1).reshape(-1, 2))
    # A zone that meets no edge of a square lies inside it, or apart from it.
    vertex = zone.vertices[0]
    inside = ((low < vertex) & (vertex < high)).all(axis=1)
    return edges.reshape(-1, 4).any(axis=1) | inside


def zone_cells(grid_map: GridMap, zone: KeepOutZone) -> np.ndarray:
    """Return bool [row, col]: the cells `zone` blocks (the module's rule), free or not."""
    if not isinstance(zone, KeepOutZone):  # a raster zone: keepout_mask.KeepOutMask
        return zone.blocked_cells(grid_map)
    res, origin = float(grid_map.resolution), np.asarray(grid_map.origin, np.float64)
    reach = zone.margin - res / 2  # m, how near a zone may come to a square that it blocks
    inset = TOUCH_FRACTION * res
    blocked = np.zeros(grid_map.free_mask.shape, dtype=bool)
    lo = zone.vertices.min(axis=0) - max(reach, 0.0) - inset  # the squares it may touch
    hi = zone.vertices.max(axis=0) + max(reach, 0.0) + inset
    first = np.maximum(np.floor((lo - origin) / res), 0).astype(np.int64)
    last = np.minimum(np.floor((hi - origin) / res),
                      [grid_map.width - 1, grid_map.height - 1]).astype(np.int64)
    if (last < first).any():
        return blocked  # the zone lies beside the map
    xs, ys = np.meshgrid(np.arange(first[0], last[0] + 1), np.arange(first[1], last[1] + 1))
    cells = np.stack([xs.ravel(), ys.ravel()], axis=1)
    low, high = cells * res + origin, (cells + 1) * res + origin
    hit = _squares_hit(KeepOutZone(zone.vertices, 0.0, zone.name), low + inset, high - inset)
    if reach >= -inset:  # touching counts: the centres would lie at the margin or inside it
        hit |= _squares_hit(KeepOutZone(zone.vertices, max(reach, 0.0), zone.name), low, high)
    blocked[cells[hit, 1], cells[hit, 0]] = True
    return blocked


def blocked_cells(grid_map: GridMap, zones: Sequence[KeepOutZone]) -> np.ndarray:
    """Return bool [row, col]: the free cells the zones block (zone_cells), pockets excluded."""
    blocked = np.zeros(grid_map.free_mask.shape, dtype=bool)
    for zone in zones:
        blocked |= zone_cells(grid_map, zone)
    return blocked & np.asarray(grid_map.free_mask, dtype=bool)


def _without_pockets(free: np.ndarray, remaining: np.ndarray, borders: grid.Borders) -> np.ndarray:
    """Keep, of each component of `free` (across `borders`), its largest piece in `remaining`."""
    components, count = grid.free_components(free, borders)
    pieces, _ = grid.free_components(remaining, borders)
    keep = np.zeros_like(remaining)
    for component in range(1, count + 1):
        labels = pieces[(components == component) & remaining]
        if labels.size:
            values, sizes = np.unique(labels, return_counts=True)
            keep |= pieces == values[int(np.argmax(sizes))]
    return keep


def coverable_map(grid_map: GridMap, zones: Sequence[KeepOutZone]) -> GridMap:
    """
    Return the map the robots may cover: `grid_map` with zone cells and pockets not free.

    Pockets are cut off across the map's borders (`GridMap.borders`), which the new map
    carries. Without zones the map is returned as it is. ValueError when the zones leave no
    free cell.
    """
    if not zones:
        return grid_map
    free = np.asarray(grid_map.free_mask, dtype=bool)
    coverable = _without_pockets(free, free & ~blocked_cells(grid_map, zones), grid_map.borders)
    if not coverable.any():
        raise ValueError(f'keep_out_zones leave no free cell of the '
                         f'{grid_map.width}x{grid_map.height} map to cover')
    return GridMap(free_mask=coverable, reward_mask=grid_map.reward_mask & coverable,
                   resolution=grid_map.resolution, origin=grid_map.origin,
                   open_east=grid_map.open_east, open_north=grid_map.open_north)
