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

"""The planner node on SimNode: topics, frames, plans that follow the policy, rejections."""

import json
from pathlib import Path

from hilbert_coverage_ros import env, policy
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.core.coverage_tracking import encode_coverage
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.nodes import planner as node_module
from hilbert_coverage_ros.nodes.planner import PlannerNode, PlannerParams
from hilbert_coverage_ros.planners.curve_guide import curve_guided_action
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.runtime import conversions, msgs
from node_harness import NodeGraph, raising
import numpy as np
import pytest

# A 4 x 3 map of 2 m cells without obstacles.
MAP = {'map_width_cells': 4, 'map_height_cells': 3, 'map_obstacle_density': 0.0,
       'map_cell_size_m': 2.0, 'horizon_cells': 4, 'replan_period_s': 5.0}
EAST = 2


class EastThenNorthPolicy:
    """A tiny deterministic policy: east if the east cell is free and unvisited, else north."""

    observation_spec = env.EnvConfig().observation_spec()
    calls = 0

    def act(self, observations):
        view = self.observation_spec['grid_size']
        window = np.asarray(observations).reshape(len(observations), -1)[:, :4 * view * view]
        window = window.reshape(len(observations), 4, view, view)
        c = view // 2
        east_open = (window[:, 0, c, c + 1] == 0) & (window[:, 1, c, c + 1] == 0)
        type(self).calls += 1
        return np.where(east_open, EAST, 0).astype(np.int64)


class Graph(NodeGraph):
    """A planner in /robot_0 and a probe playing odometry and coverage, recording the plans."""

    def __init__(self, monkeypatch=None, **overrides):
        if monkeypatch is not None:
            monkeypatch.setattr(policy, 'load_policy',
                                lambda name, threads=None: EastThenNorthPolicy())
        super().__init__(PlannerNode, 'planner', '/robot_0', start_time_ns=10_000_000_000,
                         overrides={**MAP, **overrides}, probe_namespace='/')
        self.odom = self.publisher(msgs.Odometry, '/robot_0/odom')
        self.coverage = self.publisher(msgs.OccupancyGrid, '/coverage/map')
        self.plans = self.record(msgs.Path, '/robot_0/waypoints')

    def at(self, x, y, speed=0.0, frame_id='odom', age_s=0.0):
        stamp = self.executor.now_ns - int(age_s * 1e9)
        self.odom.publish(conversions.odometry(x, y, 0.0, speed, 0.0, 0.0, stamp, frame_id))
        self.executor.spin_for(0.02)

    def at_cell(self, x, y, **kwargs):
        self.at(2.0 * x + 1.0, 2.0 * y + 1.0, **kwargs)

    def plan_cells(self, k=-1):
        points, frame_id, _ = conversions.points_from_path(self.plans[k])
        assert frame_id == 'map'
        return grid.point_to_cell(points, 2.0).tolist()


def test_topics_types_and_parameters(monkeypatch):
    graph = Graph(monkeypatch)
    topics = graph.executor.topic_types()
    assert topics['/robot_0/odom'] == 'nav_msgs/msg/Odometry'
    assert topics['/coverage/map'] == 'nav_msgs/msg/OccupancyGrid'
    assert topics['/robot_0/waypoints'] == 'nav_msgs/msg/Path'
    assert graph.node.get_parameter('policy').value == 'hppo_dir_give_way'
    assert graph.node.get_parameter('horizon_cells').value == 4


def test_plan_follows_the_policy_from_the_robot_cell(monkeypatch):
    graph = Graph(monkeypatch)
    graph.at_cell(0, 0)
    assert len(graph.plans) == 1
    # East along row 0 to the wall, then north: what the policy picks, cell centre by cell centre.
    assert graph.plan_cells() == [[0, 0], [1, 0], [2, 0], [3, 0], [3, 1]]
    points, _, stamp = conversions.points_from_path(graph.plans[0])
    assert np.allclose(points[0], [1.0, 1.0]) and stamp == 10_000_000_000
    assert EastThenNorthPolicy.calls >= 4


def test_plans_go_round_a_wall_between_free_cells_of_the_map(monkeypatch):
    free = np.ones((3, 4), dtype=bool)
    open_east = np.ones((3, 3), dtype=bool)
    open_east[0, 1] = False  # a wall between (1, 0) and (2, 0), which the policy cannot see
    walled = grid.GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=2.0,
                          open_east=open_east)
    monkeypatch.setattr(node_module, 'map_from_params', lambda params: walled)
    graph = Graph(monkeypatch)
    graph.at_cell(0, 0)
    # East to the wall, where the roll-out holds the robot; the detour goes round through row 1.
    assert graph.plan_cells() == [[0, 0], [1, 0], [1, 1], [2, 1], [3, 1]]


def test_replans_when_the_robot_leaves_the_plan_and_not_while_on_it(monkeypatch):
    graph = Graph(monkeypatch)
    graph.at_cell(0, 0)
    graph.at_cell(1, 0, speed=0.8)
    graph.at_cell(2, 0, speed=0.8)
    assert len(graph.plans) == 1
    graph.at_cell(2, 2, speed=0.8)  # pushed off the plan
    assert len(graph.plans) == 2 and graph.plan_cells()[0] == [2, 2]


@pytest.mark.parametrize('margin, plans_on_the_border', [(None, 1), (0.0, 2)])
def test_the_robot_cell_changes_with_the_entry_margin(monkeypatch, margin, plans_on_the_border):
    """Odometry 3 cm across the border into (1, 1), off the plan: no re-plan with the margin."""
    graph = Graph(monkeypatch, **({} if margin is None else {'entry_margin_m': margin}))
    graph.at_cell(0, 0)
    graph.at_cell(1, 0, speed=0.8)
    graph.at(3.0, 2.03, speed=0.8)  # the border y = 2 m of (1, 0) and (1, 1)
    assert len(graph.plans) == plans_on_the_border
    graph.at(3.0, 2.5, speed=0.8)  # well inside (1, 1): off the plan, planned from there
    assert len(graph.plans) == 2 and graph.plan_cells()[0] == [1, 1]


def test_replans_at_the_end_of_the_plan_once_settled(monkeypatch):
    graph = Graph(monkeypatch, horizon_cells=2)
    graph.at_cell(0, 0)
    assert graph.plan_cells() == [[0, 0], [1, 0], [2, 0]]
    graph.at(4.5, 1.0, speed=0.8)  # in the last cell, still moving: wait
    assert len(graph.plans) == 1
    graph.at_cell(2, 0)  # at the centre and stopped
    assert len(graph.plans) == 2 and graph.plan_cells() == [[2, 0], [3, 0], [3, 1]]


def test_a_plan_made_off_the_cell_centre_starts_where_the_robot_stands_then_the_centre(
        monkeypatch):
    # A rest between two steps 0.6 m short of the last cell's centre: the next plan must not
    # cut diagonally from there to the next cell (legs on centre lines only).
    graph = Graph(monkeypatch, horizon_cells=2)
    graph.at_cell(0, 0)
    graph.at(4.5, 1.0, speed=0.8)
    graph.at(4.4, 1.0)  # in the last cell (2, 0), stopped short of its centre
    points, _, _ = conversions.points_from_path(graph.plans[-1])
    assert len(graph.plans) == 2
    assert points[:3].tolist() == [[4.4, 1.0], [5.0, 1.0], [7.0, 1.0]]


def test_shared_coverage_steers_the_plan_and_the_bfs_detour_is_logged(monkeypatch):
    graph = Graph(monkeypatch, stall_steps=1, horizon_cells=8)
    visited = np.ones((3, 4), dtype=bool)
    visited[2, 0] = False  # only the far corner is left
    graph.coverage.publish(conversions.occupancy_grid(
        encode_coverage(np.ones((3, 4), bool), visited), 2.0, stamp_ns=graph.executor.now_ns))
    graph.at_cell(3, 0)
    cells = graph.plan_cells()
    assert cells[0] == [3, 0] and cells[-1] == [0, 2]
    assert len(cells) - 1 == 5  # a shortest route: the policy found nothing new, BFS took over
    assert graph.logged('INFO', 'completion guarantee')
    assert graph.under_test.planner.bfs_detours == 1


def test_no_plan_once_everything_is_covered(monkeypatch):
    graph = Graph(monkeypatch)
    graph.coverage.publish(conversions.occupancy_grid(
        encode_coverage(np.ones((3, 4), bool), np.ones((3, 4), bool)), 2.0,
        stamp_ns=graph.executor.now_ns))
    graph.at_cell(1, 1)
    assert graph.plans == []
    assert graph.logged('INFO', 'no more plans')


def test_plans_go_around_a_keep_out_zone_and_cover_the_rest(monkeypatch):
    zone = '4.2 0.0 5.5 3.0'  # inside cells (2, 0) and (2, 1) of the 4 x 3 map of 2 m cells
    graph = Graph(monkeypatch, keep_out_zones=zone, keep_out_margin_m=0.3)
    zones = safety.parse_keep_out_zones(zone, 0.3)
    cell = (0, 0)
    for _ in range(20):  # follow each plan to its end, settled there
        graph.at_cell(*cell)
        if graph.under_test.planner.complete:
            break
        cells = graph.plan_cells()
        for x, y in cells[1:]:
            graph.at_cell(x, y, speed=0.8)
        cell = tuple(cells[-1])
    assert graph.under_test.planner.complete
    assert graph.logged('INFO', '10 free')
    for plan in graph.plans:
        points, _, _ = conversions.points_from_path(plan)
        cells = grid.point_to_cell(points, 2.0).tolist()
        assert [2, 0] not in cells and [2, 1] not in cells
        # The bridge's own check: no waypoint and no segment between two enters the zone.
        assert safety.keep_out_violation(points, zones) is None
    # The policy sees the zone as an obstacle: east of (1, 0) is closed, so it turns north.
    assert graph.plan_cells(0)[:3] == [[0, 0], [1, 0], [1, 1]]


def test_bad_messages_are_rejected_and_never_reach_the_robot(monkeypatch):
    graph = Graph(monkeypatch)
    graph.at_cell(0, 0, frame_id='base_link')
    graph.at_cell(0, 0, age_s=2.0)
    nan = conversions.odometry(1.0, 1.0, 0.0, 0.0, 0.0, 0.0, graph.executor.now_ns)
    nan.pose.pose.position.x = float('nan')
    graph.odom.publish(nan)
    graph.coverage.publish(conversions.occupancy_grid(np.zeros((5, 5), np.int8), 2.0,
                                                      stamp_ns=graph.executor.now_ns))
    graph.coverage.publish(conversions.occupancy_grid(
        np.zeros((3, 4), np.int8), 2.0, frame_id='odom', stamp_ns=graph.executor.now_ns))
    graph.executor.spin_for(0.1)
    assert graph.plans == []
    assert graph.warned("frame_id 'base_link'", 'stale', 'non-finite', "not this planner's",
                        "frame_id 'odom'")
    graph.at_cell(0, 0)
    assert len(graph.plans) == 1


def test_absurd_odometry_and_cell_sizes_are_refused_at_the_boundary(monkeypatch, tmp_path):
    graph = Graph(monkeypatch)
    for x, y in ((1e308, 1.0), (1.0, -1e308), (2e8, 1.0)):
        graph.at(x, y)  # before: OverflowError logged as an error on every message
    assert graph.log('ERROR') == [] and graph.plans == []
    assert graph.warned(*['odom: rejected: odom: position'] * 3)
    assert 'beyond +-1e+08 m' in graph.warnings()[0]
    graph.at_cell(0, 0)  # the next good message is planned as usual
    assert len(graph.plans) == 1
    with pytest.raises(ValueError, match='map_cell_size_m'):
        Graph(monkeypatch, map_cell_size_m=1e-300)
    with pytest.raises(ValueError, match='map_origin_y_m'):
        Graph(monkeypatch, map_origin_y_m=1e300)
    map_files.save_map(grid.generate_map(4, 3, 0.0, 0), tmp_path / 'm.yaml')
    (tmp_path / 'm.yaml').write_text((tmp_path / 'm.yaml').read_text().replace(
        'resolution: 1.0', 'resolution: 1.0e-300'))
    with pytest.raises(ValueError, match='resolution'):
        Graph(monkeypatch, map_yaml=str(tmp_path / 'm.yaml'))


def test_a_failing_policy_is_logged_and_the_node_keeps_running(monkeypatch):
    graph = Graph(monkeypatch)
    planner = graph.under_test.planner
    good = planner.choose_action
    planner.choose_action = raising(RuntimeError('nan'))
    graph.at_cell(0, 0)
    assert graph.plans == []
    assert graph.logged('ERROR', 'RuntimeError: nan')
    planner.choose_action = good
    graph.at_cell(0, 0)
    assert len(graph.plans) == 1


def test_a_classical_baseline_is_selectable():
    graph = Graph(policy='baseline:hilbert_sweep')
    graph.at_cell(0, 0)
    cells = np.array(graph.plan_cells())
    assert len(cells) == 5 and np.all(np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1)
    with pytest.raises(ValueError, match='unknown baseline'):
        Graph(policy='baseline:nope')


POLICIES = Path(__file__).resolve().parent.parent / 'policies'
SHIPPED = sorted(path.stem for path in POLICIES.glob('*.json'))


def test_the_default_policy_is_the_shipped_h_ppo():
    assert 'hppo_dir_give_way' in SHIPPED and PlannerParams.policy == 'hppo_dir_give_way'
    metadata = json.loads((POLICIES / 'hppo_dir_give_way.json').read_text(encoding='utf-8'))
    assert metadata['algorithm'].startswith('hppo') and metadata['act_rule'] == 'give_way'


@pytest.mark.parametrize('name', SHIPPED)
def test_the_plan_follows_each_shipped_policy(name):
    graph = Graph(map_width_cells=6, map_height_cells=6, horizon_cells=6, stall_steps=6,
                  policy=name)
    shipped = policy.load_policy(name)
    grid_map = graph.under_test.map
    indexer = HilbertIndexer(grid_map.free_mask)
    config = env.EnvConfig().with_observation_spec(shipped.observation_spec)
    graph.at_cell(0, 0)
    cells = np.array(graph.plan_cells())
    assert len(cells) >= 2 and cells[0].tolist() == [0, 0]
    # Replay the policy on the planner's model: each planned move is the policy's greedy action
    # (up to the first step the policy does not move; the BFS detour may follow).
    visited = np.zeros_like(grid_map.free_mask)
    visited[0, 0] = True
    pointer = int(indexer.rank[0, 0])
    followed = 0
    for here, there in zip(cells[:-1], cells[1:], strict=True):
        curve_action = None
        if config.curve_action_obs:
            curve_action, pointer = curve_guided_action(grid_map.free_mask, visited,
                                                        indexer.cells, here, pointer)
        obs = env.build_observation(config, grid_map.free_mask, visited, here,
                                    reward_mask=grid_map.reward_mask,
                                    hilbert_index=indexer.index(int(here[0]), int(here[1])),
                                    curve_action=curve_action)
        action = int(shipped.act(obs[None])[0])
        if action == 4 or not np.array_equal(here + grid.ACTION_DELTAS[action], there):
            break
        visited[there[1], there[0]] = True
        followed += 1
    assert followed >= 1
    assert followed == len(cells) - 1 or graph.under_test.planner.bfs_detours >= 1


def test_main_runs_the_node_under_rclpy(run_main):
    calls, code = run_main(node_module)
    assert calls == [(node_module.PlannerNode, 'planner')] and code == 2


def test_never_plans_into_a_cell_another_robot_occupies_or_reserved(monkeypatch):
    seen = []
    act = EastThenNorthPolicy.act
    monkeypatch.setattr(EastThenNorthPolicy, 'act',
                        lambda self, obs: (seen.append(np.array(obs)), act(self, obs))[1])
    graph = Graph(monkeypatch)
    poses = graph.probe.create_publisher(msgs.Path, '/swarm/poses', 10)
    robot_2_plan = graph.probe.create_publisher(msgs.Path, '/robot_2/waypoints', 10)
    now = graph.executor.now_ns
    where = ((1.0, 1.0), (5.0, 1.0), (7.0, 5.0))
    poses.publish(msgs.make('nav_msgs/msg/Path', header=conversions.header(now, 'map'), poses=[
        conversions.pose_stamped(x, y, 0.0, 'map', now) for x, y in where]))
    graph.executor.spin_for(0.02)  # robot_1 stands in cell (2, 0), robot_2 in (3, 2) ...
    # ... and will move to (3, 1), (2, 1), (1, 1)
    robot_2_plan.publish(conversions.path_from_points(
        grid.cell_to_point(np.array([[3, 2], [3, 1], [2, 1], [1, 1], [1, 2]]), 2.0),
        stamp_ns=now))
    graph.executor.spin_for(0.02)
    graph.at_cell(0, 0)
    cells = graph.plan_cells()
    assert cells[0] == [0, 0] and len(cells) > 1
    assert not {(2, 0), (3, 2), (3, 1), (2, 1), (1, 1)} & set(map(tuple, cells)), cells
    # The policy saw robot_1 in its agents channel: two cells east of the window centre.
    view = EastThenNorthPolicy.observation_spec['grid_size']
    window = seen[0].reshape(-1)[:4 * view * view].reshape(4, view, view)
    assert window[2, view // 2, view // 2 + 2] == 1.0 and window[2].sum() >= 1.0


def test_keep_apart_off_plans_as_before(monkeypatch):
    graph = Graph(monkeypatch, keep_apart=False)
    poses = graph.probe.create_publisher(msgs.Path, '/swarm/poses', 10)
    now = graph.executor.now_ns
    poses.publish(msgs.make('nav_msgs/msg/Path', header=conversions.header(now, 'map'), poses=[
        conversions.pose_stamped(x, y, 0.0, 'map', now) for x, y in ((1.0, 1.0), (5.0, 1.0))]))
    graph.executor.spin_for(0.02)
    graph.at_cell(0, 0)
    assert graph.plan_cells() == [[0, 0], [1, 0], [2, 0], [3, 0], [3, 1]]
