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

"""Tests of visits.py: the entry rule and the vectorised counter against a per-sample loop."""

import math

from hilbert_coverage_ros.core import visits
from hilbert_coverage_ros.core.visits import NO_CELL, VisitCounter
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

CELLS = 6
ROBOTS = 3


def reference(samples: list, cells: int, robots: int) -> dict:
    """Count visits sample by sample, straight from the definition (an independent check)."""
    last = [NO_CELL] * robots
    counts, first = [0] * cells, [math.inf] * cells
    robot_visits, robot_first, flags = [0] * robots, [0] * robots, []
    for robot, key, time in samples:
        enters = key >= 0 and key != last[robot]
        last[robot] = key
        flags.append(enters and counts[key] == 0)
        if enters:
            counts[key] += 1
            robot_visits[robot] += 1
            robot_first[robot] += flags[-1]
            first[key] = min(first[key], time)
    return {'visits': counts, 'first_entry': first, 'robot_visits': robot_visits,
            'robot_first_visits': robot_first, 'flags': flags, 'last': last}


samples_strategy = st.lists(
    st.tuples(st.integers(0, ROBOTS - 1), st.integers(NO_CELL, CELLS - 1),
              st.integers(0, 50).map(float)), max_size=60)


@settings(max_examples=200, deadline=None)
@given(samples=samples_strategy, cuts=st.lists(st.integers(0, 60), max_size=6))
def test_batched_counting_matches_the_per_sample_loop(samples, cuts):
    """Batches of any size, robots interleaved, cells entered twice in one batch."""
    expected = reference(samples, CELLS, ROBOTS)
    counter = VisitCounter(CELLS, ROBOTS)
    last = [NO_CELL] * ROBOTS
    flags = np.zeros(len(samples), dtype=bool)
    bounds = sorted({0, len(samples), *(c for c in cuts if c < len(samples))})
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        batch = np.array(samples[lo:hi], dtype=np.float64).reshape(-1, 3)
        robot, key, time = batch[:, 0].astype(int), batch[:, 1].astype(int), batch[:, 2]
        entering = np.zeros(len(batch), dtype=bool)
        for r in range(ROBOTS):
            mine = np.flatnonzero(robot == r)
            entering[mine], last[r] = visits.entries(key[mine], last[r])
        flags[lo + np.flatnonzero(entering)] = counter.enter(
            key[entering], time[entering], robot[entering])
    assert counter.visits.tolist() == expected['visits']
    assert counter.first_entry.tolist() == expected['first_entry']
    assert counter.robot_visits.tolist() == expected['robot_visits']
    assert counter.robot_first_visits.tolist() == expected['robot_first_visits']
    assert flags.tolist() == expected['flags'] and last == expected['last']
    assert counter.total == sum(expected['visits'])
    assert counter.unique == sum(v > 0 for v in expected['visits'])


@settings(max_examples=100, deadline=None)
@given(samples=samples_strategy, cuts=st.lists(st.integers(0, 60), max_size=6))
def test_entries_in_time_order_give_the_same_counts_without_the_minimum(samples, cuts):
    """in_time_order and check=False, the env's settings, change no figure for ordered times."""
    keys = np.array([key for _, key, _ in samples if key >= 0], dtype=np.int64)
    robots = np.array([robot for robot, key, _ in samples if key >= 0], dtype=np.int64)
    times = np.sort(np.array([time for _, key, time in samples if key >= 0]))
    general, ordered = VisitCounter(CELLS, ROBOTS), VisitCounter(CELLS, ROBOTS,
                                                                 in_time_order=True)
    bounds = sorted({0, len(keys), *(c for c in cuts if c < len(keys))})
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        flags = general.enter(keys[lo:hi], times[lo:hi], robots[lo:hi])
        assert ordered.enter(keys[lo:hi], times[lo:hi], robots[lo:hi],
                             check=False).tolist() == flags.tolist()
    for name in ('visits', 'first_entry', 'robot_visits', 'robot_first_visits'):
        assert getattr(ordered, name).tolist() == getattr(general, name).tolist()


@settings(max_examples=100, deadline=None)
@given(keys=st.lists(st.integers(NO_CELL, CELLS - 1), max_size=40),
       last=st.integers(NO_CELL, CELLS - 1))
def test_each_change_into_a_free_cell_is_one_entry(keys, last):
    entering, carried = visits.entries(np.array(keys, dtype=np.int64), last)
    changes = [k for k, before in zip(keys, ([last] + keys)[:-1], strict=True)
               if k >= 0 and k != before]
    assert entering.sum() == len(changes)
    assert carried == (keys[-1] if keys else last)
    split = len(keys) // 2
    head, middle = visits.entries(np.array(keys[:split], dtype=np.int64), last)
    tail, _ = visits.entries(np.array(keys[split:], dtype=np.int64), middle)
    assert np.concatenate([head, tail]).tolist() == entering.tolist()


def test_start_cell_stay_and_obstacle_round_trips():
    keys = np.array([2, 2, 2, NO_CELL, 2, 3, NO_CELL, NO_CELL, 3, 3])
    entering, last = visits.entries(keys)
    assert entering.tolist() == [True, False, False, False, True, True, False, False, True,
                                 False]  # start cell once; stays none; back from an obstacle
    assert last == 3
    assert visits.entries(np.array([3]), last)[0].tolist() == [False]  # still there
    assert visits.entries(np.array([NO_CELL, NO_CELL]))[0].tolist() == [False, False]


def test_a_cell_entered_twice_in_a_batch_has_one_first_entry():
    counter = VisitCounter(4, robots=2)
    flags = counter.enter(np.array([1, 1, 2, 1]), np.array([5.0, 3.0, 4.0, 9.0]),
                          np.array([1, 0, 0, 1]))
    assert flags.tolist() == [True, False, True, False]
    assert counter.visits.tolist() == [0, 3, 1, 0]
    assert counter.first_entry.tolist() == [math.inf, 3.0, 4.0, math.inf]  # earliest time
    assert counter.robot_visits.tolist() == [2, 2]
    assert counter.robot_first_visits.tolist() == [1, 1]
    assert not counter.enter(np.array([2]), 1.0, 0).any()  # not a first entry, but earlier
    assert counter.first_entry[2] == 1.0 and counter.visited.tolist() == [False, True, True,
                                                                          False]


def test_integer_times_and_reset():
    counter = VisitCounter(6, robots=2, time_dtype=np.int32)
    assert counter.never == np.iinfo(np.int32).max and counter.first_entry.dtype == np.int32
    counter.enter(np.array([0, 1]), 0, 0)
    counter.enter(np.array([3, 4, 3]), np.array([0, 2, 5]), 1)
    counter.reset(slice(0, 3), 0)
    assert counter.visits.tolist() == [0, 0, 0, 2, 1, 0]
    assert counter.first_entry[:3].tolist() == [counter.never] * 3
    assert (counter.total, counter.unique) == (3, 2)
    assert counter.enter(np.array([0]), 7, 0).tolist() == [True]


def test_cell_keys_mark_cells_off_the_map_and_obstacles():
    free = np.array([[True, False, True], [True, True, True]])
    cells = np.array([[0, 0], [1, 0], [2, 1], [3, 0], [-1, 1], [0, 2]])
    assert visits.cell_keys(cells, free).tolist() == [0, NO_CELL, 5, NO_CELL, NO_CELL, NO_CELL]
    with pytest.raises(ValueError, match='cells'):
        visits.cell_keys(np.zeros((2, 2)), free)


def reference_held(keys: list, inside: list, last: int) -> list:
    """Entries with hysteresis sample by sample: the hold moves only on a sample inside."""
    flags = []
    for key, deep in zip(keys, inside, strict=True):
        held = key if deep else last
        flags.append(held >= 0 and held != last)
        last = held
    return flags


@settings(max_examples=150, deadline=None)
@given(samples=st.lists(st.tuples(st.integers(NO_CELL, CELLS - 1), st.booleans()), max_size=40),
       last=st.integers(NO_CELL, CELLS - 1), split=st.integers(0, 40))
def test_with_a_margin_the_hold_moves_only_on_samples_inside(samples, last, split):
    """Vectorised hold == the per-sample rule; batches split anywhere; entering keys are real."""
    keys = np.array([k for k, _ in samples], dtype=np.int64)
    inside = np.array([d for _, d in samples], dtype=bool)
    entering, carried = visits.entries(keys, last, inside)
    assert entering.tolist() == reference_held(keys.tolist(), inside.tolist(), last)
    assert inside[entering].all()  # an entry is a sample inside the cell it enters
    head, middle = visits.entries(keys[:split], last, inside[:split])
    tail, end = visits.entries(keys[split:], middle, inside[split:])
    assert np.concatenate([head, tail]).tolist() == entering.tolist() and end == carried
    assert visits.entries(keys, last, np.ones(len(keys), bool))[0].tolist() == \
        visits.entries(keys, last)[0].tolist()  # every sample inside: no hysteresis


def test_a_robot_standing_on_a_border_enters_once_with_the_margin():
    """Odometry flickering 2 cm around x = 2 m (two 2 m cells): one entry, not one per flicker."""
    free = np.ones((1, 2), dtype=bool)
    rng = np.random.default_rng(0)
    x = np.concatenate([np.linspace(1.0, 2.0, 20), 2.0 + rng.uniform(-0.02, 0.02, 200),
                        np.linspace(2.0, 3.0, 20)])
    xy = np.column_stack([x, np.full(x.size, 1.0)])
    keys, inside = visits.point_keys(xy, free, 2.0, entry_margin_m=0.1)
    entering, last = visits.entries(keys, NO_CELL, inside)
    assert keys[entering].tolist() == [0, 1] and last == 1
    assert x[entering][1] >= 2.1 and x[np.flatnonzero(entering)[1] - 1] < 2.1  # 0.1 m inside
    raw, _ = visits.entries(keys)
    assert raw.sum() > 20  # without the margin every flicker counts


def test_the_margin_is_measured_to_every_border_and_capped_at_a_quarter_cell():
    free = np.array([[True, False]])
    xy = np.array([[0.5, 0.5], [0.05, 0.5], [0.5, 0.95], [1.5, 0.5], [-0.5, 0.5], [0.3, 0.3]])
    keys, inside = visits.point_keys(xy, free, 1.0, (0.0, 0.0), 0.1)
    assert keys.tolist() == [0, 0, 0, NO_CELL, NO_CELL, 0]
    assert inside.tolist() == [True, False, False, True, True, True]
    assert visits.entry_margin(0.5, 1.0) == 0.25 and visits.entry_margin(0.1, 2.0) == 0.1
    fine = np.array([[0.05, 0.05], [0.02, 0.05], [0.126, 0.05]])  # 2.5 cm in 10 cm cells
    assert visits.point_keys(fine, np.ones((1, 2), bool), 0.1, (0.0, 0.0), 0.1)[1].tolist() == [
        True, False, True]
    assert visits.point_keys(xy, free, 1.0)[1].all()  # no margin


@pytest.mark.parametrize('call, match', [
    (lambda c: c.enter(np.array([4]), 0.0), 'keys'),
    (lambda c: c.enter(np.array([NO_CELL]), 0.0), 'keys'),
    (lambda c: c.enter(np.array([0.0]), 0.0), 'keys'),
    (lambda c: c.enter(np.array([0]), np.nan), 'times'),
    (lambda c: c.enter(np.array([0]), 0.0, 2), 'robots'),
    (lambda c: c.enter(np.array([0, 1]), np.zeros(3)), 'times'),
    (lambda c: c.enter(np.array([0, 1]), 0.0, np.zeros(1, dtype=int)), 'robots'),
    (lambda c: visits.entries(np.zeros((2, 2), dtype=np.int64)), 'keys'),
    (lambda c: visits.entries(np.zeros(2, dtype=np.int64), 0, np.ones(3, bool)), 'inside'),
    (lambda c: visits.point_keys(np.zeros((1, 2)), np.ones((2, 2), bool), 1.0,
                                 entry_margin_m=-0.1), 'entry_margin_m'),
    (lambda c: visits.entry_margin(math.nan, 1.0), 'entry_margin_m'),
    (lambda c: VisitCounter(0), 'cells'),
    (lambda c: VisitCounter(3, robots=0), 'robots'),
    (lambda c: VisitCounter(3, time_dtype=bool), 'time_dtype'),
])
def test_bad_input_is_refused_with_the_field_named(call, match):
    counter = VisitCounter(4, robots=2)
    with pytest.raises(ValueError, match=match):
        call(counter)
    assert counter.total == 0 and not counter.visits.any()
