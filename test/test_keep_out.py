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

"""Tests of keep_out.py: the cells a keep-out zone blocks, pockets, the coverable map."""

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.robots import keep_out
from hilbert_coverage_ros.robots import safety
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest


def open_map(width, height, resolution=2.0, origin=(0.0, 0.0)):
    free = np.ones((height, width), dtype=bool)
    return GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=resolution,
                   origin=origin)


def blocked(grid_map, text, margin):
    """Return the set of (x, y) cells the zones of `text` take out of `grid_map`."""
    coverable = keep_out.coverable_map(grid_map, safety.parse_keep_out_zones(text, margin))
    ys, xs = np.nonzero(grid_map.free_mask & ~coverable.free_mask)
    return set(zip(xs.tolist(), ys.tolist(), strict=True))


def test_a_zone_over_part_of_a_cell_blocks_that_cell_only():
    world = open_map(4, 4)
    assert blocked(world, '2.5 2.5 3.0 3.0', 0.0) == {(1, 1)}
    assert blocked(world, '3.0 2.5 5.0 3.0', 0.0) == {(1, 1), (2, 1)}  # across a cell border
    # Shifted origin: cell (1, 1) is [-8, -6] x [-8, -6].
    assert blocked(open_map(4, 4, origin=(-10.0, -10.0)), '-7.5 -7.5 -7 -7', 0.0) == {(1, 1)}


def test_a_zone_touching_a_border_blocks_the_neighbour_only_with_a_margin_of_half_a_cell():
    world = open_map(5, 5)
    zone = '4 4 6 6'  # exactly cell (2, 2)
    assert blocked(world, zone, 0.0) == {(2, 2)}
    assert blocked(world, zone, 0.3) == {(2, 2)}  # the neighbours' centres are 1 m away
    assert blocked(world, zone, 0.99) == {(2, 2)}
    ring = {(x, y) for x in (1, 2, 3) for y in (1, 2, 3)}
    assert blocked(world, zone, 1.0) == ring  # centres at the margin: the bridge drops that
    assert blocked(world, zone, 2.9) == ring  # the outer ring is 2 m from the zone


def test_the_margin_reaches_into_the_neighbours_past_half_a_cell():
    world = open_map(5, 5)
    zone = '4.5 4.5 5.5 5.5'  # inside cell (2, 2), 0.5 m from each side of its square
    assert blocked(world, zone, 1.0) == {(2, 2)}  # reach 0.0 m
    assert blocked(world, zone, 1.4) == {(2, 2)}  # reach 0.4 m < 0.5 m
    cross = {(2, 2), (1, 2), (3, 2), (2, 1), (2, 3)}
    assert blocked(world, zone, 1.6) == cross  # 0.6 m: the side neighbours, not the corners
    corners = {(1, 1), (1, 3), (3, 1), (3, 3)}  # 0.71 m away
    assert blocked(world, zone, 1.75) == cross | corners


def test_an_enclosed_pocket_is_blocked_too():
    world = open_map(5, 3)
    # A wall of zone cells along column 1 cuts column 0 off from the larger side.
    assert blocked(world, '2.2 0 3.8 6', 0.0) == {(1, 0), (1, 1), (1, 2), (0, 0), (0, 1),
                                                  (0, 2)}
    # A ring of four zones around cell (2, 1) of a 5 x 3 map leaves it a pocket of one cell.
    ring = '2.2 0 3.8 6; 6.2 0 7.8 6; 4 0 6 1.8; 4 4.2 6 6'
    assert (2, 1) in blocked(world, ring, 0.0)
    # Another free component of the map is not a pocket: a map with a wall has two rooms.
    walled = open_map(5, 3)
    walled.free_mask[:, 2] = False
    assert blocked(walled, '0.5 0.5 1 1', 0.0) == {(0, 0)}
    assert grid.free_components(keep_out.coverable_map(
        walled, safety.parse_keep_out_zones('0.5 0.5 1 1', 0.0)).free_mask)[1] == 2


def test_obstacles_and_reward_zones_of_blocked_cells_and_no_zones():
    world = open_map(4, 4)
    world.free_mask[0, 0] = False
    world.reward_mask[1, 1] = True
    coverable = keep_out.coverable_map(world, safety.parse_keep_out_zones('2 2 4 4', 0.0))
    assert not coverable.reward_mask.any() and not coverable.free_mask[0, 0]
    assert (coverable.resolution, coverable.origin) == (world.resolution, world.origin)
    assert keep_out.coverable_map(world, []) is world
    assert keep_out.coverable_map(world, safety.parse_keep_out_zones('20 20 30 30', 5.0)) \
        .free_mask.sum() == world.free_mask.sum()  # a zone beside the map
    with pytest.raises(ValueError, match='keep_out_zones leave no free cell of the 4x4 map'):
        keep_out.coverable_map(world, safety.parse_keep_out_zones('-1 -1 9 9', 0.0))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), resolution=st.sampled_from([0.5, 1.0, 2.0]),
       margin=st.floats(0.0, 2.0),
       zone=st.tuples(st.floats(-2, 14), st.floats(-2, 14), st.floats(0.05, 6),
                      st.floats(0.05, 6)))
def test_plans_over_coverable_cells_never_touch_a_zone(seed, resolution, margin, zone):
    """The bridge's own check passes every move between 4-adjacent coverable cells."""
    side = int(12 / resolution)
    world = grid.generate_map(side, side, obstacle_density=0.1, reward_zones=0, seed=seed,
                              resolution=resolution)
    x0, y0, w, h = zone
    zones = safety.parse_keep_out_zones(f'{x0} {y0} {x0 + w} {y0 + h}', margin)
    try:
        coverable = keep_out.coverable_map(world, zones).free_mask
    except ValueError:
        return  # the zone leaves nothing to cover
    assert grid.free_components(coverable)[1] == 1  # the generated map is one component
    ys, xs = np.nonzero(coverable)
    cells = np.stack([xs, ys], axis=1)
    for step in ((1, 0), (0, 1)):
        nxt = cells + step
        inside = (nxt[:, 0] < side) & (nxt[:, 1] < side)
        pairs = cells[inside][coverable[nxt[inside, 1], nxt[inside, 0]]]
        a = grid.cell_to_point(pairs, resolution)
        b = grid.cell_to_point(pairs + step, resolution)
        assert not zones[0].hits_segments(a, b).any()
    centres = grid.cell_to_point(cells, resolution)
    assert not zones[0].contains(centres).any()
