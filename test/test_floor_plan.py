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

"""Tests of core/floor_plan.py, and of the coarse grid of its plans against their ground truth."""

import dataclasses
import math

from hilbert_coverage_ros.core import floor_plan, map_files
from hilbert_coverage_ros.core.coarsen import coarsen, CoarsenSettings
from hilbert_coverage_ros.core.floor_plan import FloorPlanSpec, render_floor_plan
import numpy as np
import pytest
from scipy import ndimage

RADIUS = CoarsenSettings().robot_radius_m


def centres(plan, shape=None):
    """Return the map-frame x and y of every pixel centre of the plan's image."""
    rows, cols = np.indices(shape or plan.image.free.shape)
    r = plan.image.resolution
    return plan.image.origin[0] + (cols + 0.5) * r, plan.image.origin[1] + (rows + 0.5) * r


def inside(x, y, box, shrink=0.0):
    """Return where (x, y) lies in the box shrunk by `shrink` on every side."""
    return ((x >= box[0] + shrink) & (x < box[2] - shrink)
            & (y >= box[1] + shrink) & (y < box[3] - shrink))


def test_the_same_seed_draws_the_same_plan_and_another_seed_another():
    a, b = (render_floor_plan(FloorPlanSpec(seed=3)) for _ in range(2))
    assert (a.image.free == b.image.free).all() and a.doors == b.doors
    c = render_floor_plan(FloorPlanSpec(seed=4))
    assert c.doors != a.doors


@pytest.mark.parametrize('resolution', [0.03, 0.05])
def test_a_plan_is_a_building_in_unknown_space_with_thin_walls_and_open_doors(resolution):
    spec = FloorPlanSpec(width_m=20.0, height_m=14.0, resolution=resolution, noise=False,
                         origin=(3.3, -7.1), margin_m=1.5)
    plan = render_floor_plan(spec)
    image = plan.image
    assert image.resolution == resolution and image.origin == (3.3, -7.1)
    assert image.free.shape == (math.ceil(17.0 / resolution), math.ceil(23.0 / resolution))
    x, y = centres(plan)
    building = inside(x, y, plan.building)
    assert image.unknown[~building].all()  # nothing seen outside the outer walls
    assert not image.unknown[building].any()
    for room in plan.rooms:
        assert image.free[inside(x, y, room.box, resolution)].all(), room.name
    for door in plan.doors:
        assert image.free[inside(x, y, door.box, resolution)].all(), door
        x0, y0, x1, y1 = door.box
        thickness = x1 - x0 if door.crossing == 'x' else y1 - y0
        assert floor_plan.WALL_M[0] <= thickness <= floor_plan.WALL_M[1]
    assert 0.05 < image.occupied[building].mean() < 0.15  # walls, nothing else
    assert {r.kind for r in plan.rooms} >= {'corridor', 'room'}


def test_doors_vary_in_width_and_position():
    plan = render_floor_plan(FloorPlanSpec(width_m=30.0, height_m=50.0, seed=1))
    widths = np.array([d.width_m for d in plan.doors])
    assert (widths < 2 * RADIUS).sum() >= 3 and (widths > 2 * RADIUS).sum() >= 20
    assert {d.crossing for d in plan.doors} == {'x', 'y'}
    origin = np.array(plan.image.origin)

    def on_a_line(door):
        lo, hi = door.span()
        axis = 1 if door.crossing == 'x' else 0
        middle = (lo + hi) / 2 - origin[axis]
        return abs(middle / 2.0 - math.floor(middle / 2.0) - 0.5) < 1e-9

    aligned = sum(on_a_line(d) for d in plan.doors)
    assert 5 <= aligned <= len(plan.doors) - 5  # some on a cell's centre line, some off it
    assert len(plan.reachable(2 * RADIUS)) < len(plan.rooms)  # a narrow door shuts rooms out


def test_the_keep_out_mask_is_a_nav2_mask_over_the_largest_room(tmp_path):
    plan = render_floor_plan(FloorPlanSpec(resolution=0.04, seed=2))
    mask = plan.keep_out_mask
    assert mask.free.shape == plan.image.free.shape and mask.origin == plan.image.origin
    assert mask.resolution == plan.image.resolution and not mask.unknown.any()
    x, y = centres(plan)
    assert (mask.occupied == inside(x, y, plan.keep_out_box)).all()
    rooms = [r for r in plan.rooms if r.kind != 'corridor']
    biggest = max(rooms, key=lambda r: (r.box[2] - r.box[0]) * (r.box[3] - r.box[1]))
    kx0, ky0, kx1, ky1 = plan.keep_out_box
    bx0, by0, bx1, by1 = biggest.box
    assert bx0 < kx0 < kx1 < bx1 and by0 < ky0 < ky1 < by1
    map_yaml, mask_yaml = floor_plan.write_floor_plan(plan, tmp_path / 'maps', 'depot')
    assert map_yaml.name == 'depot.yaml' and mask_yaml.name == 'depot_keepout.yaml'
    for path, image in ((map_yaml, plan.image), (mask_yaml, mask)):
        loaded = map_files.load_occupancy(path)
        assert (loaded.free == image.free).all() and (loaded.occupied == image.occupied).all()
        assert loaded.origin == image.origin and loaded.resolution == image.resolution


def test_bad_specs_are_refused_by_name():
    with pytest.raises(ValueError, match='width_m'):
        FloorPlanSpec(width_m=5.0)
    with pytest.raises(ValueError, match='resolution'):
        FloorPlanSpec(resolution=0.5)


def cell_rooms(plan, grid):
    """Return, per coverable cell (row, col), the names of the rooms or doors its centre is in."""
    c = grid.resolution
    out = {}
    for row, col in zip(*np.nonzero(grid.free_mask), strict=True):
        x = grid.origin[0] + (col + 0.5) * c
        y = grid.origin[1] + (row + 0.5) * c
        names = {r.name for r in plan.rooms if inside(x, y, r.box)}
        for door in plan.doors:
            if inside(x, y, door.box):
                names |= set(door.rooms)
        out[(int(row), int(col))] = names
    return out


@pytest.mark.parametrize('seed, resolution', [(0, 0.05), (1, 0.03), (5, 0.04)])
def test_the_coarse_grid_agrees_with_the_ground_truth(seed, resolution):
    spec = FloorPlanSpec(width_m=30.0, height_m=20.0, resolution=resolution, seed=seed)
    plan = render_floor_plan(spec)
    grid = coarsen(plan.image)
    rooms = cell_rooms(plan, grid)
    reachable = plan.reachable(2 * RADIUS)
    # The walls without the noise (the same layout): metres from each pixel to the nearest.
    walls = ~render_floor_plan(dataclasses.replace(spec, noise=False)).image.free
    to_wall = ndimage.distance_transform_edt(~walls) * resolution
    c = grid.resolution
    for (row, col), names in rooms.items():
        assert names, f'cell {(col, row)} lies in no room'  # not in a wall nor outside
        assert names & reachable, f'cell {(col, row)} in {names}: no door the robot passes'
        x, y = grid.origin[0] + (col + 0.5) * c, grid.origin[1] + (row + 0.5) * c
        pixel = (int((y - spec.origin[1]) / resolution), int((x - spec.origin[0]) / resolution))
        assert to_wall[pixel] > RADIUS, (x, y)
    borders = grid.borders
    for dr, dc, open_, crossing in ((0, 1, borders.east, grid.crossing_east),
                                    (1, 0, borders.north, grid.crossing_north)):
        for row, col in zip(*np.nonzero(open_), strict=True):
            a, b = rooms[(row, col)], rooms[(row + dr, col + dc)]
            if a & b:
                continue  # within one room
            # The leg across the border, on the crossing line (off the centre line for a door
            # the line misses).
            x0 = grid.origin[0] + (col + 0.5) * c + dr * crossing[row, col]
            y0 = grid.origin[1] + (row + 0.5) * c + dc * crossing[row, col]
            x1, y1 = x0 + dc * c, y0 + dr * c
            through = [d for d in plan.doors if d.box[0] <= max(x0, x1) and min(x0, x1) <=
                       d.box[2] and d.box[1] <= max(y0, y1) and min(y0, y1) <= d.box[3]]
            assert any(d.width_m > 2 * RADIUS for d in through), ((col, row), a, b)
    assert grid.free_mask.sum() >= 20


def test_a_wide_door_on_a_centre_line_opens_its_border():
    plan = render_floor_plan(FloorPlanSpec(width_m=30.0, height_m=30.0, seed=7, noise=False))
    grid = coarsen(plan.image)
    c, (ox, oy) = grid.resolution, grid.origin
    checked = 0
    for door in plan.doors:
        lo, hi = door.span()
        if door.crossing == 'x':  # a wall along y: cells (k, near) and (k, near + 1)
            near = math.floor((door.centre[0] - ox) / c - 0.5)
            ks = range(math.floor((lo - oy) / c), math.floor((hi - oy) / c) + 1)
            pairs = [((k, near), (k, near + 1), grid.borders.east, oy + (k + 0.5) * c)
                     for k in ks]
        else:  # a wall along x: cells (near, k) and (near + 1, k)
            near = math.floor((door.centre[1] - oy) / c - 0.5)
            ks = range(math.floor((lo - ox) / c), math.floor((hi - ox) / c) + 1)
            pairs = [((near, k), (near + 1, k), grid.borders.north, ox + (k + 0.5) * c)
                     for k in ks]
        for a, b, borders, line in pairs:
            clear = min(line - lo, hi - line) > RADIUS + 0.1
            if clear and grid.free_mask[a] and grid.free_mask[b]:
                assert borders[a], door
                checked += 1
    assert checked >= 3
