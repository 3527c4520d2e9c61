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

"""Grid maps: shared cell conventions, cell <-> metric transforms, generation and BFS."""

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, shortest_path

# Action indices shared by the environment, the baselines, the policies and the planner.
# Grids are [row, col] with x = col and y = row; row 0 lies at the map origin (as in a
# nav_msgs/OccupancyGrid), so "north" is +y, i.e. the next row.
ACTION_NAMES = ('N', 'S', 'E', 'W', 'stay')
ACTION_DELTAS = np.array([[0, 1], [0, -1], [1, 0], [-1, 0], [0, 0]], dtype=np.int64)  # (dx, dy)
STAY = 4

# Cell geometry whose cell indices stay exact integers for any position a map may hold: at
# most MAX_COORDINATE_M / MIN_RESOLUTION_M = 1e12 cells from the origin, far inside int64.
MIN_RESOLUTION_M = 1e-4  # m, the smallest cell side (0.1 mm)
MAX_RESOLUTION_M = 1e4  # m, the largest cell side (10 km)
MAX_COORDINATE_M = 1e8  # m, the largest |x| or |y| of a map-frame position (UTM: < 1e7)
_MAX_CELL_INDEX = 2.0 ** 62  # |cell| point_to_cell saturates at: outside any map


def check_resolution(value, name: str = 'resolution') -> float:
    """Return a cell side as float if it lies in [MIN_RESOLUTION_M, MAX_RESOLUTION_M]."""
    side = float(value)
    if not MIN_RESOLUTION_M <= side <= MAX_RESOLUTION_M:  # NaN fails too
        raise ValueError(f'{name} must be a cell side in [{MIN_RESOLUTION_M:g}, '
                         f'{MAX_RESOLUTION_M:g}] m, got {value!r}')
    return side


def check_coordinate(value, name: str) -> float:
    """Return a map-frame coordinate as float if |value| <= MAX_COORDINATE_M."""
    coordinate = float(value)
    if not abs(coordinate) <= MAX_COORDINATE_M:  # NaN fails too
        raise ValueError(f'{name} must lie within +-{MAX_COORDINATE_M:g} m, got {value!r}')
    return coordinate


@dataclass(frozen=True)
class GridMap:
    """A coverage map: free cells, reward-zone cells and the cell geometry in the map frame."""

    free_mask: np.ndarray  # bool [row, col]; True where a robot may stand
    reward_mask: np.ndarray  # bool [row, col]; reward-zone cells (a subset of free cells)
    resolution: float = 1.0  # m, side of one cell
    origin: tuple = (0.0, 0.0)  # m, map-frame (x, y) of the outer corner of cell (0, 0)
    # Borders a robot may cross, for maps coarsened from a finer one (core.coarsen): bool
    # [row, col - 1] between (row, col) and (row, col + 1), and [row - 1, col] between (row, col)
    # and (row + 1, col). None: every border between two free cells is open.
    open_east: Optional[np.ndarray] = None
    open_north: Optional[np.ndarray] = None
    # Where a robot crosses each open border (coarsened maps with doors off the cells' centre
    # lines): float m along the border from the line through the two cells' centres, same
    # shapes as open_east / open_north; 0 or None: on that line (waypoints).
    crossing_east: Optional[np.ndarray] = None
    crossing_north: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        """Refuse a cell geometry whose cell indices would overflow, or misshapen borders."""
        check_resolution(self.resolution)
        if len(self.origin) != 2:
            raise ValueError(f'origin must be (x, y), got {self.origin!r}')
        for axis, value in zip('xy', self.origin, strict=True):
            check_coordinate(value, f'origin {axis}')
        height, width = np.shape(self.free_mask)
        for name, shape in (('open_east', (height, width - 1)),
                            ('open_north', (height - 1, width)),
                            ('crossing_east', (height, width - 1)),
                            ('crossing_north', (height - 1, width))):
            value = getattr(self, name)
            if value is not None and np.shape(value) != shape:
                raise ValueError(f'{name} must have shape {shape}, got {np.shape(value)}')
        for name in ('crossing_east', 'crossing_north'):
            value = getattr(self, name)
            if value is not None and not (np.abs(value) < self.resolution / 2).all():
                raise ValueError(f'{name} must lie within half a cell of the centre lines '
                                 f'(+-{self.resolution / 2:g} m)')

    @property
    def borders(self) -> 'Borders':
        """Return the borders a robot may cross: both cells free and the border open."""
        free = np.asarray(self.free_mask, dtype=bool)
        east = free[:, :-1] & free[:, 1:]
        north = free[:-1, :] & free[1:, :]
        if self.open_east is not None:
            east &= np.asarray(self.open_east, dtype=bool)
        if self.open_north is not None:
            north &= np.asarray(self.open_north, dtype=bool)
        return Borders(east=east, north=north)

    @property
    def height(self) -> int:
        """Return the number of rows."""
        return int(self.free_mask.shape[0])

    @property
    def width(self) -> int:
        """Return the number of columns."""
        return int(self.free_mask.shape[1])


@dataclass(frozen=True)
class Borders:
    """The borders between 4-neighbour cells a robot may cross (the one move rule)."""

    east: np.ndarray  # bool [row, col - 1]: (row, col) <-> (row, col + 1)
    north: np.ndarray  # bool [row - 1, col]: (row, col) <-> (row + 1, col)

    @classmethod
    def of(cls, free_mask: np.ndarray, borders: Optional['Borders'] = None) -> 'Borders':
        """Return `borders`, or every border between two free cells of `free_mask` when None."""
        if borders is not None:
            return borders
        return GridMap(free_mask=free_mask, reward_mask=free_mask).borders

    def moves(self) -> np.ndarray:
        """
        Return bool [row, col, action]: the ACTION_DELTAS move from the cell is allowed.

        STAY is allowed on every cell with an open border or none; moves N, S, E, W only across
        an open border (so only from a free cell onto a free cell).
        """
        height, width = self.east.shape[0], self.north.shape[1]
        out = np.zeros((height, width, len(ACTION_NAMES)), dtype=bool)
        out[:-1, :, 0] = self.north  # N: to the next row
        out[1:, :, 1] = self.north  # S
        out[:, :-1, 2] = self.east  # E: to the next column
        out[:, 1:, 3] = self.east  # W
        out[:, :, STAY] = True
        return out


def open_moves(grid_map: GridMap) -> np.ndarray:
    """Return bool [row, col, action]: which moves the map allows (Borders.moves), STAY on free."""
    moves = grid_map.borders.moves()
    moves[:, :, STAY] = np.asarray(grid_map.free_mask, dtype=bool)
    return moves


def cell_to_point(cells: np.ndarray, resolution: float, origin=(0.0, 0.0)) -> np.ndarray:
    """Map-frame centres, (N, 2) float64 metres, of integer cells given as (N, 2) (x, y)."""
    cells = np.asarray(cells)
    return (cells.astype(np.float64) + 0.5) * float(resolution) + np.asarray(origin, np.float64)


def waypoints(grid_map: GridMap, cells) -> np.ndarray:
    """
    Return the map-frame points (M, 2) a robot drives through along cells (N, 2) (x, y).

    The cells' centres; between two 4-neighbours whose border is crossed off their centre line
    (GridMap.crossing_east / crossing_north: a door the line misses) both centres moved onto
    the crossing line too, so that the axis-aligned legs go sideways in the first cell, across
    through the door, and back in the second.
    """
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    centres = cell_to_point(cells, grid_map.resolution, grid_map.origin)
    if grid_map.crossing_east is None and grid_map.crossing_north is None:
        return centres
    points = [centres[:1]]
    for (x0, y0), (x1, y1), start, end in zip(cells[:-1].tolist(), cells[1:].tolist(),
                                              centres[:-1], centres[1:], strict=True):
        offset = _crossing_offset(grid_map, (x0, y0), (x1, y1))
        if offset:
            shift = np.array([0.0, offset] if y0 == y1 else [offset, 0.0])
            points.append(np.stack([start + shift, end + shift]))
        points.append(end[None, :])
    return np.concatenate(points)


def _crossing_offset(grid_map: GridMap, a: tuple, b: tuple) -> float:
    """Return how far off the centre line the border between cells a and b is crossed (m)."""
    if abs(b[0] - a[0]) + abs(b[1] - a[1]) != 1:
        return 0.0
    x, y = min(a[0], b[0]), min(a[1], b[1])
    offsets = grid_map.crossing_east if a[1] == b[1] else grid_map.crossing_north
    if offsets is None or not (0 <= y < offsets.shape[0] and 0 <= x < offsets.shape[1]):
        return 0.0
    return float(offsets[y, x])


def point_to_cell(points: np.ndarray, resolution: float, origin=(0.0, 0.0)) -> np.ndarray:
    """
    Integer cells (N, 2) (x, y) that contain map-frame points given as (N, 2) metres.

    A point too far away for an int64 cell index gets one 2**62 cells out (outside any map);
    a non-finite point, in no cell, is a ValueError.
    """
    points = np.asarray(points, dtype=np.float64)
    if not np.isfinite(points).all():
        raise ValueError(f'points must be finite, got {points[~np.isfinite(points)][0]!r}')
    with np.errstate(over='ignore'):  # an overflow to inf saturates like any far point
        cells = np.floor((points - np.asarray(origin, np.float64)) / float(resolution))
    return np.clip(cells, -_MAX_CELL_INDEX, _MAX_CELL_INDEX).astype(np.int64)


def point_cell(x: float, y: float, resolution: float, origin=(0.0, 0.0)) -> tuple[int, int]:
    """
    Return the cell (x, y) of one map-frame point: `point_to_cell` in scalars, per message.

    Same saturation far away, same ValueError on a non-finite point.
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f'points must be finite, got {y if math.isfinite(x) else x!r}')
    res, ox, oy = float(resolution), float(origin[0]), float(origin[1])
    qx, qy = (x - ox) / res, (y - oy) / res
    if abs(qx) > _MAX_CELL_INDEX or abs(qy) > _MAX_CELL_INDEX:  # inf included
        qx = min(max(qx, -_MAX_CELL_INDEX), _MAX_CELL_INDEX)
        qy = min(max(qy, -_MAX_CELL_INDEX), _MAX_CELL_INDEX)
    return math.floor(qx), math.floor(qy)


def free_components(free_mask: np.ndarray, borders: Optional[Borders] = None) -> tuple:
    """
    Label the connected components of the free cells: (labels [row, col], count).

    Labels run 1..count, 0 on obstacles; cells are connected through `borders` (default:
    4-neighbours).
    """
    free = np.asarray(free_mask, dtype=bool)
    if borders is None:
        labels, count = ndimage.label(free)
        return labels, int(count)
    graph, node = grid_graph(free, borders)
    count, node_labels = connected_components(graph, directed=False)
    labels = np.zeros(free.shape, dtype=np.int32)
    labels[free] = node_labels + 1
    return labels, int(count)


def _check_size(width, height) -> None:
    for name, value in (('width', width), ('height', height)):
        if isinstance(value, bool) or int(value) != value or int(value) < 1:
            raise ValueError(f'{name} must be an integer >= 1, got {value!r}')


def generate_map(width: int, height: int, obstacle_density: float = 0.1,
                 reward_zones: int = 20, seed=None, resolution: float = 1.0,
                 origin=(0.0, 0.0)) -> GridMap:
    """
    Generate a random coverage map with 4-connected free space.

    Obstacles are axis-aligned rectangles (sides 1 .. max(1, min(width, height) // 8) cells,
    about two thirds of the obstacle budget) and then single cells until
    round(obstacle_density * width * height) cells are blocked. A placement is kept only if
    the free space stays one 4-connected component, so the achieved density can fall short
    of the request when no connectivity-preserving cell is found within the attempt budget
    (only at high densities). `reward_zones` free cells, drawn uniformly, form the reward
    zones. The same arguments and seed give the same map.
    """
    _check_size(width, height)
    width, height = int(width), int(height)
    resolution = check_resolution(resolution)
    origin = (check_coordinate(origin[0], 'origin x'), check_coordinate(origin[1], 'origin y'))
    density = float(obstacle_density)
    if not 0.0 <= density < 1.0:
        raise ValueError(f'obstacle_density must be in [0, 1), got {obstacle_density!r}')
    total = width * height
    budget = int(round(density * total))
    if budget >= total:
        raise ValueError(f'obstacle_density={obstacle_density!r} leaves no free cell on a '
                         f'{width}x{height} map')
    if isinstance(reward_zones, bool) or int(reward_zones) != reward_zones or reward_zones < 0:
        raise ValueError(f'reward_zones must be an integer >= 0, got {reward_zones!r}')
    if reward_zones > total - budget:
        raise ValueError(f'reward_zones={reward_zones} exceeds the {total - budget} free cells')
    rng = np.random.default_rng(seed)
    free = np.ones((height, width), dtype=bool)
    placed = 0
    max_side = max(1, min(width, height) // 8)
    rect_budget = (2 * budget) // 3
    for _ in range(4 * budget + 10):
        if placed >= rect_budget or max_side == 1:
            break
        w, h = rng.integers(1, max_side + 1, size=2)
        x0 = int(rng.integers(0, width - w + 1))
        y0 = int(rng.integers(0, height - h + 1))
        block = free[y0:y0 + h, x0:x0 + w]
        new = int(block.sum())
        if new == 0 or placed + new > rect_budget:
            continue
        saved = block.copy()
        block[...] = False
        if free_components(free)[1] == 1:
            placed += new
        else:
            block[...] = saved
    candidates = rng.permutation(np.flatnonzero(free))
    for flat in candidates:
        if placed >= budget:
            break
        y, x = divmod(int(flat), width)
        free[y, x] = False
        if _single_cell_keeps_connected(free, x, y):
            placed += 1
        else:
            free[y, x] = True
    reward = np.zeros_like(free)
    free_flat = np.flatnonzero(free)
    chosen = rng.choice(free_flat, size=int(reward_zones), replace=False)
    reward.flat[chosen] = True
    return GridMap(free_mask=free, reward_mask=reward, resolution=float(resolution),
                   origin=(float(origin[0]), float(origin[1])))


def _single_cell_keeps_connected(free: np.ndarray, x: int, y: int) -> bool:
    """Whether the free space (with (x, y) just blocked) is still one component."""
    y0, y1 = max(0, y - 1), min(free.shape[0], y + 2)
    x0, x1 = max(0, x - 1), min(free.shape[1], x + 2)
    patch = free[y0:y1, x0:x1]
    # A cell whose free 4-neighbours are linked inside its 3x3 patch cannot cut the space.
    neighbours = [(y + dy, x + dx) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                  if 0 <= y + dy < free.shape[0] and 0 <= x + dx < free.shape[1]
                  and free[y + dy, x + dx]]
    if not neighbours:
        return False  # (x, y) was the last free cell
    labels, _ = ndimage.label(patch)
    if len({labels[ny - y0, nx - x0] for ny, nx in neighbours}) == 1:
        return True
    return free_components(free)[1] == 1


def grid_graph(free_mask: np.ndarray, borders: Optional[Borders] = None) -> tuple:
    """
    Return the free cells as a graph: (CSR adjacency, node number per cell).

    Node k is the k-th free cell in row-major order; the node grid holds -1 on obstacles.
    Edges join 4-neighbours across the open `borders` (default: every pair of free cells).
    """
    free = np.asarray(free_mask, dtype=bool)
    open_borders = Borders.of(free, borders)
    node = np.full(free.shape, -1, dtype=np.int64)
    node[free] = np.arange(int(free.sum()))
    pairs = []
    for a, b, keep in ((node[:, :-1], node[:, 1:], open_borders.east),
                       (node[:-1, :], node[1:, :], open_borders.north)):
        keep = keep & (a >= 0) & (b >= 0)
        pairs.append((a[keep], b[keep]))
    src = np.concatenate([p[0] for p in pairs] + [p[1] for p in pairs])
    dst = np.concatenate([p[1] for p in pairs] + [p[0] for p in pairs])
    count = int(free.sum())
    # float64 data with sorted indices is what scipy's csgraph routines take without a copy.
    graph = csr_matrix((np.ones(src.size, dtype=np.float64), (src, dst)), shape=(count, count))
    graph.sort_indices()
    return graph, node


def _check_cell(free: np.ndarray, cell, name: str) -> tuple:
    x, y = (int(v) for v in np.asarray(cell).reshape(2))
    if not (0 <= x < free.shape[1] and 0 <= y < free.shape[0]) or not free[y, x]:
        raise ValueError(f'{name}={(x, y)} is not a free cell of the map')
    return x, y


def bfs_distances(free_mask: np.ndarray, start, borders: Optional[Borders] = None) -> np.ndarray:
    """BFS step distances [row, col] from the free cell `start` (x, y); -1 where unreachable."""
    free = np.asarray(free_mask, dtype=bool)
    x, y = _check_cell(free, start, 'start')
    graph, node = grid_graph(free, borders)
    dist_nodes = shortest_path(graph, method='D', unweighted=True, indices=int(node[y, x]))
    out = np.full(free.shape, -1, dtype=np.int64)
    reached = np.isfinite(dist_nodes)
    out.flat[np.flatnonzero(free)[reached]] = dist_nodes[reached].astype(np.int64)
    return out


def bfs_path(free_mask: np.ndarray, start, goal, borders: Optional[Borders] = None) -> np.ndarray:
    """
    Shortest path over free cells across open `borders`, start and goal included, (N, 2) (x, y).

    Raises ValueError when start or goal is not free or the goal cannot be reached.
    """
    free = np.asarray(free_mask, dtype=bool)
    sx, sy = _check_cell(free, start, 'start')
    gx, gy = _check_cell(free, goal, 'goal')
    graph, node = grid_graph(free, borders)
    _, pred = breadth_first_order(graph, int(node[gy, gx]), directed=True,
                                  return_predecessors=True)
    cells = np.flatnonzero(free)
    current = int(node[sy, sx])
    goal_node = int(node[gy, gx])
    path = [current]
    while current != goal_node:
        current = int(pred[current])
        if current < 0:
            raise ValueError(f'goal={(gx, gy)} is not reachable from start={(sx, sy)}')
        path.append(current)
    flat = cells[np.asarray(path)]
    return np.stack([flat % free.shape[1], flat // free.shape[1]], axis=1).astype(np.int64)
