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

"""The simulation's stub RobotSdk: commands go to a simulator over a topic, state from odometry."""

from collections.abc import Callable, Sequence
import math
from typing import Optional

from hilbert_coverage_ros.robots.sdk import (
    ClockSkew, CommandResult, LeaseInfo, RobotState, SdkSettings)
import numpy as np


class TopicSdk:
    """
    The stub RobotSdk of the simulation: commands go out on a topic, state comes from odometry.

    The bridge publishes what ``publish_trajectory`` and ``publish_stop`` get (kinematic_sim
    executes it). Lease, E-Stop and time sync are kept locally (the kinematic model holds the
    robot-side lease); the clock skew is zero because simulator and bridge share one clock.
    """

    def __init__(self, publish_trajectory: Callable[[np.ndarray, float, str], None],
                 publish_stop: Callable[[float, str], None], frame_id: str) -> None:
        """Send commands through the two callbacks; report the state in `frame_id`."""
        self.publish_trajectory = publish_trajectory
        self.publish_stop = publish_stop
        self.frame_id = frame_id
        self.lease: Optional[LeaseInfo] = None
        self.commands = 0
        self.executing = False
        self.state: Optional[RobotState] = None

    def observe_odometry(self, time_s: float, pose: Sequence[float],
                         body_twist: Sequence[float]) -> None:
        """Take the robot state from odometry: pose (x, y, theta), twist in the body frame."""
        x, y, theta = pose
        vx, vy, omega = body_twist
        c, s = math.cos(theta), math.sin(theta)
        self.state = RobotState(
            time_s=time_s, x=x, y=y, theta=theta,
            vx=c * vx - s * vy, vy=s * vx + c * vy, omega=omega,
            frame=self.frame_id, powered=True, estopped=False, lease_held=self.lease is not None,
            executing=self.executing, safety_stop=False, message='')

    def time_sync(self) -> ClockSkew:
        """Return the zero skew of a shared clock."""
        return ClockSkew(0.0, 0.0)

    def robot_time(self, local_time_s: float) -> float:
        """Return the local time: the robot shares the clock."""
        return float(local_time_s)

    def acquire_lease(self) -> LeaseInfo:
        """Take the body lease."""
        seq = 1 if self.lease is None else self.lease.sequence[0] + 1
        self.lease = LeaseInfo('body', 'sim', (seq,))
        return self.lease

    def keep_lease_alive(self) -> None:
        """Retain the lease; ValueError when none is held."""
        if self.lease is None:
            raise ValueError('lease: none held')

    def return_lease(self) -> None:
        """Return the lease."""
        self.lease = None

    def estop_check_in(self) -> None:
        """Check in with the E-Stop: nothing to do, the simulated robot has no E-Stop endpoint."""

    def power_on(self) -> None:
        """Nothing to do: the simulated robot stands powered."""

    def send_se2_trajectory(self, points: np.ndarray, reference_time_s: float,
                            frame: str) -> CommandResult:
        """Publish timed poses (M, 4) (no velocities: Spot's SE2 trajectory has none)."""
        self.commands += 1
        if self.lease is None:
            return CommandResult(False, self.commands, 'no lease held')
        self.publish_trajectory(points, reference_time_s, frame)
        self.executing = True
        return CommandResult(True, self.commands, 'sent')

    def update(self, local_time_s: float) -> None:
        """Nothing to send later: whole trajectories go out in one message."""

    def stop(self) -> None:
        """Publish the stop command (a trajectory without points)."""
        self.publish_stop(0.0 if self.state is None else self.state.time_s, self.frame_id)
        self.executing = False

    def robot_state(self) -> RobotState:
        """Return the latest state (ValueError before any odometry)."""
        if self.state is None:
            raise ValueError('robot state: no odometry received yet')
        return self.state


def connect(settings: SdkSettings) -> TopicSdk:
    """Return the stub over the bridge's command outlet (the registry's 'sim' factory)."""
    return TopicSdk(settings.publish_trajectory, settings.publish_stop, settings.command_frame)
