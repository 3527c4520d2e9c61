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

"""Tests for the kinematic Spot model behind the SDK stub."""

from hilbert_coverage_ros.core.grid import cell_to_point
from hilbert_coverage_ros.motion import sampling
from hilbert_coverage_ros.robots.safety import KeepOutZone
from hilbert_coverage_ros.robots.sdk import RobotSdk
from hilbert_coverage_ros.robots.spot.kinematic import KinematicConfig, KinematicSpot
import numpy as np
import pytest

DT = 0.02
CELLS = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 2], [1, 2], [2, 2], [2, 1], [2, 0]])


def _plan(resolution=2.0, **kwargs):
    points = cell_to_point(CELLS, resolution)
    return points, sampling.time_parameterize(points, v_max=0.8, a_max=0.5, omega_max=0.9,
                                              **kwargs)


def _ready(config=None, zones=(), start=(1.0, 1.0, 0.0)):
    spot = KinematicSpot(config or KinematicConfig(), zones, start)
    spot.acquire_lease()
    return spot


def _run(spot, seconds):
    truth, odom = [], []
    for _ in range(int(round(seconds / DT))):
        spot.step(DT)
        truth.append(spot.ground_truth())
        state = spot.robot_state()
        odom.append((state.x, state.y, state.theta))
    return np.array(truth), np.array(odom)


def _planned_path(tr):
    """Return the trajectory's positions as a polyline: every 5th sample and the last."""
    xy = np.column_stack([tr.x, tr.y])
    xy = np.vstack([xy[::5], xy[-1:]])
    return xy[np.concatenate([[True], np.abs(np.diff(xy, axis=0)).sum(axis=1) > 0])]


def _lateral_error(xy, path):
    """Return the distance from each point to the polyline ``path``."""
    a, b = path[:-1][None], path[1:][None]
    ab = b - a
    t = np.clip(((xy[:, None] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
    return np.linalg.norm(xy[:, None] - (a + t[..., None] * ab), axis=-1).min(axis=1)


def test_model_implements_the_protocol():
    assert isinstance(KinematicSpot(), RobotSdk)


@pytest.mark.parametrize('corner', ['stop', 'fillet'])
def test_tracks_a_trajectory_within_5_cm_at_zero_noise(corner):
    points, tr = _plan(corner=corner, fillet_radius=0.8)
    spot = _ready(start=(points[0, 0], points[0, 1], tr.theta[0]))
    result = spot.send_se2_trajectory(tr.timed_poses(), spot.now, 'odom')
    assert result.accepted, result.message
    truth, _ = _run(spot, tr.duration + 2.0)
    error = _lateral_error(truth[:, :2], _planned_path(tr))
    assert error.mean() < 0.05
    assert np.linalg.norm(truth[-1, :2] - points[-1]) < 0.02
    assert not spot.robot_state().safety_stop


def test_clock_offset_is_applied_through_the_reference_time():
    points, tr = _plan()
    spot = _ready(KinematicConfig(clock_offset_s=1234.5), start=(points[0, 0], points[0, 1], 0))
    assert spot.robot_time(10.0) == pytest.approx(1244.5)
    assert spot.time_sync().offset_s == pytest.approx(1234.5)
    # Starting 3 s from now (local clock): the base waits, then follows.
    spot.send_se2_trajectory(tr.timed_poses(), spot.now + 3.0, 'vision')
    truth, _ = _run(spot, 2.5)
    assert np.linalg.norm(truth[-1, :2] - points[0]) < 1e-9
    truth, _ = _run(spot, 4.0)
    assert np.linalg.norm(truth[-1, :2] - points[0]) > 0.2


def test_keep_out_zone_refuses_a_command_that_enters_it():
    points, tr = _plan()
    zone = KeepOutZone.rectangle(2.5, 2.5, 3.5, 3.5, name='pillar')
    spot = _ready(zones=[zone], start=(points[0, 0], points[0, 1], 0))
    result = spot.send_se2_trajectory(tr.timed_poses(), spot.now, 'odom')
    assert not result.accepted and 'keep-out' in result.message
    truth, _ = _run(spot, 2.0)
    assert np.allclose(truth[-1, :2], points[0])


def test_keep_out_zone_stops_the_base_before_entry():
    points = np.array([[1.0, 1.0], [9.0, 1.0]])
    tr = sampling.time_parameterize(points, v_max=1.2, a_max=0.8, omega_max=1.0)
    spot = _ready(start=(1.0, 1.0, 0.0))
    assert spot.send_se2_trajectory(tr.timed_poses(), spot.now, 'odom').accepted
    _run(spot, 2.5)
    # A zone appears across the path once the base is at speed.
    zone = KeepOutZone.rectangle(5.0, 0.0, 6.0, 2.0)
    spot.zones = (zone,)
    truth, _ = _run(spot, 8.0)
    assert (truth[:, 0] < 5.0).all()
    assert not zone.contains(truth[:, :2]).any()
    state = spot.robot_state()
    assert state.safety_stop and not state.executing and 'keep-out' in state.message
    assert np.hypot(state.vx, state.vy) < 1e-9


def test_holds_still_until_the_first_setpoint_is_due_then_tracks():
    spot = _ready(start=(1.0, 1.0, 0.0))
    # One setpoint 0.4 m away, due 2 s from now: before, the base set off at once.
    target = np.array([[0.0, 1.4, 1.0, 0.0]])
    assert spot.send_se2_trajectory(target, spot.now + 2.0, 'odom').accepted
    truth, _ = _run(spot, 1.98)
    assert np.allclose(truth[:, :2], [1.0, 1.0])
    truth, _ = _run(spot, 3.0)
    assert np.linalg.norm(truth[-1, :2] - [1.4, 1.0]) < 0.01
    # Before their time a moving base brakes to rest and waits (here for a plan starting 4 s on).
    _, tr = _plan()
    spot = _ready(start=(1.0, 1.0, tr.theta[0]))
    assert spot.send_se2_trajectory(tr.timed_poses(), spot.now, 'odom').accepted
    _run(spot, 3.0)
    assert spot.send_se2_trajectory(tr.timed_poses(), spot.now + 4.0, 'odom').accepted
    _run(spot, 3.0)
    assert np.hypot(*spot.ground_truth_velocity()[:2]) < 1e-9


def test_refuses_a_command_whose_approach_crosses_a_zone_and_never_enters_it():
    zone = KeepOutZone.rectangle(4.0, 0.0, 5.0, 2.0, margin=0.3)
    spot = _ready(zones=[zone], start=(1.0, 1.0, 0.0))
    # A single setpoint beyond the zone: before, accepted (one point has no segment to test);
    # the base set off at 1.6 m/s and only the guard stopped it at the boundary.
    result = spot.send_se2_trajectory(np.array([[0.0, 9.0, 1.0, 0.0]]), spot.now, 'odom')
    assert not result.accepted and 'approach' in result.message
    truth, _ = _run(spot, 6.0)
    assert np.allclose(truth[:, :2], [1.0, 1.0])
    # Whatever slips through (here the zone appears after the command), the base stops at the
    # boundary: its ground truth never enters.
    spot.zones = ()
    assert spot.send_se2_trajectory(np.array([[0.0, 9.0, 1.0, 0.0]]), spot.now, 'odom').accepted
    spot.zones = (zone,)
    truth, _ = _run(spot, 10.0)
    assert not zone.contains(truth[:, :2]).any() and truth[:, 0].max() > 3.0
    assert spot.robot_state().safety_stop


def test_refuses_without_lease_or_after_estop_timeout():
    points, tr = _plan()
    spot = KinematicSpot(KinematicConfig(estop_timeout_s=0.5), start_pose=(1.0, 1.0, 0.0))
    result = spot.send_se2_trajectory(tr.timed_poses(), 0.0, 'odom')
    assert not result.accepted and 'lease' in result.message
    spot.acquire_lease()
    spot.estop_check_in()
    _run(spot, 0.4)
    spot.estop_check_in()
    _run(spot, 0.4)
    assert not spot.robot_state().estopped
    _run(spot, 0.4)
    state = spot.robot_state()
    assert state.estopped and not state.powered
    assert not spot.send_se2_trajectory(tr.timed_poses(), spot.now, 'odom').accepted
    with pytest.raises(ValueError, match='E-Stop'):
        spot.power_on()


def test_refuses_bad_frame_and_too_fast_trajectories():
    spot = _ready()
    ok = np.array([[0.0, 1.0, 1.0, 0.0], [1.0, 1.5, 1.0, 0.0]])
    assert not spot.send_se2_trajectory(ok, 0.0, 'map').accepted
    fast = np.array([[0.0, 1.0, 1.0, 0.0], [0.1, 2.0, 1.0, 0.0]])
    result = spot.send_se2_trajectory(fast, 0.0, 'odom')
    assert not result.accepted and 'v_max' in result.message
    assert spot.send_se2_trajectory(ok, 0.0, 'odom').accepted


def test_drift_and_noise_are_seeded_and_separate_odometry_from_truth():
    points, tr = _plan()
    config = KinematicConfig(odom_position_noise_m=0.01, odom_heading_noise_rad=0.005,
                             odom_scale_drift=0.02, odom_heading_drift=0.01, seed=7)
    runs = []
    for _ in range(2):
        spot = _ready(config, start=(points[0, 0], points[0, 1], tr.theta[0]))
        spot.send_se2_trajectory(tr.timed_poses(), spot.now, 'odom')
        runs.append(_run(spot, tr.duration))
    (truth_a, odom_a), (truth_b, odom_b) = runs
    np.testing.assert_array_equal(truth_a, truth_b)
    np.testing.assert_array_equal(odom_a, odom_b)
    gap = np.linalg.norm(truth_a[:, :2] - odom_a[:, :2], axis=1)
    assert gap[-1] > 0.01
    # Odometry follows the plan; the truth drifts away from it.
    path = _planned_path(tr)
    assert _lateral_error(odom_a[:, :2], path).mean() < _lateral_error(truth_a[:, :2],
                                                                       path).mean()


def test_stop_brings_the_base_to_rest_within_acceleration_limits():
    tr = sampling.time_parameterize([[1.0, 1.0], [9.0, 1.0]], v_max=1.2, a_max=0.8,
                                    omega_max=1.0)
    config = KinematicConfig()
    spot = _ready(config, start=(1.0, 1.0, 0.0))
    spot.send_se2_trajectory(tr.timed_poses(), spot.now, 'odom')
    _run(spot, 3.0)
    speed_before = np.hypot(*spot.ground_truth_velocity()[:2])
    spot.stop()
    speeds = []
    for _ in range(200):
        spot.step(DT)
        speeds.append(np.hypot(*spot.ground_truth_velocity()[:2]))
    speeds = np.array([speed_before] + speeds)
    assert speeds[-1] == 0.0
    assert (-np.diff(speeds) <= config.a_max * DT + 1e-9).all()


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match='v_max'):
        KinematicConfig(v_max=0.0)
    with pytest.raises(ValueError, match='odom_scale_drift'):
        KinematicConfig(odom_scale_drift=-1.0)
    with pytest.raises(ValueError, match='start_pose'):
        KinematicSpot(start_pose=(0.0, np.nan, 0.0))
    with pytest.raises(ValueError, match='dt'):
        KinematicSpot().step(0.0)
    with pytest.raises(ValueError, match='lease'):
        KinematicSpot().keep_lease_alive()
