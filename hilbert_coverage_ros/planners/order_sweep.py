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

"""The order sweep: a cell order cut into contiguous segments, one swept by each agent."""

from typing import Optional

from hilbert_coverage_ros.core.grid import Borders
from hilbert_coverage_ros.env import CoverageCore, MapLayout
from hilbert_coverage_ros.planners.base import Baseline, Unjam
from hilbert_coverage_ros.planners.curve_guide import curve_guided_action, CurveGuide
from hilbert_coverage_ros.planners.partition import assign_segments, segment_starts
import numpy as np


class OrderSweep(Baseline):
    """
    Partition a cell order into N contiguous segments and sweep each with one agent.

    Segments are assigned to agents by minimum total BFS distance (across open borders) from the
    agents' cells to the segment starts. An agent moves toward the next unvisited cell of the order
    from its pointer (directly when adjacent, else by BFS); once its segment is done it carries on
    along the order into the following segments (cyclically), which helps the agents still
    sweeping. When robots are lost, the unvisited rest of the order is cut again among the
    survivors.
    """

    name = 'order_sweep'

    def order_of(self, layout: MapLayout) -> np.ndarray:
        """Return the order to partition, as padded flat cells."""
        raise NotImplementedError

    def __init__(self, seed: int = 0) -> None:
        """Seed the deadlock breaker."""
        self.seed = seed

    def reset(self, core: CoverageCore) -> None:
        """Build the orders and assign the segments of every env of `core`."""
        self.unjam = Unjam(self.seed)
        self.guide = CurveGuide(core, self.order_of)
        n, s = core.num_agents, core.cells_per_env
        pointers = np.empty((core.num_envs, n), dtype=np.int64)
        for b, layout in enumerate(core.layouts):
            order = self.order_of(layout)
            starts = segment_starts(len(order), n)
            agents = core.pos[b * n:(b + 1) * n] - b * s
            pointers[b] = starts[assign_segments(layout, agents, order[starts])]
        self.guide.reset(pointers=pointers)

    def robots_lost(self, core: CoverageCore, lost: np.ndarray, env_ids: np.ndarray) -> None:
        """Cut the rest of the order among the survivors (CurveGuide.resplit)."""
        self.guide.resplit(lost, env_ids)

    def act(self, core: CoverageCore) -> np.ndarray:
        """Follow the order from each agent's pointer."""
        act = self.unjam(core, self.guide.actions().reshape(-1))
        return act.reshape(core.num_envs, core.num_agents)


class OrderActions:
    """
    An ActionSource without learning: follow a cell order (curve_guided_action).

    The robot moves toward the first unvisited cell at or after its pointer in the order
    (cyclically), directly or by BFS, and the pointer only moves on; it starts at the robot's
    first cell. The swarm's start cells (swarm.config.start_cells) begin each robot's own
    segment of the order, as OrderSweep assigns them.
    """

    def __init__(self, free_mask: np.ndarray, order_cells: np.ndarray,
                 borders: Optional[Borders] = None) -> None:
        """Follow `order_cells` ((F, 2) x, y: each free cell once), moving across `borders`."""
        self.free_mask = np.asarray(free_mask, dtype=bool)
        self.borders = borders
        self.order_cells = np.asarray(order_cells, dtype=np.int64)
        self.rank = np.full(self.free_mask.shape, -1, dtype=np.int64)
        self.rank[self.order_cells[:, 1], self.order_cells[:, 0]] = np.arange(len(order_cells))
        self.pointer: Optional[int] = None

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return the move toward the next unvisited cell of the order."""
        x, y = int(cell[0]), int(cell[1])
        if self.pointer is None:
            self.pointer = int(self.rank[y, x])
        action, self.pointer = curve_guided_action(
            self.free_mask, visited, self.order_cells, (x, y), self.pointer, self.borders)
        return int(action)
