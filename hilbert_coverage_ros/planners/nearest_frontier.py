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

"""The nearest-frontier baseline: each agent heads for its closest unvisited cell."""

from typing import Optional

from hilbert_coverage_ros.core.grid import ACTION_DELTAS, Borders, GridMap, STAY
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env import CoverageCore
from hilbert_coverage_ros.planners.base import ActionSource, Baseline, Unjam
from hilbert_coverage_ros.planners.rollout import route_to_nearest_unvisited
import numpy as np
from scipy.sparse.csgraph import breadth_first_order


class NearestFrontier(Baseline):
    """
    Each agent goes to its closest unvisited cell (BFS distance) of the shared visited grid.

    An unvisited 4-neighbour across an open border is taken directly (the last direction first,
    then N, S, E, W); otherwise the agent keeps its target until someone visits it, then picks
    the closest unvisited cell again (BFS across open borders, the map's `MapLayout.graph`).
    Agents may pick the same target: they do not communicate.
    """

    name = 'frontier'

    def __init__(self, seed: int = 0) -> None:
        """Seed the deadlock breaker."""
        self.seed = seed

    def reset(self, core: CoverageCore) -> None:
        """Forget targets and tables."""
        self.unjam = Unjam(self.seed)
        m = core.num_envs * core.num_agents
        self.target = np.full(m, -1, dtype=np.int64)
        self.tables = np.full((m, core.cells_per_env), STAY, dtype=np.int8)
        self.last = np.full(m, STAY, dtype=np.int64)

    def act(self, core: CoverageCore) -> np.ndarray:
        """Pick each agent's move."""
        pos = core.pos
        moves = np.arange(4)
        neighbours = pos[:, None] + core.deltas[None, moves]
        open_new = core.can_move(pos[:, None], moves[None, :]) & ~core.is_visited(neighbours)
        last_ok = (self.last < 4) & open_new[np.arange(len(pos)), np.minimum(self.last, 3)]
        first_open = np.where(open_new.any(axis=1), open_new.argmax(axis=1), STAY)
        act = np.where(last_ok, self.last, first_open)
        far = np.flatnonzero(~open_new.any(axis=1))
        if far.size:
            lost = far[(self.target[far] < 0)
                       | core.is_visited(np.maximum(self.target[far], 0))]
            for slot in lost.tolist():
                self._retarget(core, slot)
            local = pos[far] - core.slot_env[far] * core.cells_per_env
            act[far] = np.where(self.target[far] >= 0, self.tables[far, local], STAY)
        self.last = self.unjam(core, act.astype(np.int64))
        return self.last.reshape(core.num_envs, core.num_agents)

    @classmethod
    def robot_actions(cls, grid_map: GridMap, indexer: HilbertIndexer,
                      seed: int = 0) -> ActionSource:
        """Head for the nearest unvisited cell of `grid_map`."""
        return FrontierActions(grid_map.free_mask, grid_map.borders)

    def _retarget(self, core: CoverageCore, slot: int) -> None:
        b = slot // core.num_agents
        layout = core.layouts[b]
        base = b * core.cells_per_env
        here = int(core.pos[slot]) - base
        order, _ = breadth_first_order(layout.graph, int(layout.node_of[here]), directed=True,
                                       return_predecessors=True)
        cells = layout.lin_of_node[order]
        unvisited = np.flatnonzero(~core.is_visited(cells + base))
        if unvisited.size == 0:
            self.target[slot] = -1
            return
        target = int(cells[unvisited[0]])
        self.target[slot] = target + base
        self.tables[slot] = layout.step_table(target)


class FrontierActions:
    """An ActionSource without learning: the first move toward the nearest unvisited cell."""

    def __init__(self, free_mask: np.ndarray, borders: Optional[Borders] = None) -> None:
        """Move over `free_mask` across the open `borders` (default: all between free cells)."""
        self.free_mask = np.asarray(free_mask, dtype=bool)
        self.borders = borders

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return the first move of a BFS route to the nearest unvisited cell (stay if none)."""
        route = route_to_nearest_unvisited(self.free_mask, visited, cell, self.borders)
        if not len(route):
            return STAY
        step = route[0] - np.asarray(cell, dtype=np.int64)
        return int(np.flatnonzero(np.all(ACTION_DELTAS == step, axis=1))[0])
