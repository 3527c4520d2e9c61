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

"""Offline tests of the bosdyn-client adapter: the protobufs it builds and its batching."""

import importlib.util
import math
import subprocess
import sys

from hilbert_coverage_ros.motion.path import wrap_angle
from hilbert_coverage_ros.robots.safety import KeepOutZone
from hilbert_coverage_ros.robots.sdk import RobotSdk
from hilbert_coverage_ros.robots.spot import bosdyn_sdk
import numpy as np
import pytest

needs_bosdyn = pytest.mark.skipif(importlib.util.find_spec('bosdyn') is None,
                                  reason='bosdyn-client (the [spot] extra) is not installed')


def test_package_imports_without_bosdyn():
    code = ('import sys; import hilbert_coverage_ros.robots.spot.bosdyn_sdk, '
            'hilbert_coverage_ros.robots.spot.kinematic, hilbert_coverage_ros.robots.safety; '
            "assert not any(m.split('.')[0] == 'bosdyn' for m in sys.modules)")
    subprocess.run([sys.executable, '-c', code], check=True, timeout=60)


def test_missing_bosdyn_raises_a_clear_import_error(monkeypatch):
    bosdyn_sdk._bosdyn.cache_clear()
    monkeypatch.setitem(sys.modules, 'bosdyn', None)
    try:
        with pytest.raises(ImportError, match=r'\[spot\] extra'):
            bosdyn_sdk.build_trajectory_command(np.zeros((1, 4)), 0.0, 'vision')
    finally:
        bosdyn_sdk._bosdyn.cache_clear()


def test_batches_overlap_and_cover_every_point():
    batches = bosdyn_sdk.trajectory_batches(13, 5, 1)
    assert batches == [(0, 5), (4, 9), (8, 13)]
    batches = bosdyn_sdk.trajectory_batches(600, 250, 50)
    assert batches == [(0, 250), (200, 450), (400, 600)]
    assert bosdyn_sdk.trajectory_batches(3, 250, 50) == [(0, 3)]
    with pytest.raises(ValueError, match='overlap'):
        bosdyn_sdk.trajectory_batches(10, 5, 5)


def _timed(n=600, dt=0.02):
    t = np.arange(n) * dt
    return np.column_stack([t, 0.5 * t, np.zeros(n), np.full(n, 3.5)])


@needs_bosdyn
def test_command_protobuf_carries_the_timed_poses():
    from bosdyn.api.spot import robot_command_pb2 as spot_command_pb2
    from bosdyn.util import duration_to_seconds

    points = _timed(5)
    command = bosdyn_sdk.build_trajectory_command(points, 1700000000.25, 'odom')
    request = command.synchronized_command.mobility_command.se2_trajectory_request
    assert request.se2_frame_name == 'odom'
    traj = request.trajectory
    assert traj.reference_time.seconds == 1700000000
    assert traj.reference_time.nanos == 250_000_000
    assert len(traj.points) == 5
    for row, point in zip(points, traj.points, strict=True):
        assert duration_to_seconds(point.time_since_reference) == pytest.approx(row[0])
        assert point.pose.position.x == pytest.approx(row[1])
        assert point.pose.position.y == pytest.approx(row[2])
        assert point.pose.angle == pytest.approx(wrap_angle(row[3]))
    params = spot_command_pb2.MobilityParams()
    assert command.synchronized_command.mobility_command.params.Unpack(params)
    with pytest.raises(ValueError, match='frame'):
        bosdyn_sdk.build_trajectory_command(points, 0.0, 'map')


class _Recorder:
    """A stand-in for the bosdyn clients: records calls, returns canned answers."""

    def __init__(self, fail=None):
        self.calls = []
        self.fail = fail
        self.state = None

    def robot_command(self, command, end_time_secs=None, timesync_endpoint=None):
        if self.fail is not None:
            raise self.fail
        self.calls.append(('robot_command', command, end_time_secs, timesync_endpoint))
        return len(self.calls)

    def acquire(self):
        from bosdyn.api import lease_pb2
        from bosdyn.client.lease import Lease

        proto = lease_pb2.Lease(resource='body', epoch='e1', sequence=[3])
        self.calls.append(('acquire',))
        return Lease(proto)

    def retain_lease(self, lease):
        self.calls.append(('retain', lease))

    def return_lease(self, lease):
        self.calls.append(('return', lease))

    def get_robot_state(self):
        return self.state


class _TimeSync:
    """A time-sync endpoint with a fixed skew of +100 s."""

    def __init__(self):
        from bosdyn.util import seconds_to_duration

        self.has_established_time_sync = False
        self.clock_skew = seconds_to_duration(100.0)
        self.round_trip_time = seconds_to_duration(0.004)

    def establish_timesync(self):
        self.has_established_time_sync = True

    def get_new_estimate(self):
        return True

    def robot_timestamp_from_local_secs(self, local):
        from bosdyn.util import seconds_to_timestamp

        return seconds_to_timestamp(local + 100.0)


class _Robot:
    """A stand-in for an authenticated bosdyn Robot."""

    def __init__(self, client):
        self.client = client
        self.time_sync = type('TimeSyncThread', (), {'endpoint': _TimeSync()})()
        self.powered = False

    def ensure_client(self, name):
        return self.client

    def power_on(self, timeout_sec):
        self.powered = True


class _Estop:
    """A stand-in for an EstopEndpoint that counts check-ins."""

    def __init__(self):
        self.check_ins = 0

    def allow(self):
        self.check_ins += 1


def _sdk(fail=None, zones=()):
    client = _Recorder(fail)
    estop = _Estop()
    sdk = bosdyn_sdk.BosdynSdk(_Robot(client), zones=zones, estop_endpoint=estop)
    return sdk, client, estop


@needs_bosdyn
def test_sdk_implements_the_protocol_and_its_housekeeping():
    sdk, client, estop = _sdk()
    assert isinstance(sdk, RobotSdk)
    skew = sdk.time_sync()
    assert skew.offset_s == pytest.approx(100.0) and skew.round_trip_s == pytest.approx(0.004)
    assert sdk.robot_time(5.0) == pytest.approx(105.0)
    with pytest.raises(ValueError, match='lease'):
        sdk.keep_lease_alive()
    lease = sdk.acquire_lease()
    assert lease.resource == 'body' and lease.sequence == (3,)
    sdk.keep_lease_alive()
    sdk.return_lease()
    assert [c[0] for c in client.calls] == ['acquire', 'retain', 'return']
    sdk.estop_check_in()
    sdk.estop_check_in()
    assert estop.check_ins == 2
    sdk.power_on()
    assert sdk.robot.powered


@needs_bosdyn
def test_long_trajectory_goes_out_in_overlapping_batches():
    from bosdyn.util import duration_to_seconds

    sdk, client, _ = _sdk()
    points = _timed(600)
    reference = 50.0
    result = sdk.send_se2_trajectory(points, reference, 'vision')
    assert result.accepted
    sent = [c for c in client.calls if c[0] == 'robot_command']
    assert len(sent) == 1
    sdk.update(reference + points[199, 0])  # just before the second batch's first point
    assert len([c for c in client.calls if c[0] == 'robot_command']) == 1
    sdk.update(reference + points[200, 0])
    sdk.update(reference + points[300, 0])
    sdk.update(reference + points[400, 0])
    sdk.update(reference + points[599, 0])
    sent = [c for c in client.calls if c[0] == 'robot_command']
    assert len(sent) == 3
    starts = []
    for _, command, end_time, endpoint in sent:
        traj = command.synchronized_command.mobility_command.se2_trajectory_request.trajectory
        # One reference time for all batches; the client converts it to robot time.
        assert traj.reference_time.seconds + traj.reference_time.nanos * 1e-9 == reference
        times = [duration_to_seconds(p.time_since_reference) for p in traj.points]
        starts.append(times[0])
        assert end_time == pytest.approx(reference + times[-1] + sdk.config.end_slack_s)
        assert endpoint is sdk.robot.time_sync.endpoint
    assert starts == pytest.approx([points[0, 0], points[200, 0], points[400, 0]])


@needs_bosdyn
def test_refusals_come_back_as_results():
    from bosdyn.client.exceptions import Error

    zone = KeepOutZone.rectangle(1.0, -1.0, 2.0, 1.0)
    sdk, client, _ = _sdk(zones=[zone])
    result = sdk.send_se2_trajectory(_timed(600), 0.0, 'vision')
    assert not result.accepted and 'keep-out' in result.message
    assert not client.calls
    sdk, client, _ = _sdk(fail=Error('not powered on'))
    result = sdk.send_se2_trajectory(_timed(10), 0.0, 'vision')
    assert not result.accepted and 'not powered on' in result.message


@needs_bosdyn
def test_stop_drops_queued_batches():
    sdk, client, _ = _sdk()
    sdk.send_se2_trajectory(_timed(600), 0.0, 'vision')
    sdk.stop()
    sdk.update(1e9)
    sent = [c[1] for c in client.calls if c[0] == 'robot_command']
    assert len(sent) == 2 and sent[-1].full_body_command.HasField('stop_request')


@needs_bosdyn
def test_robot_state_reads_pose_velocity_and_flags():
    from bosdyn.api import geometry_pb2, robot_state_pb2
    from bosdyn.client.math_helpers import Quat, SE3Pose

    sdk, client, _ = _sdk()
    state = robot_state_pb2.RobotState()
    kin = state.kinematic_state
    kin.acquisition_timestamp.seconds = 200
    edges = kin.transforms_snapshot.child_to_parent_edge_map
    edges['vision'].parent_frame_name = ''
    edges['body'].parent_frame_name = 'vision'
    edges['body'].parent_tform_child.CopyFrom(
        SE3Pose(1.5, -2.0, 0.4, Quat.from_yaw(math.pi / 4)).to_proto())
    kin.velocity_of_body_in_vision.linear.CopyFrom(geometry_pb2.Vec3(x=0.3, y=0.1, z=0.0))
    kin.velocity_of_body_in_vision.angular.z = 0.2
    state.power_state.motor_power_state = robot_state_pb2.PowerState.STATE_ON
    state.estop_states.add(name='sw', state=robot_state_pb2.EStopState.STATE_NOT_ESTOPPED)
    client.state = state
    out = sdk.robot_state()
    assert (out.x, out.y) == pytest.approx((1.5, -2.0))
    assert out.theta == pytest.approx(math.pi / 4)
    assert (out.vx, out.vy, out.omega) == pytest.approx((0.3, 0.1, 0.2))
    assert out.powered and not out.estopped and out.frame == 'vision' and out.time_s == 200


@needs_bosdyn
def test_connect_authenticates_and_syncs_time(monkeypatch):
    import bosdyn.client

    robot = _Robot(_Recorder())
    seen = {}

    class _Sdk:
        """A stand-in for bosdyn's Sdk."""

        def create_robot(self, hostname):
            seen['host'] = hostname
            robot.authenticate = lambda user, password: seen.update(user=user, password=password)
            return robot

    monkeypatch.setattr(bosdyn.client, 'create_standard_sdk', lambda name: _Sdk())
    sdk = bosdyn_sdk.BosdynSdk.connect('192.168.80.3', 'admin', 'secret')
    assert seen == {'host': '192.168.80.3', 'user': 'admin', 'password': 'secret'}
    assert sdk.robot is robot and robot.time_sync.endpoint.has_established_time_sync
