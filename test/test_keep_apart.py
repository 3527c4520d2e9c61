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

"""keep_apart: blocked cells, the deadlock rule, the bridge's conflict test, closest approach."""

from hilbert_coverage_ros.planners.nearest_frontier import FrontierActions
from hilbert_coverage_ros.planners.robot_planner import RobotPlanner
from hilbert_coverage_ros.robots import keep_apart
from hilbert_coverage_ros.robots.keep_apart import Neighbour, plan_constraints
import numpy as np


def cells(*xy):
    return np.array(xy, dtype=np.int64).reshape(-1, 2)


def test_swarm_member_reads_the_index_off_the_namespace():
    assert keep_apart.swarm_member('/robot_3') == ('/robot_', 3)
    assert keep_apart.swarm_member('/site/spot12/') == ('/site/spot', 12)
    assert keep_apart.swarm_member('/') is None and keep_apart.swarm_member('/robot') is None


def test_a_robot_reserves_its_cell_and_its_next_moves_only():
    plan = cells((0, 0), (1, 0), (2, 0), (3, 0), (4, 0))
    assert keep_apart.reserved_cells(plan, (1, 0), 2).tolist() == [[1, 0], [2, 0], [3, 0]]
    assert keep_apart.reserved_cells(plan, (4, 0), 2).tolist() == [[4, 0]]  # plan done
    assert keep_apart.reserved_cells(plan, (7, 7), 2).tolist() == [[7, 7]]  # off its plan


def test_a_robot_about_to_walk_out_and_back_is_not_taken_for_idle():
    # Into a dead end and back (office corridor, 2026-12-22): reserving only after the last
    # visit of its cell made it look idle, so a robot facing it planned into the same cell and
    # both bridges held for good.
    plan = cells((8, 4), (9, 4), (8, 4))
    reserved = keep_apart.reserved_cells(plan, (8, 4), 3)
    assert reserved.tolist() == [[8, 4], [9, 4]] and not Neighbour(1, plan[0], reserved).idle
    c = plan_constraints((6, 12), 3, (10, 4), [Neighbour(1, plan[0], reserved)], waited_s=0.0,
                         deadlock_timeout_s=10.0, idle=False)
    assert c.blocked[4, 9] and c.blocked[4, 8]
    loop = cells((0, 0), (1, 0), (1, 1), (0, 1), (0, 0), (0, 2))
    assert keep_apart.reserved_cells(loop, (0, 0), 2).tolist() == [
        [0, 0], [1, 0], [1, 1], [0, 2]]


def test_other_robots_cells_and_reservations_are_blocked_never_the_own_cell():
    other = Neighbour(1, np.array([3, 0]), cells((3, 0), (2, 0), (1, 0)))
    c = plan_constraints((3, 5), 0, (0, 0), [other], waited_s=0.0, deadlock_timeout_s=10.0,
                         idle=False)
    assert sorted(map(tuple, np.argwhere(c.blocked)[:, ::-1].tolist())) == [
        (1, 0), (2, 0), (3, 0)]
    assert not c.must_yield and c.others.tolist() == [[3, 0]]
    mine = plan_constraints((3, 5), 1, (3, 0), [Neighbour(0, np.array([3, 0]), cells((3, 0)))],
                            waited_s=0.0, deadlock_timeout_s=10.0, idle=False)
    assert not mine.blocked[0, 3]


def test_the_deadlock_rule_lets_the_lower_index_through_and_the_other_yields():
    # Robot 0 at (1, 0) wants (2, 0), robot 1 at (2, 0) wants (1, 0): each blocks the other.
    r0 = Neighbour(0, np.array([1, 0]), cells((1, 0), (2, 0), (3, 0)))
    r1 = Neighbour(1, np.array([2, 0]), cells((2, 0), (1, 0), (0, 0)))
    for waited in (0.0, 10.0):
        c1 = plan_constraints((2, 4), 1, (2, 0), [r0], waited_s=waited, deadlock_timeout_s=10.0,
                              idle=False)
        assert c1.blocked[0, 1] and c1.must_yield  # robot 1 gives way, patient or not
    c0 = plan_constraints((2, 4), 0, (1, 0), [r1], waited_s=0.0, deadlock_timeout_s=10.0,
                          idle=False)
    assert c0.blocked[0, 2] and not c0.must_yield  # robot 0 waits for a while ...
    c0 = plan_constraints((2, 4), 0, (1, 0), [r1], waited_s=10.0, deadlock_timeout_s=10.0,
                          idle=False)
    assert not c0.blocked.any() and not c0.must_yield  # ... then plans through robot 1


def test_an_idle_robot_yields_to_anyone():
    r0_idle = Neighbour(0, np.array([2, 0]), cells((2, 0)))
    r1 = Neighbour(1, np.array([1, 0]), cells((1, 0), (2, 0), (3, 0)))
    c0 = plan_constraints((2, 4), 0, (2, 0), [r1], waited_s=0.0, deadlock_timeout_s=10.0,
                          idle=True)
    assert c0.must_yield
    c1 = plan_constraints((2, 4), 1, (1, 0), [r0_idle], waited_s=10.0, deadlock_timeout_s=10.0,
                          idle=False)
    assert not c1.blocked[0, 2]  # an impatient robot plans through an idle one


def test_clearance_widens_blocking_on_cells_smaller_than_a_spot():
    assert keep_apart.clearance_offsets(1.5, 2.0).tolist() == [[0, 0]]
    assert len(keep_apart.clearance_offsets(1.5, 1.0)) == 9
    other = Neighbour(1, np.array([2, 2]), cells((2, 2)))
    c = plan_constraints((5, 5), 0, (0, 0), [other], waited_s=0.0, deadlock_timeout_s=1.0,
                         idle=False, offsets=keep_apart.clearance_offsets(1.5, 1.0))
    assert c.blocked.sum() == 9 and c.blocked[1:4, 1:4].all()


def test_yield_route_leaves_for_the_nearest_unblocked_cell():
    free = np.ones((2, 4), dtype=bool)
    free[1, :] = [False, False, True, False]  # a pocket above (2, 0)
    blocked = np.zeros_like(free)
    blocked[0, [0, 1, 3]] = True
    assert keep_apart.yield_route(free, blocked, (2, 0)).tolist() == [[2, 1]]
    blocked[1, 2] = True
    assert keep_apart.yield_route(free, blocked, (2, 0)).shape == (0, 2)


def test_a_robot_boxed_in_by_moves_ahead_walks_on_ahead_to_get_out_of_the_way():
    # A corridor: robot 0 at (0, 0) plans east through robot 1 at (1, 0), reserving (1, 0) to
    # (3, 0). Robot 1 has no free cell beside it; it walks on ahead, never through robot 0.
    free = np.ones((1, 6), dtype=bool)
    r0 = Neighbour(0, np.array([0, 0]), cells((0, 0), (1, 0), (2, 0), (3, 0)))
    c1 = plan_constraints(free.shape, 1, (1, 0), [r0], waited_s=0.0, deadlock_timeout_s=10.0,
                          idle=True)
    assert c1.must_yield and c1.passable.tolist() == [[False, False, True, True, False, False]]
    assert keep_apart.yield_route(free, c1.blocked, (1, 0)).shape == (0, 2)
    assert keep_apart.yield_route(free, c1.blocked, (1, 0), passable=c1.passable).tolist() == [
        [2, 0], [3, 0], [4, 0]]
    walled = free.copy()
    walled[0, 4:] = False  # nothing beyond the moves ahead: no route
    assert keep_apart.yield_route(walled, c1.blocked, (1, 0), passable=c1.passable).shape == (
        0, 2)


def test_a_boxed_in_robot_never_walks_back_towards_the_robot_it_yields_to():
    # A corridor (row 1) with a pocket at (1, 0), behind robot 0's next move: the nearest free
    # cell, but on the way back to robot 0. Only the moves beyond the yielding robot are open.
    free = np.zeros((2, 7), dtype=bool)
    free[1, :] = True
    free[0, 1] = True
    r0 = Neighbour(0, np.array([0, 1]), cells((0, 1), (1, 1), (2, 1), (3, 1)))
    c = plan_constraints(free.shape, 1, (2, 1), [r0], waited_s=0.0, deadlock_timeout_s=10.0,
                         idle=True)
    assert np.argwhere(c.passable)[:, ::-1].tolist() == [[3, 1]]
    assert keep_apart.yield_route(free, c.blocked, (2, 1), passable=c.passable).tolist() == [
        [3, 1], [4, 1]]


def corridor_step(planners, robots, now):
    """Plan and move two robots one cell per step; a move into the other's cell waits."""
    for i, planner in enumerate(planners):
        j = 1 - i
        other_plan = planners[j].plan.cells if len(planners[j].plan.cells) else robots[j][None]
        reserved = keep_apart.reserved_cells(other_plan, robots[j], 3)
        c = plan_constraints(planner.model.free_mask.shape, i, robots[i],
                             [Neighbour(j, robots[j], reserved)],
                             waited_s=planner.waited_s(now), deadlock_timeout_s=5.0,
                             idle=planner.idle)
        update = planner.update(now, c)
        if update is not None:
            assert not c.blocked[update.cells[1:, 1], update.cells[1:, 0]].any()
    for i, planner in enumerate(planners):
        plan = planner.plan
        if plan.progress < len(plan.cells) - 1:
            target = plan.cells[plan.progress + 1]
            if not np.array_equal(target, robots[1 - i]):
                robots[i] = target.copy()
        planner.observe_cell(robots[i], settled=True)
    assert not np.array_equal(robots[0], robots[1])


def test_two_robots_wanting_each_others_cells_in_a_corridor_pass_by_the_pocket():
    # A corridor of 7 cells with a pocket at (3, 1); robot 0 must reach the east end, robot 1
    # the west end. Without the deadlock rule both wait for ever.
    free = np.zeros((2, 7), dtype=bool)
    free[0, :] = True
    free[1, 3] = True
    planners = [RobotPlanner(free, FrontierActions(free), horizon=8, stall_steps=1,
                             replan_period_s=1.0) for _ in range(2)]
    for planner, end in zip(planners, (6, 0), strict=True):
        visited = free.copy()
        visited[0, end] = False  # robot 0 has the east end left to cover, robot 1 the west
        planner.observe_coverage(visited)
    # Side by side at the pocket, each wants the other's cell.
    robots = [np.array([2, 0]), np.array([3, 0])]
    for planner, cell in zip(planners, robots, strict=True):
        planner.observe_cell(cell)
    for step in range(60):
        corridor_step(planners, robots, float(step))
        if all(p.complete for p in planners):
            break
    assert all(p.complete for p in planners), robots


def test_a_robot_planned_through_in_a_corridor_yields_ahead_of_the_other():
    # Office seed 10 (wall-blind order, 2026-12-22): impatient robot 0 planned through idle
    # robot 1, whose only ways out were robot 0's cell and robot 0's moves ahead. Robot 1 found
    # no yield route and stayed; robot 0's bridge held it for good (0.913 coverage at 1500 s).
    free = np.ones((1, 7), dtype=bool)
    planner = RobotPlanner(free, FrontierActions(free), horizon=8, stall_steps=1,
                           replan_period_s=1.0)
    visited = free.copy()
    visited[0, 3] = False  # left to cover, but on robot 0's moves ahead
    planner.observe_coverage(visited)
    planner.observe_cell(np.array([1, 0]))
    r0 = Neighbour(0, np.array([0, 0]), cells((0, 0), (1, 0), (2, 0), (3, 0)))
    c = plan_constraints(free.shape, 1, (1, 0), [r0], waited_s=0.0, deadlock_timeout_s=10.0,
                         idle=planner.idle)
    update = planner.update(0.0, c)  # its first plan: a yield route, never into robot 0's cell
    assert update is not None and update.cells.tolist() == [[1, 0], [2, 0], [3, 0], [4, 0]]
    # It runs through robot 0's moves ahead on purpose: they do not make it resend the route,
    # neither at once nor as the robot walks it.
    assert planner.update(0.02, c) is None
    planner.observe_cell(np.array([2, 0]))
    c = plan_constraints(free.shape, 1, (2, 0), [r0], waited_s=0.0, deadlock_timeout_s=10.0,
                         idle=planner.idle)
    assert planner.update(0.3, c) is None and planner.plans_published == 1


def test_the_bridge_conflict_is_closing_in_not_being_near():
    here = np.array([0.0, 0.0])
    ahead = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    assert keep_apart.separation_conflict(here, ahead, [[2.2, 0.0]], 1.5) == (0, 2.2)
    assert keep_apart.separation_conflict(here, ahead, [[0.0, 3.0], [2.6, 0.0]], 1.5) is None
    away = np.array([[0.0, 0.0], [-0.5, 0.0]])  # already too close, moving away: no hold
    assert keep_apart.separation_conflict(here, away, [[1.0, 0.0]], 1.5) is None
    assert keep_apart.separation_conflict(here, ahead, [[2.2, 0.0]], 0.0) is None  # off


def test_setpoints_ahead_and_the_resume_point():
    poses = np.column_stack([np.arange(6.0), np.arange(6.0), np.zeros(6), np.zeros(6)])
    assert keep_apart.setpoints_ahead(poses, 1.5, 2.0)[:, 0].tolist() == [1.5, 2.0, 3.0]
    assert keep_apart.setpoints_ahead(poses, 9.0, 2.0).tolist() == [[5.0, 0.0]]
    assert keep_apart.resume_index(poses, [2.2, 0.0], 1.5) == 2


def test_closest_approach_compares_robots_at_the_same_time():
    t = np.linspace(0.0, 10.0, 11)
    a = (t, np.column_stack([t, np.zeros_like(t)]))  # east along y = 0
    b = (t + 0.5, np.column_stack([10.0 - t, np.ones_like(t)]))  # west along y = 1, offset
    distance, when, pair = keep_apart.min_pairwise_distance([a, b])
    # Pairing samples by index would say 1.0 m (a at 5 s with b at 5.5 s); at equal times the
    # closest samples are 0.5 m apart in x.
    assert pair == (0, 1) and np.isclose(distance, np.hypot(0.5, 1.0))
    assert when in (5.0, 5.5)
    assert keep_apart.min_pairwise_distance([a])[0] == np.inf
