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


"""Tests of the replay analysis on small bags written here by rosbags (MCAP, sqlite3)."""

from pathlib import Path
import tempfile

from bag_messages import (
    cell_path, CUSTOM_DEF, DT, line_run, NS, occupancy, odom, plan, STORAGES, TS, write_bag)
from hilbert_coverage_ros.bags import analysis
from hilbert_coverage_ros.core import grid, map_files, visits
from hilbert_coverage_ros.core.coverage_tracking import CoverageTracker
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer


@pytest.mark.parametrize('storage', STORAGES)
def test_known_lateral_offset_recovered(tmp_path, storage):
    """A robot driving 0.25 m beside an L-shaped plan gives mean and max 0.25 m within 1 mm."""
    offset = 0.25
    leg = np.linspace(0.0, 4.0, 120)
    track = np.concatenate([np.column_stack([leg, np.full_like(leg, -offset)]),
                            np.column_stack([np.full_like(leg, 4.0 + offset), leg])])
    messages = [('/robot_0/waypoints', 0, plan(0, [(0, 0), (4, 0), (4, 4)]))]
    messages += line_run('robot_0', track, start_ns=DT)
    bag = write_bag(tmp_path / 'bag', storage, messages)
    result = analysis.analyse(str(bag))
    r = result.robots['robot_0']
    assert not result.partial
    assert abs(r['mean_lateral_deviation_m'] - offset) < 1e-3
    assert abs(r['max_lateral_deviation_m'] - offset) < 1e-3
    assert r['samples_without_plan'] == 0
    assert r['odom_samples'] == len(track)
    assert r['path_length_m'] == pytest.approx(np.hypot(*np.diff(track, axis=0).T).sum())


@pytest.mark.parametrize('storage', STORAGES)
def test_plan_replaced_mid_run_is_honoured_from_arrival(tmp_path, storage):
    """Samples use the latest plan received before them; samples before any plan are skipped."""
    track = np.column_stack([np.linspace(0, 5, 100), np.zeros(100)])  # along y = 0
    first_plan_ns, replan_ns = 10 * DT + DT // 2, 60 * DT + DT // 2
    messages = line_run('robot_0', track)
    messages += [('/robot_0/waypoints', first_plan_ns, plan(first_plan_ns, [(0, 0), (5, 0)])),
                 ('/robot_0/waypoints', replan_ns, plan(replan_ns, [(0, 1.5), (5, 1.5)]))]
    result = analysis.analyse(str(write_bag(tmp_path / 'bag', storage, messages)))
    r = result.robots['robot_0']
    # samples 0..10 precede the first plan, 11..60 follow plan 1 (on it), 61..99 plan 2 (1.5 m)
    assert r['samples_without_plan'] == 11
    assert r['mean_lateral_deviation_m'] == pytest.approx(1.5 * 39 / 89, abs=1e-9)
    assert r['max_lateral_deviation_m'] == pytest.approx(1.5)
    assert r['replans'] == 1


@pytest.mark.parametrize('storage', STORAGES)
def test_coverage_time_and_redundancy_match_hand_counts(tmp_path, storage):
    """Visits are cell entries; coverage time runs from the first sample to the last new cell."""
    resolution, dwell = 2.0, 5
    free = np.ones((2, 3), bool)
    free[1, 2] = False  # obstacle at x=2, y=1: 5 free cells
    # robot_0: (0,0) (1,0) (0,0) (1,0) (2,0): 5 visits of 3 cells, new cells at samples 0, 5, 20
    cells_0 = [(0, 0), (1, 0), (0, 0), (1, 0), (2, 0)]
    # robot_1 starts 3 samples later: (0,1) (1,1) (1,0): 3 visits of 3 cells, last new at 10
    cells_1 = [(0, 1), (1, 1), (1, 0)]
    messages = [('/coverage/map', 0, occupancy(0, free, resolution))]
    messages += line_run('robot_0', cell_path(cells_0, dwell, resolution), start_ns=DT)
    messages += line_run('robot_1', cell_path(cells_1, dwell, resolution), start_ns=4 * DT)
    result = analysis.analyse(str(write_bag(tmp_path / 'bag', storage, messages)))
    r0, r1, swarm = result.robots['robot_0'], result.robots['robot_1'], result.swarm
    assert (r0['visits'], r0['unique_cells'], r0['redundancy']) == (5, 3, pytest.approx(5 / 3))
    assert r0['revisits_per_cell'] == pytest.approx(2 / 3)
    assert r0['coverage_time_s'] == pytest.approx(20 * DT / NS)
    assert r0['coverage_ratio'] == pytest.approx(3 / 5)
    assert (r1['visits'], r1['redundancy']) == (3, pytest.approx(1.0))
    assert r1['coverage_time_s'] == pytest.approx(10 * DT / NS)
    # swarm: 8 visits of 5 cells; every free cell first entered by t = 1 + 20 samples (robot_0's
    # (2,0)); robot_1's (1,1) at 4 + 5 samples is earlier. From the first sample (1 sample in).
    assert swarm['coverage_ratio'] == pytest.approx(1.0)
    assert swarm['redundancy'] == pytest.approx(8 / 5)
    assert swarm['coverage_time_s'] == pytest.approx(20 * DT / NS)
    assert result.robots['robot_0']['mean_lateral_deviation_m'] is None  # no plan in the bag


@settings(max_examples=10, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 1), st.integers(0, 4), st.integers(1, 3)),
                min_size=1, max_size=20))
def test_visits_agree_with_the_coverage_monitor_tracker(moves):
    """
    Random walks (leaving the map, hitting the obstacle) count as coverage_tracking counts.

    Samples swing up to 0.2 m off the centres of 0.5 m cells, so some lie within the 0.1 m
    entry margin of a border: both count them with the same hysteresis.
    """
    free = np.ones((3, 4), bool)
    free[1, 1] = False
    cells = {0: np.array([0, 0]), 1: np.array([3, 2])}
    tracker = CoverageTracker(free, robots=2, resolution=0.5,
                              entry_margin_m=visits.DEFAULT_ENTRY_MARGIN_M)
    messages, t_ns = [], 0
    for robot, action, dwell in moves:
        cells[robot] = np.clip(cells[robot] + grid.ACTION_DELTAS[action], -1, 4)
        for _ in range(dwell):
            t_ns += DT
            x, y = (cells[robot] + 0.5) * 0.5 + 0.2 * np.sin([t_ns, 2.0 * t_ns])  # jitter
            messages.append((f'/robot_{robot}/odom', t_ns, odom(t_ns, float(x), float(y))))
            tracker.observe_position(robot, x, y, t_ns / NS)
    messages.append(('/coverage/map', 0, occupancy(0, free, 0.5)))
    with tempfile.TemporaryDirectory() as tmp:
        result = analysis.analyse(str(write_bag(Path(tmp) / 'b', StoragePlugin.MCAP, messages)))
    expected = tracker.stats()
    swarm = result.swarm
    assert (swarm['visits'], swarm['unique_cells']) == (expected.visits, expected.unique_cells)
    assert swarm['coverage_ratio'] == pytest.approx(expected.coverage_ratio)
    if expected.unique_cells:
        assert swarm['coverage_time_s'] == pytest.approx(expected.coverage_time_s, abs=1e-9)
        assert swarm['redundancy'] == pytest.approx(expected.redundancy)
    else:  # nothing covered: undefined here, where the monitor publishes 0
        assert swarm['coverage_time_s'] is None and swarm['redundancy'] is None
    for name, robot in result.robots.items():
        assert robot['visits'] == expected.robot_visits[int(name[-1])]


def test_odometry_flickering_on_a_border_is_one_entry_with_the_margin(tmp_path):
    """A robot resting on the border of two 2 m cells (the 0.25 m steps): 2 visits, not 42."""
    free = np.ones((1, 2), bool)
    x = np.concatenate([np.full(10, 1.0), 2.0 + 0.02 * (-1.0) ** np.arange(40),
                        np.full(10, 3.0)])  # centre of (0, 0), the border, centre of (1, 0)
    messages = [('/coverage/map', 0, occupancy(0, free, 2.0))]
    messages += line_run('robot_0', np.column_stack([x, np.ones_like(x)]), start_ns=DT)
    bag = str(write_bag(tmp_path / 'bag', StoragePlugin.MCAP, messages))
    result = analysis.analyse(bag)
    assert (result.swarm['visits'], result.swarm['redundancy']) == (2, 1.0)
    assert result.as_dict()['entry_margin_m'] == visits.DEFAULT_ENTRY_MARGIN_M
    assert result.swarm['coverage_time_s'] == pytest.approx(50 * DT / NS)  # once 0.1 m inside
    raw = analysis.analyse(bag, entry_margin_m=0.0)
    assert raw.swarm['visits'] == 42 and raw.swarm['coverage_time_s'] == pytest.approx(
        10 * DT / NS)  # every flicker an entry; the first touch of the border
    with pytest.raises(ValueError, match='entry_margin_m'):
        analysis.analyse(bag, entry_margin_m=-1.0)


def test_map_file_overrides_the_bag(tmp_path):
    """--map FILE (nav2 YAML) gives the geometry when the bag has no /coverage/map."""
    free = np.ones((2, 4), bool)
    free[0, 3] = False
    world = grid.GridMap(free, np.zeros_like(free), resolution=0.5)
    map_files.save_map(world, tmp_path / 'm.yaml')
    track = cell_path([(0, 0), (1, 0), (2, 0), (3, 0)], 3, 0.5)
    bag = write_bag(tmp_path / 'bag', StoragePlugin.SQLITE3, line_run('robot_0', track))
    assert analysis.analyse(str(bag)).swarm['coverage_ratio'] is None
    result = analysis.analyse(str(bag), world=map_files.load_map(tmp_path / 'm.yaml'))
    assert result.swarm['coverage_ratio'] == pytest.approx(3 / 7)
    assert result.robots['robot_0']['coverage_time_s'] == pytest.approx(6 * DT / NS)


def test_ground_truth_is_scored_separately(tmp_path):
    """Ground truth gets its own deviation keys; odometry keys stay those of odom."""
    track = np.column_stack([np.linspace(0, 3, 50), np.full(50, 0.1)])
    messages = [('/robot_0/waypoints', 0, plan(0, [(0, 0), (3, 0)]))]
    messages += line_run('robot_0', track, start_ns=DT)
    messages += line_run('robot_0', track * [1, 0.5], start_ns=DT + 1, topic='ground_truth')
    r = analysis.analyse(str(write_bag(tmp_path / 'b', StoragePlugin.MCAP, messages)))
    r = r.robots['robot_0']
    assert r['mean_lateral_deviation_m'] == pytest.approx(0.1)
    assert r['ground_truth_mean_lateral_deviation_m'] == pytest.approx(0.05)
    assert r['ground_truth_samples'] == 50


def test_robot_positions_reads_each_robots_ground_truth_or_odometry(tmp_path):
    track = np.column_stack([np.linspace(0, 3, 50), np.full(50, 0.1)])
    messages = line_run('robot_0', track) + line_run('robot_1', track * 2, topic='ground_truth')
    messages += line_run('robot_0', track + 1, start_ns=1, topic='ground_truth')
    bag = str(write_bag(tmp_path / 'b', StoragePlugin.MCAP, messages))
    truth = analysis.robot_positions(bag)
    assert sorted(truth) == ['/robot_0', '/robot_1']
    assert np.allclose(truth['/robot_0'], track + 1) and np.allclose(truth['/robot_1'], track * 2)
    assert list(analysis.robot_positions(bag, 'odom')) == ['/robot_0']
    with pytest.raises(ValueError, match='role'):
        analysis.robot_positions(bag, 'waypoints')


def test_corrupted_odometry_payloads_are_skipped_and_marked(tmp_path):
    """A message whose bytes do not decode is counted, skipped, and makes the result partial."""
    bag = tmp_path / 'bag'
    good = TS.serialize_cdr(odom(0, 1.0, 0.0), 'nav_msgs/msg/Odometry')
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection('/robot_0/odom', 'nav_msgs/msg/Odometry', typestore=TS)
        writer.write(conn, 1, good)
        writer.write(conn, 2, good[:20])
    result = analysis.analyse(str(bag))
    assert result.partial and result.robots['robot_0']['odom_samples'] == 1
    assert any('undecodable' in p for p in result.problems)


def test_unknown_message_type_on_another_topic_is_ignored(tmp_path):
    """Topics the analysis does not need may carry any type."""
    track = np.column_stack([np.linspace(0, 1, 20), np.zeros(20)])
    custom = {'/robot_0/blob': ('acme_msgs/msg/Blob', CUSTOM_DEF, b'\x00\x01\x00\x00' + bytes(16))}
    bag = write_bag(tmp_path / 'bag', StoragePlugin.MCAP, line_run('robot_0', track), custom)
    result = analysis.analyse(str(bag))
    assert not result.partial and result.robots['robot_0']['odom_samples'] == 20


def test_bag_recorded_from_the_sim_graph_agrees_with_the_coverage_monitor(tmp_path):
    """A SimBagRecorder bag of the real coverage monitor: fidelity's coverage is the monitor's."""
    from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorNode
    from hilbert_coverage_ros.runtime import conversions, msgs
    from hilbert_coverage_ros.runtime.sim import SimNode
    from hilbert_coverage_ros.runtime.sim_bag import SimBagRecorder
    from hilbert_coverage_ros.runtime.sim_executor import SimExecutor

    executor = SimExecutor(start_time_ns=5 * NS)
    monitor = CoverageMonitorNode(SimNode('coverage_monitor', '/', executor, parameter_overrides={
        'robots': 2, 'map_width_cells': 4, 'map_height_cells': 3, 'map_obstacle_density': 0.0,
        'map_cell_size_m': 1.0, 'publish_period_s': 0.5}))
    probe = SimNode('probe', '/', executor)
    odom_pubs = [probe.create_publisher(msgs.Odometry, f'/robot_{i}/odom', 10) for i in range(2)]
    plan_pub = probe.create_publisher(msgs.Path, '/robot_0/waypoints', 10)
    rng = np.random.default_rng(7)
    with SimBagRecorder(executor, tmp_path / 'bag') as recorder:
        executor.spin_for(0.6)  # the first /coverage/map is in the bag before any odometry
        plan_pub.publish(conversions.path_from_points(np.array([[0.5, 0.5], [3.5, 0.5]]),
                                                      stamp_ns=executor.now_ns))
        cells = np.array([[0, 0], [3, 2]])
        for _ in range(60):
            for robot in range(2):
                cells[robot] = np.clip(cells[robot] + grid.ACTION_DELTAS[rng.integers(5)], 0,
                                       [3, 2])
                x, y = cells[robot] + 0.5 + rng.normal(0.0, 0.05, 2)
                odom_pubs[robot].publish(
                    conversions.odometry(x, y, 0.0, 0.0, 0.0, 0.0, executor.now_ns))
            executor.spin_for(0.1)
        executor.spin_for(0.5)
    assert recorder.counts['/robot_0/odom'] == 60
    expected = monitor.tracker.stats()
    result = analysis.analyse(str(tmp_path / 'bag'))
    assert result.map_source == '/coverage/map' and not result.partial
    swarm = result.swarm
    assert (swarm['visits'], swarm['unique_cells']) == (expected.visits, expected.unique_cells)
    assert swarm['coverage_ratio'] == pytest.approx(expected.coverage_ratio)
    assert swarm['redundancy'] == pytest.approx(expected.redundancy)
    assert swarm['coverage_time_s'] == pytest.approx(expected.coverage_time_s)
    assert result.robots['robot_0']['mean_lateral_deviation_m'] is not None
    assert result.robots['robot_1']['mean_lateral_deviation_m'] is None  # it had no plan


def test_robots_are_listed_in_natural_order(tmp_path):
    """robot_2 comes before robot_10; any namespace with odom is a robot."""
    point = np.zeros((2, 2))
    messages = (line_run('robot_10', point) + line_run('robot_2', point)
                + line_run('spot/base', point))
    result = analysis.analyse(str(write_bag(tmp_path / 'b', StoragePlugin.MCAP, messages)))
    assert list(result.robots) == ['robot_2', 'robot_10', 'spot/base']
