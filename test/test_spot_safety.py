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

"""Tests for the bridge safety logic: keep-out zones, the watchdog, trajectory checks."""

from hilbert_coverage_ros.motion import sampling
from hilbert_coverage_ros.robots import safety
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

SQUARE = safety.KeepOutZone.rectangle(2.0, 2.0, 4.0, 4.0, name='square')


def test_contains_inside_outside_and_margin():
    pts = np.array([[3.0, 3.0], [1.0, 3.0], [4.0, 3.0], [4.2, 3.0], [5.0, 5.0]])
    np.testing.assert_array_equal(SQUARE.contains(pts), [True, False, True, False, False])
    wide = safety.KeepOutZone(SQUARE.vertices, margin=0.3)
    np.testing.assert_array_equal(wide.contains(pts), [True, False, True, True, False])


def test_segment_crossing_a_zone_is_a_violation_even_with_clear_endpoints():
    path = np.array([[0.0, 3.0], [1.0, 3.0], [6.0, 3.0], [7.0, 3.0]])
    assert safety.keep_out_violation(path, [SQUARE]) == 2
    assert safety.keep_out_violation(path[[0, 1]], [SQUARE]) is None
    assert safety.keep_out_violation(path, []) is None


def test_violation_reports_the_earliest_index_over_zones():
    far = safety.KeepOutZone.rectangle(10.0, -1.0, 11.0, 1.0)
    near = safety.KeepOutZone(np.array([[3.0, -1.0], [4.0, 0.0], [3.0, 1.0]]))  # a triangle
    path = np.column_stack([np.linspace(0.0, 12.0, 13), np.zeros(13)])
    assert safety.keep_out_violation(path, [far, near]) == 3
    assert safety.keep_out_violation(path, [far]) == 10


def test_violation_accepts_trajectories_and_timed_poses():
    tr = sampling.time_parameterize([[0.0, 3.0], [6.0, 3.0]], v_max=1.0, a_max=1.0,
                                    omega_max=1.0)
    index = safety.keep_out_violation(tr, [SQUARE])
    assert index is not None and tr.x[index] >= 2.0 and tr.x[index - 1] < 2.0
    assert safety.keep_out_violation(tr.timed_poses(), [SQUARE]) == index
    with pytest.raises(ValueError, match='shape'):
        safety.keep_out_violation(np.zeros((3, 3)), [SQUARE])


@settings(max_examples=40, deadline=None)
@given(a=st.tuples(st.floats(-5, 9), st.floats(-5, 9)),
       b=st.tuples(st.floats(-5, 9), st.floats(-5, 9)))
def test_segment_test_agrees_with_dense_sampling(a, b):
    seg = np.linspace(a, b, 2001)
    dense = SQUARE.contains(seg).any()
    exact = bool(SQUARE.hits_segments(np.array([a]), np.array([b]))[0])
    # Dense sampling can only miss a corner clip (within one sample spacing), never invent one.
    assert exact or not dense
    if exact and not dense:
        step = np.linalg.norm(np.subtract(b, a)) / 2000
        assert safety.KeepOutZone(SQUARE.vertices, margin=step + 1e-9).contains(seg).any()


def test_zone_validation():
    with pytest.raises(ValueError, match='vertices'):
        safety.KeepOutZone(np.zeros((2, 2)))
    with pytest.raises(ValueError, match='margin'):
        safety.KeepOutZone(SQUARE.vertices, margin=-1.0)
    with pytest.raises(ValueError, match='x_min < x_max'):
        safety.KeepOutZone.rectangle(1.0, 0.0, 0.0, 1.0)


def test_watchdog_odometry_and_setpoints():
    dog = safety.Watchdog(setpoint_timeout_s=0.5, odom_timeout_s=0.2)
    assert dog.reason(0.0) is not None and 'odometry' in dog.reason(0.0)
    dog.feed_odometry(1.0)
    assert dog.reason(1.1) is None  # no setpoint yet: nothing to stop
    assert dog.reason(1.3) is not None and 'odometry stale' in dog.reason(1.3)
    dog.feed_odometry(1.3)
    dog.feed_setpoints(1.3, end_time=5.0)  # a trajectory running until t = 5 s
    for now in np.arange(1.3, 5.4, 0.1):
        dog.feed_odometry(now)
        assert dog.reason(now) is None
    dog.feed_odometry(5.6)
    assert dog.reason(5.6) is not None and 'setpoints stale' in dog.reason(5.6)
    dog.feed_setpoints(5.6)
    assert dog.reason(5.7) is None
    with pytest.raises(ValueError, match='odom_timeout_s'):
        safety.Watchdog(1.0, 0.0)


def _poses(t, x, y, theta):
    return np.column_stack([t, x, y, theta])


def test_validate_accepts_a_parameterised_trajectory():
    tr = sampling.time_parameterize([[0, 0], [2, 0], [2, 2]], v_max=0.8, a_max=0.5,
                                    omega_max=1.0)
    out = safety.validate_se2_trajectory(tr.timed_poses(), 'vision', v_max=0.8, omega_max=1.0)
    assert out.shape == (tr.t.size, 4)


@pytest.mark.parametrize('points, frame, match', [
    (_poses([0, 1], [0, 1], [0, 0], [0, 0]), 'map', 'frame'),
    (np.zeros((3, 3)), 'odom', r'\(M >= 1, 4\)'),
    (_poses([0, 1], [0, np.nan], [0, 0], [0, 0]), 'odom', r'points\[1\] is not finite'),
    (_poses([-1, 1], [0, 1], [0, 0], [0, 0]), 'odom', '>= 0'),
    (_poses([0, 1, 1], [0, 0.1, 0.2], [0, 0, 0], [0, 0, 0]), 'odom', r'strictly: points\[2\]'),
    (_poses([0, 1], [0, 2], [0, 0], [0, 0]), 'odom', 'v_max'),
    (_poses([0, 1], [0, 0], [0, 0], [0, 3]), 'odom', 'omega_max'),
])
def test_validate_rejects(points, frame, match):
    with pytest.raises(ValueError, match=match):
        safety.validate_se2_trajectory(points, frame, v_max=1.0, omega_max=1.0)


def test_gate_command_drops_commands_entering_a_zone():
    points = _poses([0, 4, 8], [0, 3, 6], [3, 3, 3], [0, 0, 0])
    with pytest.raises(safety.KeepOutViolation) as err:
        safety.gate_command(points, 'odom', [SQUARE], v_max=1.0, omega_max=1.0)
    assert err.value.index == 1
    clear = _poses([0, 4], [0, 1], [3, 3], [0, 0])
    assert safety.gate_command(clear, 'odom', [SQUARE], v_max=1.0, omega_max=1.0).shape == (2, 4)


def test_gate_command_covers_the_approach_from_the_robot():
    plan = _poses([0, 2], [1.0, 1.0], [3.0, 1.0], [0, 0])  # from (1, 3) to (1, 1), 1 m/s

    def gate(points, start, offset=0.5, zones=()):
        return safety.gate_command(points, 'odom', list(zones), v_max=1.0, omega_max=1.0,
                                   start=start, max_start_offset_m=offset)

    assert gate(plan, (0.0, 1.3, 3.0)).shape == (2, 4)
    with pytest.raises(safety.StartOffsetError, match='starts 2.00 m') as err:
        gate(plan[:1], (0.0, 3.0, 3.0))  # one point is no excuse
    assert err.value.offset_m == pytest.approx(2.0)
    # A late command is compared with the setpoint due now: 1 s in, (1, 2).
    assert gate(plan, (1.0, 1.0, 2.2)).shape == (2, 4)
    with pytest.raises(safety.StartOffsetError, match='starts 1.00 m'):
        gate(plan, (1.0, 1.0, 3.0))
    # Due 0.2 s from now, 0.4 m away: 2 m/s on the approach.
    with pytest.raises(ValueError, match='on the approach'):
        gate(plan, (-0.2, 1.4, 3.0))
    assert gate(plan, (-0.5, 1.4, 3.0)).shape == (2, 4)
    # The approach crosses the square; the plan itself does not touch it.
    beside = _poses([0, 2], [4.1, 4.1], [3.0, 1.0], [0, 0])
    with pytest.raises(safety.KeepOutViolation, match='approach') as hit:
        gate(beside, (0.0, 1.9, 3.0), offset=3.0, zones=[SQUARE])
    assert hit.value.index == 0
    with pytest.raises(ValueError, match='finite'):
        gate(plan, (0.0, np.nan, 3.0))
    # Without a start (no robot pose to compare with) only the setpoints are checked.
    assert safety.gate_command(plan, 'odom', [], v_max=1.0, omega_max=1.0).shape == (2, 4)


def test_keep_out_zone_parameter_format():
    zones = safety.parse_keep_out_zones('4 0 5 2', safety.KEEP_OUT_MARGIN_M)
    assert [z.name for z in zones] == ['keep_out_0']
    assert zones[0].contains([[3.8, 1.0]])[0] and not zones[0].contains([[3.6, 1.0]])[0]
    with pytest.raises(ValueError, match=r'keep_out_zones\[0\]'):
        safety.parse_keep_out_zones('a b c d', 0.0)
