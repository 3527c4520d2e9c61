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

"""Tests of rollout: the grid model, roll-outs and the BFS completion guarantee."""

from hilbert_coverage_ros.core.grid import ACTION_DELTAS, STAY
from hilbert_coverage_ros.planners.rollout import (
    CoverageModel, roll_out, RollOutState, route_to_nearest_unvisited)
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.sparse import csgraph, lil_matrix

EAST = 2


def always(action: int):
    """Return an action source that always picks `action`."""
    return lambda visited, cell: action


def grid_distances(free: np.ndarray, start) -> np.ndarray:
    """Shortest 4-connected path lengths from `start` over free cells (an independent oracle)."""
    h, w = free.shape
    graph = lil_matrix((h * w, h * w))
    for y in range(h):
        for x in range(w):
            for dx, dy in ((1, 0), (0, 1)):
                nx, ny = x + dx, y + dy
                if nx < w and ny < h and free[y, x] and free[ny, nx]:
                    graph[y * w + x, ny * w + nx] = 1
    dist = csgraph.shortest_path(graph.tocsr(), directed=False, indices=start[1] * w + start[0])
    return dist.reshape(h, w)


small_maps = st.integers(0, 2 ** 31 - 1).map(
    lambda seed: np.random.default_rng(seed).random((5, 6)) > 0.25)


def test_model_marks_free_cells_once_and_merges():
    free = np.ones((2, 3), dtype=bool)
    free[1, 2] = False
    model = CoverageModel.empty(free)
    assert model.mark(np.array([0, 0])) is True
    assert model.mark(np.array([0, 0])) is False
    assert model.mark(np.array([2, 1])) is False  # obstacle
    assert model.mark(np.array([7, 0])) is False  # off the map
    shared = np.ones((2, 3), dtype=bool)
    model.merge(shared)
    assert model.unvisited == 0 and not model.visited[1, 2]
    with pytest.raises(ValueError, match='visited_mask shape'):
        model.merge(np.ones((3, 3), dtype=bool))
    with pytest.raises(ValueError, match='free_mask'):
        CoverageModel.empty(np.zeros((2, 2), dtype=bool))


@settings(max_examples=40, deadline=None)
@given(free=small_maps, data=st.data())
def test_bfs_route_reaches_a_nearest_unvisited_cell(free, data):
    free_cells = np.argwhere(free)
    if len(free_cells) < 2:
        return
    visited = free & np.asarray(data.draw(st.lists(st.booleans(), min_size=30, max_size=30)),
                                dtype=bool).reshape(5, 6)
    sy, sx = free_cells[data.draw(st.integers(0, len(free_cells) - 1))]
    visited[sy, sx] = True
    route = route_to_nearest_unvisited(free, visited, np.array([sx, sy]))
    dist = grid_distances(free, (sx, sy))
    reachable_unvisited = free & ~visited & np.isfinite(dist)
    if not reachable_unvisited.any():
        assert route.shape == (0, 2)
        return
    assert len(route) == dist[reachable_unvisited].min()
    steps = np.diff(np.vstack([[sx, sy], route]), axis=0)
    assert np.all(np.abs(steps).sum(axis=1) == 1)
    assert np.all(free[route[:, 1], route[:, 0]])
    ex, ey = route[-1]
    assert not visited[ey, ex]


def test_plan_follows_the_policy():
    free = np.ones((3, 5), dtype=bool)
    plan = roll_out(CoverageModel.empty(free), np.array([0, 1]), always(EAST), horizon=3,
                    stall_steps=2)
    assert plan.cells.tolist() == [[0, 1], [1, 1], [2, 1], [3, 1]]
    assert plan.bfs_detours == 0


def test_curve_following_source_is_followed_cell_by_cell():
    # A tiny deterministic source that walks a boustrophedon order; the plan must be that order.
    free = np.ones((2, 3), dtype=bool)
    order = [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)]

    def source(visited, cell):
        nxt = order[order.index(tuple(int(v) for v in cell)) + 1]
        delta = np.array(nxt) - cell
        return int(np.flatnonzero(np.all(ACTION_DELTAS == delta, axis=1))[0])

    plan = roll_out(CoverageModel.empty(free), np.array([0, 0]), source, horizon=10,
                    stall_steps=1)
    assert [tuple(c) for c in plan.cells.tolist()] == order


def test_stalled_policy_gets_a_bfs_detour_and_it_is_counted():
    free = np.ones((1, 4), dtype=bool)
    # East until the wall, then the policy bumps the wall: no new cells, so BFS takes over.
    model = CoverageModel.empty(free)
    for x in (1, 2, 3):
        model.mark(np.array([x, 0]))
    plan = roll_out(model, np.array([3, 0]), always(EAST), horizon=10, stall_steps=2)
    assert plan.cells.tolist() == [[3, 0], [2, 0], [1, 0], [0, 0]]
    assert plan.bfs_detours == 1


@settings(max_examples=30, deadline=None)
@given(free=small_maps, start=st.integers(0, 29))
def test_completion_guarantee_covers_every_reachable_cell_even_with_a_useless_policy(free, start):
    free_cells = np.argwhere(free)
    if not len(free_cells):
        return
    sy, sx = free_cells[start % len(free_cells)]
    plan = roll_out(CoverageModel.empty(free), np.array([sx, sy]), always(STAY), horizon=200,
                    stall_steps=1)
    covered = np.zeros_like(free)
    covered[plan.cells[:, 1], plan.cells[:, 0]] = True
    reachable = np.isfinite(grid_distances(free, (sx, sy)))
    assert np.array_equal(covered, reachable & free)
    assert (plan.bfs_detours > 0) == (int((reachable & free).sum()) > 1)


class StallingOrder:
    """A source that follows an order but never moves (a policy stuck on visited cells)."""

    def __init__(self, order_cells, pointer):
        self.order_cells = np.asarray(order_cells, dtype=np.int64)
        self.pointer = pointer

    def __call__(self, visited, cell):
        return STAY


def test_a_detour_of_a_source_that_follows_an_order_goes_to_its_curve_target():
    # A corridor 1 x 7; the robot at x = 3, both ends unvisited. Its own part of the order runs
    # east (pointer at x = 4 onwards): the detour goes east to x = 6, not west to the nearer x = 0.
    free = np.ones((1, 7), dtype=bool)
    model = CoverageModel.empty(free)
    for x in (1, 2, 3, 4, 5):
        model.mark(np.array([x, 0]))
    order = [[x, 0] for x in (3, 4, 5, 6, 0, 1, 2)]
    source = StallingOrder(order, pointer=None)
    plan = roll_out(model, np.array([3, 0]), source, horizon=3, stall_steps=1,
                    resume=RollOutState(pointer=1))
    assert plan.cells.tolist() == [[3, 0], [4, 0], [5, 0], [6, 0]] and plan.bfs_detours == 1
    assert source.pointer == 3 and plan.states[-1].pointer == 3
    # Without an order (or before its pointer starts) the nearest unvisited cell, as before.
    plan = roll_out(model, np.array([3, 0]), always(STAY), horizon=3, stall_steps=1)
    assert plan.cells.tolist() == [[3, 0], [2, 0], [1, 0], [0, 0]]


def test_roll_out_respects_the_horizon_and_rejects_bad_input():
    free = np.ones((4, 4), dtype=bool)
    plan = roll_out(CoverageModel.empty(free), np.array([0, 0]), always(STAY), horizon=5,
                    stall_steps=1)
    assert plan.moves == 5
    with pytest.raises(ValueError, match='horizon'):
        roll_out(CoverageModel.empty(free), np.array([0, 0]), always(STAY), horizon=0,
                 stall_steps=1)
    with pytest.raises(ValueError, match='start_cell'):
        roll_out(CoverageModel.empty(free), np.array([9, 0]), always(STAY), horizon=3,
                 stall_steps=1)
    with pytest.raises(ValueError, match='policy action 7'):
        roll_out(CoverageModel.empty(free), np.array([0, 0]), always(7), horizon=3,
                 stall_steps=1)
