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
Non-learned coverage planners that act on a `CoverageCore`, for all its envs and agents at once.

What each agent knows: the static map, its own cell and, for the sweeps and the frontier
planner, the shared visited grid (what the coverage monitor publishes on ``/coverage/map``). No
agent knows another's position, plan or target: there is no other communication. Each planner
is reset on a core (`reset(core)`) and then gives the actions of every agent (`act(core)`).
"""

from typing import Optional

from hilbert_coverage_ros.core.grid import STAY
from hilbert_coverage_ros.env.core import CoverageCore
from hilbert_coverage_ros.env.layout import MapLayout
from hilbert_coverage_ros.planners.curve_guide import CurveGuide
import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import breadth_first_order, shortest_path


class Planner:
    """Base of the planners: `reset(core)` once per episode batch, then `act(core)` per step."""

    name = 'planner'

    def reset(self, core: CoverageCore) -> None:
        """Prepare for the current episodes of `core`."""

    def act(self, core: CoverageCore) -> np.ndarray:
        """Return the actions (B, N) int64 for the current state of `core`."""
        raise NotImplementedError


class Unjam:
    """
    Break head-on deadlocks: an agent whose move was cancelled steps aside at random.

    The collision rule cancels swaps and moves into a cell whose occupant stays, so two agents
    heading for each other's cells would wait forever. An agent that wanted to move but did not
    takes, with probability 1/2, a random move into a free neighbour no agent stands in (what it
    senses in its own window), then resumes its plan.
    """

    def __init__(self, seed: int) -> None:
        """Seed the side-steps."""
        self.rng = np.random.default_rng(seed)
        self.prev_pos = None
        self.prev_act = None

    def __call__(self, core: CoverageCore, act: np.ndarray) -> np.ndarray:
        """Return `act` (M,) with side-steps for the jammed agents."""
        pos = core.pos
        if self.prev_pos is not None and len(self.prev_pos) == len(pos):
            jammed = (pos == self.prev_pos) & (self.prev_act != STAY) & (act != STAY)
            jammed &= self.rng.random(len(pos)) < 0.5
            slots = np.flatnonzero(jammed)
            if slots.size:
                nbr = pos[slots, None] + core.deltas[None, :4]
                ok = (core.obstacle[nbr] == 0) & (core.occupant[nbr] < 0)
                score = np.where(ok, self.rng.random(ok.shape), -1.0)
                pick = score.argmax(axis=1)
                act = act.copy()
                act[slots] = np.where(ok.any(axis=1), pick, act[slots])
        self.prev_pos = pos.copy()
        self.prev_act = act.copy()
        return act


class RandomWalk(Planner):
    """Each agent moves N, S, E or W uniformly at random (never stays); knows nothing."""

    name = 'random'

    def __init__(self, seed: int = 0) -> None:
        """Seed the walk."""
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def reset(self, core: CoverageCore) -> None:
        """Restart the random stream (same seed, same walk)."""
        self.rng = np.random.default_rng(self.seed)

    def act(self, core: CoverageCore) -> np.ndarray:
        """Draw one move per agent."""
        return self.rng.integers(0, 4, size=(core.num_envs, core.num_agents))


def segment_starts(free_count: int, num_agents: int) -> np.ndarray:
    """Return the first order position of each of N contiguous, near-equal segments."""
    return (np.arange(num_agents) * int(free_count)) // int(num_agents)


def assign_segments(layout: MapLayout, agent_lin: np.ndarray, start_lin: np.ndarray) -> np.ndarray:
    """
    Return, per agent, the segment it sweeps: a minimum-total-BFS-distance assignment.

    `agent_lin` and `start_lin` are padded flat cells of the agents and of the segment starts.
    Agents that already stand on the segment starts keep them.
    """
    nodes = layout.node_of[agent_lin]
    dist = shortest_path(layout.graph, method='D', unweighted=True, indices=nodes)
    cost = dist[:, layout.node_of[start_lin]]
    cost = np.where(np.isfinite(cost), cost, 1e9)
    rows, cols = linear_sum_assignment(cost)
    segment = np.empty(len(agent_lin), dtype=np.int64)
    segment[rows] = cols
    return segment


class OrderSweep(Planner):
    """
    Partition a cell order into N contiguous segments and sweep each with one agent.

    Segments are assigned to agents by minimum total BFS distance from the agents' cells to the
    segment starts. An agent moves toward the next unvisited cell of the order from its
    pointer (directly when adjacent, else by BFS); once its segment is done it carries on along
    the order into the following segments (cyclically), which helps the agents still sweeping.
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

    def act(self, core: CoverageCore) -> np.ndarray:
        """Follow the order from each agent's pointer."""
        act = self.unjam(core, self.guide.actions().reshape(-1))
        return act.reshape(core.num_envs, core.num_agents)


class HilbertSweep(OrderSweep):
    """The Hilbert-partition sweep: segments of the obstacle-aware Hilbert order."""

    name = 'hilbert_sweep'

    def order_of(self, layout: MapLayout) -> np.ndarray:
        """Return the obstacle-aware Hilbert order."""
        return layout.order


def boustrophedon_order(layout: MapLayout) -> np.ndarray:
    """Return the free cells column by column, y up in even columns and down in odd ones."""
    free = layout.free_pad.reshape(-1, layout.row)[layout.pad:layout.pad + layout.height,
                                                   layout.pad:layout.pad + layout.width]
    ys, xs = np.nonzero(free)
    key_y = np.where(xs % 2 == 0, ys, -ys)
    order = np.lexsort((key_y, xs))
    return (ys[order] + layout.pad) * layout.row + xs[order] + layout.pad


class Boustrophedon(OrderSweep):
    """Boustrophedon partition: segments of the column-wise lawn-mower order (strips)."""

    name = 'boustrophedon'

    def order_of(self, layout: MapLayout) -> np.ndarray:
        """Return the lawn-mower order."""
        return boustrophedon_order(layout)


class NearestFrontier(Planner):
    """
    Each agent goes to its closest unvisited cell (BFS distance) of the shared visited grid.

    An unvisited 4-neighbour is taken directly (the last direction first, then N, S, E, W);
    otherwise the agent keeps its target until someone visits it, then picks the closest
    unvisited cell again. Agents may pick the same target: they do not communicate.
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
        neighbours = pos[:, None] + core.deltas[None, :4]
        open_new = (core.obstacle[neighbours] == 0) & ~core.is_visited(neighbours)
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


BASELINES = {cls.name: cls for cls in (RandomWalk, HilbertSweep, NearestFrontier, Boustrophedon)}


def make_baseline(name: str, seed: int = 0) -> Planner:
    """Return a fresh planner by name: random, hilbert_sweep, frontier or boustrophedon."""
    if name not in BASELINES:
        raise ValueError(f'baseline must be one of {sorted(BASELINES)}, got {name!r}')
    return BASELINES[name](seed)


def run_planner(core: CoverageCore, planner: Planner, max_steps: Optional[int] = None) -> int:
    """Reset `core` and `planner`, step until every env is done; return the steps taken."""
    core.reset()
    planner.reset(core)
    steps = 0
    limit = int(core.horizon.max()) if max_steps is None else max_steps
    while not core.done.all() and steps < limit:
        core.step(planner.act(core))
        steps += 1
    return steps
