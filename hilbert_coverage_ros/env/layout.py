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

"""One map prepared for the batched core (`MapLayout`) and the egocentric window gathered there."""

import copy

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import GridMap, STAY
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env.config import CHANNELS
import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import breadth_first_order, connected_components

# Bits of the per-cell state byte the observation is gathered from (one gather per step).
OBSTACLE_BIT = np.uint8(1)
VISITED_BIT = np.uint8(2)
AGENT_BIT = np.uint8(4)
REWARD_BIT = np.uint8(8)
_SHIFTS = np.arange(len(CHANNELS), dtype=np.uint8)[:, None]


class MapLayout:
    """
    One map prepared for the core: padded flat arrays, Hilbert order, moves and the BFS graph.

    Moves, the BFS graph and the components all follow the map's borders (the one move rule,
    `core.grid.open_moves`): ``moves_pad`` [cell * NUM_ACTIONS + action] tells whether the
    action from a padded cell is allowed (STAY on free cells only).
    """

    def __init__(self, grid_map: GridMap, pad: int) -> None:
        """Pad `grid_map` by `pad` cells of obstacle on every side and precompute its tables."""
        free = np.asarray(grid_map.free_mask, dtype=bool)
        if free.ndim != 2 or not free.any():
            raise ValueError(f'map has no free cell (shape {free.shape})')
        self.grid_map = grid_map
        self.height, self.width = free.shape
        self.pad = pad
        self.row = self.width + 2 * pad  # padded row stride
        self.size = (self.height + 2 * pad) * self.row  # padded cells
        self.indexer = HilbertIndexer(free, grid_map.borders)
        self.free_count = len(self.indexer)
        padded = padded_map(grid_map, pad)
        padded_free = padded.free_mask
        self.free_pad = padded_free.ravel()
        self.obstacle_pad = (~self.free_pad).astype(np.uint8)
        reward = np.zeros_like(padded_free)
        reward[pad:pad + self.height, pad:pad + self.width] = grid_map.reward_mask & free
        self.reward_pad = reward.ravel()
        cells = self.indexer.cells
        self.order = self.cell_lin(cells)  # padded flat index of the k-th cell of the order
        self.rank_pad = np.full(self.size, -1, dtype=np.int64)
        self.rank_pad[self.order] = np.arange(self.free_count)
        self.hindex_pad = np.zeros(self.size, dtype=np.float32)
        scale = 1.0 / (self.free_count - 1) if self.free_count > 1 else 0.0
        self.hindex_pad[self.order] = np.arange(self.free_count) * scale
        borders = padded.borders
        self.moves_pad = grid.open_moves(padded).reshape(-1)
        graph, node = grid.grid_graph(padded_free, borders)
        self.graph = graph
        self.node_of = node.ravel()
        self.lin_of_node = np.flatnonzero(self.free_pad)
        self.move_of = _delta_action(np.arange(-self.row - 1, self.row + 2), self.row)
        labels, _ = grid.free_components(padded_free, borders)
        self.component = labels.ravel().astype(np.int32)

    def cell_lin(self, cells: np.ndarray) -> np.ndarray:
        """Return the padded flat index of (N, 2) (x, y) cells."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        return (cells[:, 1] + self.pad) * self.row + cells[:, 0] + self.pad

    def step_table(self, target_lin: int) -> np.ndarray:
        """Return the action toward `target_lin` from every padded cell, int8 (stay where none)."""
        table = np.full(self.size, STAY, dtype=np.int8)
        root = int(self.node_of[target_lin])
        _, pred = breadth_first_order(self.graph, root, directed=True, return_predecessors=True)
        reached = np.flatnonzero(pred >= 0)
        here = self.lin_of_node[reached]
        table[here] = self.move_of[self.lin_of_node[pred[reached]] - here + self.row + 1]
        return table

    def without_cells(self, lin: np.ndarray) -> 'MapLayout':
        """
        Return a copy whose BFS graph and components leave out padded cells `lin`.

        For planning around robots that fell there (env.episodes failures): the map, its order
        and the Hilbert index stay; routes, step tables and components avoid those cells.
        """
        keep = np.ones(self.graph.shape[0])
        keep[self.node_of[np.asarray(lin, dtype=np.int64)]] = 0.0
        mask = sparse.diags(keep)
        out = copy.copy(self)
        out.graph = (mask @ self.graph @ mask).tocsr()
        out.graph.eliminate_zeros()
        _, labels = connected_components(out.graph, directed=False)
        out.component = self.component.copy()
        out.component[self.lin_of_node] = labels + 1
        return out

    def move_action(self, diff: np.ndarray) -> np.ndarray:
        """Return the action moving by padded flat offset `diff` (N, S, E, W); STAY otherwise."""
        return self.move_of[np.clip(diff, -self.row - 1, self.row + 1) + self.row + 1]


def padded_map(grid_map: GridMap, pad: int) -> GridMap:
    """
    Return the free cells and borders of `grid_map` inside `pad` cells of obstacle on each side.

    Only what moves depend on is carried (no reward zones, unit cells at the origin).
    """
    free = np.pad(np.asarray(grid_map.free_mask, dtype=bool), pad)
    borders = {}
    for name in ('open_east', 'open_north'):
        value = getattr(grid_map, name)
        borders[name] = None if value is None else np.pad(np.asarray(value, dtype=bool), pad)
    return GridMap(free_mask=free, reward_mask=np.zeros_like(free), **borders)


def _delta_action(diff: np.ndarray, row: int) -> np.ndarray:
    """Return the action moving by flat offset `diff` (N, S, E, W); STAY for other offsets."""
    table = np.full(2 * row + 3, STAY, dtype=np.int8)
    table[np.array([row, -row, 1, -1]) + row + 1] = np.arange(4, dtype=np.int8)
    return table[np.clip(diff, -row - 1, row + 1) + row + 1]


def window_offsets(view_size: int, row: int) -> np.ndarray:
    """Flat offsets of the egocentric window cells, [r, k] row-major (r along +y)."""
    half = view_size // 2
    d = np.arange(-half, half + 1, dtype=np.int64)
    return (d[:, None] * row + d[None, :]).ravel()


def gather_window(state: np.ndarray, centre: np.ndarray, offsets: np.ndarray,
                  out: np.ndarray) -> None:
    """
    Write the 0/1 channels of the windows around `centre` (M,) flat cells into `out`.

    `state` is a flat uint8 grid of bits (1 obstacle, 2 visited, 4 agent, 8 unvisited reward
    zone); `out` is (M, >= 4 * len(offsets)) float32 and gets the channel-major layout.
    """
    window = state[centre[:, None] + offsets]
    window[:, len(offsets) // 2] &= ~AGENT_BIT  # the agent itself is not an 'other agent'
    bits = (window[:, None, :] >> _SHIFTS) & 1
    out[:, :len(CHANNELS) * len(offsets)] = bits.reshape(len(centre), -1)
