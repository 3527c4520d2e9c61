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

"""The coverage monitor on SimNode: topics, map encoding, stats, rejected odometry, failures."""

from hilbert_coverage_ros.core.coverage_tracking import (
    decode_coverage, OBSTACLE, UNVISITED, VISITED,
)
from hilbert_coverage_ros.nodes import coverage_monitor as node_module
from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorNode
from hilbert_coverage_ros.runtime import conversions, msgs
from node_harness import NodeGraph, raising
import numpy as np
import pytest

MAP = {'robots': 2, 'map_width_cells': 3, 'map_height_cells': 2, 'map_obstacle_density': 0.0,
       'map_cell_size_m': 2.0, 'map_origin_x_m': -1.0, 'map_origin_y_m': 0.0,
       'publish_period_s': 0.5}


class Graph(NodeGraph):
    """The monitor plus a probe that plays both robots' odometry and records the outputs."""

    def __init__(self, **overrides):
        super().__init__(CoverageMonitorNode, 'coverage_monitor', '/',
                         start_time_ns=10_000_000_000, overrides={**MAP, **overrides})
        self.odom = [self.publisher(msgs.Odometry, f'/robot_{i}/odom') for i in range(2)]
        self.maps = self.record(msgs.OccupancyGrid, '/coverage/map')
        self.stats = self.record(msgs.DiagnosticArray, '/coverage/stats')

    def at(self, robot, x, y, frame_id='odom', age_s=0.0):
        stamp = self.executor.now_ns - int(age_s * 1e9)
        self.odom[robot].publish(conversions.odometry(x, y, 0.0, 0.0, 0.0, 0.0, stamp, frame_id))
        self.executor.spin_for(0.1)

    def swarm_values(self):
        return conversions.statuses_from_diagnostic_array(self.stats[-1])[0]['values']


def test_topics_and_types():
    graph = Graph()
    topics = graph.executor.topic_types()
    assert topics['/robot_0/odom'] == topics['/robot_1/odom'] == 'nav_msgs/msg/Odometry'
    assert topics['/coverage/map'] == 'nav_msgs/msg/OccupancyGrid'
    assert topics['/coverage/stats'] == 'diagnostic_msgs/msg/DiagnosticArray'


def test_map_and_stats_follow_the_robots():
    graph = Graph()
    graph.at(0, 0.0, 1.0)  # cell (0, 0): the map origin is at x = -1 m
    graph.at(1, 3.5, 3.0)  # cell (2, 1)
    graph.at(0, 2.0, 1.0)  # cell (1, 0)
    graph.at(0, 0.5, 1.0)  # back in (0, 0): a revisit
    graph.executor.spin_for(0.5)
    grid = conversions.grid_from_occupancy(graph.maps[-1])
    assert grid.frame_id == 'map' and grid.resolution == 2.0 and grid.origin == (-1.0, 0.0)
    expected = np.array([[VISITED, VISITED, UNVISITED], [UNVISITED, UNVISITED, VISITED]])
    assert np.array_equal(grid.data, expected)
    assert decode_coverage(grid.data).sum() == 3
    values = graph.swarm_values()
    assert float(values['coverage_ratio']) == pytest.approx(3 / 6)
    assert float(values['redundancy']) == pytest.approx(4 / 3)
    assert values['covered'] == 'false'
    robots = conversions.statuses_from_diagnostic_array(graph.stats[-1])[1:]
    assert [r['hardware_id'] for r in robots] == ['robot_0', 'robot_1']
    assert [r['values']['cells_first_visited'] for r in robots] == ['2', '1']
    for robot, x, y in ((1, 1.5, 3.0), (1, -0.5, 3.0), (0, 4.0, 1.0)):
        graph.at(robot, x, y)
    graph.executor.spin_for(0.5)
    values = graph.swarm_values()
    assert values['covered'] == 'true' and float(values['coverage_ratio']) == 1.0
    assert graph.logged('INFO', 'covered all 6 free cells')


@pytest.mark.parametrize('margin, visits', [(None, 2), (0.0, 6)])
def test_odometry_flickering_on_a_border_counts_once_with_the_entry_margin(margin, visits):
    """A robot resting on x = 1 m, the border of (0, 0) and (1, 0), then moving into (1, 0)."""
    graph = Graph(**({} if margin is None else {'entry_margin_m': margin}))
    for x in (0.0, 1.02, 0.98, 1.03, 0.99, 1.01, 2.0):
        graph.at(0, x, 1.0)
    graph.executor.spin_for(0.5)
    values = graph.swarm_values()
    assert values['visits'] == str(visits) and values['unique_cells'] == '2'


def test_obstacles_are_marked_in_the_map():
    graph = Graph(map_width_cells=8, map_height_cells=8, map_obstacle_density=0.2, map_seed=3)
    graph.executor.spin_for(0.5)
    grid = conversions.grid_from_occupancy(graph.maps[-1])
    assert np.array_equal(grid.data == OBSTACLE, ~graph.under_test.map.free_mask)
    assert (grid.data == OBSTACLE).sum() > 0


def test_the_ratio_is_over_the_cells_outside_the_keep_out_zones():
    # Cell (1, 1) is [1, 3] x [2, 4] m (origin x = -1 m): the zone covers part of it.
    graph = Graph(keep_out_zones='1.5 2.5 2.5 3.5')
    graph.at(0, 0.0, 1.0)  # (0, 0)
    graph.at(0, 0.0, 3.0)  # (0, 1)
    graph.at(1, 2.0, 1.0)  # (1, 0)
    graph.executor.spin_for(0.5)
    grid = conversions.grid_from_occupancy(graph.maps[-1])
    assert grid.data[1, 1] == OBSTACLE and (grid.data == OBSTACLE).sum() == 1
    values = graph.swarm_values()
    assert values['free_cells'] == '5' and float(values['coverage_ratio']) == pytest.approx(3 / 5)
    graph.at(1, 4.0, 1.0)  # (2, 0)
    graph.at(1, 4.0, 3.0)  # (2, 1): every coverable cell
    graph.executor.spin_for(0.5)
    values = graph.swarm_values()
    assert values['covered'] == 'true' and float(values['coverage_ratio']) == 1.0
    assert graph.logged('INFO', 'covered all 5 free cells')


def test_bad_odometry_is_rejected_and_not_counted():
    graph = Graph()
    graph.at(0, 0.0, 1.0, frame_id='map_wrong')
    graph.at(0, 0.0, 1.0, age_s=3.0)
    nan = conversions.odometry(0.0, 1.0, 0.0, 0.0, 0.0, 0.0, graph.executor.now_ns)
    nan.pose.pose.position.y = float('nan')
    graph.odom[0].publish(nan)
    graph.executor.spin_for(0.5)
    warnings = [w for w in graph.warnings() if 'unreachable' not in w]  # no odometry came
    assert len(warnings) == 3 and all(w.startswith('/robot_0/odom: rejected') for w in warnings)
    assert graph.swarm_values()['unique_cells'] == '0'


def test_absurd_odometry_and_cell_sizes_are_refused_at_the_boundary():
    graph = Graph()
    with np.errstate(all='raise'):  # before: a silent cast of 1e308 to a garbage cell
        graph.at(0, 1e308, 1.0)
        graph.at(1, 0.0, -1e308)
    warnings = graph.warnings()
    assert len(warnings) == 2 and graph.log('ERROR') == []
    assert warnings[0].startswith('/robot_0/odom: rejected') and 'position' in warnings[0]
    assert warnings[1].startswith('/robot_1/odom: rejected')
    graph.at(0, 0.0, 1.0)  # the next good message counts
    graph.executor.spin_for(0.5)
    assert graph.swarm_values()['unique_cells'] == '1'
    with pytest.raises(ValueError, match='map_cell_size_m'):
        Graph(map_cell_size_m=1e-300)


def test_a_failing_callback_is_logged_and_the_monitor_keeps_running(monkeypatch):
    graph = Graph()
    monkeypatch.setattr(graph.under_test.tracker, 'observe_position',
                        raising(RuntimeError('boom')))
    graph.at(0, 0.0, 1.0)
    assert graph.logged('ERROR', 'RuntimeError: boom')
    monkeypatch.undo()
    graph.at(0, 0.0, 1.0)
    graph.executor.spin_for(0.5)
    assert graph.swarm_values()['unique_cells'] == '1'


def test_bad_parameters_fail_at_start_up():
    with pytest.raises(ValueError, match='robots'):
        Graph(robots=0)


def test_main_runs_the_node_under_rclpy(run_main):
    calls, code = run_main(node_module)
    assert calls == [(node_module.CoverageMonitorNode, 'coverage_monitor')]
    assert code == 2


def test_a_silent_robot_is_marked_unreachable_then_back_then_lost_with_the_cells_it_leaves():
    graph = Graph(unreachable_after_s=1.0, lost_after_s=3.0)

    def robot(index):
        statuses = conversions.statuses_from_diagnostic_array(graph.stats[-1])
        return next(s for s in statuses if s['name'] == f'coverage/robot_{index}')

    for _ in range(8):  # both robots report for 1.6 s
        graph.at(0, 0.0, 1.0)
        graph.at(1, 2.0, 1.0)
    assert robot(0)['values']['reachability'] == 'reachable' and robot(0)['level'] == 0
    for _ in range(16):  # robot 0's link is cut: only robot 1 reports
        graph.at(1, 2.0, 1.0)
    assert robot(0)['values']['reachability'] == 'unreachable' and robot(0)['level'] == 1
    assert float(robot(0)['values']['odom_age_s']) > 1.0
    assert graph.swarm_values()['unreachable_robots'] == '1'
    assert robot(1)['values']['reachability'] == 'reachable'
    graph.at(0, 0.0, 1.0)  # back
    graph.executor.spin_for(0.5)
    assert robot(0)['values']['reachability'] == 'reachable'
    assert graph.swarm_values()['unreachable_robots'] == '0'
    for _ in range(40):  # robot 0's host dies: 4 s of silence
        graph.at(1, 2.0, 1.0)
    lost = robot(0)
    assert lost['values']['reachability'] == 'lost' and lost['level'] == 2
    assert lost['values']['cells_left_when_lost'] == '4'  # 6 free cells, 2 visited
    assert graph.logged('WARN', 'robot_0 lost, 4 free cells left to the others')
