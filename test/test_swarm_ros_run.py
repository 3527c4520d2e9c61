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

"""Tests for swarm.ros_run's process plan: every node its executable, namespace and params."""

from pathlib import Path
import sys

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.runtime import launch
from hilbert_coverage_ros.runtime.launch import ProcessSpec
from hilbert_coverage_ros.swarm.ros_run import process_plan
from swarm_fakes import config


def test_process_plan_runs_every_node_in_its_namespace_with_the_params(tmp_path, monkeypatch):
    # With ros2cli present: `ros2 run` per node and `ros2 bag record`.
    monkeypatch.setattr(launch, 'ros2_available', lambda package=launch.PACKAGE: True)
    monkeypatch.setattr(launch, 'rosbag2_available', lambda: True)
    cfg = config(tmp_path, robots=2, bag=Path('/data/run1'))
    plan = process_plan(cfg, Path('/tmp/overlay.yaml'))
    params = ('--params-file', str(cfg.params_file.resolve()), '--params-file',
              '/tmp/overlay.yaml', '--log-level', 'WARN')
    assert plan[0] == ProcessSpec('bag', ('ros2', 'bag', 'record', '-s', 'mcap', '-a',
                                          '--use-sim-time', '-o', '/data/run1'))
    assert plan[1] == ProcessSpec('coverage_monitor', ('ros2', 'run', 'hilbert_coverage_ros',
                                                       'coverage_monitor', '--ros-args',
                                                       *params))
    assert plan[2:6] == [
        ProcessSpec(f'robot_0/{exe}', ('ros2', 'run', 'hilbert_coverage_ros', exe,
                                       '--ros-args', '-r', '__ns:=/robot_0', *params))
        for exe in ('kinematic_sim', 'spot_bridge', 'trajectory', 'planner')]
    assert [p.name for p in plan[6:]] == [
        'robot_1/kinematic_sim', 'robot_1/spot_bridge', 'robot_1/trajectory', 'robot_1/planner']
    assert all('__ns:=/robot_1' in p.argv for p in plan[6:])
    assert [p.name for p in process_plan(config(tmp_path, robots=1, bag=None),
                                         Path('o.yaml'))][0] == 'coverage_monitor'


def test_without_ros2cli_each_node_runs_its_installed_executable_and_our_recorder(
        tmp_path, monkeypatch):
    prefix = tmp_path / 'install'
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages').mkdir(parents=True)
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / launch.PACKAGE).touch()
    scripts = prefix / 'lib' / launch.PACKAGE
    scripts.mkdir(parents=True)
    for exe in graph.NODES:
        (scripts / exe).touch()
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}'
    (site / 'site-packages').mkdir(parents=True)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    monkeypatch.setenv('PATH', str(tmp_path))  # no ros2 here
    plan = process_plan(config(tmp_path, robots=1, bag=tmp_path / 'bag'), Path('/o.yaml'),
                        verbose=True)
    assert plan[0].argv[0] == str(scripts / 'bag_recorder')
    assert plan[0].argv[-2:] == ('-p', f'output:={tmp_path / "bag"}')
    assert [p.argv[0] for p in plan[1:]] == [
        str(scripts / exe) for exe in ('coverage_monitor', 'kinematic_sim', 'spot_bridge',
                                       'trajectory', 'planner')]
    assert '--log-level' not in plan[1].argv
    env = launch.child_environment({'PYTHONPATH': '/elsewhere',
                                    'HILBERT_COVERAGE_MSGS': 'rosbags'})
    assert env['PYTHONPATH'].split(':') == [str(site / 'site-packages'), '/elsewhere']
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['HILBERT_COVERAGE_MSGS'] == 'ros'
    assert launch.child_environment({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'})[
        'ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
