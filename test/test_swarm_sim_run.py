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

"""Tests for swarm.sim_run: the embedded run, its observer, result, summary, plot and bag."""

import logging

from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.runtime import conversions, msgs
from hilbert_coverage_ros.runtime.params_file import load_ros2_params_yaml
from hilbert_coverage_ros.swarm import config as swarm_config, sim_run
from hilbert_coverage_ros.swarm.config import SwarmConfig
from hilbert_coverage_ros.swarm.observer import format_summary, JSON_KEYS
from hilbert_coverage_ros.swarm.plot import write_plot
from hilbert_coverage_ros.swarm.sim_run import run_sim
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
from swarm_fakes import config, FAKES, SPEED_MPS


def test_sim_run_stops_when_covered_and_records_every_topic(tmp_path):
    cfg = config(tmp_path, density=0.3)
    result, observer = run_sim(cfg, node_class=FAKES.__getitem__)
    assert result.covered and result.sim_time_s == pytest.approx(3.0)
    assert result.coverage_ratio == 1.0 and result.redundancy == 1.25
    assert [r['cells_first_visited'] for r in result.rows] == [3, 4]
    # Samples from 0.02 s to 2.98 s: the monitor's 3 s stats (created first) end the run.
    assert result.rows[0]['path_length_m'] == pytest.approx((2.98 - 0.02) * SPEED_MPS)
    assert result.real_time_factor > 1.0
    assert set(result.summary()) == set(JSON_KEYS)
    with Reader(tmp_path / 'bag') as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
    assert topics == {'/robot_0/odom': 'nav_msgs/msg/Odometry',
                      '/robot_0/ground_truth': 'nav_msgs/msg/Odometry',
                      '/robot_1/odom': 'nav_msgs/msg/Odometry',
                      '/robot_1/ground_truth': 'nav_msgs/msg/Odometry',
                      '/coverage/stats': 'diagnostic_msgs/msg/DiagnosticArray',
                      '/coverage/map': 'nav_msgs/msg/OccupancyGrid'}
    write_plot(observer, tmp_path / 'paths.png')
    assert (tmp_path / 'paths.png').read_bytes()[:4] == b'\x89PNG'


def test_sim_run_gives_nodes_the_params_file_and_the_command_line(tmp_path):
    built = {}

    def node_class(executable):
        def make(node):
            built[node.get_fully_qualified_name()] = instance = FAKES[executable](node)
            return instance
        return make

    run_sim(config(tmp_path, bag=None, density=0.3), node_class=node_class)
    assert built['/robot_1/planner'].policy == 'from_file'
    assert built['/robot_1/planner'].density == 0.3
    assert built['/coverage_monitor'].robots == 2 and built['/coverage_monitor'].odom_count > 0
    run_sim(config(tmp_path, bag=None, policy='hdqn'), node_class=node_class)
    assert built['/robot_0/planner'].policy == 'hdqn'


def test_sim_run_stops_at_the_time_limit_when_not_covered(tmp_path):
    result, _ = run_sim(config(tmp_path, bag=None, max_sim_time_s=2.0),
                        node_class=FAKES.__getitem__)
    assert not result.covered and result.sim_time_s == pytest.approx(2.0)
    assert 'NOT fully covered' in format_summary(result)


GRAPH_TOPICS = {
    '/coverage/map': 'nav_msgs/msg/OccupancyGrid',
    '/coverage/stats': 'diagnostic_msgs/msg/DiagnosticArray',
    '/swarm/poses': 'nav_msgs/msg/Path',
    **{f'/robot_{i}/{topic}': kind for i in range(2) for topic, kind in (
        ('odom', 'nav_msgs/msg/Odometry'), ('ground_truth', 'nav_msgs/msg/Odometry'),
        ('waypoints', 'nav_msgs/msg/Path'), ('trajectory_path', 'nav_msgs/msg/Path'),
        ('trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory'),
        ('sdk/se2_trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory'),
        ('status', 'diagnostic_msgs/msg/DiagnosticArray'))},
}


def test_two_real_robots_cover_a_4x4_map_and_the_bag_holds_the_whole_graph(tmp_path):
    cfg = SwarmConfig(robots=2, params_file=swarm_config.default_params_file(),
                      max_sim_time_s=300.0, bag=tmp_path / 'bag', grid_width=4, grid_height=4,
                      density=0.0, cell_size_m=1.0, policy='baseline:hilbert_sweep')
    result, _ = run_sim(cfg)
    assert result.covered and result.coverage_ratio == 1.0
    assert sum(row['cells_first_visited'] for row in result.rows) == 16
    assert all(row['path_length_m'] > 0.0 for row in result.rows)
    assert result.callback_errors == 0
    with Reader(tmp_path / 'bag') as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == GRAPH_TOPICS


CENTRE_ZONE = '14 16 20 18'  # cells (7, 8) .. (9, 8), free, in the centre of the default map


def test_four_robots_cover_every_cell_outside_a_keep_out_zone_and_never_enter_it(tmp_path):
    """
    The default swarm with a 3-cell zone in the map centre covers the coverable cells.

    Before the planners and the monitor knew the zones, the bridges dropped the plans through
    the zone every re-plan period and the swarm stopped short of coverage until the time limit.
    """
    from hilbert_coverage_ros.bags.analysis import robot_positions
    from hilbert_coverage_ros.nodes.common import map_from_params, MapParams

    params = swarm_config.default_params_file()
    cfg = SwarmConfig(robots=4, params_file=params, max_sim_time_s=600.0, bag=tmp_path / 'bag',
                      keep_out_zones=CENTRE_ZONE)
    result, _ = run_sim(cfg)
    assert result.covered and result.coverage_ratio == 1.0 and result.callback_errors == 0
    coverable = map_from_params(MapParams(keep_out_zones=CENTRE_ZONE)).free_mask
    assert int(coverable.sum()) == int(map_from_params(MapParams()).free_mask.sum()) - 3
    assert sum(row['cells_first_visited'] for row in result.rows) == int(coverable.sum())
    margin = load_ros2_params_yaml(params, '/robot_0/spot_bridge')['keep_out_margin_m']
    zones = safety.parse_keep_out_zones(CENTRE_ZONE, margin)
    truth = robot_positions(str(tmp_path / 'bag'))
    assert sorted(truth) == [f'/robot_{i}' for i in range(4)]
    for xy in truth.values():  # 10 Hz samples and the segments between them
        assert len(xy) > 100 and safety.keep_out_violation(xy, zones) is None
    store = get_typestore(Stores.ROS2_JAZZY)
    drops = {}
    with Reader(tmp_path / 'bag') as reader:
        status = [c for c in reader.connections if c.topic.endswith('/status')]
        for conn, _, raw in reader.messages(status):
            for entry in conversions.statuses_from_diagnostic_array(
                    store.deserialize_cdr(raw, conn.msgtype)):
                if entry['name'] == 'spot_bridge/keep_out':
                    drops[conn.topic] = entry['values']['drops']
    assert drops == {f'/robot_{i}/status': '0' for i in range(4)}  # no plan through the zone


def test_a_failing_node_leaves_a_finished_bag(tmp_path, monkeypatch):
    def storm(node):
        publisher = node.create_publisher(msgs.Path, 'loop', 10)
        node.create_subscription(msgs.Path, 'loop', publisher.publish, 10)
        loop = conversions.path_from_points([[0.0, 0.0]])
        node.create_timer(0.5, lambda: publisher.publish(loop))
    monkeypatch.setattr(sim_run, 'load_node_class', {**FAKES, 'trajectory': storm}.get)
    with pytest.raises(RuntimeError, match='message storm'):
        run_sim(config(tmp_path, robots=1))
    with Reader(tmp_path / 'bag') as reader:
        assert sum(1 for _ in reader.messages()) > 0


def test_two_robots_that_must_cross_keep_apart_and_cover(tmp_path):
    from hilbert_coverage_ros.bags.analysis import ground_truth_tracks
    from hilbert_coverage_ros.robots.keep_apart import min_pairwise_distance

    # Nearest-frontier robots on an open 4 x 4 map of 2 m cells drive through each other
    # without keeping apart (0.01 m measured); with it they keep >= 1.2 m and still cover.
    off = {'/**/planner': {'keep_apart': False}, '/**/spot_bridge': {'min_separation_m': 0.0}}
    distances = []
    for name, extra in (('off', off), ('on', {})):
        cfg = SwarmConfig(robots=2, params_file=swarm_config.default_params_file(),
                          max_sim_time_s=300.0, bag=tmp_path / name, grid_width=4,
                          grid_height=4, density=0.0, policy='baseline:frontier', extra=extra)
        result, _ = run_sim(cfg)
        assert result.covered and result.coverage_ratio == 1.0 and result.callback_errors == 0
        distances.append(min_pairwise_distance(
            list(ground_truth_tracks(str(tmp_path / name)).values()))[0])
    assert distances[0] < 1.2 <= distances[1], distances


def test_a_robot_whose_bridge_fails_stays_put_and_the_others_cover(tmp_path, caplog):
    from hilbert_coverage_ros.bags.analysis import ground_truth_tracks
    from hilbert_coverage_ros.swarm.faults import parse_fault

    # Three Hilbert-sweep robots on an open 6 x 6 map of 1 m cells; robot 1's bridge fails at
    # 4 s: the monitor marks it lost 3 s later and robots 0 and 2 re-split what is left.
    extra = {'/**/coverage_monitor': {'unreachable_after_s': 1.0, 'lost_after_s': 3.0}}
    cfg = SwarmConfig(robots=3, params_file=swarm_config.default_params_file(),
                      max_sim_time_s=300.0, bag=tmp_path / 'bag', grid_width=6, grid_height=6,
                      density=0.0, cell_size_m=1.0, policy='baseline:hilbert_sweep',
                      extra=extra)
    with caplog.at_level(logging.WARNING):
        result, _ = run_sim(cfg, faults=(parse_fault('fail', '1@4'),))
    assert result.covered and result.coverage_ratio == 1.0 and result.callback_errors == 0
    assert result.extra['failures'] == [{'t_s': 4.0, 'robot': 'robot_1',
                                         'event': 'bridge failed'}]
    rows = {row['robot']: row['cells_first_visited'] for row in result.rows}
    assert sum(rows.values()) == 36 and rows['robot_1'] < 12  # short of its third
    tracks = ground_truth_tracks(str(tmp_path / 'bag'))
    t, _ = tracks['/robot_1']
    assert t[-1] <= 4.0 + 1e-6  # its simulator stopped with the bridge: no pose after 4 s
    assert max(tracks['/robot_0'][0][-1], tracks['/robot_2'][0][-1]) > 7.0
    # Both survivors re-cut what was left between the two of them, each its own part.
    takeovers = [record.getMessage() for record in caplog.records
                 if 'lost: ' in record.getMessage()]
    assert sorted(m.split('] [')[1].split(']')[0] for m in takeovers) == [
        'robot_0.planner', 'robot_2.planner'], takeovers
    assert all('left to robots [0, 2]' in m for m in takeovers)
    assert len({m.rsplit(' ', 1)[-1] for m in takeovers}) == 2  # two different parts
