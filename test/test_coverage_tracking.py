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

"""Tests of the coverage-monitor logic: visits, stats and the coverage-map encoding."""

from hilbert_coverage_ros.core.coverage_tracking import (
    CoverageTracker, decode_coverage, encode_coverage, OBSTACLE, UNVISITED, VISITED)
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest


def test_visits_follow_the_design_definitions():
    free = np.ones((2, 3), dtype=bool)
    free[1, 2] = False
    tracker = CoverageTracker(free, robots=2)
    assert tracker.observe(0, (0, 0), 1.0)  # start cell counts once
    assert not tracker.observe(0, (0, 0), 1.5)  # staying adds nothing
    assert tracker.observe(1, (1, 0), 1.0)
    assert tracker.observe(0, (0, 1), 2.0)
    assert not tracker.observe(0, (0, 0), 3.0)  # a revisit
    assert not tracker.observe(1, (2, 1), 3.0)  # obstacle: no visit
    assert not tracker.observe(1, (9, 9), 3.5)  # off the map: no visit
    assert not tracker.observe(1, (1, 0), 4.0)  # back onto the map: a visit (a revisit here)
    stats = tracker.stats()
    assert stats.unique_cells == 3 and stats.visits == 5 and stats.free_cells == 5
    assert stats.coverage_ratio == pytest.approx(3 / 5)
    assert stats.redundancy == pytest.approx(5 / 3)
    assert stats.revisits_per_cell == pytest.approx(2 / 3)
    assert stats.coverage_time_s == pytest.approx(1.0)  # from 1.0 to the last first entry
    assert not stats.covered
    assert stats.robot_first_visits == (2, 1) and stats.robot_visits == (3, 2)


def test_full_coverage_sets_the_flag_and_time():
    free = np.ones((1, 3), dtype=bool)
    tracker = CoverageTracker(free, robots=1)
    for t, x in ((0.5, 0), (2.0, 1), (4.5, 2)):
        tracker.observe(0, (x, 0), t)
    stats = tracker.stats()
    assert stats.covered and stats.coverage_ratio == 1.0 and stats.redundancy == 1.0
    assert stats.coverage_time_s == pytest.approx(4.0)


def test_empty_tracker_and_bad_input():
    tracker = CoverageTracker(np.ones((2, 2), dtype=bool), robots=1)
    stats = tracker.stats()
    assert stats.coverage_ratio == 0.0 and stats.redundancy == 0.0 and stats.coverage_time_s == 0.0
    with pytest.raises(ValueError, match='robot 3'):
        tracker.observe(3, (0, 0), 0.0)
    with pytest.raises(ValueError, match='time_s'):
        tracker.observe(0, (0, 0), float('nan'))
    with pytest.raises(ValueError, match='robots'):
        CoverageTracker(np.ones((2, 2), dtype=bool), robots=0)


def test_positions_change_cell_only_inside_by_the_margin():
    """observe_position holds the robot in its cell until it is entry_margin_m inside the next."""
    tracker = CoverageTracker(np.ones((1, 3), dtype=bool), robots=1, resolution=2.0,
                              origin=(-1.0, 0.0), entry_margin_m=0.1)
    assert tracker.observe_position(0, 0.0, 1.0, 0.0)  # start cell (0, 0)
    for t, x in enumerate((0.98, 1.02, 0.99, 1.05, 1.01), start=1):  # on the border x = 1 m
        assert not tracker.observe_position(0, x, 1.0, float(t))
    assert tracker.observe_position(0, 1.2, 1.0, 6.0)  # 0.2 m inside (1, 0): entered
    assert not tracker.observe_position(0, 0.95, 1.0, 7.0)  # back 5 cm: still in (1, 0)
    stats = tracker.stats()
    assert (stats.visits, stats.unique_cells, stats.redundancy) == (2, 2, 1.0)
    assert stats.coverage_time_s == pytest.approx(6.0)
    with pytest.raises(ValueError, match='entry_margin_m'):
        CoverageTracker(np.ones((1, 3), dtype=bool), robots=1, entry_margin_m=float('inf'))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 31 - 1))
def test_encoding_round_trips_and_marks_obstacles(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((4, 5)) > 0.3
    visited = free & (rng.random((4, 5)) > 0.5)
    grid = encode_coverage(free, visited)
    assert grid.dtype == np.int8
    assert np.array_equal(decode_coverage(grid), visited)
    assert np.all(grid[~free] == OBSTACLE)
    assert np.all(grid[free & ~visited] == UNVISITED) and np.all(grid[visited] == VISITED)


def test_decode_rejects_foreign_values():
    with pytest.raises(ValueError, match='coverage map value 7'):
        decode_coverage(np.array([[0, 7]], dtype=np.int8))


@settings(max_examples=30, deadline=None)
@given(walk=st.lists(st.tuples(st.integers(0, 1), st.integers(-1, 3), st.integers(0, 2)),
                     min_size=1, max_size=40))
def test_redundancy_is_visits_per_unique_cell(walk):
    free = np.ones((3, 3), dtype=bool)
    tracker = CoverageTracker(free, robots=2)
    for step, (robot, x, y) in enumerate(walk):
        tracker.observe(robot, (x, y), float(step))
    stats = tracker.stats()
    assert stats.visits == tracker.visit_count.sum() == sum(stats.robot_visits)
    assert stats.unique_cells == sum(stats.robot_first_visits)
    if stats.unique_cells:
        assert stats.redundancy >= 1.0
        assert stats.redundancy == pytest.approx(stats.visits / stats.unique_cells)
