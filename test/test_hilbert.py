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

"""Tests of Hilbert indexing, with the PyPI ``hilbertcurve`` package as an independent oracle."""

from hilbert_coverage_ros.core.hilbert import index_to_xy, xy_to_index
from hilbertcurve.hilbertcurve import HilbertCurve
import numpy as np
import pytest


@pytest.mark.parametrize('order', range(1, 17))
def test_indices_match_hilbertcurve_both_directions(order):
    oracle = HilbertCurve(p=order, n=2)
    rng = np.random.default_rng(order)
    points = rng.integers(0, 2 ** order, size=(64, 2))
    expected = oracle.distances_from_points(points.tolist())
    assert xy_to_index(points[:, 0], points[:, 1], order).tolist() == expected
    distances = rng.integers(0, 4 ** order, size=64)
    xs, ys = index_to_xy(distances, order)
    assert np.stack([xs, ys], axis=1).tolist() == oracle.points_from_distances(
        distances.tolist())


@pytest.mark.parametrize('order', range(1, 17))
def test_round_trip(order):
    rng = np.random.default_rng(100 + order)
    distances = rng.integers(0, 4 ** order, size=500)
    given_distances = distances.copy()
    xs, ys = index_to_xy(distances, order)
    given_cells = (xs.copy(), ys.copy())
    assert np.array_equal(xy_to_index(xs, ys, order), distances)
    assert np.array_equal(distances, given_distances)
    assert np.array_equal(xs, given_cells[0]) and np.array_equal(ys, given_cells[1])
    side = 2 ** order
    assert xs.min() >= 0 and ys.min() >= 0 and xs.max() < side and ys.max() < side


@pytest.mark.parametrize('order', range(1, 9))
def test_whole_square_is_a_4_adjacent_permutation(order):
    xs, ys = index_to_xy(np.arange(4 ** order), order)
    cells = np.stack([xs, ys], axis=1)
    assert len(np.unique(ys * 2 ** order + xs)) == 4 ** order
    assert np.all(np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1)
    assert np.array_equal(xy_to_index(xs, ys, order), np.arange(4 ** order))


def test_plain_ints_give_ints_and_arrays_keep_their_shape():
    oracle = HilbertCurve(p=5, n=2)
    index = xy_to_index(3, 17, 5)
    assert type(index) is int and index == oracle.distance_from_point([3, 17])
    x, y = index_to_xy(index, 5)
    assert (type(x), type(y)) == (int, int) and (x, y) == (3, 17)
    grid_y, grid_x = np.mgrid[0:8, 0:8].astype(np.int32)
    indices = xy_to_index(grid_x, grid_y, 3)
    assert indices.shape == (8, 8) and indices.dtype == np.int64
    assert sorted(indices.ravel().tolist()) == list(range(64))
    assert xy_to_index(np.arange(4), 0, 2).tolist() == [
        xy_to_index(int(x), 0, 2) for x in range(4)]
    assert xy_to_index(np.array([], dtype=np.int64), np.array([], dtype=np.int64), 3).size == 0


@pytest.mark.parametrize('order', [0, 17, -1, 2.0, True, None])
def test_bad_order_raises(order):
    with pytest.raises(ValueError, match='order'):
        xy_to_index(0, 0, order)
    with pytest.raises(ValueError, match='order'):
        index_to_xy(0, order)


@pytest.mark.parametrize('x, y, name', [
    (-1, 0, 'x'), (0, -3, 'y'), (16, 0, 'x'), (0, 16, 'y'),
    (np.array([1, 2, 99]), np.array([0, 0, 0]), 'x'),
    (np.array([0.0, 1.0]), np.array([0, 1]), 'x'),
    (np.array([0, 1]), np.array([True, False]), 'y'),
    (1.5, 0, 'x'),
])
def test_bad_coordinates_raise(x, y, name):
    with pytest.raises(ValueError, match=f'^{name} must'):
        xy_to_index(x, y, 4)


@pytest.mark.parametrize('d', [-1, 256, np.array([0, 300]), np.array([1.0]), np.uint64(2 ** 63)])
def test_bad_indices_raise(d):
    with pytest.raises(ValueError, match='^d must'):
        index_to_xy(d, 4)
