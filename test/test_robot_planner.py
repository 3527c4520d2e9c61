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

"""Tests of robot_planner: progress along a plan, re-plan reasons, locate and the re-planning."""

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import GridMap, STAY
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.planners.order_sweep import OrderActions
from hilbert_coverage_ros.planners.robot_planner import (
    locate, PlanInForce, plans_agree, progress_on_plan, replan_reason, RobotPlanner)
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

EAST = 2


def always(action: int):
    """Return an action source that always picks `action`."""
    return lambda visited, cell: action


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
    planner = RobotPlanner(free, always(EAST), horizon=3, stall_steps=2, replan_period_s=1.0)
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
    planner = RobotPlanner(free, always(STAY), horizon=5, stall_steps=1, replan_period_s=1.0)
    planner.observe_cell(np.array([1, 0]))
    update = planner.update(0.0)
    assert update is not None and update.bfs_detours == 2 and planner.bfs_detours == 2
    planner.observe_coverage(np.ones((1, 3), dtype=bool))
    assert planner.complete and planner.update(5.0) is None
    with pytest.raises(ValueError, match='replan_period_s'):
        RobotPlanner(free, always(STAY), horizon=5, stall_steps=1, replan_period_s=0.0)


def test_planner_resends_a_plan_the_robot_made_no_progress_on():
    free = np.ones((1, 6), dtype=bool)
    planner = RobotPlanner(free, always(EAST), horizon=3, stall_steps=2, replan_period_s=1.0)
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


def test_a_robot_walking_steps_slower_than_the_period_is_not_sent_its_plan_again():
    """Rest-to-rest steps: a 2 m cell takes longer than a period, with rests (settled) between."""
    free = np.ones((1, 6), dtype=bool)
    planner = RobotPlanner(free, always(EAST), horizon=3, stall_steps=2, replan_period_s=1.0)
    planner.observe_cell(np.array([0, 0]))
    assert planner.update(0.0).reason == 'no_plan'
    for now in (1.0, 2.0, 3.0):  # a step (moving), then a rest, in the same cell each period
        planner.observe_cell(np.array([0, 0]), settled=False)
        planner.observe_cell(np.array([0, 0]), settled=True)
        assert planner.update(now) is None
    assert planner.plans_published == 1
    planner.observe_cell(np.array([0, 0]), settled=True, moving=True)  # turning in place
    assert planner.update(4.0) is None
    planner.observe_cell(np.array([0, 0]), settled=True)  # then it stands still a whole period
    again = planner.update(5.0)
    assert again is not None and again.reason == 'no_progress'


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
    # The order source's pointer runs ahead during a roll-out; the next roll-out, from where the
    # robot really is, must resume it there: back to the next cell of the order, not further.
    free = np.ones((4, 4), dtype=bool)
    order = HilbertIndexer(free).cells
    planner = RobotPlanner(free, OrderActions(free, order), horizon=6, stall_steps=4,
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
    # The source aims at the order's next unvisited cell after the real progress: rank 5.
    assert planner.plan.states[1].pointer == 5
    assert order[5].tolist() in off.cells.tolist()


def test_a_pacing_policy_meets_the_detour_however_often_the_planner_replans():
    # A policy pacing between two visited cells; the robot executes one move per re-plan.
    free = np.ones((1, 6), dtype=bool)

    def pace(visited, cell):
        return EAST if cell[0] == 0 else 3  # W

    planner = RobotPlanner(free, pace, horizon=6, stall_steps=3, replan_period_s=1.0)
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


def test_a_period_re_plan_in_the_first_cell_resends_the_same_plan():
    """Stopped in its start cell (a rest between 0.25 m steps): the order starts over there."""
    free = np.ones((5, 5), dtype=bool)
    indexer = HilbertIndexer(free)
    planner = RobotPlanner(free, OrderActions(free, indexer.cells), horizon=24, stall_steps=3,
                           replan_period_s=5.0)
    planner.observe_cell(indexer.cells[0])
    first = planner.update(0.0)
    planner.observe_cell(indexer.cells[0])
    again = planner.update(5.5)
    assert again.reason == 'no_progress' and again.bfs_detours == 0
    assert again.cells.tolist() == first.cells.tolist() == indexer.cells[:25].tolist()
