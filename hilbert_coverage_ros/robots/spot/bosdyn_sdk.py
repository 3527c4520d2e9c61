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
RobotSdk over Boston Dynamics' bosdyn-client (the optional ``[spot]`` extra).

bosdyn is imported only when this module's functions run, so the package imports and tests
without it. Command building is pure (no robot needed); :class:`BosdynSdk` sends long
trajectories in overlapping batches, all on one reference time, as Spot's ROS 2 driver does.
"""

from dataclasses import dataclass
import functools
import importlib
import math
import os
import types

from hilbert_coverage_ros.motion.path import wrap_angle
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.robots.sdk import (
    ClockSkew, CommandResult, FRAMES, LeaseInfo, RobotState, SdkSettings)
import numpy as np

_MISSING = ('bosdyn-client is not installed; install the [spot] extra '
            '(pip install bosdyn-client) to drive a real Spot')


_MODULES = {name: f'bosdyn.{path}' for name, path in (
    ('util', 'util'), ('basic_command_pb2', 'api.basic_command_pb2'),
    ('geometry_pb2', 'api.geometry_pb2'), ('mobility_command_pb2', 'api.mobility_command_pb2'),
    ('robot_command_pb2', 'api.robot_command_pb2'), ('robot_state_pb2', 'api.robot_state_pb2'),
    ('synchronized_command_pb2', 'api.synchronized_command_pb2'),
    ('trajectory_pb2', 'api.trajectory_pb2'), ('exceptions', 'client.exceptions'),
    ('frame_helpers', 'client.frame_helpers'), ('estop', 'client.estop'),
    ('lease', 'client.lease'), ('robot_command', 'client.robot_command'),
    ('robot_state', 'client.robot_state'))}


@functools.lru_cache(maxsize=1)
def _bosdyn() -> types.SimpleNamespace:
    """Import the bosdyn modules this adapter uses, or raise ImportError saying how to get them."""
    try:
        return types.SimpleNamespace(**{name: importlib.import_module(path)
                                        for name, path in _MODULES.items()})
    except ImportError as err:
        raise ImportError(_MISSING) from err


def trajectory_batches(n_points: int, batch_size: int, overlap: int) -> list:
    """
    Split ``n_points`` into index ranges [start, stop) of at most ``batch_size`` points.

    Consecutive batches share ``overlap`` points, so the next batch starts while the previous
    one still has ``overlap - 1`` points ahead; the last batch ends at the last point.
    """
    if batch_size < 2 or not 0 < overlap < batch_size:
        raise ValueError(f'need batch_size >= 2 and 0 < overlap < batch_size, got '
                         f'batch_size={batch_size}, overlap={overlap}')
    if n_points < 1:
        raise ValueError(f'n_points must be >= 1, got {n_points}')
    stride = batch_size - overlap
    out = []
    start = 0
    while True:
        stop = min(start + batch_size, n_points)
        out.append((start, stop))
        if stop == n_points:
            return out
        start += stride


def build_se2_trajectory(points, reference_time_s: float):
    """Return a bosdyn ``trajectory_pb2.SE2Trajectory`` of timed poses (M, 4)."""
    bd = _bosdyn()
    arr = np.asarray(points, dtype=np.float64)
    traj = bd.trajectory_pb2.SE2Trajectory(
        reference_time=bd.util.seconds_to_timestamp(float(reference_time_s)),
        interpolation=bd.trajectory_pb2.POS_INTERP_LINEAR)
    for t, x, y, theta in arr:
        traj.points.add(
            pose=bd.geometry_pb2.SE2Pose(position=bd.geometry_pb2.Vec2(x=float(x), y=float(y)),
                                         angle=wrap_angle(float(theta))),
            time_since_reference=bd.util.seconds_to_duration(float(t)))
    return traj


def build_trajectory_command(points, reference_time_s: float, frame: str, params=None):
    """
    Return the ``RobotCommand`` that makes Spot follow timed poses (M, 4) in ``frame``.

    The SE2Trajectory (reference time plus points at ``time_since_reference``) goes into a
    ``basic_command_pb2.SE2TrajectoryCommand.Request`` with ``se2_frame_name`` ``frame``
    ('vision' or 'odom'), a mobility command with ``params`` (default
    ``RobotCommandBuilder.mobility_params()``), and a synchronized RobotCommand.
    ``RobotCommandClient.robot_command`` converts ``reference_time`` from the local clock to the
    robot's (through its time-sync endpoint), so pass a local time here; ``end_time`` is set
    from its ``end_time_secs`` argument.
    """
    if frame not in FRAMES:
        raise ValueError(f'frame must be one of {FRAMES}, got {frame!r}')
    bd = _bosdyn()
    request = bd.basic_command_pb2.SE2TrajectoryCommand.Request(
        trajectory=build_se2_trajectory(points, reference_time_s), se2_frame_name=frame)
    mobility = bd.mobility_command_pb2.MobilityCommand.Request(se2_trajectory_request=request)
    mobility.params.Pack(params if params is not None else
                         bd.robot_command.RobotCommandBuilder.mobility_params())
    return bd.robot_command_pb2.RobotCommand(
        synchronized_command=bd.synchronized_command_pb2.SynchronizedCommand.Request(
            mobility_command=mobility))


@dataclass(frozen=True)
class BosdynConfig:
    """Limits the adapter checks before sending, batching, and E-Stop/lease settings."""

    v_max: float = 1.6  # m/s, refused above (Spot's hardware limit)
    omega_max: float = 1.5  # rad/s
    batch_size: int = 250  # points per RobotCommand
    overlap: int = 50  # points shared by consecutive batches (1 s at 50 Hz)
    end_slack_s: float = 1.0  # s, a batch's command ends this long after its last point
    estop_timeout_s: float = 9.0  # s
    client_name: str = 'hilbert_coverage_ros'


class BosdynSdk:
    """
    :class:`~hilbert_coverage_ros.robots.sdk.RobotSdk` over an authenticated ``bosdyn`` Robot.

    ``robot`` is ``bosdyn.client.create_standard_sdk(name).create_robot(host)`` after
    ``authenticate``; the local clock is ``time.time()`` (bosdyn's time sync compares against
    it). Keep-out ``zones`` drop commands before they are sent. ``estop_endpoint`` defaults to a
    new ``EstopEndpoint`` set up as the robot's only E-Stop (``force_simple_setup``) at the
    first check-in.
    """

    def __init__(self, robot, config: BosdynConfig = BosdynConfig(), zones=(),
                 estop_endpoint=None) -> None:
        """Bind to ``robot`` and its clients; nothing is sent yet."""
        bd = self._bd = _bosdyn()
        self.robot = robot
        self.config = config
        self.zones = tuple(zones)
        self._command_client = robot.ensure_client(
            bd.robot_command.RobotCommandClient.default_service_name)
        self._lease_client = robot.ensure_client(bd.lease.LeaseClient.default_service_name)
        self._state_client = robot.ensure_client(
            bd.robot_state.RobotStateClient.default_service_name)
        self._time_sync = robot.time_sync.endpoint
        self._estop = estop_endpoint
        self._lease = None
        self._queue = []  # batches to send: (due local time, points, reference time, frame)
        self._frame = 'vision'
        self._end_robot_s = -math.inf
        self._message = ''

    @classmethod
    def connect(cls, hostname: str, username: str, password: str,
                config: BosdynConfig = BosdynConfig(), zones=()) -> 'BosdynSdk':
        """Create, authenticate and time-sync a bosdyn Robot at ``hostname``; wrap it."""
        _bosdyn()
        from bosdyn.client import create_standard_sdk

        robot = create_standard_sdk(config.client_name).create_robot(hostname)
        robot.authenticate(username, password)
        sdk = cls(robot, config, zones)
        sdk.time_sync()
        return sdk

    def time_sync(self) -> ClockSkew:
        """Run the time-sync exchange (establishing it the first time); return the skew."""
        if self._time_sync.has_established_time_sync:
            self._time_sync.get_new_estimate()
        else:
            self._time_sync.establish_timesync()
        skew = self._bd.util.duration_to_seconds(self._time_sync.clock_skew)
        round_trip = self._bd.util.duration_to_seconds(self._time_sync.round_trip_time)
        return ClockSkew(skew, round_trip)

    def robot_time(self, local_time_s: float) -> float:
        """Convert a local time to the robot's clock through the time-sync endpoint."""
        stamp = self._time_sync.robot_timestamp_from_local_secs(float(local_time_s))
        return stamp.seconds + stamp.nanos * 1e-9

    def acquire_lease(self) -> LeaseInfo:
        """Acquire the body lease."""
        self._lease = self._lease_client.acquire()
        proto = self._lease.lease_proto
        return LeaseInfo(proto.resource, proto.epoch, tuple(proto.sequence))

    def keep_lease_alive(self) -> None:
        """Retain the held lease; raise ValueError when none is held."""
        if self._lease is None:
            raise ValueError('lease: none held (call acquire_lease first)')
        self._lease_client.retain_lease(self._lease)

    def return_lease(self) -> None:
        """Return the held lease (no-op without one)."""
        if self._lease is not None:
            self._lease_client.return_lease(self._lease)
            self._lease = None

    def estop_check_in(self) -> None:
        """Check in with the E-Stop (allow motor power), setting the endpoint up first."""
        if self._estop is None:
            estop = self._bd.estop
            client = self.robot.ensure_client(estop.EstopClient.default_service_name)
            self._estop = estop.EstopEndpoint(client, self.config.client_name,
                                              self.config.estop_timeout_s)
            self._estop.force_simple_setup()
        self._estop.allow()

    def power_on(self) -> None:
        """Power the motors on (blocking, as bosdyn's Robot.power_on)."""
        self.robot.power_on(timeout_sec=20)

    def send_se2_trajectory(self, points, reference_time_s: float,
                            frame: str) -> CommandResult:
        """Gate and send the first batch now; the rest go out from ``update``."""
        try:
            arr = safety.gate_command(points, frame, self.zones, v_max=self.config.v_max,
                                      omega_max=self.config.omega_max)
        except ValueError as err:
            self._message = str(err)
            return CommandResult(False, 0, self._message)
        batches = trajectory_batches(arr.shape[0], self.config.batch_size, self.config.overlap)
        self._queue = [(reference_time_s + arr[start, 0], arr[start:stop], reference_time_s,
                        frame) for start, stop in batches]
        self._frame = frame
        return self._send_next()

    def update(self, local_time_s: float) -> None:
        """Send the next batch once the robot reaches its first point (inside the overlap)."""
        if self._queue and local_time_s >= self._queue[0][0]:
            self._send_next()

    def _send_next(self) -> CommandResult:
        _, batch, reference, frame = self._queue.pop(0)
        command = build_trajectory_command(batch, reference, frame)
        end_local = reference + batch[-1, 0] + self.config.end_slack_s
        try:
            command_id = self._command_client.robot_command(
                command, end_time_secs=end_local, timesync_endpoint=self._time_sync)
        except self._bd.exceptions.Error as err:
            self._queue = []
            self._message = f'robot refused the trajectory: {err}'
            return CommandResult(False, 0, self._message)
        self._end_robot_s = self.robot_time(reference + batch[-1, 0])
        self._message = ''
        return CommandResult(True, int(command_id), 'accepted')

    def stop(self) -> None:
        """Drop queued batches and send a stop command."""
        self._queue = []
        self._end_robot_s = -math.inf
        builder = self._bd.robot_command.RobotCommandBuilder
        self._command_client.robot_command(builder.stop_command())

    def robot_state(self) -> RobotState:
        """Return the body pose and velocity in the last command's frame, and status flags."""
        bd = self._bd
        state = self._state_client.get_robot_state()
        kin = state.kinematic_state
        pose = bd.frame_helpers.get_a_tform_b(kin.transforms_snapshot, self._frame,
                                              bd.frame_helpers.BODY_FRAME_NAME)
        se2 = pose.get_closest_se2_transform()
        vel = kin.velocity_of_body_in_vision if self._frame == 'vision' else \
            kin.velocity_of_body_in_odom
        stamp = kin.acquisition_timestamp
        time_s = stamp.seconds + stamp.nanos * 1e-9
        power = state.power_state.motor_power_state
        estopped = any(e.state == bd.robot_state_pb2.EStopState.STATE_ESTOPPED
                       for e in state.estop_states)
        return RobotState(
            time_s=time_s, x=float(se2.x), y=float(se2.y), theta=wrap_angle(float(se2.angle)),
            vx=float(vel.linear.x), vy=float(vel.linear.y), omega=float(vel.angular.z),
            frame=self._frame, powered=power == bd.robot_state_pb2.PowerState.STATE_ON,
            estopped=estopped, lease_held=self._lease is not None,
            executing=bool(self._queue) or time_s < self._end_robot_s, safety_stop=False,
            message=self._message)


def connect_from_environment(settings: SdkSettings) -> BosdynSdk:
    """
    Connect to the Spot at ``settings.hostname`` (the registry's 'bosdyn' factory).

    The credentials come from BOSDYN_CLIENT_USERNAME and BOSDYN_CLIENT_PASSWORD, never from a
    parameters file; ValueError when either is unset.
    """
    username = os.environ.get('BOSDYN_CLIENT_USERNAME', '')
    password = os.environ.get('BOSDYN_CLIENT_PASSWORD', '')
    if not username or not password:
        raise ValueError("sdk 'bosdyn': set BOSDYN_CLIENT_USERNAME and BOSDYN_CLIENT_PASSWORD")
    return BosdynSdk.connect(settings.hostname, username, password,
                             BosdynConfig(v_max=settings.v_max, omega_max=settings.omega_max),
                             settings.zones)
