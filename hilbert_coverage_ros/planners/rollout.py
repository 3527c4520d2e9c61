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
One robot's roll-out: its grid model of visited cells and an action source rolled forward on it.

A roll-out carries a completion guarantee: a BFS detour to the nearest unvisited cell whenever
the action source stops finding new cells.
"""

from dataclasses import dataclass, field
from typing import Optional

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, STAY
from hilbert_coverage_ros.planners.base import ActionSource
from hilbert_coverage_ros.planners.curve_guide import curve_target
import numpy as np


@dataclass
class CoverageModel:
    """
    The robot's belief of which free cells are visited (its own entries and shared coverage).

    Moves and routes follow `borders` (`GridMap.borders`, the one move rule of core.grid; None:
    every border between two free cells is open).
    """

    free_mask: np.ndarray  # bool [row, col]
    visited: np.ndarray  # bool [row, col], only ever True on free cells; change it via mark/merge
    borders: Optional[grid.Borders] = None  # the borders a robot may cross
    unvisited: int = field(init=False)  # free cells not yet visited
    moves: np.ndarray = field(init=False, repr=False)  # bool [row, col, action] (Borders.moves)

    def __post_init__(self) -> None:
        """Count the unvisited free cells once (mark and merge keep the count); table the moves."""
        self.unvisited = int(np.count_nonzero(self.free_mask & ~self.visited))
        self.moves = grid.Borders.of(self.free_mask, self.borders).moves()

    @classmethod
    def empty(cls, free_mask: np.ndarray,
              borders: Optional[grid.Borders] = None) -> 'CoverageModel':
        """Make a model with nothing visited over `free_mask`, moves across open `borders`."""
        free = np.asarray(free_mask, dtype=bool)
        if free.ndim != 2 or not free.any():
            raise ValueError(
                f'free_mask must be a 2-D grid with a free cell, got shape {free.shape}')
        return cls(free_mask=free, visited=np.zeros_like(free), borders=borders)

    def is_free(self, cell: np.ndarray) -> bool:
        """Tell whether cell (x, y) lies inside the map on a free cell."""
        x, y = int(cell[0]), int(cell[1])
        height, width = self.free_mask.shape
        return 0 <= x < width and 0 <= y < height and bool(self.free_mask[y, x])

    def can_move(self, cell: np.ndarray, action: int) -> bool:
        """Tell whether `action` from free cell (x, y) ends on a free cell, crossing no wall."""
        target = np.asarray(cell, dtype=np.int64).reshape(2) + ACTION_DELTAS[action]
        return self.is_free(target) and bool(self.moves[int(cell[1]), int(cell[0]), action])

    def mark(self, cell: np.ndarray) -> bool:
        """Mark cell (x, y) visited; return True when it was a free, unvisited cell."""
        if not self.is_free(cell):
            return False
        x, y = int(cell[0]), int(cell[1])
        new = not self.visited[y, x]
        self.visited[y, x] = True
        self.unvisited -= int(new)
        return new

    def merge(self, visited_mask: np.ndarray) -> None:
        """Add cells another source (the shared coverage map) reports visited."""
        visited_mask = np.asarray(visited_mask, dtype=bool)
        if visited_mask.shape != self.free_mask.shape:
            raise ValueError(
                f'visited_mask shape {visited_mask.shape} != map shape {self.free_mask.shape}')
        self.visited |= visited_mask & self.free_mask
        self.unvisited = int(np.count_nonzero(self.free_mask & ~self.visited))

    def copy(self) -> 'CoverageModel':
        """Return an independent model; roll-outs mark cells on it, not on the original."""
        return CoverageModel(free_mask=self.free_mask, visited=self.visited.copy(),
                             borders=self.borders)


def route_to_nearest_unvisited(free_mask: np.ndarray, visited: np.ndarray, start: np.ndarray,
                               borders: Optional[grid.Borders] = None) -> np.ndarray:
    """
    Shortest route from `start` to the nearest free unvisited cell (BFS across open `borders`).

    Returns the cells after `start`, (K, 2) int (x, y), ending on the unvisited cell; (0, 2) when
    no unvisited cell is reachable. Among equally near cells the first in row-major order wins,
    so routes are deterministic.
    """
    distances = grid.bfs_distances(free_mask, start, borders)
    candidates = (distances > 0) & ~np.asarray(visited, dtype=bool)
    if not candidates.any():
        return np.zeros((0, 2), dtype=np.int64)
    nearest = np.where(candidates, distances, np.iinfo(np.int64).max)
    goal_y, goal_x = np.unravel_index(int(np.argmin(nearest)), nearest.shape)
    return grid.bfs_path(free_mask, start, (int(goal_x), int(goal_y)), borders)[1:]


def detour_route(model: CoverageModel, cell: np.ndarray, source: ActionSource) -> np.ndarray:
    """
    Return the completion guarantee's route from `cell` (the cells after it; (0, 2): none).

    A source that follows an order (`order_cells` and a started `pointer`: the order sweeps,
    a policy with the curve input) is taken to its curve target (`curve_target`: the first
    unvisited reachable cell at or after its pointer, which moves there), so the robot stays on
    its own part of the order; any other source, or one with no target left, to the nearest
    unvisited cell (`route_to_nearest_unvisited`).
    """
    order = getattr(source, 'order_cells', None)
    pointer = getattr(source, 'pointer', None)
    if order is not None and pointer is not None:
        target = curve_target(model.free_mask, model.visited, order, cell, pointer,
                              model.borders)
        if target is not None:
            source.pointer = target
            goal = np.asarray(order[target], dtype=np.int64)
            return grid.bfs_path(model.free_mask, cell, goal, model.borders)[1:]
    return route_to_nearest_unvisited(model.free_mask, model.visited, cell, model.borders)


@dataclass(frozen=True)
class RollOutState:
    """
    What a roll-out carries from cell to cell, recorded at every plan cell.

    The planner resumes the next roll-out from the state of the cell the robot really reached,
    so that a hypothetical future never leaks into the next plan and a policy that wastes moves
    (say, pacing between two visited cells) meets the BFS detour however often it re-plans.
    """

    pointer: Optional[int] = None  # the source's `pointer` (None: stateless or not started)
    stalled: int = 0  # policy steps in a row that found no new cell (stall_steps: on a detour)


@dataclass
class Plan:
    """A roll-out: the cells to visit, starting with the robot's cell, and what it took."""

    cells: np.ndarray  # (K + 1, 2) int (x, y); cells[0] is the robot's cell, K <= horizon moves
    bfs_detours: int = 0  # times the completion guarantee routed to the nearest unvisited cell
    states: tuple = ()  # RollOutState on reaching each cell

    @property
    def moves(self) -> int:
        """Count the cell-to-cell moves in the plan."""
        return int(len(self.cells) - 1)


def roll_out(model: CoverageModel, start_cell: np.ndarray, choose_action: ActionSource, *,
             horizon: int, stall_steps: int, resume: RollOutState = RollOutState(),
             blocked: Optional[np.ndarray] = None) -> Plan:
    """
    Roll the policy forward over a copy of `model` from `start_cell` for up to `horizon` moves.

    An action into an obstacle, off the map or across a closed border (the model's `borders`)
    leaves the robot in place, as in the environment.
    When `stall_steps` consecutive policy steps find no new cell, the plan takes the BFS route of
    `detour_route` (to the source's curve target, else the nearest unvisited cell) and hands back
    to the policy (counted in `Plan.bfs_detours`). The
    roll-out ends early when every reachable free cell is visited. `resume` continues the state
    of an earlier roll-out (a source's pointer is set from it, None restarting it). `blocked`
    (bool [row, col]) cells count as obstacles for this roll-out (other robots' cells and
    reservations, keep_apart); the start cell never is.
    """
    if horizon < 1:
        raise ValueError(f'horizon must be >= 1, got {horizon}')
    if stall_steps < 1:
        raise ValueError(f'stall_steps must be >= 1, got {stall_steps}')
    cell = np.asarray(start_cell, dtype=np.int64).reshape(2)
    if not model.is_free(cell):
        raise ValueError(f'start_cell {cell.tolist()} is not a free cell of the map')
    model = model.copy()
    if blocked is not None:
        free = model.free_mask & ~np.asarray(blocked, dtype=bool)
        free[cell[1], cell[0]] = True
        model = CoverageModel(free_mask=free, visited=model.visited, borders=model.borders)
    model.mark(cell)
    if hasattr(choose_action, 'pointer'):  # None: not started (at the start cell's rank)
        choose_action.pointer = resume.pointer
    cells = [cell.copy()]
    stalled = resume.stalled
    states = [RollOutState(getattr(choose_action, 'pointer', None), stalled)]
    detours = 0
    while len(cells) - 1 < horizon and model.unvisited:
        if stalled >= stall_steps:
            route = detour_route(model, cell, choose_action)
            if not len(route):
                break
            detours += 1
            for k, step in enumerate(route[:horizon - (len(cells) - 1)]):
                model.mark(step)
                cells.append(step.copy())
                # Mid-route a resumed roll-out carries the detour on; its end hands back.
                done = k == len(route) - 1
                states.append(RollOutState(getattr(choose_action, 'pointer', None),
                                           0 if done else stall_steps))
            cell = cells[-1]
            stalled = states[-1].stalled
            continue
        action = int(choose_action(model.visited, cell))
        if not 0 <= action < len(ACTION_DELTAS):
            raise ValueError(f'policy action {action} is not one of 0..{len(ACTION_DELTAS) - 1}')
        if action == STAY or not model.can_move(cell, action):
            stalled += 1
            continue
        target = cell + ACTION_DELTAS[action]
        stalled = 0 if model.mark(target) else stalled + 1
        cell = target
        cells.append(cell.copy())
        states.append(RollOutState(getattr(choose_action, 'pointer', None), stalled))
    return Plan(cells=np.array(cells, dtype=np.int64).reshape(-1, 2), bfs_detours=detours,
                states=tuple(states))
