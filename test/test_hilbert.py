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

from hilbert_coverage_ros.core.hilbert import count_jumps, curve, HilbertIndexer, index_to_xy
from hilbert_coverage_ros.core.hilbert import xy_to_index
from hilbertcurve.hilbertcurve import HilbertCurve
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
import numpy as np
import pytest


def _diagonal_and_other_steps(cells: np.ndarray):
    steps = np.abs(np.diff(cells, axis=0))
    diagonal = (steps[:, 0] == 1) & (steps[:, 1] == 1)
    other = (steps.sum(axis=1) != 1) & ~diagonal
    return int(diagonal.sum()), int(other.sum())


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


def test_curve_every_rectangle_up_to_40():
    for width in range(1, 41):
        for height in range(1, 41):
            cells = curve(width, height)
            assert cells.shape == (width * height, 2)
            assert tuple(cells[0]) == (0, 0)
            assert cells[:, 0].min() >= 0 and cells[:, 0].max() < width
            assert cells[:, 1].min() >= 0 and cells[:, 1].max() < height
            flat = np.sort(cells[:, 1] * width + cells[:, 0])
            assert np.array_equal(flat, np.arange(width * height))
            longer, shorter = max(width, height), min(width, height)
            expected = int(longer % 2 == 1 and shorter % 2 == 0 and shorter > 2)
            assert _diagonal_and_other_steps(cells) == (expected, 0), (width, height)


@pytest.mark.parametrize('order', range(1, 8))
def test_curve_of_power_of_two_square_is_the_hilbert_order(order):
    side = 2 ** order
    xs, ys = index_to_xy(np.arange(side * side), order)
    assert np.array_equal(curve(side, side), np.stack([xs, ys], axis=1))


def test_curve_is_read_only_and_rejects_bad_sides():
    cells = curve(5, 3)
    with pytest.raises(ValueError):
        cells[0, 0] = 1
    for width, height in [(0, 3), (3, 0), (-2, 2), (2.0, 2), (True, 2)]:
        with pytest.raises(ValueError, match='width|height'):
            curve(width, height)


def test_count_jumps():
    assert count_jumps(np.array([[0, 0], [1, 0], [3, 0], [3, 1], [2, 2]])) == 2
    assert count_jumps(np.zeros((1, 2), dtype=np.int64)) == 0
    assert count_jumps(curve(16, 16)) == 0
    with pytest.raises(ValueError, match='cells'):
        count_jumps(np.zeros((3, 3), dtype=np.int64))
    with pytest.raises(ValueError, match='cells'):
        count_jumps(np.zeros((3, 2)))


@settings(max_examples=50, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 14), st.integers(1, 14)),
              elements=st.sampled_from([True, True, True, False])))
def test_indexer_orders_every_free_cell_once(free_mask):
    assume(free_mask.any())
    indexer = HilbertIndexer(free_mask)
    height, width = free_mask.shape
    cells = indexer.cells
    free_count = int(free_mask.sum())
    assert cells.shape == (free_count, 2) and len(indexer) == free_count
    assert np.all(free_mask[cells[:, 1], cells[:, 0]])
    assert len(np.unique(cells[:, 1] * width + cells[:, 0])) == free_count
    assert np.array_equal(indexer.rank[cells[:, 1], cells[:, 0]], np.arange(free_count))
    assert np.all(indexer.rank[~free_mask] == -1)
    full = curve(width, height)
    assert indexer.jumps_before == count_jumps(full[free_mask[full[:, 1], full[:, 0]]])
    assert indexer.jumps_after == count_jumps(cells) <= indexer.jumps_before
    scale = max(free_count - 1, 1)
    assert np.allclose(indexer.index(cells[:, 0], cells[:, 1]), np.arange(free_count) / scale)
    assert indexer.index(*cells[0].tolist()) == 0.0
    assert indexer.index(*cells[-1].tolist()) == (1.0 if free_count > 1 else 0.0)
    for i in range(free_count - 1):
        assert indexer.next_cell(*cells[i].tolist()) == tuple(cells[i + 1].tolist())
    assert indexer.next_cell(*cells[-1].tolist()) is None


def test_indexer_without_obstacles_is_the_curve():
    indexer = HilbertIndexer(np.ones((6, 8), dtype=bool))
    assert np.array_equal(indexer.cells, curve(8, 6))
    assert indexer.jumps_before == indexer.jumps_after == 0
    assert indexer.index(0, 0) == 0.0 and indexer.index(*curve(8, 6)[-1].tolist()) == 1.0
    # The documented diagonal step of an odd-by-even rectangle counts as a jump.
    assert HilbertIndexer(np.ones((6, 9), dtype=bool)).jumps_before == 1
    single = HilbertIndexer(np.array([[False, True]]))
    assert single.index(1, 0) == 0.0 and single.next_cell(1, 0) is None


def test_indexer_repairs_jumps_on_a_random_map():
    free_mask = np.random.default_rng(0).random((24, 24)) >= 0.1
    indexer = HilbertIndexer(free_mask)
    assert indexer.jumps_after < indexer.jumps_before
    assert not indexer.cells.flags.writeable and not indexer.rank.flags.writeable


@pytest.mark.parametrize('free_mask, match', [
    (np.zeros((3, 4), dtype=bool), 'no free cell'),
    (np.zeros((0, 4), dtype=bool), 'non-empty 2-D'),
    (np.ones(5, dtype=bool), 'non-empty 2-D'),
    (np.ones((2, 2, 2), dtype=bool), 'non-empty 2-D'),
    (np.ones((3, 3), dtype=np.int64), 'boolean'),
])
def test_indexer_rejects_bad_masks(free_mask, match):
    with pytest.raises(ValueError, match=match):
        HilbertIndexer(free_mask)


def test_indexer_rejects_bad_cells():
    free_mask = np.ones((4, 5), dtype=bool)
    free_mask[2, 3] = False
    indexer = HilbertIndexer(free_mask)
    with pytest.raises(ValueError, match='obstacle'):
        indexer.index(3, 2)
    with pytest.raises(ValueError, match='obstacle'):
        indexer.index(np.array([0, 3]), np.array([0, 2]))
    with pytest.raises(ValueError, match='obstacle'):
        indexer.next_cell(3, 2)
    with pytest.raises(ValueError, match='^x must'):
        indexer.index(5, 0)
    with pytest.raises(ValueError, match='^y must'):
        indexer.next_cell(0, -1)
    with pytest.raises(ValueError, match='one cell'):
        indexer.next_cell(np.array([0, 1]), np.array([0, 0]))
