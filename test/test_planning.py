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

"""Tests of the planner logic: grid model, roll-outs, BFS completion guarantee, re-plans."""

import sys
import types

from hilbert_coverage_ros import env
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, GridMap, STAY
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.planners import baselines
from hilbert_coverage_ros.planners.planning import (
    baseline_actor, CoverageModel, CoveragePlanner, locate, make_actor, OrderActor, PlanInForce,
    plans_agree, progress_on_plan, replan_reason, roll_out, route_to_nearest_unvisited)
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.sparse import csgraph, lil_matrix

EAST = 2


def always(action: int):
    """Return an actor that always picks `action`."""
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


def test_curve_following_actor_is_followed_cell_by_cell():
    # A tiny deterministic actor that walks a boustrophedon order; the plan must be that order.
    free = np.ones((2, 3), dtype=bool)
    order = [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)]

    def actor(visited, cell):
        nxt = order[order.index(tuple(int(v) for v in cell)) + 1]
        delta = np.array(nxt) - cell
        return int(np.flatnonzero(np.all(ACTION_DELTAS == delta, axis=1))[0])

    plan = roll_out(CoverageModel.empty(free), np.array([0, 0]), actor, horizon=10,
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


def test_progress_tolerates_border_flicker_and_detects_leaving():
    plan = np.array([[0, 0], [1, 0], [2, 0], [2, 1]])
    assert progress_on_plan(plan, 0, np.array([1, 0])) == 1
    assert progress_on_plan(plan, 2, np.array([1, 0])) == 2  # flicker back: still on the plan
    assert progress_on_plan(plan, 3, np.array([1, 0])) is None  # two cells back: left it
    assert progress_on_plan(plan, 1, np.array([0, 1])) is None


def test_replan_reasons():
    plan = PlanInForce()
    assert replan_reason(plan, np.array([0, 0]), 0.0, 5.0) == 'no_plan'
    plan = PlanInForce(cells=np.array([[0, 0], [1, 0], [2, 0]]), stamp_s=0.0)
    assert replan_reason(plan, np.array([1, 0]), 1.0, 5.0) is None and plan.progress == 1
    assert replan_reason(plan, np.array([1, 0]), 6.0, 5.0) == 'period'
    assert replan_reason(plan, np.array([2, 0]), 2.0, 5.0) == 'plan_done'
    assert replan_reason(plan, np.array([0, 1]), 2.0, 5.0) == 'left_plan'
    assert plans_agree(np.array([[1, 0], [2, 0]]), np.array([[1, 0], [2, 0], [3, 0]]))
    assert not plans_agree(np.array([[1, 0], [2, 0]]), np.array([[1, 0], [1, 1]]))


def test_planner_publishes_on_start_keeps_an_agreeing_plan_and_replans_off_plan():
    free = np.ones((3, 6), dtype=bool)
    planner = CoveragePlanner(free, always(EAST), horizon=3, stall_steps=2, replan_period_s=1.0)
    assert planner.update(0.0) is None  # no odometry yet
    planner.observe_cell(np.array([0, 0]))
    first = planner.update(0.0)
    assert first is not None and first.reason == 'no_plan'
    assert first.cells.tolist() == [[0, 0], [1, 0], [2, 0], [3, 0]]
    planner.observe_cell(np.array([1, 0]))
    assert planner.update(0.5) is None
    assert planner.update(1.5) is None  # the periodic plan only extends the plan in force
    planner.observe_cell(np.array([1, 1]))  # pushed off the plan
    off = planner.update(1.6)
    assert off is not None and off.reason == 'left_plan' and off.cells[0].tolist() == [1, 1]
    assert planner.plans_published == 2


def test_planner_counts_detours_and_stops_when_complete():
    free = np.ones((1, 3), dtype=bool)
    planner = CoveragePlanner(free, always(STAY), horizon=5, stall_steps=1, replan_period_s=1.0)
    planner.observe_cell(np.array([1, 0]))
    update = planner.update(0.0)
    assert update is not None and update.bfs_detours == 2 and planner.bfs_detours == 2
    planner.observe_coverage(np.ones((1, 3), dtype=bool))
    assert planner.complete and planner.update(5.0) is None
    with pytest.raises(ValueError, match='replan_period_s'):
        CoveragePlanner(free, always(STAY), horizon=5, stall_steps=1, replan_period_s=0.0)


def test_planner_resends_a_plan_the_robot_made_no_progress_on():
    free = np.ones((1, 6), dtype=bool)
    planner = CoveragePlanner(free, always(EAST), horizon=3, stall_steps=2, replan_period_s=1.0)
    planner.observe_cell(np.array([0, 0]))
    assert planner.update(0.0).reason == 'no_plan'
    planner.observe_cell(np.array([1, 0]))
    assert planner.update(1.0) is None  # progressed: the periodic plan agrees, not resent
    planner.observe_cell(np.array([1, 0]), settled=True)  # stopped (a watchdog stop, say)
    again = planner.update(2.0)
    assert again is not None and again.reason == 'no_progress'
    assert again.cells.tolist() == [[1, 0], [2, 0], [3, 0], [4, 0]]
    planner.observe_cell(np.array([1, 0]), settled=False)
    assert planner.update(3.5) is None  # moving again: periodic re-plans wait until settled


def test_order_actor_sweeps_its_order_from_the_start_cell():
    free = np.ones((2, 3), dtype=bool)
    order = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]])
    plan = roll_out(CoverageModel.empty(free), np.array([2, 1]), OrderActor(free, order),
                    horizon=10, stall_steps=1)
    # From rank 3 on, then cyclically back to the start of the order.
    assert plan.cells.tolist() == [[2, 1], [1, 1], [0, 1], [0, 0], [1, 0], [2, 0]]
    assert plan.bfs_detours == 0


def test_a_policy_is_loaded_for_single_threaded_inference(monkeypatch):
    """make_actor loads a named policy with threads=1 and acts with it."""
    calls = []

    class FakePolicy:
        observation_spec = env.EnvConfig().observation_spec()

        def act(self, obs):
            return np.array([EAST])

    def load_policy(name, threads=None):
        calls.append((name, threads))
        return FakePolicy()

    # The real policy module imports torch (slow); the planner only calls load_policy.
    fake = types.ModuleType('hilbert_coverage_ros.policy')
    fake.load_policy = load_policy
    monkeypatch.setitem(sys.modules, 'hilbert_coverage_ros.policy', fake)
    free = np.ones((2, 3), dtype=bool)
    grid_map = GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=2.0)
    actor = make_actor('hppo', grid_map, HilbertIndexer(free))
    assert calls == [('hppo', 1)]
    assert actor(np.zeros_like(free), np.array([0, 0])) == EAST


@pytest.mark.parametrize('name', sorted(baselines.BASELINES))
def test_every_baseline_is_selectable_and_covers_a_small_map(name):
    free = np.ones((3, 4), dtype=bool)
    free[1, 1] = False
    grid_map = GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=2.0)
    actor = make_actor('baseline:' + name, grid_map, HilbertIndexer(free), seed=1)
    plan = roll_out(CoverageModel.empty(free), np.array([0, 0]), actor, horizon=60,
                    stall_steps=3)
    covered = np.zeros_like(free)
    covered[plan.cells[:, 1], plan.cells[:, 0]] = True
    assert np.array_equal(covered, free)
    assert np.all(np.abs(np.diff(plan.cells, axis=0)).sum(axis=1) == 1)
    if name in ('hilbert_sweep', 'boustrophedon', 'frontier'):
        assert plan.moves <= 2 * int(free.sum())


def test_unknown_baseline_is_refused():
    free = np.ones((2, 2), dtype=bool)
    grid_map = GridMap(free_mask=free, reward_mask=np.zeros_like(free))
    with pytest.raises(ValueError, match="unknown baseline.*'baseline:frontier'"):
        baseline_actor('nope', grid_map, HilbertIndexer(free))


@settings(max_examples=50, deadline=None)
@given(x=st.floats(-10, 10), y=st.floats(-10, 10))
def test_locate_agrees_with_the_grid_convention(x, y):
    grid_map = GridMap(free_mask=np.ones((3, 3), bool), reward_mask=np.zeros((3, 3), bool),
                       resolution=2.0, origin=(-1.0, 0.5))
    cell, _ = locate(np.array([x, y]), 0.0, grid_map, 0.2, 0.05)
    assert cell.tolist() == grid.point_to_cell(np.array([[x, y]]), 2.0, (-1.0, 0.5))[0].tolist()


def test_locate_finds_the_cell_and_whether_the_robot_is_settled():
    grid_map = GridMap(free_mask=np.ones((3, 3), bool), reward_mask=np.zeros((3, 3), bool),
                       resolution=2.0, origin=(-1.0, 0.0))
    cell, settled = locate(np.array([0.1, 1.1]), 0.8, grid_map, 0.2, 0.05)
    assert cell.tolist() == [0, 0] and settled
    cell, settled = locate(np.array([0.6, 1.0]), 0.8, grid_map, 0.2, 0.05)
    assert cell.tolist() == [0, 0] and not settled
    assert locate(np.array([0.6, 1.0]), 0.01, grid_map, 0.2, 0.05)[1]  # stopped off-centre


def test_a_roll_out_does_not_leak_into_the_next_one():
    # The order actor's pointer runs ahead during a roll-out; the next roll-out, from where the
    # robot really is, must resume it there: back to the next cell of the order, not further.
    free = np.ones((4, 4), dtype=bool)
    order = HilbertIndexer(free).cells
    planner = CoveragePlanner(free, OrderActor(free, order), horizon=6, stall_steps=4,
                              replan_period_s=1.0)
    planner.observe_cell(order[0])
    first = planner.update(0.0)
    assert first.cells.tolist() == order[:7].tolist()
    for cell in first.cells[1:5]:
        planner.observe_cell(cell)
    assert planner.update(1.0) is None  # the periodic roll-out agrees with the plan in force
    planner.observe_cell(order[12])  # pushed off the plan
    off = planner.update(1.1)
    assert off.reason == 'left_plan'
    # The actor aims at the order's next unvisited cell after the real progress: rank 5.
    assert planner.plan.states[1].pointer == 5
    assert order[5].tolist() in off.cells.tolist()


def test_a_pacing_policy_meets_the_detour_however_often_the_planner_replans():
    # A policy pacing between two visited cells; the robot executes one move per re-plan.
    free = np.ones((1, 6), dtype=bool)

    def pace(visited, cell):
        return EAST if cell[0] == 0 else 3  # W

    planner = CoveragePlanner(free, pace, horizon=6, stall_steps=3, replan_period_s=1.0)
    planner.observe_cell(np.array([1, 0]))
    planner.observe_cell(np.array([0, 0]))
    now, reached = 0.0, set()
    for _ in range(60):
        update = planner.update(now)
        if planner.complete:
            break
        cells = update.cells if update is not None else planner.plan.remaining
        planner.observe_cell(cells[1])  # one move, then the period elapses
        reached.add(int(cells[1][0]))
        now += 1.0
    assert planner.complete and reached == set(range(6))  # the BFS detours took it on
    assert planner.bfs_detours >= 4  # one per cell the policy would never reach
