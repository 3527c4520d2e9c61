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

"""Tests for waypoint -> SE(2) trajectory conversion: path, speed profile and sampling."""

import math

from hilbert_coverage_ros.core.grid import ACTION_DELTAS, cell_to_point, point_to_cell
from hilbert_coverage_ros.motion import sampling, speed_profile
from hilbert_coverage_ros.motion.path import manhattan_path, wrap_angle
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

RES = 1.0
LIMITS = {'v_max': 0.8, 'a_max': 0.5, 'omega_max': 1.0}


@st.composite
def manhattan_walks(draw):
    """Draw a random N/S/E/W walk of cells (with stays and reversals) and its limits."""
    moves = draw(st.lists(st.integers(0, 4), min_size=1, max_size=24))
    cells = np.vstack([[0, 0], np.cumsum(ACTION_DELTAS[moves], axis=0)])
    if (cells == cells[0]).all():
        cells[-1] = (1, 0)
    limits = {
        'v_max': draw(st.floats(0.2, 1.6)),
        'a_max': draw(st.floats(0.2, 1.5)),
        'omega_max': draw(st.floats(0.3, 2.0)),
    }
    return cells, limits


def _finite_differences(tr):
    dt = np.diff(tr.t)
    speed = np.hypot(np.diff(tr.x), np.diff(tr.y)) / dt
    accel = np.hypot(np.diff(tr.vx), np.diff(tr.vy)) / dt
    turn_rate = np.abs(wrap_angle(np.diff(tr.theta))) / dt
    return speed, accel, turn_rate


def _check_trajectory(tr, cells, limits, dt=0.02):
    n = tr.t.size
    for name in ('x', 'y', 'theta', 'vx', 'vy', 'omega'):
        assert getattr(tr, name).shape == (n,)
    assert tr.t[0] == 0.0
    assert (np.diff(tr.t) > 0).all()
    assert np.diff(tr.t).max() <= 1.5 * dt + 1e-12
    speed, accel, turn_rate = _finite_differences(tr)
    assert speed.max() <= 1.02 * limits['v_max']
    assert accel.max() <= 1.02 * limits['a_max']
    assert turn_rate.max() <= 1.02 * limits['omega_max']
    assert np.hypot(tr.vx, tr.vy).max() <= 1.02 * limits['v_max']
    assert np.abs(tr.omega).max() <= 1.02 * limits['omega_max']
    start, end = cell_to_point(cells[[0, -1]], RES)
    assert (tr.x[0], tr.y[0]) == tuple(start)
    assert (tr.x[-1], tr.y[-1]) == tuple(end)
    for i in (0, -1):
        assert tr.vx[i] == tr.vy[i] == tr.omega[i] == 0.0
    inside = point_to_cell(np.column_stack([tr.x, tr.y]), RES)
    plan = {tuple(c) for c in cells.tolist()}
    assert {tuple(c) for c in inside.tolist()} <= plan


@settings(max_examples=30, deadline=None)
@given(walk=manhattan_walks(), method=st.sampled_from(speed_profile.METHODS))
def test_stop_corners_stay_within_limits_and_cells(walk, method):
    cells, limits = walk
    tr = sampling.time_parameterize(cell_to_point(cells, RES), method=method, **limits)
    _check_trajectory(tr, cells, limits)
    # The heading changes only while the base stands still.
    turning = tr.omega != 0
    assert (tr.vx[turning] == 0).all() and (tr.vy[turning] == 0).all()
    both = turning[:-1] & turning[1:]
    assert (np.diff(tr.x)[both] == 0).all() and (np.diff(tr.y)[both] == 0).all()
    moving = (tr.vx != 0) | (tr.vy != 0)
    both = moving[:-1] & moving[1:]
    assert (np.diff(tr.theta)[both] == 0).all()


def _rest_to_rest_time(amount, v_max, a_max):
    """Return the time-optimal rest-to-rest time over `amount` (trapezoid or triangle)."""
    if amount >= v_max * v_max / a_max:
        return amount / v_max + v_max / a_max
    return 2.0 * math.sqrt(amount / a_max)


@settings(max_examples=25, deadline=None)
@given(walk=manhattan_walks(), method=st.sampled_from(speed_profile.METHODS),
       step_deg=st.sampled_from([15.0, 30.0, 45.0]), linear=st.sampled_from([None, 0.25, 0.35]))
def test_discrete_steps_stay_within_limits_and_each_piece_starts_at_rest(walk, method, step_deg,
                                                                         linear):
    cells, limits = walk
    step = math.radians(step_deg)
    alpha = sampling.DEFAULT_ALPHA_MAX
    tr = sampling.time_parameterize(cell_to_point(cells, RES), method=method,
                                    heading_step_rad=step, linear_step_m=linear, **limits)
    _check_trajectory(tr, cells, limits)
    turning = tr.omega != 0
    assert (tr.vx[turning] == 0).all() and (tr.vy[turning] == 0).all()
    # A turn of at most `step` from rest to rest never turns faster than sqrt(alpha * step), a
    # step of at most `linear` never walks faster than sqrt(a_max * linear).
    assert np.abs(tr.omega).max() <= math.sqrt(alpha * step) * (1 + 1e-6)
    if linear is not None:
        speed = np.hypot(tr.vx, tr.vy)
        assert speed.max() <= math.sqrt(limits['a_max'] * linear) * (1 + 1e-6)


@pytest.mark.parametrize('method', speed_profile.METHODS)
def test_turns_are_split_into_30_degree_rest_to_rest_pieces(method):
    """A 90-degree turn is 3 turns of 30 degrees, a reversal 6, each from rest to rest."""
    omega, alpha, step = 1.5, 2.0, math.radians(30.0)
    limits = dict(LIMITS, omega_max=omega, alpha_max=alpha, method=method)
    pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 0.5]]  # +90 deg, then a reversal
    lines = sum(_rest_to_rest_time(d, 0.8, 0.5) for d in (1.0, 1.0, 0.5))
    continuous = sampling.time_parameterize(pts, **limits)
    stepped = sampling.time_parameterize(pts, **limits, heading_step_rad=step)
    turns = [_rest_to_rest_time(a, omega, alpha) for a in (math.pi / 2, math.pi)]
    assert continuous.duration == pytest.approx(lines + sum(turns), rel=0.02)
    pieces = 9 * _rest_to_rest_time(step, omega, alpha)  # 3 + 6 turns of 30 degrees
    assert stepped.duration == pytest.approx(lines + pieces, rel=0.02)
    assert stepped.theta[-1] == pytest.approx(continuous.theta[-1])
    assert np.abs(continuous.omega).max() == pytest.approx(omega)
    assert np.abs(stepped.omega).max() <= math.sqrt(alpha * step) * (1 + 1e-6)
    # 0.25 m steps: 2.5 m of segments in 4 + 4 + 2 steps from rest to rest.
    walked = sampling.time_parameterize(pts, **limits, heading_step_rad=step,
                                        linear_step_m=0.25)
    assert walked.duration == pytest.approx(10 * _rest_to_rest_time(0.25, 0.8, 0.5) + pieces,
                                            rel=0.02)


@settings(max_examples=25, deadline=None)
@given(walk=manhattan_walks(), method=st.sampled_from(speed_profile.METHODS),
       fraction=st.floats(0.1, 1.0))
def test_fillet_corners_stay_within_limits_and_cells(walk, method, fraction):
    cells, limits = walk
    tr = sampling.time_parameterize(cell_to_point(cells, RES), method=method,
                                    corner='fillet', fillet_radius=fraction * RES / 2,
                                    **limits)
    _check_trajectory(tr, cells, limits)


@settings(max_examples=25, deadline=None)
@given(walk=manhattan_walks(), corner=st.sampled_from(speed_profile.CORNERS))
def test_toppra_is_never_slower_than_forward_backward(walk, corner):
    cells, limits = walk
    points = cell_to_point(cells, RES)
    kwargs = dict(limits, corner=corner, fillet_radius=0.4)
    fast = sampling.time_parameterize(points, method='toppra', **kwargs)
    ref = sampling.time_parameterize(points, method='forward_backward', **kwargs)
    assert fast.method == 'toppra' and not fast.fallback
    assert fast.duration <= 1.01 * ref.duration


@pytest.mark.parametrize('corner', speed_profile.CORNERS)
def test_toppra_on_a_varied_path_matches_forward_backward(corner):
    """Segments of all different lengths (no repeated stretch): one TOPP-RA for them all."""
    rng = np.random.default_rng(7)
    step = rng.uniform(0.3, 3.0, 40) * rng.choice([-1.0, 1.0], 40)
    moves = np.zeros((40, 2))
    moves[0::2, 0], moves[1::2, 1] = step[0::2], step[1::2]
    points = np.vstack([[0.0, 0.0], np.cumsum(moves, axis=0)])
    kwargs = dict(LIMITS, corner=corner, fillet_radius=0.15)
    fast = sampling.time_parameterize(points, method='toppra', **kwargs)
    ref = sampling.time_parameterize(points, method='forward_backward', **kwargs)
    assert fast.method == 'toppra' and not fast.fallback
    assert fast.duration <= 1.01 * ref.duration
    assert fast.duration == pytest.approx(ref.duration, rel=0.01)
    speed, accel, turn_rate = _finite_differences(fast)
    assert speed.max() <= 1.02 * LIMITS['v_max'] and accel.max() <= 1.02 * LIMITS['a_max']
    assert turn_rate.max() <= 1.02 * LIMITS['omega_max']


@pytest.mark.parametrize('length', [0.1, 0.9, 1.28, 3.0, 17.0])
@pytest.mark.parametrize('method', speed_profile.METHODS)
def test_straight_segment_matches_trapezoid(length, method):
    v, a = 0.8, 0.5
    tr = sampling.time_parameterize([[0.0, 0.0], [length, 0.0]], method=method,
                                    v_max=v, a_max=a, omega_max=1.0)
    if length >= v * v / a:
        expected = length / v + v / a
    else:
        expected = 2.0 * math.sqrt(length / a)
    assert tr.duration == pytest.approx(expected, rel=0.02)
    assert (np.diff(tr.x) >= 0).all() and (tr.y == 0).all() and (tr.theta == 0).all()


def test_turn_in_place_matches_its_trapezoid():
    omega, alpha = 1.0, 2.0
    pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    straight = sampling.time_parameterize(pts[:2], **LIMITS)
    tr = sampling.time_parameterize(pts, **LIMITS, alpha_max=alpha)
    turn = math.pi / 2
    expected = turn / omega + omega / alpha
    assert tr.duration == pytest.approx(2 * straight.duration + expected, rel=0.02)
    assert tr.theta[-1] == pytest.approx(math.pi / 2)


def test_fillet_is_faster_than_stopping_and_bounds_arc_speed():
    cells = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [1, 2]])
    points = cell_to_point(cells, 2.0)
    stop = sampling.time_parameterize(points, **LIMITS)
    fillet = sampling.time_parameterize(points, **LIMITS, corner='fillet', fillet_radius=1.0)
    assert fillet.duration < stop.duration
    on_arc = np.abs(fillet.omega) > 0
    assert on_arc.any()
    speed = np.hypot(fillet.vx, fillet.vy)
    assert speed[on_arc].max() <= LIMITS['omega_max'] * 1.0 + 1e-9
    assert np.allclose(np.abs(fillet.omega[on_arc]), speed[on_arc] / 1.0)


def test_collinear_vertices_do_not_stop_the_base():
    points = cell_to_point(np.array([[0, 0], [1, 0], [2, 0], [3, 0]]), RES)
    through = sampling.time_parameterize(points, **LIMITS)
    direct = sampling.time_parameterize(points[[0, -1]], **LIMITS)
    assert through.duration == pytest.approx(direct.duration)


def test_manhattan_path_inserts_x_first_l_corners_and_drops_duplicates():
    path = manhattan_path([[0, 0], [0, 0], [2, 1], [2, 1], [2, 3]])
    np.testing.assert_array_equal(path, [[0, 0], [2, 0], [2, 1], [2, 3]])


def test_toppra_failure_falls_back_to_forward_backward(monkeypatch):
    points = cell_to_point(np.array([[0, 0], [3, 0], [3, 2]]), RES)
    ref = sampling.time_parameterize(points, method='forward_backward', **LIMITS)
    import toppra.algorithm
    monkeypatch.setattr(toppra.algorithm.TOPPRA, 'compute_parameterization',
                        lambda *args: (None, None, None))
    tr = sampling.time_parameterize(points, method='toppra', **LIMITS)
    assert tr.fallback and tr.method == 'toppra+forward_backward'
    assert tr.duration == pytest.approx(ref.duration)


def test_toppra_failure_on_one_stretch_falls_back_there_only(monkeypatch):
    """One toppra problem holds every stretch; a nan in it costs only that stretch."""
    import toppra.algorithm
    cells = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [4, 1], [5, 1]])
    points = cell_to_point(cells, RES)
    ref = sampling.time_parameterize(points, method='forward_backward', **LIMITS)
    real = toppra.algorithm.TOPPRA.compute_parameterization

    def broken(self, *args):
        sdd, sd, extra = real(self, *args)
        sd = sd.copy()
        sd[sd.size // 2] = np.nan
        return sdd, sd, extra

    monkeypatch.setattr(toppra.algorithm.TOPPRA, 'compute_parameterization', broken)
    tr = sampling.time_parameterize(points, method='toppra', **LIMITS)
    assert tr.fallback and tr.method == 'toppra+forward_backward'
    assert tr.duration == pytest.approx(ref.duration, rel=1e-6)
    _check_trajectory(tr, cells, LIMITS)


def test_result_is_read_only():
    tr = sampling.time_parameterize([[0, 0], [1, 0]], **LIMITS)
    with pytest.raises(ValueError):
        tr.x[0] = 5.0
    assert tr.timed_poses().shape == (tr.t.size, 4)


@pytest.mark.parametrize('points, match', [
    ([[0.0, 0.0]], 'at least two distinct'),
    ([[1.0, 1.0], [1.0, 1.0]], 'at least two distinct'),
    ([[0.0, 0.0], [np.nan, 1.0]], r'points\[1\] is not finite'),
    ([[0.0, 0.0], [np.inf, 1.0]], r'points\[1\] is not finite'),
    ([0.0, 1.0, 2.0], 'shape'),
    (np.zeros((100_001, 2)), 'more than 100000'),
])
def test_bad_points_raise(points, match):
    with pytest.raises(ValueError, match=match):
        sampling.time_parameterize(points, **LIMITS)


@pytest.mark.parametrize('name', ['v_max', 'a_max', 'omega_max', 'dt', 'alpha_max'])
@pytest.mark.parametrize('value', [0.0, -1.0, math.nan, math.inf])
def test_bad_limits_raise(name, value):
    kwargs = dict(LIMITS, **{name: value})
    with pytest.raises(ValueError, match=name):
        sampling.time_parameterize([[0, 0], [1, 0]], **kwargs)


def test_bad_options_raise():
    pts = [[0, 0], [1, 0], [1, 1]]
    with pytest.raises(ValueError, match='method'):
        sampling.time_parameterize(pts, **LIMITS, method='spline')
    with pytest.raises(ValueError, match='corner'):
        sampling.time_parameterize(pts, **LIMITS, corner='cut')
    with pytest.raises(ValueError, match='fillet_radius'):
        sampling.time_parameterize(pts, **LIMITS, corner='fillet')
    with pytest.raises(ValueError, match='fillet_radius'):
        sampling.time_parameterize(pts, **LIMITS, corner='fillet', fillet_radius=1.5)
    with pytest.raises(ValueError, match="heading_step_rad needs corner 'stop'"):
        sampling.time_parameterize(pts, **LIMITS, corner='fillet', fillet_radius=0.5,
                                   heading_step_rad=0.5)
    for name in ('heading_step_rad', 'linear_step_m'):
        for value in (0.0, -0.5, math.nan):
            with pytest.raises(ValueError, match=name):
                sampling.time_parameterize(pts, **LIMITS, **{name: value})


def test_wrap_angle_range():
    angles = np.linspace(-20, 20, 401)
    wrapped = wrap_angle(angles)
    assert (wrapped >= -np.pi).all() and (wrapped < np.pi).all()
    assert np.allclose(np.cos(wrapped), np.cos(angles))
    assert wrap_angle(3 * np.pi) == pytest.approx(-np.pi)


def test_wrap_angle_of_one_float_is_bit_for_bit_the_array_one():
    """The scalar path (the controllers') gives exactly what the array path gives."""
    angles = np.concatenate([np.random.default_rng(0).normal(0.0, 30.0, 2000),
                             [0.0, -0.0, np.pi, -np.pi, 2 * np.pi, 1e-300, 1e6]])
    scalar = np.array([wrap_angle(a) for a in angles.tolist()])
    assert all(type(wrap_angle(a)) is float for a in (1.0, np.float64(4.0), 7))
    assert scalar.tobytes() == wrap_angle(angles).tobytes()
