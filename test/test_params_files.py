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

"""params/*.yaml hold exactly each node's parameter fields, and every node starts from them."""

import dataclasses
from pathlib import Path

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.graph import robot_namespace
from hilbert_coverage_ros.nodes.common import MapParams
from hilbert_coverage_ros.runtime.params_file import load_ros2_params_yaml, params_file_mismatches
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
import pytest

PARAMS = Path(__file__).resolve().parent.parent / 'params'
FILES = tuple(sorted(path.name for path in PARAMS.glob('*.yaml')))  # every shipped file
# (node fully qualified name, parameters dataclass, node class) of every node of the graph
NODES = tuple(
    (f'{robot_namespace(0)}/{exe}' if exe in graph.ROBOT_EXECUTABLES else f'/{exe}',
     graph.NODES[exe].params_class(), graph.NODES[exe].node_class())
    for exe in graph.SWARM_EXECUTABLES + graph.ROBOT_EXECUTABLES)


@pytest.mark.parametrize('name', FILES)
@pytest.mark.parametrize('fqn, params_class', [(n[0], n[1]) for n in NODES])
def test_file_keys_are_exactly_the_dataclass_fields(name, fqn, params_class):
    assert params_file_mismatches(PARAMS / name, fqn, params_class) == []


@pytest.mark.parametrize('name', FILES)
def test_a_robot_in_any_namespace_gets_the_same_parameters(name):
    for node in graph.ROBOT_EXECUTABLES:
        first = load_ros2_params_yaml(PARAMS / name, f'/robot_0/{node}')
        assert first and first == load_ros2_params_yaml(PARAMS / name, f'/robot_11/{node}')


@pytest.mark.parametrize('name', FILES)
def test_planner_and_monitor_share_one_map(name):
    planner = load_ros2_params_yaml(PARAMS / name, '/robot_0/planner')
    monitor = load_ros2_params_yaml(PARAMS / name, '/coverage_monitor')
    for field in dataclasses.fields(MapParams):
        assert planner[field.name] == monitor[field.name], field.name
    assert planner['entry_margin_m'] == monitor['entry_margin_m']  # one cell per pose


@pytest.mark.parametrize('name', FILES)
def test_every_node_starts_from_the_file(name):
    executor = SimExecutor()
    for fqn, _, node_class in NODES:
        namespace, _, node_name = fqn.rpartition('/')
        # The planner's shipped policy is tested with the policy itself (test_node_planner).
        overrides = {'policy': 'baseline:hilbert_sweep'} if node_name == 'planner' else {}
        node = SimNode(node_name, namespace or '/', executor, params_files=[PARAMS / name],
                       parameter_overrides=overrides)
        node_class(node)
        assert node.get_logger().lines('WARN') == [] and node.get_logger().lines('ERROR') == []


def test_spot_file_is_the_papers_hardware_scenario():
    planner = load_ros2_params_yaml(PARAMS / 'spot_5x5.yaml', '/robot_0/planner')
    assert (planner['map_width_cells'], planner['map_height_cells']) == (5, 5)
    assert planner['map_width_cells'] * planner['map_cell_size_m'] == 10.0  # 10 m x 10 m
    assert planner['map_obstacle_density'] == 0.0
    limits = load_ros2_params_yaml(PARAMS / 'spot_5x5.yaml', '/robot_0/trajectory')
    assert limits['v_max_mps'] == 0.8
    assert 0.8 <= limits['omega_max_radps'] <= 1.0 and 0.4 <= limits['a_max_mps2'] <= 0.6
    assert limits['corner'] == 'stop' and limits['heading_step_deg'] == 30.0  # 30-degree turns
    assert load_ros2_params_yaml(PARAMS / 'spot_5x5.yaml', '/coverage_monitor')['robots'] == 1


@pytest.mark.parametrize('name', FILES)
def test_the_map_and_every_guard_read_one_keep_out_string(name):
    # The planners and the monitor cover what the bridges and the simulators let the robot enter.
    keys = ('keep_out_zones', 'keep_out_margin_m')
    values = {fqn: tuple(load_ros2_params_yaml(PARAMS / name, fqn)[key] for key in keys)
              for fqn in ('/robot_0/planner', '/coverage_monitor', '/robot_0/spot_bridge',
                          '/robot_0/kinematic_sim')}
    assert len(set(values.values())) == 1, values
