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

"""
Coverage metrics and the T_conv convergence criterion, exactly as docs/design.md defines them.

Grid metrics take ``[..., row, col]`` arrays and reduce the last two axes, so a batch of maps
(B, H, W) gives (B,) results and a single map a float.
"""

import math
from typing import Optional, Union

import numpy as np
from scipy import stats

FloatOrArray = Union[float, np.ndarray]


def _result(value: np.ndarray) -> FloatOrArray:
    return float(value) if np.ndim(value) == 0 else value


def coverage_ratio(visits: np.ndarray, free_mask: np.ndarray) -> FloatOrArray:
    """Return free cells visited at least once / free cells (ValueError if none is free)."""
    visits = np.asarray(visits)
    free = np.asarray(free_mask, dtype=bool)
    if visits.shape[-2:] != free.shape[-2:]:
        raise ValueError(f'visits shape {visits.shape} does not match free_mask {free.shape}')
    free_count = free.sum(axis=(-2, -1))
    if np.any(free_count == 0):
        raise ValueError('free_mask has no free cell')
    return _result(((visits > 0) & free).sum(axis=(-2, -1)) / free_count)


def redundancy(visits: np.ndarray) -> FloatOrArray:
    """Return total visits / unique cells visited (visits per unique cell); nan if none."""
    visits = np.asarray(visits)
    unique = (visits > 0).sum(axis=(-2, -1))
    total = visits.sum(axis=(-2, -1), dtype=np.float64)
    with np.errstate(invalid='ignore', divide='ignore'):
        return _result(np.where(unique > 0, total / np.maximum(unique, 1), np.nan))


def revisits_per_unique_cell(visits: np.ndarray) -> FloatOrArray:
    """Return redundancy - 1 (the paper's Spot figure)."""
    return _result(np.asarray(redundancy(visits)) - 1.0)


def coverage_time(first_visit: np.ndarray, start_time: float = 0.0) -> FloatOrArray:
    """
    Return the time from the first step to the last first entry of a cell.

    `first_visit` holds each cell's first-entry time (steps or seconds); negative or NaN marks
    never visited. Start cells have time `start_time` (0 for the env), so the result is
    max(first entry) - start_time; 0 when nothing but the start cells was visited.
    """
    times = np.asarray(first_visit, dtype=np.float64)
    valid = np.isfinite(times) & (times >= start_time)
    latest = np.where(valid, times, -np.inf).max(axis=(-2, -1), initial=-np.inf)
    return _result(np.where(np.isfinite(latest), latest - start_time, 0.0))


def rolling_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Return the trailing means over full windows: entry k is mean(values[k : k + window])."""
    values = np.asarray(values, dtype=np.float64)
    if window < 1:
        raise ValueError(f'window must be >= 1, got {window}')
    if values.size < window:
        return np.zeros(0)
    sums = np.cumsum(np.concatenate([[0.0], values]))
    return (sums[window:] - sums[:-window]) / window


def t_conv(rewards, steps: Optional[np.ndarray] = None, window: int = 5,
           fraction: float = 0.9, consecutive: int = 10) -> float:
    """
    Return T_conv of one run: when the rolling mean reward first stays near the run's maximum.

    `rewards` are the evaluation rewards in order (one per evaluation, every 10,000 steps in
    the paper) and `steps` the training step of each (default 1, 2, ... : evaluation numbers).
    The rolling mean over `window` evaluations (full windows only; the k-th mean ends at
    evaluation k + window - 1) must stay >= `fraction` of the maximum of that rolling mean
    for `consecutive` windows in a row; T_conv is the step of the evaluation that ends the
    first of those windows. For a negative maximum the threshold is max - (1 - fraction) *
    |max|, which equals fraction * max for a positive one. Returns math.inf if never.
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    if rewards.ndim != 1:
        raise ValueError(f'rewards must be 1-D, got shape {rewards.shape}')
    if not np.isfinite(rewards).all():
        raise ValueError('rewards must be finite')
    steps = np.arange(1, rewards.size + 1) if steps is None else np.asarray(steps)
    if steps.shape != rewards.shape:
        raise ValueError(f'steps shape {steps.shape} does not match rewards {rewards.shape}')
    if not 0.0 < fraction <= 1.0 or consecutive < 1:
        raise ValueError(f'need 0 < fraction <= 1 and consecutive >= 1, got {fraction}, '
                         f'{consecutive}')
    means = rolling_mean(rewards, window)
    if means.size < consecutive:
        return math.inf
    best = means.max()
    threshold = best - (1.0 - fraction) * abs(best)
    above = (means >= threshold - 1e-12 * max(1.0, abs(best))).astype(np.int64)
    runs = rolling_mean(above, consecutive) * consecutive
    hits = np.flatnonzero(runs >= consecutive - 0.5)
    if hits.size == 0:
        return math.inf
    return float(steps[hits[0] + window - 1])


def t_half_width(values, confidence: float = 0.95) -> float:
    """Half-width of the `confidence` t-interval of the mean of `values`; nan under 2 values."""
    values = np.asarray(values, dtype=np.float64)
    if values.size < 2:
        return math.nan
    return float(stats.t.ppf(0.5 + confidence / 2.0, values.size - 1)
                 * values.std(ddof=1) / math.sqrt(values.size))


def t_conv_summary(values, confidence: float = 0.95) -> dict:
    """
    Summarise T_conv over seeds: mean and a `confidence` t-interval (scipy.stats.t).

    Any seed that never converged (inf) makes the mean and the interval inf; `finite_mean`
    and `never` report the others. With one finite value the interval is nan.
    """
    values = np.asarray(list(values), dtype=np.float64)
    if values.size == 0:
        raise ValueError('t_conv_summary needs at least one value')
    finite = values[np.isfinite(values)]
    never = int(values.size - finite.size)
    n = int(values.size)
    if never:
        mean, low, high = math.inf, math.inf, math.inf
    else:
        mean = float(values.mean())
        half = t_half_width(values, confidence)
        low, high = mean - half, mean + half
    return {'mean': mean, 'ci_low': low, 'ci_high': high, 'confidence': confidence,
            'n': n, 'never': never,
            'finite_mean': float(finite.mean()) if finite.size else math.inf}
