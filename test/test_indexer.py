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

"""Tests of the obstacle-aware Hilbert order of a map's free cells."""

from hilbert_coverage_ros.core.coarsen import coarsen
from hilbert_coverage_ros.core.curve import count_jumps, curve
from hilbert_coverage_ros.core.floor_plan import FloorPlanSpec, render_floor_plan
from hilbert_coverage_ros.core.grid import Borders
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
import numpy as np
import pytest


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


def _walls(free_mask: np.ndarray, east_closed, north_closed) -> Borders:
    """Return the borders of `free_mask` with the given ones closed (walls between cells)."""
    open_borders = Borders.of(free_mask)
    east, north = open_borders.east.copy(), open_borders.north.copy()
    east[east_closed] = False
    north[north_closed] = False
    return Borders(east=east, north=north)


def test_a_count_of_jumps_with_borders_counts_a_step_through_a_wall():
    cells = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
    walls = _walls(np.ones((2, 2), bool), np.array([[False], [True]]), np.zeros((1, 2), bool))
    assert count_jumps(cells) == 0 and count_jumps(cells, walls) == 1
    assert count_jumps(cells, Borders.of(np.ones((2, 2), bool))) == 0


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_on_a_floor_plan_the_order_steps_through_fewer_walls(seed):
    # A coarsened office: rooms whose walls run between free cells, joined by doors.
    plan = render_floor_plan(FloorPlanSpec(width_m=20.0, height_m=14.0, seed=seed))
    grid_map = coarsen(plan.image)
    walls = grid_map.borders
    blind = HilbertIndexer(grid_map.free_mask)
    aware = HilbertIndexer(grid_map.free_mask, walls)
    assert aware.jumps_after == count_jumps(aware.cells, walls) < count_jumps(blind.cells, walls)
    assert sorted(map(tuple, aware.cells.tolist())) == sorted(map(tuple, blind.cells.tolist()))


def test_every_border_open_is_the_order_without_borders():
    free = np.random.default_rng(1).random((12, 10)) >= 0.2
    assert np.array_equal(HilbertIndexer(free, Borders.of(free)).cells,
                          HilbertIndexer(free).cells)


@settings(max_examples=40, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(2, 10), st.integers(2, 10)),
              elements=st.sampled_from([True, True, True, False])), st.data())
def test_walls_never_add_jumps_and_every_free_cell_stays_ordered_once(free_mask, data):
    assume(free_mask.any())
    height, width = free_mask.shape
    east_closed = data.draw(arrays(np.bool_, (height, width - 1)))
    north_closed = data.draw(arrays(np.bool_, (height - 1, width)))
    walls = _walls(free_mask, east_closed, north_closed)
    indexer = HilbertIndexer(free_mask, walls)
    cells = indexer.cells
    assert len(np.unique(cells[:, 1] * width + cells[:, 0])) == int(free_mask.sum())
    assert np.all(free_mask[cells[:, 1], cells[:, 0]])
    assert indexer.jumps_after == count_jumps(cells, walls) <= indexer.jumps_before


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
