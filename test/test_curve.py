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

"""Tests of the generalised Hilbert curve of a rectangle and of counting jumps."""

from hilbert_coverage_ros.core.curve import count_jumps, curve
from hilbert_coverage_ros.core.hilbert import index_to_xy
import numpy as np
import pytest


def _diagonal_and_other_steps(cells: np.ndarray):
    steps = np.abs(np.diff(cells, axis=0))
    diagonal = (steps[:, 0] == 1) & (steps[:, 1] == 1)
    other = (steps.sum(axis=1) != 1) & ~diagonal
    return int(diagonal.sum()), int(other.sum())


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
