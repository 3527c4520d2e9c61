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

"""Tests for runtime.conversions: messages to arrays and back, through CDR as bags hold them."""

import math

from cdr_roundtrip import roundtrip
from hilbert_coverage_ros.runtime import conversions
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

finite = st.floats(-1e4, 1e4, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(st.floats(-math.pi + 1e-9, math.pi, allow_nan=False))
def test_yaw_quaternion_roundtrip(theta):
    assert math.isclose(conversions.quaternion_to_yaw(conversions.quaternion_msg(theta)), theta,
                        abs_tol=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(finite, finite), min_size=0, max_size=12), st.integers(0, 2**40))
def test_path_roundtrip_through_cdr(points, stamp):
    pts = np.array(points, dtype=np.float64).reshape(-1, 2)
    back, frame, stamp_back = conversions.points_from_path(
        roundtrip(conversions.path_from_points(pts, frame_id='map', stamp_ns=stamp)))
    np.testing.assert_allclose(back, pts)
    assert (frame, stamp_back) == ('map', stamp)


def test_path_headings_point_along_the_path():
    msg = conversions.path_from_points(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]]))
    yaws = [conversions.quaternion_to_yaw(p.pose.orientation) for p in msg.poses]
    np.testing.assert_allclose(yaws, [0.0, math.pi / 2, math.pi / 2])


def test_non_finite_values_are_refused_both_ways():
    with pytest.raises(ValueError, match='non-finite'):
        conversions.path_from_points(np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError):
        conversions.odometry(0.0, 0.0, np.inf, 0.0, 0.0, 0.0, 0)
    bad = conversions.path_from_points(np.array([[0.0, 0.0]]))
    bad.poses[0].pose.position.x = float('nan')
    with pytest.raises(ValueError, match='non-finite'):
        conversions.points_from_path(bad)
    odom = conversions.odometry(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)
    odom.twist.twist.linear.x = float('inf')
    with pytest.raises(ValueError):
        conversions.odometry_to_pose(odom)
    with pytest.raises(ValueError):
        conversions.diagnostic_array([{'name': 'x', 'values': {'v': float('nan')}}], 0)
    with pytest.raises(ValueError):
        conversions.diagnostic_array([{'name': 'x', 'values': {'v': np.float32('inf')}}], 0)


@settings(max_examples=30, deadline=None)
@given(finite, finite, st.floats(-3.0, 3.0), finite, finite, finite, st.integers(0, 2**50))
def test_odometry_roundtrip(x, y, theta, vx, vy, omega, stamp):
    msg = roundtrip(conversions.odometry(x, y, theta, vx, vy, omega, stamp, 'odom', 'base_link'))
    state = conversions.odometry_to_pose(msg)
    np.testing.assert_allclose(state[:6], (x, y, theta, vx, vy, omega), atol=1e-9)
    assert state.stamp_ns == stamp
    assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')


def test_occupancy_grid_keeps_row_col_layout_and_origin():
    data = np.array([[0, 100, -1], [50, 0, 0]], dtype=np.int8)
    msg = roundtrip(conversions.occupancy_grid(data, 2.0, (-1.0, 3.0), 'map', 7))
    assert (msg.info.width, msg.info.height) == (3, 2)
    grid = conversions.grid_from_occupancy(msg)
    np.testing.assert_array_equal(grid.data, data)
    assert (grid.resolution, grid.origin, grid.frame_id, grid.stamp_ns) == (
        2.0, (-1.0, 3.0), 'map', 7)
    with pytest.raises(ValueError, match='-1..100'):
        conversions.occupancy_grid(np.array([[101]]), 1.0)
    with pytest.raises(ValueError, match='resolution'):
        conversions.occupancy_grid(data, 0.0)


def test_multi_dof_trajectory_roundtrip_keeps_times_and_reference():
    t = np.array([0.0, 0.02, 0.5, 1.25])
    cols = [t, t * 2, -t, t / 4, t + 1, t - 1, t * 0.1]
    msg = roundtrip(conversions.multi_dof_joint_trajectory(*cols, reference_ns=3_000_000_123,
                                                           frame_id='map'))
    assert conversions.time_to_ns(msg.points[2].time_from_start) == 500_000_000
    back = conversions.se2_from_trajectory(msg)
    for got, want in zip(back[:7], cols, strict=True):
        np.testing.assert_allclose(got, want, atol=1e-9)
    assert (back.reference_ns, back.frame_id) == (3_000_000_123, 'map')
    with pytest.raises(ValueError, match='non-decreasing'):
        conversions.multi_dof_joint_trajectory(t[::-1], *cols[1:], reference_ns=0)
    with pytest.raises(ValueError, match='length'):
        conversions.multi_dof_joint_trajectory(t, t[:2], *cols[2:], reference_ns=0)


def test_diagnostic_array_roundtrip():
    statuses = [{'name': 'coverage', 'level': 'WARN', 'message': 'stale', 'hardware_id': 'r0',
                 'values': {'coverage_ratio': 0.25, 'covered': 3, 'done': True}}]
    back = conversions.statuses_from_diagnostic_array(
        roundtrip(conversions.diagnostic_array(statuses, 9)))
    assert back[0]['level'] == 1 and back[0]['message'] == 'stale'
    assert back[0]['values'] == {'coverage_ratio': '0.25', 'covered': '3', 'done': 'True'}
    with pytest.raises(ValueError, match='level'):
        conversions.diagnostic_array([{'name': 'x', 'level': 7}], 0)


def test_time_messages_split_seconds_and_nanoseconds():
    stamp = conversions.time_msg(12_345_678_901)
    assert (stamp.sec, stamp.nanosec) == (12, 345_678_901)
    assert conversions.time_to_ns(stamp) == 12_345_678_901
    with pytest.raises(ValueError):
        conversions.time_msg(-1)
