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

"""Tests of metrics.py against the docs/design.md definitions."""

import math

from hilbert_coverage_ros.core import metrics
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy import stats


def test_grid_metrics_on_a_hand_example():
    visits = np.array([[1, 0, 3], [0, 2, 0]])
    free = np.array([[True, True, True], [False, True, True]])
    assert metrics.coverage_ratio(visits, free) == 3 / 5
    assert metrics.redundancy(visits) == 6 / 3
    assert metrics.revisits_per_unique_cell(visits) == 6 / 3 - 1
    first = np.array([[0, -1, 4], [-1, 7, -1]])
    assert metrics.coverage_time(first) == 7
    seconds = np.array([[10.0, np.nan], [12.5, 11.0]])
    assert metrics.coverage_time(seconds, start_time=10.0) == 2.5


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), batch=st.integers(1, 4))
def test_batched_metrics_equal_per_map_metrics(seed, batch):
    rng = np.random.default_rng(seed)
    visits = rng.integers(0, 3, (batch, 4, 5)) * rng.integers(0, 2, (batch, 4, 5))
    free = rng.random((batch, 4, 5)) < 0.8
    free[:, 0, 0] = True
    visits[:, 0, 0] = 1
    ratios = metrics.coverage_ratio(visits, free)
    for b in range(batch):
        assert ratios[b] == pytest.approx(metrics.coverage_ratio(visits[b], free[b]))
        unique = np.count_nonzero(visits[b])
        assert metrics.redundancy(visits)[b] == pytest.approx(visits[b].sum() / unique)


def test_metric_edge_cases():
    assert math.isnan(metrics.redundancy(np.zeros((2, 2))))
    assert metrics.coverage_time(np.full((2, 2), -1)) == 0.0
    with pytest.raises(ValueError, match='no free cell'):
        metrics.coverage_ratio(np.zeros((2, 2)), np.zeros((2, 2), bool))
    with pytest.raises(ValueError, match='shape'):
        metrics.coverage_ratio(np.zeros((2, 2)), np.ones((3, 2), bool))


def test_t_conv_finds_the_start_of_the_stable_run():
    # Rises to a plateau at 10 from evaluation 8 on; rolling window 1 keeps the raw values.
    rewards = np.concatenate([np.linspace(0, 7, 7), np.full(15, 10.0)])
    steps = 10_000 * np.arange(1, len(rewards) + 1)
    assert metrics.t_conv(rewards, steps, window=1) == steps[7]
    # With window 3 the first window whose mean is >= 9 ends one evaluation later.
    means = metrics.rolling_mean(rewards, 3)
    first = int(np.flatnonzero(means >= 9.0)[0])
    assert metrics.t_conv(rewards, steps, window=3) == steps[first + 2]


def test_t_conv_needs_ten_consecutive_windows():
    spiky = np.tile([10.0, 0.0], 12)
    assert metrics.t_conv(spiky, window=1) == math.inf
    short = np.full(9, 5.0)
    assert metrics.t_conv(short, window=1) == math.inf
    assert metrics.t_conv(np.full(10, 5.0), window=1) == 1.0


def test_t_conv_with_negative_rewards():
    rewards = np.concatenate([np.full(5, -50.0), np.full(12, -10.0)])
    assert metrics.t_conv(rewards, window=1) == 6.0  # -10 is within 10 % of |max| = 10


def test_t_conv_summary_is_a_t_interval():
    values = [30_000.0, 40_000.0, 35_000.0, 50_000.0, 45_000.0]
    summary = metrics.t_conv_summary(values)
    half = stats.t.ppf(0.975, 4) * np.std(values, ddof=1) / math.sqrt(5)
    assert summary['mean'] == pytest.approx(np.mean(values))
    assert summary['ci_high'] - summary['mean'] == pytest.approx(half)
    assert summary['n'] == 5 and summary['never'] == 0
    never = metrics.t_conv_summary(values[:4] + [math.inf])
    assert never['mean'] == math.inf and never['never'] == 1
    assert never['finite_mean'] == pytest.approx(np.mean(values[:4]))
    with pytest.raises(ValueError):
        metrics.t_conv_summary([])
