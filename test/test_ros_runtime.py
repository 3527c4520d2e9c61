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
The ros runtime on real processes and real DDS (rclpy and Fast DDS from the venv).

Each test runs in its own random ROS_DOMAIN_ID with discovery limited to this host, is bounded
in wall time, and fails if any process it started in its domain is still running afterwards.
"""

import importlib.util
import json
import os
from pathlib import Path
import signal
import subprocess

from hilbert_coverage_ros import graph
import pytest
from ros_processes import (
    domain_environment, kill_leftovers, probe_node, processes_in_domain, python_module,
    random_domain_id, spin_until)
from rosbags.rosbag2 import Reader

pytestmark = pytest.mark.skipif(importlib.util.find_spec('rclpy') is None,
                                reason='needs rclpy (requirements-ros.txt)')

SWARM = python_module('hilbert_coverage_ros.orchestrator')
RUN_TIMEOUT_S = 240


@pytest.fixture
def domain():
    """Give the test a domain id of its own; fail it if a process of that domain is left."""
    domain_id = random_domain_id()
    yield domain_id
    left = kill_leftovers(domain_id)
    assert not left, f'processes left running in domain {domain_id}: {left}'


def swarm_args(tmp_path: Path, *extra: str) -> list:
    """Return a `swarm --runtime ros` command line writing under tmp_path."""
    return SWARM + ['--runtime', 'ros', '--bag', str(tmp_path / 'bag'), '--json',
                    str(tmp_path / 'summary.json'), '--no-plot', *extra]


def wait_for_sim_clock(domain_id: int, proc: subprocess.Popen, sim_seconds: float) -> None:
    """Block until the swarm's /clock has passed sim_seconds (a probe node of the test's own)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    with probe_node(domain_id) as (node, executor):
        latest = []
        node.create_subscription(Clock, '/clock', lambda m: latest.append(m.clock.sec), QoSProfile(
            depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        reached = spin_until(executor, lambda: (latest and latest[-1] >= sim_seconds)
                             or proc.poll() is not None, RUN_TIMEOUT_S)
    assert reached and proc.poll() is None, 'the swarm ended before its clock ran'


def node_pid(domain_id: int, *argv_parts: str) -> int:
    """Return the pid of the process in the domain whose command line holds every part."""
    for pid in processes_in_domain(domain_id):
        try:
            argv = Path(f'/proc/{pid}/cmdline').read_bytes().decode().split('\0')
        except OSError:
            continue
        if all(any(part in arg for arg in argv) for part in argv_parts):
            return pid
    raise AssertionError(f'no process with {argv_parts} in domain {domain_id}')


@pytest.mark.parametrize('executor', ['single', 'events'])
def test_one_robot_covers_a_small_map_over_dds_and_the_bag_scores_the_same(domain, tmp_path,
                                                                           executor):
    proc = subprocess.run(
        swarm_args(tmp_path, '--robots', '1', '--grid', '3', '--density', '0', '--rate', '20',
                   '--max-sim-time', '300', '--executor', executor),
        env=domain_environment(domain), capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    assert summary['runtime'] == 'ros' and summary['coverage_ratio'] == 1.0
    assert summary['executor'] == executor
    assert set(summary['processes']) == {'bag', 'coverage_monitor', 'robot_0/kinematic_sim',
                                         'robot_0/spot_bridge', 'robot_0/trajectory',
                                         'robot_0/planner'}
    assert all(p['exit'] == 0 and p['cpu_s'] > 0.0 for p in summary['processes'].values())
    assert summary['sim_time_s'] > summary['coverage_time_s'] > 0.0
    with Reader(tmp_path / 'bag') as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert set(graph.topic_names(1)) <= set(counts)
    assert counts['/robot_0/odom'] > 40 * summary['coverage_time_s']  # 50 Hz odometry
    report = subprocess.run(
        python_module('hilbert_coverage_ros.fidelity') + [str(tmp_path / 'bag'), '--json'],
        env=domain_environment(domain), capture_output=True, text=True, timeout=120)
    assert report.returncode == 0, report.stderr[-2000:]
    swarm = json.loads(report.stdout)['swarm']
    assert swarm['coverage_ratio'] == summary['coverage_ratio']
    assert swarm['redundancy'] == pytest.approx(summary['redundancy'])
    # The bag holds every sample; the monitor (best-effort odometry, freshness checked against
    # its own /clock, which may lag) can miss a few around a cell entry: a few 20 ms samples.
    assert swarm['coverage_time_s'] == pytest.approx(summary['coverage_time_s'], abs=0.5)


def test_a_failed_robot_is_dropped_and_the_survivor_covers_its_cells_over_dds(domain, tmp_path):
    params = tmp_path / 'params.yaml'
    text = (Path(__file__).resolve().parent.parent / 'params' / 'swarm.yaml').read_text()
    params.write_text(text.replace('lost_after_s: 30.0', 'lost_after_s: 10.0'), encoding='utf-8')
    proc = subprocess.run(
        swarm_args(tmp_path, '--robots', '2', '--grid', '4', '--density', '0', '--params',
                   str(params), '--max-sim-time', '300', '--fail-robot', '1@6'),
        env=domain_environment(domain), capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]  # a bridge that fails is no node failure
    assert 'robot_1 lost' in proc.stderr, proc.stderr[-3000:]
    summary = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    assert summary['coverage_ratio'] == 1.0
    assert summary['failures'] == [{'t_s': 6.0, 'robot': 'robot_1', 'event': 'bridge failed'}]
    for name in ('robot_1/spot_bridge', 'robot_1/kinematic_sim'):
        assert summary['processes'][name]['exit'] == -signal.SIGKILL, name
    assert summary['processes']['robot_0/spot_bridge']['exit'] == 0
    with Reader(tmp_path / 'bag') as reader:
        stamps = [stamp * 1e-9 for connection, stamp, _ in reader.messages()
                  if connection.topic == '/robot_1/ground_truth']
    assert stamps and max(stamps) < 6.0 + 1.0  # its simulator went with its bridge


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_ends_every_child_and_the_bag_stays_readable(domain, tmp_path, sig):
    proc = subprocess.Popen(swarm_args(tmp_path, '--robots', '1', '--grid', '8'),
                            env=domain_environment(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        wait_for_sim_clock(domain, proc, 2)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=90)
    finally:
        proc.kill()
    assert proc.returncode == 128 + sig, err[-3000:]
    assert f'stopped by {signal.Signals(sig).name}' in err and 'Traceback' not in err
    summary = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    assert summary['exit_code'] == 128 + sig and len(summary['processes']) == 6
    for name, child in summary['processes'].items():
        assert child['exit'] is not None, name
        assert not Path(f'/proc/{child["pid"]}').exists(), name
    assert processes_in_domain(domain) == []
    with Reader(tmp_path / 'bag') as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts['/clock'] >= 100 and counts['/robot_0/odom'] > 0
        assert sum(1 for _ in reader.messages()) == sum(counts.values())


def test_a_child_killed_by_sigkill_stops_the_swarm_and_is_named(domain, tmp_path):
    proc = subprocess.Popen(swarm_args(tmp_path, '--robots', '1', '--grid', '8'),
                            env=domain_environment(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        wait_for_sim_clock(domain, proc, 1)
        os.kill(node_pid(domain, 'planner', '__ns:=/robot_0'), signal.SIGKILL)
        _, err = proc.communicate(timeout=90)
    finally:
        proc.kill()
    assert proc.returncode == 3
    assert 'robot_0/planner killed by SIGKILL' in err
    summary = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    assert summary['processes']['robot_0/planner']['exit'] == -signal.SIGKILL
    assert all(c['exit'] is not None for c in summary['processes'].values())
    with Reader(tmp_path / 'bag') as reader:
        assert any(c.topic == '/robot_0/odom' for c in reader.connections)


@pytest.mark.parametrize('content, named', [
    ("/**:\n  ros__parameters:\n    odom_timeout_s: 'soon'\n", 'odom_timeout_s'),
    ('/**:\n  ros__parameters:\n    odom_timeout_s: [1.0,\n', 'not valid YAML'),
    ('- a list\n', 'must map to a dictionary'),
    ('/**/spot_bridge:\n  ros__parameters:\n    keep_out_zone: x\n',
     'keep_out_zone (section /**/spot_bridge) is not a parameter of /spot_bridge (did you mean '
     "'keep_out_zones'?)"),
    ('/**:\n  ros__parameters:\n    odom_timeout_s: -1.0\n', 'odom_timeout_s'),
])
def test_a_bad_parameter_file_ends_the_node_with_one_line_and_exit_2(
        domain, tmp_path, content, named):
    params = tmp_path / 'bad.yaml'
    params.write_text(content, encoding='utf-8')
    proc = subprocess.run(
        python_module('hilbert_coverage_ros.nodes.spot_bridge')
        + ['--ros-args', '--params-file', str(params)],
        env=domain_environment(domain), capture_output=True, text=True, timeout=60)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and named in lines[0], proc.stderr
    assert 'Traceback' not in proc.stderr + proc.stdout


def test_a_late_subscriber_gets_the_latched_coverage_map(domain):
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import OccupancyGrid
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    monitor = subprocess.Popen(
        python_module('hilbert_coverage_ros.nodes.coverage_monitor')
        + ['--ros-args', '-p', 'publish_period_s:=0.2', '-p', 'robots:=1'],
        env=domain_environment(domain), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        text=True)
    try:
        with probe_node(domain) as (node, executor):
            assert spin_until(executor, lambda: node.count_publishers('/coverage/map') == 1, 60)
            [info] = node.get_publishers_info_by_topic('/coverage/map')
            assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE
            assert info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
            # (DDS discovery does not carry the history depth; a depth-1 late joiner gets one.)
            # Join only after the monitor has published: a late joiner, as RViz or nav2 are.
            stats = []
            node.create_subscription(DiagnosticArray, '/coverage/stats', stats.append, 10)
            assert spin_until(executor, lambda: len(stats) >= 2, 30)
            maps = []
            node.create_subscription(OccupancyGrid, '/coverage/map', maps.append, QoSProfile(
                depth=1, reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL))
            assert spin_until(executor, lambda: bool(maps), 10)
            assert (maps[0].info.width, maps[0].info.height) == (16, 16)
            assert maps[0].header.frame_id == 'map'
    finally:
        monitor.send_signal(signal.SIGINT)
        monitor.communicate(timeout=30)
    assert monitor.returncode == 0


def test_the_bridge_stops_the_robot_and_returns_the_lease_on_sigterm(domain):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    bridge = subprocess.Popen(
        python_module('hilbert_coverage_ros.nodes.spot_bridge')
        + ['--ros-args', '-r', '__ns:=/robot_0'],
        env=domain_environment(domain), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        text=True)
    try:
        with probe_node(domain) as (node, executor):
            commands = []
            node.create_subscription(
                MultiDOFJointTrajectory, '/robot_0/sdk/se2_trajectory', commands.append,
                QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL))
            assert spin_until(
                executor, lambda: node.count_publishers('/robot_0/sdk/se2_trajectory') == 1, 60)
            assert not commands  # nothing commanded before the stop
            # The probe saw the bridge's writer; give the bridge's side of the match a moment
            # too (its stop is only waited for by subscribers it has matched).
            spin_until(executor, lambda: False, 1.0)
            bridge.send_signal(signal.SIGTERM)
            assert spin_until(executor, lambda: bool(commands), 30)
        _, err = bridge.communicate(timeout=30)
    finally:
        bridge.kill()
    assert bridge.returncode == 0
    assert len(commands[0].points) == 0  # the stop command
    assert 'robot stopped, lease returned' in err
