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

"""nav2 keep-out masks: loading, blocked cells, the raster test, nodes and CLIs that take one."""

import json

from hilbert_coverage_ros import fidelity, orchestrator, spot_experiment
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.map_files import OccupancyImage, save_occupancy
from hilbert_coverage_ros.nodes.common import map_from_params, MapParams
from hilbert_coverage_ros.robots import keep_out, keepout_mask, safety
from hilbert_coverage_ros.robots.keepout_mask import KeepOutMask, load_keepout_mask
import numpy as np
import pytest


def write_mask(path, box, resolution, origin, shape):
    """Write a nav2 mask whose occupied pixels are those inside box (x0, y0, x1, y1) m."""
    centres_x = origin[0] + (np.arange(shape[1]) + 0.5) * resolution
    centres_y = origin[1] + (np.arange(shape[0]) + 0.5) * resolution
    inside = ((centres_x[None, :] > box[0]) & (centres_x[None, :] < box[2])
              & (centres_y[:, None] > box[1]) & (centres_y[:, None] < box[3]))
    save_occupancy(OccupancyImage(free=~inside, occupied=inside, resolution=resolution,
                                  origin=origin), path)
    return path


def open_map(width, height, resolution=1.0, origin=(0.0, 0.0)):
    free = np.ones((height, width), dtype=bool)
    return grid.GridMap(free_mask=free, reward_mask=np.zeros_like(free),
                        resolution=resolution, origin=origin)


@pytest.mark.parametrize('margin', [0.0, 0.2, 0.45, 1.3])
def test_a_mask_at_its_own_resolution_and_origin_blocks_the_cells_of_its_rectangle(
        tmp_path, margin):
    # Mask pixels of 0.1 m from (-1.3, 0.7); the map's cells are 1 m from (0, 0).
    box = (2.2, 3.0, 4.0, 4.6)  # pixel-aligned: x from -1.3 + 35 * 0.1, y from 0.7 + 23 * 0.1
    path = write_mask(tmp_path / 'mask.yaml', box, 0.1, (-1.3, 0.7), (70, 90))
    mask = load_keepout_mask(path, margin)
    assert mask.resolution == 0.1 and mask.origin == (-1.3, 0.7)
    world = open_map(10, 8)
    expected = keep_out.zone_cells(world, safety.KeepOutZone.rectangle(
        *box, margin=margin + mask.slack_m))
    assert (mask.blocked_cells(world) == expected).all()
    assert expected[3:5, 2:4].all()  # the cells under the box, at least
    coverable = map_from_params(MapParams(map_width_cells=10, map_height_cells=8,
                                          map_obstacle_density=0.0, map_cell_size_m=1.0,
                                          keep_out_mask=str(path), keep_out_margin_m=margin))
    assert (coverable.free_mask == ~expected).all()


def test_the_raster_test_holds_the_margin_and_errs_by_at_most_its_slack():
    keep = np.zeros((60, 80), dtype=bool)
    keep[20:36, 30:50] = True  # x 2.5 .. 4.5, y 1.5 .. 2.3 at 0.05 m from (1, 0.5)
    mask = KeepOutMask(keep, 0.05, (1.0, 0.5), margin=0.3)
    exact = safety.KeepOutZone.rectangle(2.5, 1.5, 3.5, 2.3, margin=0.3)
    loose = safety.KeepOutZone.rectangle(2.5, 1.5, 3.5, 2.3, margin=0.3 + mask.slack_m)
    rng = np.random.default_rng(1)
    points = rng.uniform(0.0, 6.0, (20000, 2))
    ends = points + rng.uniform(-1.5, 1.5, points.shape)
    inside = mask.contains(points)
    assert (inside >= exact.contains(points)).all() and (inside <= loose.contains(points)).all()
    hits = mask.hits_segments(points, ends)
    assert (hits >= exact.hits_segments(points, ends)).all()
    assert (hits <= loose.hits_segments(points, ends)).all()
    assert mask.inside([[3.0, 2.0], [2.45, 2.0]]).tolist() == [True, False]
    assert mask.clearance_m([[3.0, 2.0], [3.0, 3.3]]) == pytest.approx([0.0, 1.0], abs=0.04)
    # A path along the margin's edge passes, one grazing the zone does not.
    assert safety.keep_out_violation([[1.0, 2.9], [5.0, 2.9]], [mask]) is None
    assert safety.keep_out_violation([[1.0, 2.5], [5.0, 2.5]], [mask]) == 1


def test_a_bad_mask_is_one_clear_error(tmp_path):
    with pytest.raises(ValueError, match="keep_out_mask: map YAML '.*nope.yaml' does not exist"):
        keepout_mask.keep_out_zones('', str(tmp_path / 'nope.yaml'), 0.3)
    (tmp_path / 'bad.yaml').write_text('image: bad.pgm\nresolution: -1\norigin: [0, 0, 0]\n')
    with pytest.raises(ValueError, match='keep_out_mask: .*resolution'):
        MapParams(keep_out_mask=str(tmp_path / 'bad.yaml'))
    assert keepout_mask.keep_out_zones('0 0 1 1', '', 0.3)[0].name == 'keep_out_0'


def test_every_cli_refuses_a_bad_mask_in_one_line_with_exit_2(tmp_path, capsys):
    missing = str(tmp_path / 'missing.yaml')
    assert orchestrator.main(['--no-bag', '--keepout-mask', missing]) == 2
    err = capsys.readouterr().err
    assert err.startswith('swarm: --keepout-mask: map YAML') and err.count('\n') == 1
    assert spot_experiment.main(['--out', str(tmp_path / 'o'), '--keepout-mask', missing]) == 2
    err = capsys.readouterr().err
    assert err.startswith('spot_experiment: error: --keepout-mask') and err.count('\n') == 1
    assert fidelity.main([str(tmp_path), '--keepout-mask', missing]) == 2
    err = capsys.readouterr().err
    assert err.startswith('fidelity: error:') and err.count('\n') == 1


def test_the_bridge_drops_a_trajectory_into_the_mask_and_keeps_running(tmp_path):
    from test_node_spot_bridge import Graph

    path = write_mask(tmp_path / 'mask.yaml', (4.0, 0.0, 5.0, 2.0), 0.05, (2.0, -1.0), (80, 100))
    graph = Graph(keep_out_mask=str(path), keep_out_margin_m=0.2)
    graph.executor.spin_for(0.1)
    graph.send(graph.plan([[1.0, 1.0], [7.0, 1.0]])[1])
    assert graph.commands == [] and 'keep-out zone' in graph.warnings()[-1]
    graph.send(graph.plan([[1.0, 1.0], [3.4, 1.0]])[1], seconds=1.0)  # 0.6 m short of it
    assert len(graph.commands) == 1
    assert graph.statuses()['spot_bridge/keep_out']['values'] == {'zones': '1', 'drops': '1'}


def test_the_simulated_robot_never_enters_its_mask(tmp_path):
    from test_node_kinematic_sim import Graph

    path = write_mask(tmp_path / 'mask.yaml', (3.0, 2.0, 4.0, 4.0), 0.1, (0.0, 0.0), (60, 60))
    graph = Graph(keep_out_mask=str(path), keep_out_margin_m=0.2)
    graph.send([[1.0, 3.0], [7.0, 3.0]])  # straight through it
    graph.executor.spin_for(6.0)
    assert graph.warned('keep-out zone')
    truth = np.array([graph.pose(m) for m in graph.truth])
    mask = load_keepout_mask(path, 0.2)
    assert len(truth) > 50 and not mask.contains(truth).any()
    with pytest.raises(ValueError, match='lies in keep-out zone keep_out_mask mask.yaml'):
        Graph(keep_out_mask=str(path), start_x_m=3.5)


def tiny_floor_plan(directory):
    """
    Write a 10 m x 6 m room at 0.1 m with a wall at x = 6 m, open only by a door at y 0.4 .. 1.6 m.

    As 2 m cells: 5 x 3, the wall closing the borders between columns 2 and 3 but in row 0.
    Its mask (0.05 m pixels, another origin) covers cell (2, 1).
    """
    free = np.ones((60, 100), dtype=bool)
    occupied = np.zeros_like(free)
    occupied[[0, -1], :] = occupied[:, [0, -1]] = True
    occupied[:, 59:61] = True
    occupied[4:16, 59:61] = False
    free &= ~occupied
    save_occupancy(OccupancyImage(free=free, occupied=occupied, resolution=0.1,
                                  origin=(0.0, 0.0)), directory / 'room.yaml')
    mask = write_mask(directory / 'room_keepout.yaml', (4.0, 2.0, 6.0, 4.0), 0.05,
                      (-0.5, -0.25), (140, 220))
    return directory / 'room.yaml', mask


def test_a_swarm_on_a_fine_plan_covers_every_cell_outside_the_mask_and_never_enters_it(
        tmp_path, capsys):
    from hilbert_coverage_ros.swarm import config as swarm_config
    from hilbert_coverage_ros.swarm.config import SwarmConfig
    from hilbert_coverage_ros.swarm.sim_run import run_sim

    plan, mask_path = tiny_floor_plan(tmp_path)
    world = map_from_params(MapParams(map_yaml=str(plan)))
    coverable = map_from_params(MapParams(map_yaml=str(plan), keep_out_mask=str(mask_path)))
    assert world.free_mask.shape == (3, 5) and world.free_mask.all()
    assert coverable.free_mask.sum() == 14 and not coverable.free_mask[1, 2]
    assert not coverable.open_east[1:, 2].any() and coverable.open_east[0, 2]  # the door
    cfg = SwarmConfig(robots=2, params_file=swarm_config.default_params_file(),
                      max_sim_time_s=400.0, bag=tmp_path / 'bag', map_yaml=str(plan),
                      keepout_mask=str(mask_path), policy='baseline:hilbert_sweep')
    result, observer = run_sim(cfg)
    assert result.covered and result.coverage_ratio == 1.0 and result.callback_errors == 0
    assert result.summary()['coverable_cells'] == 14
    assert sum(row['cells_first_visited'] for row in result.rows) == 14
    assert fidelity.main([str(tmp_path / 'bag'), '--json', '--keepout-mask', str(mask_path),
                          '--floor-plan', str(plan), '--plot', str(tmp_path / 'plots')]) == 0
    check = json.loads(capsys.readouterr().out)['keepout_mask']
    assert check['poses'] > 200 and check['poses_inside'] == 0
    assert check['min_clearance_m'] > 0.3  # the bridge's margin
    assert (tmp_path / 'plots' / 'paths_floor_plan.png').read_bytes()[:4] == b'\x89PNG'
    from hilbert_coverage_ros.swarm.plot import swarm_backdrop, write_plot
    backdrop = swarm_backdrop(cfg)
    assert backdrop.floor.resolution == 0.1 and backdrop.mask.resolution == 0.05
    write_plot(observer, tmp_path / 'paths.png', backdrop)
    assert (tmp_path / 'paths.png').read_bytes()[:4] == b'\x89PNG'


def test_keepout_mask_reaches_every_node_of_the_swarm_and_the_spot_trial(tmp_path):
    from hilbert_coverage_ros.swarm.config import overlay_sections, overrides_for
    from swarm_fakes import config

    path = write_mask(tmp_path / 'm.yaml', (2.0, 2.0, 4.0, 4.0), 0.1, (0.0, 0.0), (80, 80))
    args = orchestrator.build_parser().parse_args(
        ['--params', str(config(tmp_path).params_file), '--no-bag', '--keepout-mask',
         str(path)])
    sections = overlay_sections(orchestrator.config_from_args(args))
    for fqn in ('/robot_3/planner', '/robot_3/spot_bridge', '/robot_3/kinematic_sim',
                '/coverage_monitor'):
        assert overrides_for(sections, fqn)['keep_out_mask'] == str(path.resolve())
    trial = spot_experiment.SpotTrial(map_yaml='plan.yaml', keepout_mask=str(path))
    run = trial.config('baseline:hilbert_sweep', 1, None)
    assert (run.map_yaml, run.keepout_mask) == ('plan.yaml', str(path))


def test_the_spot_trial_runs_on_a_fine_plan_with_its_mask(tmp_path, capsys):
    from hilbert_coverage_ros.swarm.config import default_params_file

    plan, mask_path = tiny_floor_plan(tmp_path)
    code = spot_experiment.main(['--params', str(default_params_file()), '--map', str(plan),
                                 '--keepout-mask', str(mask_path), '--runs', '1', '--methods',
                                 'Hilbert sweep', '--out', str(tmp_path / 'exp'),
                                 '--max-sim-time', '400'])
    out = capsys.readouterr().out
    assert code == 0 and '| Hilbert sweep | 1/1 |' in out
    assert '`room.yaml` as 14 coverable 2 m cells outside the keep-out mask' in out
