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
The curve-guided action: follow a cell order to the next unvisited cell, batched and single-robot.

Each agent keeps a pointer into the obstacle-aware Hilbert order, starting at its start cell, and
moves toward the first cell at or after the pointer (cyclically) that no agent has visited yet,
directly when it is 4-adjacent across an open border and along a BFS shortest path otherwise
(moves, paths and components follow the map's borders, `core.grid.open_moves`). `CurveGuide`
acts on a `CoverageCore` (duck-typed, so this module does not import the env package that uses
it); `curve_guided_action` is the same rule on plain masks.
"""

from collections.abc import Callable
from typing import Optional, TYPE_CHECKING

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, STAY
from hilbert_coverage_ros.planners.partition import resplit_pointers
import numpy as np

if TYPE_CHECKING:
    from hilbert_coverage_ros.env.core import CoverageCore
    from hilbert_coverage_ros.env.layout import MapLayout


class CurveGuide:
    """
    Follow a cell order per agent over the envs of a core: next unvisited cell, BFS transit.

    Each agent (slot) has a pointer into its env's order; `actions()` moves the pointer to the
    first cell at or after it (cyclically) that no agent has visited and that lies in the agent's
    connected component, and returns the move toward that cell: the direct move when it is
    4-adjacent across an open border, else the first step of a BFS shortest path (a per-agent table
    of moves toward its target, rebuilt only when the target changes). All of it is batched over
    agents; only table rebuilds loop. `order_of(layout)` gives an env's order as padded flat
    indices (default: the obstacle-aware Hilbert order).
    """

    def __init__(self, core: 'CoverageCore',
                 order_of: Optional[Callable[['MapLayout'], np.ndarray]] = None) -> None:
        """Attach to `core`; call `reset` (the core does for its own guide) before `actions`."""
        self.core = core
        self.order_of = order_of if order_of is not None else (lambda layout: layout.order)
        m = core.num_envs * core.num_agents
        self.order = np.zeros((core.num_envs, core.max_free), dtype=np.int64)
        self.order_len = np.ones(core.num_envs, dtype=np.int64)
        self.position = np.zeros(core.num_envs * core.cells_per_env, dtype=np.int64)
        self.pointer = np.zeros(m, dtype=np.int64)
        self.tables = np.full((m, core.cells_per_env), STAY, dtype=np.int8)
        self.table_target = np.full(m, -1, dtype=np.int64)
        self.table_builds = 0  # BFS table rebuilds so far (for benchmarks)
        # Every map of a core has the same row stride, so any layout converts moves.
        self._move_action = core.pool[0].move_action

    def reset(self, env_ids: Optional[np.ndarray] = None,
              pointers: Optional[np.ndarray] = None) -> None:
        """
        Load the orders of `env_ids` (default all) from their current maps.

        Pointers start at each agent's current cell, or at `pointers` ((len(env_ids), N)
        positions in the order) when given.
        """
        core = self.core
        env_ids = np.arange(core.num_envs) if env_ids is None else np.asarray(env_ids)
        n, s = core.num_agents, core.cells_per_env
        for j, b in enumerate(env_ids.tolist()):
            order = np.asarray(self.order_of(core.layouts[b]), dtype=np.int64)
            self.order[b, :len(order)] = order + b * s
            self.order[b, len(order):] = order[-1] + b * s
            self.order_len[b] = len(order)
            local = self.position[b * s:(b + 1) * s]
            local[:] = -1
            local[order] = np.arange(len(order))
            slots = slice(b * n, (b + 1) * n)
            if pointers is None:
                self.pointer[slots] = self.position[core.pos[slots]]
            else:
                self.pointer[slots] = np.asarray(pointers[j], dtype=np.int64)
            self.table_target[slots] = -1

    def resplit(self, lost: np.ndarray, env_ids: np.ndarray) -> None:
        """
        Cut the unvisited rest of each env's order in `env_ids` among its agents not `lost`.

        `lost` is (B, N) bool (every agent lost so far); partition.resplit_pointers moves the
        survivors' pointers, so their targets (and a policy's curve input) take the lost share.
        """
        core = self.core
        n, s = core.num_agents, core.cells_per_env
        for b in np.asarray(env_ids, dtype=np.int64).tolist():
            slots = b * n + np.flatnonzero(~np.asarray(lost[b], dtype=bool))
            order = self.order[b, :self.order_len[b]]
            if not slots.size:
                continue
            pointers = resplit_pointers(core.layouts[b], order - b * s,
                                        ~core.is_visited(order), core.pos[slots] - b * s)
            if pointers is not None:
                self.pointer[slots] = pointers
                self.table_target[slots] = -1

    def targets(self) -> np.ndarray:
        """Target cell (flat index) of every slot after advancing pointers; -1 where none."""
        core = self.core
        env = core.slot_env
        target = self.order[env, self.pointer]
        comp = core.component[core.pos]
        stale = core.is_visited(target) | (core.component[target] != comp)
        result = target.copy()
        need = np.flatnonzero(stale)
        if need.size:
            result[need] = self._advance(need, env[need], comp[need])
        return result

    def _advance(self, slots: np.ndarray, env: np.ndarray, comp: np.ndarray) -> np.ndarray:
        """Move the pointers of `slots` to their next valid cell; return the cells (-1 none)."""
        is_visited, component = self.core.is_visited, self.core.component
        start = self.pointer[slots]
        length = self.order_len[env]
        found = np.full(len(slots), -1, dtype=np.int64)
        active = np.arange(len(slots))
        offset, width = 0, 8
        while active.size:
            steps = offset + np.arange(width, dtype=np.int64)
            cand = (start[active, None] + steps) % length[active, None]
            cells = self.order[env[active, None], cand]
            ok = ~is_visited(cells) & (component[cells] == comp[active, None])
            ok &= steps < length[active, None]
            hit = ok.any(axis=1)
            first = ok.argmax(axis=1)
            rows = active[hit]
            self.pointer[slots[rows]] = cand[hit, first[hit]]
            found[rows] = cells[hit, first[hit]]
            offset += width
            width *= 4
            active = active[~hit & (offset < length[active])]
        return found

    def _two_step(self, pos: np.ndarray, target: np.ndarray) -> np.ndarray:
        """
        First move of a two-move path pos -> target across open borders; STAY if none.

        The middle cell must lie in the agent's component too: a robot lost there is not one
        (CoverageCore.robots_lost).
        """
        row, can_move = self.core.row, self.core.can_move
        dy, dx = np.divmod(target, row)
        py, px = np.divmod(pos, row)
        dy, dx = dy - py, dx - px
        act = np.full(len(pos), STAY, dtype=np.int64)
        near = (np.abs(dx) + np.abs(dy)) == 2
        component = self.core.component
        for step_x, step_y in ((np.sign(dx), 0 * dy), (0 * dx, np.sign(dy))):
            flat = step_y * row + step_x
            ok = near & (flat != 0) & (act == STAY)
            first = self._move_action(flat)
            middle = np.where(ok, pos + flat, pos)
            ok &= can_move(pos, first) & can_move(middle, self._move_action(target - middle))
            ok &= component[middle] == component[pos]
            act[ok] = first[ok]
        return act

    def actions(self) -> np.ndarray:
        """Curve-guided action of every agent, (B, N) int64 (stay where nothing is left)."""
        core = self.core
        target = self.targets()
        pos = core.pos
        diff = target - pos
        act = self._move_action(diff).astype(np.int64)
        act[(target < 0) | ~core.can_move(pos, act)] = STAY  # a closed border: go round
        far = np.flatnonzero((act == STAY) & (target >= 0))
        if far.size:
            # Two cells away: a free middle cell (or corner of a diagonal) gives a shortest path.
            act[far] = self._two_step(pos[far], target[far])
            far = far[act[far] == STAY]
        if far.size:
            s = core.cells_per_env
            stale = far[self.table_target[far] != target[far]]
            for slot in stale.tolist():
                b = slot // core.num_agents
                self.tables[slot] = core.layouts[b].step_table(int(target[slot]) - b * s)
                self.table_target[slot] = target[slot]
            self.table_builds += len(stale)
            act[far] = self.tables[far, pos[far] - core.slot_env[far] * s]
        return act.reshape(core.num_envs, core.num_agents)


def curve_target(free_mask: np.ndarray, visited: np.ndarray, order_cells: np.ndarray, cell,
                 pointer: int, borders: Optional[grid.Borders] = None) -> Optional[int]:
    """
    Return the rank in `order_cells` of one agent's curve target, None when none is left.

    The target is the first cell at or after `pointer` (cyclically) that is unvisited and
    reachable from `cell` across the open `borders` (the agent's own cell counts as visited:
    it stands there). Same rule as `CurveGuide`.
    """
    free = np.asarray(free_mask, dtype=bool)
    seen = np.asarray(visited, dtype=bool)
    cells = np.asarray(order_cells, dtype=np.int64)
    x, y = (int(v) for v in np.asarray(cell).reshape(2))
    dist = grid.bfs_distances(free, (x, y), borders)
    ranks = (int(pointer) + np.arange(len(cells))) % len(cells)
    ok = ~seen[cells[ranks, 1], cells[ranks, 0]] & (dist[cells[ranks, 1], cells[ranks, 0]] > 0)
    return int(ranks[ok.argmax()]) if ok.any() else None


def curve_guided_action(free_mask: np.ndarray, visited: np.ndarray, order_cells: np.ndarray,
                        cell, pointer: int, borders: Optional[grid.Borders] = None) -> tuple:
    """
    One agent's curve-guided action on plain masks: returns (action, new pointer).

    `order_cells` is the (F, 2) order (e.g. `HilbertIndexer.cells`), `pointer` the agent's
    position in it. The action is the first move of a BFS shortest path to the curve target
    (`curve_target`) across the open `borders` (`GridMap.borders`; default every border between
    free cells), and the new pointer the target's rank; stay with the pointer unchanged when no
    target is left. Same rule as `CurveGuide`.
    """
    target = curve_target(free_mask, visited, order_cells, cell, pointer, borders)
    if target is None:
        return STAY, int(pointer)
    cells = np.asarray(order_cells, dtype=np.int64)
    path = grid.bfs_path(np.asarray(free_mask, dtype=bool), tuple(np.asarray(cell).reshape(2)),
                         cells[target], borders)
    step = path[1] - path[0]
    return int(np.flatnonzero((ACTION_DELTAS == step).all(axis=1))[0]), target
