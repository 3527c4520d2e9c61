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

"""Tests of core/coarsen.py: fine maps as the grid of robot-sized cells robots cover."""

import math
import time

from hilbert_coverage_ros import orchestrator
from hilbert_coverage_ros.core import coarsen, map_files
from hilbert_coverage_ros.core import grid as grid_module
from hilbert_coverage_ros.core.coarsen import CoarsenSettings, load_coverage_map
from hilbert_coverage_ros.core.floor_plan import FloorPlanSpec, render_floor_plan
from hilbert_coverage_ros.core.grid import generate_map
from hilbert_coverage_ros.core.map_files import OccupancyImage
from hilbert_coverage_ros.nodes.common import map_from_params, MapParams
import numpy as np
import pytest

ORIGIN = (-12.34, 5.67)  # m, not a multiple of the cell or the pixel


class Drawing:
    """A fine map drawn in metres (map frame): all free, then boxes occupied or unknown."""

    def __init__(self, width_m, height_m, resolution=0.05, origin=ORIGIN):
        self.r, self.origin = resolution, origin
        shape = (math.floor(height_m / resolution + 1e-9), math.floor(width_m / resolution + 1e-9))
        self.free = np.ones(shape, dtype=bool)
        self.occupied = np.zeros(shape, dtype=bool)
        rows, cols = np.indices(shape)
        self.x = origin[0] + (cols + 0.5) * resolution  # pixel centres
        self.y = origin[1] + (rows + 0.5) * resolution

    def box(self, x0, y0, x1, y1, what='occupied'):
        """Mark the pixels whose centres lie in a box given relative to the origin."""
        inside = ((self.x >= self.origin[0] + x0) & (self.x < self.origin[0] + x1)
                  & (self.y >= self.origin[1] + y0) & (self.y < self.origin[1] + y1))
        self.free[inside] = what == 'free'
        self.occupied[inside] = what == 'occupied'
        return self

    def image(self, reward_zones=()):
        return OccupancyImage(free=self.free.copy(), occupied=self.occupied.copy(),
                              resolution=self.r, origin=self.origin, reward_zones=reward_zones)


def wall_with_door(door_width, door_middle_y, resolution=0.05, thickness=0.1):
    """Two 2 m x 2 m cells side by side (a 4 m x 2 m map), a wall at x = 2 m with a door."""
    drawing = Drawing(4.0, 2.0, resolution)
    drawing.box(2.0 - thickness / 2, 0.0, 2.0 + thickness / 2, 2.0)
    if door_width:
        drawing.box(2.0 - thickness, door_middle_y - door_width / 2, 2.0 + thickness,
                    door_middle_y + door_width / 2, 'free')
    return drawing


@pytest.mark.parametrize('resolution', [0.03, 0.04, 0.05])
@pytest.mark.parametrize('width, middle, is_open', [
    (1.0, 1.0, True),  # wide, on the centre line y = 1 m
    (1.2, 1.15, True),  # 0.15 m off the line: 0.45 m from the nearer jamb, still on it
    (1.0, 1.5, True),  # wide, but the centre line runs along its jamb: crossed off the line
    (0.8, 0.7, True),  # off the line, its clear band 0.65-0.75 m a pixel or two wide
    (1.0, 0.3, False),  # its clear band 0.15-0.45 m: too close to robots in the cell below
    (0.6, 1.0, False),  # narrower than 2 x 0.35 m: a wall
    (0.6, 1.5, False),  # the same off the line
    (0.0, 1.0, False),  # no door
])
def test_a_door_opens_the_border_only_when_the_robot_passes_it_clear_of_its_jambs(
        resolution, width, middle, is_open):
    grid = coarsen.coarsen(wall_with_door(width, middle, resolution).image())
    assert grid.resolution == 2.0 and grid.origin == ORIGIN
    assert grid.free_mask.shape == (1, 2)
    assert bool(grid.borders.east[0, 0]) is is_open
    # Closed: two cells the robot cannot pass between, only one (the largest, the first) stays.
    assert grid.free_mask.tolist() == [[True, is_open]]
    crossing = 1.0 + float(grid.crossing_east[0, 0])  # m above the origin, on the wall
    radius = CoarsenSettings().robot_radius_m
    if not is_open:
        assert crossing == 1.0
    elif abs(middle - 1.0) <= width / 2 - radius - 2 * resolution:
        assert crossing == 1.0  # the centre line is clear: no detour
    else:  # through the door, at least the radius from both jambs (a pixel's rounding)
        assert middle - width / 2 + radius - resolution <= crossing
        assert crossing <= middle + width / 2 - radius + resolution
        centre = np.array(ORIGIN) + 1.0
        assert grid_module.waypoints(grid, [[0, 0], [1, 0]]) == pytest.approx(np.array(
            [centre, centre + [0, crossing - 1], centre + [2, crossing - 1], centre + [2, 0]]))


def test_a_crossing_line_keeps_clear_of_robots_parked_in_the_cells_beside_it():
    from hilbert_coverage_ros.robots.keep_apart import MIN_SEPARATION_M

    assert coarsen.CROSSING_CLEARANCE_M > MIN_SEPARATION_M
    reach = 2.0 - coarsen.CROSSING_CLEARANCE_M  # m off the centre line, 2 m cells
    near = coarsen.coarsen(wall_with_door(0.8, 1.0 + reach - 0.05).image())
    assert near.borders.east.all() and abs(near.crossing_east[0, 0]) <= reach
    far = coarsen.coarsen(wall_with_door(0.8, 1.0 + reach + 0.4).image())  # band beyond reach
    assert not far.borders.east.any()


def test_a_door_is_crossed_at_the_middle_of_its_clear_band():
    grid = coarsen.coarsen(wall_with_door(1.0, 1.2, 0.02).image())  # clear at 1.05-1.35 m
    assert 1.0 + grid.crossing_east[0, 0] == pytest.approx(1.2, abs=0.03)


def test_a_thin_wall_closes_the_border_between_two_free_cells():
    drawing = Drawing(6.0, 4.0).box(3.95, 0.0, 4.05, 2.0)  # 0.1 m thick, the lower row only
    grid = coarsen.coarsen(drawing.image())
    assert grid.free_mask.all()  # the cells beside the wall: centres 0.95 m from it
    assert grid.borders.east.tolist() == [[True, False], [True, True]]
    assert grid.borders.north.all()  # the robot goes round through the upper row


def test_a_cell_whose_centre_is_within_the_radius_of_a_wall_is_not_coverable():
    for gap, coverable in ((0.30, False), (0.45, True)):
        # A 0.3 m x 0.3 m pillar `gap` metres above the middle cell's centre (3 m, 1 m).
        drawing = Drawing(6.0, 2.0).box(2.85, 1.0 + gap, 3.15, 1.3 + gap)
        grid = coarsen.coarsen(drawing.image())
        assert grid.free_mask[0, 1] == coverable
        assert grid.free_mask[0, 0]  # the others far from it
    settings = CoarsenSettings(robot_radius_m=0.2)  # a smaller robot stands there
    assert coarsen.coarsen(Drawing(6.0, 2.0).box(2.85, 1.3, 3.15, 1.6).image(),
                           settings).free_mask.all()


def test_unknown_is_never_free():
    # A quarter of the cell unknown: 0.75 free, coverable at 0.7, not at 0.8; occupied the same.
    for what in ('unknown', 'occupied'):
        drawing = Drawing(2.0, 2.0).box(0.0, 1.5, 2.0, 2.0, what)
        assert coarsen.coarsen(drawing.image(), CoarsenSettings(min_free_fraction=0.7)).free_mask
        with pytest.raises(ValueError, match='no 2 m cell'):
            coarsen.coarsen(drawing.image(), CoarsenSettings(min_free_fraction=0.8))
    # An unmapped strip between two free cells is a wall; an unmapped blob near a centre blocks it.
    strip = Drawing(4.0, 2.0).box(1.9, 0.0, 2.1, 2.0, 'unknown')
    assert not coarsen.coarsen(strip.image()).borders.east.any()
    blob = Drawing(4.0, 2.0).box(2.6, 0.9, 2.8, 1.1, 'unknown')  # 0.2 m from (3 m, 1 m)
    assert coarsen.coarsen(blob.image()).free_mask.tolist() == [[True, False]]
    nothing = Drawing(4.0, 2.0).box(0.0, 0.0, 4.0, 2.0, 'unknown')
    with pytest.raises(ValueError, match='coverable'):
        coarsen.coarsen(nothing.image())


def test_a_speck_of_noise_blocks_nothing_but_a_post_is_driven_round():
    speck = Drawing(4.0, 2.0).box(1.95, 0.95, 2.05, 1.05)  # 2 x 2 pixels on the centre line
    grid = coarsen.coarsen(speck.image())
    assert grid.borders.east.all() and grid.crossing_east[0, 0] == 0.0
    nav2_rule = CoarsenSettings(speck_area_m2=0.0)
    detour = coarsen.coarsen(speck.image(), nav2_rule).crossing_east[0, 0]
    assert abs(detour) >= 0.05 + 0.35 - 0.05  # nav2's rule: the speck is a post (+- a pixel)
    post = Drawing(4.0, 2.0).box(1.9, 0.9, 2.1, 1.1)  # 0.2 m x 0.2 m: an obstacle
    # Driven round 0.45 m off the line or more: too near robots in the cells beside.
    assert not coarsen.coarsen(post.image()).borders.east.any()
    wall = Drawing(4.0, 2.0).box(1.9, 0.0, 2.1, 1.6)  # 0.4 m free at the top: too narrow
    assert not coarsen.coarsen(wall.image()).borders.east.any()


def test_the_partial_last_column_counts_what_lies_beyond_the_image_as_unknown():
    half = coarsen.coarsen(Drawing(5.0, 2.0).image())  # last column 1 m of 2: half free
    assert half.free_mask.tolist() == [[True, True, False]]
    most = coarsen.coarsen(Drawing(5.6, 2.0).image())  # 1.6 m, centre 0.6 m inside the image
    assert most.free_mask.tolist() == [[True, True, True]]
    short = coarsen.coarsen(Drawing(5.3, 2.0).image())  # centre 0.3 m from the image's edge
    assert short.free_mask.tolist() == [[True, True, False]]


def test_only_the_largest_reachable_component_stays_and_reward_zones_follow_their_cells():
    drawing = Drawing(10.0, 2.0).box(3.95, 0.0, 4.05, 2.0)  # 2 cells | 3 cells
    image = drawing.image(reward_zones=((10, 10), (150, 20), (9999, 0)))
    grid = coarsen.coarsen(image)
    assert grid.free_mask.tolist() == [[False, False, True, True, True]]
    assert grid.reward_mask.tolist() == [[False, False, False, True, False]]  # (10, 10) pruned
    assert not grid.borders.east[0, :2].any()


def test_settings_are_checked_by_name():
    for kwargs, name in (({'cell_size_m': 0.0}, 'cell_size_m'),
                         ({'min_free_fraction': 1.0}, 'min_free_fraction'),
                         ({'robot_radius_m': 101.0}, 'robot_radius_m'),
                         ({'robot_radius_m': float('nan')}, 'robot_radius_m'),
                         ({'speck_area_m2': -1.0}, 'speck_area_m2')):
        with pytest.raises(ValueError, match=name):
            CoarsenSettings(**kwargs)
    with pytest.raises(ValueError, match='finer than'):
        coarsen.coarsen(Drawing(4.0, 4.0, resolution=2.0).image())


def test_a_coarse_map_file_loads_unchanged(tmp_path):
    world = generate_map(7, 5, 0.2, reward_zones=3, seed=4, resolution=2.0, origin=(1.5, -3.0))
    map_files.save_map(world, tmp_path / 'coarse.yaml')
    grid = load_coverage_map(tmp_path / 'coarse.yaml')
    assert (grid.free_mask == world.free_mask).all()
    assert (grid.reward_mask == world.reward_mask).all() and grid.reward_mask.sum() == 3
    assert grid.resolution == 2.0 and grid.origin == (1.5, -3.0)
    assert grid.open_east is None and grid.open_north is None
    # Coarser than the cell: as it is.
    coarser = generate_map(4, 4, 0.1, reward_zones=0, seed=1, resolution=3.0)
    map_files.save_map(coarser, tmp_path / 'coarser.yaml')
    assert (load_coverage_map(tmp_path / 'coarser.yaml').free_mask == coarser.free_mask).all()


def test_a_fine_map_file_is_coarsened_and_a_changed_file_loaded_again(tmp_path):
    path = tmp_path / 'fine.yaml'
    map_files.save_occupancy(wall_with_door(1.0, 1.0).image(), path)
    first = load_coverage_map(path)
    assert first.free_mask.tolist() == [[True, True]] and first is load_coverage_map(path)
    with pytest.raises(ValueError, match='read-only'):
        first.free_mask[0, 0] = False  # shared by every node of an embedded run
    map_files.save_occupancy(wall_with_door(0.5, 1.0, thickness=0.2).image(), path)
    assert load_coverage_map(path).free_mask.tolist() == [[True, False]]
    one_pixel_cells = load_coverage_map(path, CoarsenSettings(cell_size_m=0.05))
    assert one_pixel_cells.free_mask.shape == (40, 80) and one_pixel_cells.open_east is None


def test_map_params_coarsen_a_loaded_map(tmp_path):
    path = tmp_path / 'fine.yaml'
    map_files.save_occupancy(Drawing(8.0, 4.0).box(3.9, 0.0, 4.1, 4.0).image(), path)
    grid = map_from_params(MapParams(map_yaml=str(path)))
    assert grid.free_mask.shape == (2, 4) and grid.free_mask.sum() == 4
    metre_cells = map_from_params(MapParams(map_yaml=str(path), map_cell_size_m=1.0))
    assert metre_cells.free_mask.sum() == 16
    with pytest.raises(ValueError, match='coverable'):  # no centre 1.05 m from the wall and edges
        map_from_params(MapParams(map_yaml=str(path), map_robot_radius_m=1.05))
    with pytest.raises(ValueError, match='map_min_free_fraction'):
        map_from_params(MapParams(map_yaml=str(path), map_min_free_fraction=1.0))


def test_a_rotated_map_is_refused_with_one_line(tmp_path, capsys):
    path = tmp_path / 'yaw.yaml'
    map_files.save_occupancy(Drawing(4.0, 2.0).image(), path)
    path.write_text(path.read_text().replace('origin: [-12.34, 5.67, 0.0]',
                                             'origin: [-12.34, 5.67, 0.5]'))
    with pytest.raises(ValueError, match='yaw'):
        load_coverage_map(path)
    assert orchestrator.main(['--map', str(path), '--no-bag', '--no-plot']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'yaw' in err and 'Traceback' not in err


def test_a_1000_by_1700_pixel_map_loads_and_coarsens_well_under_a_second(tmp_path):
    spec = FloorPlanSpec(width_m=50.0, height_m=29.0, resolution=0.03, margin_m=0.5)
    map_files.save_occupancy(render_floor_plan(spec).image, tmp_path / 'big.yaml')
    best = math.inf
    for radius in (0.35, 0.3, 0.25):  # new settings each time: no grid kept from before
        start = time.perf_counter()
        grid = load_coverage_map(tmp_path / 'big.yaml', CoarsenSettings(robot_radius_m=radius))
        best = min(best, time.perf_counter() - start)
    assert grid.free_mask.shape == (15, 26) and grid.free_mask.sum() > 100
    assert best < 1.0, f'{best:.2f} s'  # the bench measures it: about 0.2 s on 2 cores


def test_a_robot_passes_a_door_off_the_centre_line_through_the_door(tmp_path):
    from hilbert_coverage_ros.swarm import config as swarm_config
    from hilbert_coverage_ros.swarm.config import SwarmConfig
    from hilbert_coverage_ros.swarm.sim_run import run_sim

    drawing = Drawing(4.0, 4.0, origin=(0.0, 0.0))
    drawing.box(1.95, 0.0, 2.05, 4.0)  # a wall between the west and east columns of cells
    drawing.box(1.9, 0.9, 2.1, 1.9, 'free')  # its door, off both rows' centre lines (1 m, 3 m)
    map_files.save_occupancy(drawing.image(), tmp_path / 'plan.yaml')
    grid = load_coverage_map(tmp_path / 'plan.yaml')
    assert grid.free_mask.all() and grid.borders.east.any()
    assert (grid.crossing_east[grid.borders.east] != 0.0).all()  # the door's border only
    cfg = SwarmConfig(robots=1, params_file=swarm_config.default_params_file(),
                      max_sim_time_s=300.0, bag=None, map_yaml=str(tmp_path / 'plan.yaml'),
                      policy='baseline:hilbert_sweep')
    result, observer = run_sim(cfg)
    assert result.covered and result.coverage_ratio == 1.0 and result.callback_errors == 0
    track = np.array(observer.tracks[0].xy)
    over_the_wall = track[np.abs(track[:, 0] - 2.0) < 0.15]
    assert len(over_the_wall) > 0  # it went from one column to the other, through the door
    assert ((over_the_wall[:, 1] > 0.9 + 0.25) & (over_the_wall[:, 1] < 1.9 - 0.25)).all()
