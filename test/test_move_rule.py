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
The one move rule (GridMap.open_east / open_north) in every consumer of a map.

The env, the baselines (team and one-robot forms), the curve guide, a shipped policy's
roll-out, the robot planner, keep_apart's yield routes and keep_out's pockets, on hand-made maps
whose walls part free cells. Moves are checked against the raw border arrays here (an
independent check, not the library's `Borders.moves`).
"""

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, GridMap
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env.config import EnvConfig
from hilbert_coverage_ros.env.core import CoverageCore
from hilbert_coverage_ros.env.layout import MapLayout
from hilbert_coverage_ros.planners.actions import make_action_source
from hilbert_coverage_ros.planners.base import Unjam
from hilbert_coverage_ros.planners.curve_guide import curve_guided_action
from hilbert_coverage_ros.planners.registry import BASELINES, make_baseline
from hilbert_coverage_ros.planners.robot_planner import RobotPlanner
from hilbert_coverage_ros.planners.rollout import CoverageModel, roll_out
from hilbert_coverage_ros.robots import keep_apart, keep_out, safety
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

N, S, E, W, STAY = 0, 1, 2, 3, 4


def walled(free: np.ndarray, east_walls=(), north_walls=(), resolution=2.0) -> GridMap:
    """Make a map whose borders are open but for the east / north walls of the (x, y) cells."""
    free = np.asarray(free, dtype=bool)
    height, width = free.shape
    open_east = np.ones((height, width - 1), dtype=bool)
    open_north = np.ones((height - 1, width), dtype=bool)
    for x, y in east_walls:
        open_east[y, x] = False
    for x, y in north_walls:
        open_north[y, x] = False
    return GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=resolution,
                   open_east=open_east, open_north=open_north)


def door_map() -> GridMap:
    """
    Make two rooms, 3 x 4 and 3 x 4, parted by a wall between x = 2 and x = 3 with a door at y = 3.

    The right room has a second wall, between y = 1 and y = 2 for x = 3, 4 (door at x = 5).
    """
    return walled(np.ones((4, 6), dtype=bool), east_walls=[(2, y) for y in range(3)],
                  north_walls=[(3, 1), (4, 1)])


def two_row_map() -> GridMap:
    """Make a 2-row corridor whose middle east border is closed in row 0 only."""
    return walled(np.ones((2, 4), dtype=bool), east_walls=[(1, 0)])


def walks_into_a_wall(grid_map: GridMap, cell, action) -> bool:
    """Whether `action` from `cell` heads for a free cell on the map across a closed border."""
    target = np.asarray(cell) + ACTION_DELTAS[int(action)]
    height, width = grid_map.free_mask.shape
    return bool(0 <= target[0] < width and 0 <= target[1] < height
                and grid_map.free_mask[target[1], target[0]]
                and not crossing_ok(grid_map, cell, target))


def crossing_ok(grid_map: GridMap, a, b) -> bool:
    """Whether one step a -> b (x, y) stays or crosses an open border between free cells."""
    (ax, ay), (bx, by) = (int(v) for v in a), (int(v) for v in b)
    free = grid_map.free_mask
    if (ax, ay) == (bx, by):
        return True
    if abs(ax - bx) + abs(ay - by) != 1 or not (free[ay, ax] and free[by, bx]):
        return False
    if ay == by:
        return bool(grid_map.open_east is None or grid_map.open_east[ay, min(ax, bx)])
    return bool(grid_map.open_north is None or grid_map.open_north[min(ay, by), ax])


def assert_path_respects(grid_map: GridMap, cells) -> None:
    cells = np.asarray(cells).reshape(-1, 2)
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        assert crossing_ok(grid_map, a, b), f'{a.tolist()} -> {b.tolist()} crosses a wall'


def covered_all(grid_map: GridMap, cells) -> bool:
    seen = np.zeros_like(grid_map.free_mask)
    cells = np.asarray(cells).reshape(-1, 2)
    seen[cells[:, 1], cells[:, 0]] = True
    return bool(np.array_equal(seen, grid_map.free_mask))


# ------------------------------------------------------------------------ the env

def one_agent_core(grid_map: GridMap, start, **changes) -> CoverageCore:
    height, width = grid_map.free_mask.shape
    core = CoverageCore(EnvConfig(width=width, height=height, num_agents=1, **changes),
                        maps=[grid_map])
    core.reset(starts=np.array([[start]]))
    return core


def test_a_move_across_a_closed_border_is_blocked_as_a_move_into_an_obstacle():
    cfg = EnvConfig()
    core = one_agent_core(two_row_map(), (1, 0))
    _, reward, *_ = core.step(np.array([[E]]))
    assert core.positions()[0, 0].tolist() == [1, 0]  # the wall holds
    assert reward[0, 0] == pytest.approx(-cfg.step_cost - cfg.blocked_penalty)
    # The same move in the open row goes through, and earns the new cell.
    core = one_agent_core(two_row_map(), (1, 1))
    _, reward, *_ = core.step(np.array([[E]]))
    assert core.positions()[0, 0].tolist() == [2, 1]
    assert reward[0, 0] == pytest.approx(-cfg.step_cost + cfg.new_cell_reward)
    # Into an obstacle: the same position and reward as into the wall.
    free = np.ones((2, 4), dtype=bool)
    free[0, 2] = False
    core = one_agent_core(GridMap(free_mask=free, reward_mask=np.zeros_like(free)), (1, 0))
    _, obstacle_reward, *_ = core.step(np.array([[E]]))
    assert obstacle_reward[0, 0] == pytest.approx(-cfg.step_cost - cfg.blocked_penalty)


@st.composite
def walled_maps(draw):
    width, height = draw(st.integers(2, 6)), draw(st.integers(2, 5))
    cells = st.lists(st.booleans(), min_size=width * height, max_size=width * height)
    free = np.array(draw(cells), dtype=bool).reshape(height, width) | (
        np.arange(width * height).reshape(height, width) < 3)  # at least 3 free cells
    east = np.array(draw(st.lists(st.booleans(), min_size=height * (width - 1),
                                  max_size=height * (width - 1))), dtype=bool)
    north = np.array(draw(st.lists(st.booleans(), min_size=(height - 1) * width,
                                   max_size=(height - 1) * width)), dtype=bool)
    return GridMap(free_mask=free, reward_mask=np.zeros_like(free),
                   open_east=east.reshape(height, width - 1),
                   open_north=north.reshape(height - 1, width))


@settings(max_examples=40, deadline=None)
@given(grid_map=walled_maps(), agents=st.integers(1, 3), seed=st.integers(0, 2 ** 16))
def test_env_agents_never_cross_a_closed_border(grid_map, agents, seed):
    height, width = grid_map.free_mask.shape
    cfg = EnvConfig(width=width, height=height, num_agents=agents, start='random',
                    curve_action_obs=True, horizon=60)
    core = CoverageCore(cfg, num_envs=2, seed=seed, maps=[grid_map])
    rng = np.random.default_rng(seed)
    for _ in range(40):
        before, done = core.positions(), core.done.copy()
        guided = core.curve_guided_actions()
        act = rng.integers(0, 5, size=(2, agents))
        _, reward, *_ = core.step(act)
        after = core.positions()
        for b in range(2):
            for i in range(agents):
                a, c = before[b, i], after[b, i]
                assert crossing_ok(grid_map, a, c)
                # The curve guide never proposes a move across a wall either.
                assert crossing_ok(grid_map, a, a + ACTION_DELTAS[guided[b, i]])
                if not done[b] and walks_into_a_wall(grid_map, a, act[b, i]):
                    assert a.tolist() == c.tolist()  # a wall blocks whatever the others do
                    assert reward[b, i] == pytest.approx(-cfg.step_cost - cfg.blocked_penalty)


def test_a_map_with_every_border_open_steps_exactly_as_one_without_borders():
    base = grid.generate_map(9, 7, 0.2, 3, seed=4)
    height, width = base.free_mask.shape
    explicit = GridMap(free_mask=base.free_mask, reward_mask=base.reward_mask,
                       open_east=np.ones((height, width - 1), dtype=bool),
                       open_north=np.ones((height - 1, width), dtype=bool))
    cfg = EnvConfig(width=width, height=height, num_agents=3, start='random',
                    curve_action_obs=True, hilbert_shaping=True, auto_reset=True)
    cores = [CoverageCore(cfg, num_envs=2, seed=7, maps=[m]) for m in (base, explicit)]
    actions = np.random.default_rng(0).integers(0, 5, size=(200, 2, 3))
    for step in actions:
        (obs_a, rew_a, *_), (obs_b, rew_b, *_) = (core.step(step) for core in cores)
        assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)


def test_layout_bfs_and_components_go_through_the_door_only():
    grid_map = door_map()
    layout = MapLayout(grid_map, pad=2)
    start, goal = layout.cell_lin([[2, 0]])[0], layout.cell_lin([[3, 0]])[0]
    table = layout.step_table(int(goal))
    cell, path = int(start), []
    while cell != goal and len(path) < 40:
        action = int(table[cell])
        assert action != STAY
        nxt = cell + int(ACTION_DELTAS[action, 1] * layout.row + ACTION_DELTAS[action, 0])
        path.append((cell, nxt))
        cell = nxt
    xy = [(c % layout.row - 2, c // layout.row - 2) for c in [path[0][0]] + [p[1] for p in path]]
    assert_path_respects(grid_map, xy)
    # Up to the door at y = 3, through it, round the second wall by x = 5 and back down.
    assert len(path) == 11
    assert grid.bfs_distances(grid_map.free_mask, (2, 0), grid_map.borders)[0, 3] == 11
    assert len(grid.bfs_path(grid_map.free_mask, (2, 0), (3, 0))) == 2  # no walls: next door
    # A closed door parts the map into two components.
    shut = walled(grid_map.free_mask, east_walls=[(2, y) for y in range(4)])
    labels = MapLayout(shut, pad=2).component
    left, right = layout.cell_lin([[0, 0], [5, 3]])
    assert labels[left] != labels[right] > 0


def test_the_curve_guide_detours_through_the_door_and_covers_both_rooms():
    grid_map = door_map()
    core = one_agent_core(grid_map, (0, 0), horizon=200)
    cells = [core.positions()[0, 0].copy()]
    for _ in range(200):
        _, _, terminated, _, _ = core.step(core.curve_guided_actions())
        cells.append(core.positions()[0, 0].copy())
        if terminated.all():
            break
    assert terminated.all()
    assert_path_respects(grid_map, cells)


def test_the_curve_guide_stays_in_its_room_when_the_door_is_shut():
    shut = walled(np.ones((4, 6), dtype=bool), east_walls=[(2, y) for y in range(4)])
    core = one_agent_core(shut, (0, 0), horizon=60)
    for _ in range(30):
        core.step(core.curve_guided_actions())
    visited = core.visited_masks()[0]
    assert visited[:, :3].all() and not visited[:, 3:].any()
    assert (core.curve_guided_actions() == STAY).all()  # nothing reachable is left


@pytest.mark.parametrize('name', sorted(BASELINES))
@pytest.mark.parametrize('agents', [1, 3])
def test_every_baseline_covers_a_walled_map_without_crossing_a_wall(name, agents):
    grid_map = door_map()
    cfg = EnvConfig(width=6, height=4, num_agents=agents, horizon=3000)
    core = CoverageCore(cfg, num_envs=2, seed=1, maps=[grid_map])
    baseline = make_baseline(name, seed=3)
    core.reset()
    baseline.reset(core)
    steps = 0
    while not core.done.all() and steps < 3000:
        before = core.positions()
        act = baseline.act(core)
        core.step(act)
        after = core.positions()
        for b in range(2):
            for i in range(agents):
                assert crossing_ok(grid_map, before[b, i], after[b, i])
                # Planned moves (targets, BFS tables, side-steps) never even try a wall.
                assert name == 'random' or not walks_into_a_wall(grid_map, before[b, i],
                                                                 act[b, i])
        steps += 1
    assert (core.covered == core.free_count).all(), name


def test_a_jammed_agent_never_side_steps_into_a_wall():
    # Agent 0 at (1, 0): west is free, north is agent 1, east lies behind the wall.
    grid_map = two_row_map()
    core = CoverageCore(EnvConfig(width=4, height=2, num_agents=2), maps=[grid_map])
    core.reset(starts=np.array([[[1, 0], [1, 1]]]))
    steps = set()
    for seed in range(40):
        unjam = Unjam(seed)
        act = np.array([N, STAY])
        unjam(core, act)
        steps.add(int(unjam(core, act)[0]))  # jammed: it wanted to move and did not
    assert steps == {N, W}  # kept its plan, or stepped west; never east into the wall


# ------------------------------------------------------------- one robot's roll-outs

@pytest.mark.parametrize('name', sorted(BASELINES))
@pytest.mark.parametrize('start', [(0, 0), (2, 0), (5, 0), (3, 3)])
def test_every_baseline_robot_form_covers_a_walled_map_without_crossing_a_wall(name, start):
    grid_map = door_map()
    source = make_action_source('baseline:' + name, grid_map,
                                HilbertIndexer(grid_map.free_mask), seed=2)
    tried = []

    def recorded(visited, cell):
        action = source(visited, cell)
        tried.append(walks_into_a_wall(grid_map, cell, action))
        return action

    model = CoverageModel.empty(grid_map.free_mask, grid_map.borders)
    plan = roll_out(model, np.array(start), recorded, horizon=400, stall_steps=3)
    assert_path_respects(grid_map, plan.cells)
    assert covered_all(grid_map, plan.cells)
    assert name == 'random' or not any(tried)  # their BFS knows the walls


def test_a_roll_out_blocks_a_policy_that_walks_into_a_wall_and_detours():
    grid_map = two_row_map()
    model = CoverageModel.empty(grid_map.free_mask, grid_map.borders)
    plan = roll_out(model, np.array([0, 0]), lambda visited, cell: E, horizon=20,
                    stall_steps=2)
    assert_path_respects(grid_map, plan.cells)
    assert plan.cells[:2].tolist() == [[0, 0], [1, 0]] and plan.bfs_detours >= 1
    assert covered_all(grid_map, plan.cells)
    assert not model.can_move(np.array([1, 0]), E) and model.can_move(np.array([1, 1]), E)
    # Cells another robot holds (keep_apart) take nothing away from the walls.
    blocked = np.zeros((2, 4), dtype=bool)
    blocked[1, 3] = True
    plan = roll_out(model, np.array([0, 0]), lambda visited, cell: E, horizon=20,
                    stall_steps=2, blocked=blocked)
    assert_path_respects(grid_map, plan.cells)
    assert plan.cells[:2].tolist() == [[0, 0], [1, 0]] and len(plan.cells) > 2


def test_a_shipped_policy_rolls_out_over_a_walled_map_without_crossing_a_wall():
    grid_map = door_map()
    source = make_action_source('hppo_dir', grid_map, HilbertIndexer(grid_map.free_mask))
    model = CoverageModel.empty(grid_map.free_mask, grid_map.borders)
    plan = roll_out(model, np.array([2, 0]), source, horizon=300, stall_steps=4)
    assert_path_respects(grid_map, plan.cells)
    assert covered_all(grid_map, plan.cells)


def test_a_policy_sees_the_curve_guided_action_round_the_wall():
    grid_map = two_row_map()
    source = make_action_source('hppo_dir', grid_map, HilbertIndexer(grid_map.free_mask))
    visited = np.zeros((2, 4), dtype=bool)
    visited[0, :2] = True
    source.pointer = int(source.indexer.rank[0, 1])
    target = source.indexer.cells[source.pointer + 1]
    assert target.tolist() == [2, 0]  # next in the order: just behind the wall
    feature = source.observation(visited, np.array([1, 0]))[-5:]
    assert feature.tolist() == np.eye(5)[N].tolist()  # round through row 1, not E


def test_curve_guided_action_on_masks_goes_round_the_wall():
    grid_map = two_row_map()
    order = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [2, 1], [1, 1], [0, 1]])
    visited = np.zeros((2, 4), dtype=bool)
    visited[0, :2] = True
    action, pointer = curve_guided_action(grid_map.free_mask, visited, order, (1, 0), 1,
                                          grid_map.borders)
    assert (action, pointer) == (N, 2)  # (2, 0) lies behind the wall: round through row 1
    action, _ = curve_guided_action(grid_map.free_mask, visited, order, (1, 0), 1)
    assert action == E  # without the borders the wall is not there


def test_the_robot_planner_plans_round_walls_and_its_yield_route_too():
    grid_map = door_map()
    planner = RobotPlanner(grid_map.free_mask, lambda visited, cell: E, horizon=60,
                           stall_steps=2, replan_period_s=5.0, borders=grid_map.borders)
    planner.observe_cell(np.array([0, 0]))
    update = planner.update(0.0)
    assert update.cells[:3].tolist() == [[0, 0], [1, 0], [2, 0]]  # then the wall holds
    assert_path_respects(grid_map, update.cells)
    assert update.bfs_detours >= 1


def test_a_robot_boxed_in_by_a_wall_and_reserved_cells_waits_instead_of_yielding_through():
    corridor = two_row_map()
    planner = RobotPlanner(corridor.free_mask, lambda visited, cell: E, horizon=20,
                           stall_steps=2, replan_period_s=5.0, borders=corridor.borders)
    planner.observe_cell(np.array([1, 0]))
    blocked = np.zeros((2, 4), dtype=bool)
    blocked[0, 0] = blocked[1, 1] = True  # west and north reserved, east behind the wall
    must_yield = keep_apart.Constraints(blocked=blocked, must_yield=True,
                                        others=np.array([[0, 0], [1, 1]]))
    assert planner.update(0.0, must_yield) is None
    assert planner.waited_s(1.0) == pytest.approx(1.0)


def test_yield_routes_respect_walls():
    corridor = two_row_map()  # the robot at (1, 0) has the wall east of it
    here = np.array([1, 0])
    blocked = np.zeros((2, 4), dtype=bool)
    blocked[0, 0] = True
    with_walls = keep_apart.yield_route(corridor.free_mask, blocked, here, corridor.borders)
    assert with_walls.tolist() == [[1, 1]]
    # Without the wall (2, 0) ties with (1, 1) and comes first in row-major order.
    assert keep_apart.yield_route(corridor.free_mask, blocked, here).tolist() == [[2, 0]]
    blocked[1, 1] = True  # boxed in: the only neighbours are reserved or behind the wall
    assert len(keep_apart.yield_route(corridor.free_mask, blocked, here, corridor.borders)) == 0
    assert keep_apart.yield_route(corridor.free_mask, blocked, here).tolist() == [[2, 0]]


# ---------------------------------------------------------------------- keep-out

def test_keep_out_pockets_are_cut_off_through_walls_and_the_borders_carried():
    # 5 x 2: a zone over cell (2, 0); the wall between (2, 1) and (3, 1) then leaves the cells
    # east of it reachable only through the zone: a pocket. Without the wall they are not one.
    free = np.ones((2, 5), dtype=bool)
    grid_map = walled(free, east_walls=[(2, 1)])
    zones = safety.parse_keep_out_zones('4.5 0.5 5.5 1.5', 0.0)  # inside cell (2, 0)
    coverable = keep_out.coverable_map(grid_map, zones)
    assert coverable.free_mask.tolist() == [[True, True, False, False, False],
                                            [True, True, True, False, False]]
    assert np.array_equal(coverable.open_east, grid_map.open_east)
    assert np.array_equal(coverable.open_north, grid_map.open_north)
    open_map = GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=2.0)
    assert keep_out.coverable_map(open_map, zones).free_mask.sum() == 9
