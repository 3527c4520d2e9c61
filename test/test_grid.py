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

"""Tests of grid.py: map generation, cell transforms and BFS."""


from collections import deque
import dataclasses

from hilbert_coverage_ros.core import grid
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest


def reference_bfs(free: np.ndarray, start: tuple) -> np.ndarray:
    """Plain queue BFS (the definition) to check grid.bfs_distances against."""
    dist = np.full(free.shape, -1, dtype=np.int64)
    dist[start[1], start[0]] = 0
    queue = deque([start])
    while queue:
        x, y = queue.popleft()
        for dx, dy in grid.ACTION_DELTAS[:4]:
            nx, ny = x + int(dx), y + int(dy)
            if 0 <= nx < free.shape[1] and 0 <= ny < free.shape[0] and free[ny, nx] \
                    and dist[ny, nx] < 0:
                dist[ny, nx] = dist[y, x] + 1
                queue.append((nx, ny))
    return dist


@settings(max_examples=40, deadline=None)
@given(width=st.integers(1, 14), height=st.integers(1, 14), density=st.floats(0.0, 0.45),
       zones=st.integers(0, 3), seed=st.integers(0, 10_000))
def test_generated_maps_are_connected_with_the_requested_obstacles(width, height, density,
                                                                   zones, seed):
    budget = int(round(density * width * height))
    if budget >= width * height:
        return
    m = grid.generate_map(width, height, density, reward_zones=min(zones, width * height - budget),
                          seed=seed)
    assert m.free_mask.shape == (height, width)
    assert grid.free_components(m.free_mask)[1] == 1
    assert np.count_nonzero(~m.free_mask) <= budget
    assert not (m.reward_mask & ~m.free_mask).any()
    assert m.reward_mask.sum() == min(zones, width * height - budget)


def test_generation_hits_the_density_and_is_seeded():
    a = grid.generate_map(32, 32, 0.1, reward_zones=5, seed=3)
    b = grid.generate_map(32, 32, 0.1, reward_zones=5, seed=3)
    c = grid.generate_map(32, 32, 0.1, reward_zones=5, seed=4)
    assert np.count_nonzero(~a.free_mask) == round(0.1 * 32 * 32)
    assert (a.free_mask == b.free_mask).all() and (a.reward_mask == b.reward_mask).all()
    assert (a.free_mask != c.free_mask).any()
    # Rectangles as well as single cells: some obstacle has an obstacle 4-neighbour.
    blocked = ~a.free_mask
    assert (blocked[:, 1:] & blocked[:, :-1]).any()


@pytest.mark.parametrize('kwargs, field', [
    ({'obstacle_density': 1.0}, 'obstacle_density'),
    ({'obstacle_density': -0.1}, 'obstacle_density'),
    ({'width': 0}, 'width'),
    ({'height': -3}, 'height'),
    ({'reward_zones': 99}, 'reward_zones'),
    ({'reward_zones': -1}, 'reward_zones'),
    ({'resolution': 1e-300}, 'resolution'),
    ({'resolution': 0.0}, 'resolution'),
    ({'resolution': float('inf')}, 'resolution'),
    ({'origin': (1e308, 0.0)}, 'origin x'),
    ({'origin': (0.0, float('nan'))}, 'origin y'),
])
def test_bad_generation_arguments_raise(kwargs, field):
    args = {'width': 8, 'height': 8, 'obstacle_density': 0.1, 'reward_zones': 2}
    args.update(kwargs)
    with pytest.raises(ValueError, match=field):
        grid.generate_map(**args)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 1000), size=st.integers(2, 9))
def test_bfs_matches_the_definition(seed, size):
    m = grid.generate_map(size, size, 0.3, reward_zones=0, seed=seed)
    cells = np.argwhere(m.free_mask)[:, ::-1]
    start, goal = tuple(cells[0]), tuple(cells[-1])
    expected = reference_bfs(m.free_mask, start)
    assert (grid.bfs_distances(m.free_mask, start) == expected).all()
    path = grid.bfs_path(m.free_mask, start, goal)
    assert len(path) == expected[goal[1], goal[0]] + 1
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    assert (np.abs(np.diff(path, axis=0)).sum(axis=1) == 1).all()
    assert m.free_mask[path[:, 1], path[:, 0]].all()


def test_bfs_rejects_blocked_and_unreachable_cells():
    free = np.array([[True, False, True]])
    with pytest.raises(ValueError, match='not reachable'):
        grid.bfs_path(free, (0, 0), (2, 0))
    with pytest.raises(ValueError, match='start'):
        grid.bfs_distances(free, (1, 0))
    assert grid.bfs_distances(free, (0, 0)).tolist() == [[0, -1, -1]]


def test_cell_point_round_trip():
    cells = np.array([[0, 0], [3, 7]])
    points = grid.cell_to_point(cells, 0.5, (1.0, -2.0))
    assert np.allclose(points[1], (1.0 + 3.5 * 0.5, -2.0 + 7.5 * 0.5))
    assert (grid.point_to_cell(points, 0.5, (1.0, -2.0)) == cells).all()


def test_far_points_lie_in_far_cells_and_non_finite_ones_in_none():
    with np.errstate(all='raise'):  # before: 'invalid value encountered in cast', garbage out
        cells = grid.point_to_cell(np.array([[1e308, -1e308], [3.0, 1.0]]), 1e-4)
    assert cells[0].tolist() == [2 ** 62, -2 ** 62] and cells[1].tolist() == [30000, 10000]
    with pytest.raises(ValueError, match='finite'):
        grid.point_to_cell(np.array([[np.nan, 0.0]]), 1.0)


def test_waypoints_detour_onto_the_crossing_line_of_a_door_off_the_centre_line():
    free = np.ones((2, 2), dtype=bool)
    plain = grid.GridMap(free_mask=free, reward_mask=~free, resolution=2.0, origin=(10.0, 20.0))
    path = [[0, 0], [1, 0], [1, 1], [0, 1]]
    centres = np.array([[11.0, 21.0], [13.0, 21.0], [13.0, 23.0], [11.0, 23.0]])
    assert grid.waypoints(plain, path).tolist() == centres.tolist()
    doors = dataclasses.replace(plain, crossing_east=np.array([[0.5], [0.0]]),
                                crossing_north=np.array([[0.0, -0.75]]))
    points = grid.waypoints(doors, path)
    assert points.tolist() == [[11.0, 21.0], [11.0, 21.5], [13.0, 21.5], [13.0, 21.0],
                               [12.25, 21.0], [12.25, 23.0], [13.0, 23.0], [11.0, 23.0]]
    back = grid.waypoints(doors, path[::-1])  # the same door, driven the other way
    assert back[-4:].tolist() == [[13.0, 21.0], [13.0, 21.5], [11.0, 21.5], [11.0, 21.0]]
    assert grid.waypoints(doors, [[0, 0], [1, 1]]).tolist() == [[11.0, 21.0], [13.0, 23.0]]
    with pytest.raises(ValueError, match='half a cell'):
        dataclasses.replace(plain, crossing_east=np.array([[1.0], [0.0]]))
    with pytest.raises(ValueError, match='shape'):
        dataclasses.replace(plain, crossing_north=np.zeros((2, 2)))


@settings(max_examples=200, deadline=None)
@given(x=st.floats(allow_nan=False, allow_infinity=False),
       y=st.floats(allow_nan=False, allow_infinity=False),
       resolution=st.sampled_from([0.05, 1.0, 2.0]),
       origin=st.sampled_from([(0.0, 0.0), (-3.5, 1.25)]))
def test_point_cell_is_point_to_cell_of_one_point(x, y, resolution, origin):
    """The scalar cell of a point (far ones saturated at 2**62) is the array one."""
    expected = grid.point_to_cell(np.array([[x, y]]), resolution, origin)[0].tolist()
    assert list(grid.point_cell(x, y, resolution, origin)) == expected


def test_point_cell_refuses_a_non_finite_point():
    with pytest.raises(ValueError, match='finite'):
        grid.point_cell(0.0, float('nan'), 1.0)
