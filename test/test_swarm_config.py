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

"""Tests for swarm.config: overlay parameters, start cells, bounds, the params-file check."""

from pathlib import Path

from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.runtime.params_file import load_ros2_params_yaml
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
from hilbert_coverage_ros.swarm import config as swarm_config, sim_run
from hilbert_coverage_ros.swarm.config import overlay_sections, overrides_for
import numpy as np
import pytest
from swarm_fakes import config, FAKES

ROOT = Path(__file__).resolve().parent.parent


def test_overlay_sets_map_robots_and_policy_on_the_right_nodes(tmp_path):
    cfg = config(tmp_path, grid_width=5, grid_height=4, density=0.2, map_seed=3,
                 cell_size_m=2.0, policy='baseline:frontier')
    sections = overlay_sections(cfg)
    planner = overrides_for(sections, '/robot_1/planner')
    assert planner == {'map_yaml': '', 'map_width_cells': 5, 'map_height_cells': 4,
                       'map_obstacle_density': 0.2, 'map_seed': 3, 'map_cell_size_m': 2.0,
                       'policy': 'baseline:frontier'}
    assert overrides_for(sections, '/coverage_monitor')['robots'] == 2
    assert 'policy' not in overrides_for(sections, '/robot_1/trajectory')
    written = swarm_config.write_overlay(sections, tmp_path / 'overlay.yaml')
    assert load_ros2_params_yaml(written, '/robot_1/planner') == planner
    assert overlay_sections(config(tmp_path)) == {'/coverage_monitor': {'robots': 2}}


def test_no_robot_starts_in_a_keep_out_zone(tmp_path):
    plain = config(tmp_path, robots=3, grid_width=4, grid_height=4, density=0.0,
                   cell_size_m=2.0)
    assert overrides_for(swarm_config.run_sections(plain), '/robot_0/kinematic_sim')[
        'start_x_m'] == 1.0  # cell (0, 0) starts the Hilbert order
    cfg = config(tmp_path, robots=3, grid_width=4, grid_height=4, density=0.0, cell_size_m=2.0,
                 keep_out_zones='0 0 2 2; 3 5 5 7')  # cell (0, 0), and part of 4 cells
    sections = swarm_config.run_sections(cfg)
    zones = safety.parse_keep_out_zones(cfg.keep_out_zones, 0.3)
    coverable = swarm_config.swarm_map(cfg, sections).free_mask
    assert coverable.sum() == 16 - 5
    for i in range(3):
        start = overrides_for(sections, f'/robot_{i}/kinematic_sim')
        x, y = start['start_x_m'], start['start_y_m']
        assert not any(zone.contains([[x, y]])[0] for zone in zones)
        assert coverable[int(y // 2), int(x // 2)]


def test_config_refuses_impossible_values(tmp_path):
    with pytest.raises(ValueError, match='--robots'):
        config(tmp_path, robots=0)
    with pytest.raises(ValueError, match='--density'):
        config(tmp_path, density=1.0)


def test_each_robot_simulator_gets_its_own_seed(tmp_path):
    """Robot i's kinematic_sim seed is the base seed (file, then command line) plus i."""
    from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimNode

    params = tmp_path / 'seeded.yaml'
    params.write_text('/**/kinematic_sim:\n  ros__parameters:\n    seed: 7\n', encoding='utf-8')
    cfg = config(tmp_path, robots=3, params_file=params, grid_width=4, density=0.0)
    sections = swarm_config.run_sections(cfg)
    seeds = [overrides_for(sections, f'/robot_{i}/kinematic_sim')['seed'] for i in range(3)]
    assert seeds == [7, 8, 9]
    cfg.extra = {'/**/kinematic_sim': {'seed': 20}}
    built = {}

    def node_class(executable):
        def make(node):
            cls = KinematicSimNode if executable == 'kinematic_sim' else FAKES[executable]
            built[node.get_fully_qualified_name()] = instance = cls(node)
            return instance
        return make

    sim_run.build_sim_swarm(cfg, SimExecutor(), node_class)
    assert [built[f'/robot_{i}/kinematic_sim'].params.seed for i in range(3)] == [20, 21, 22]


def test_start_cells_follow_the_hilbert_order_and_are_distinct():
    free = np.ones((4, 4), dtype=bool)
    free[0, 1] = False
    cells = swarm_config.start_cells(free, 3)
    order = HilbertIndexer(free).cells
    assert cells.tolist() == order[[0, 5, 10]].tolist()
    with pytest.raises(ValueError, match='only 15 free cells'):
        swarm_config.start_cells(free, 16)


def test_the_shipped_params_files_name_only_parameters_their_nodes_declare():
    for path in sorted((ROOT / 'params').glob('*.yaml')):
        swarm_config.check_params_file(path, robots=16)
