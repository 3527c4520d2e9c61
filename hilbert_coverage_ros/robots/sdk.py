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
What the bridge needs from a robot's SDK (modelled on Spot's, paper Sec. V): protocol and types.

Implemented by the simulation's stub (``topic_sdk.TopicSdk``), the kinematic model
(``spot.kinematic.KinematicSpot``) and the bosdyn-client adapter (``spot.bosdyn_sdk.BosdynSdk``);
``registry`` names the ones a bridge can drive. Times are float seconds; ``local`` means the
caller's clock, ``robot`` the robot's clock (they differ by the time-sync skew).
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

# Frames an SE2TrajectoryCommand may use (bosdyn frame_helpers VISION_FRAME_NAME, ODOM_FRAME_NAME).
FRAMES = ('vision', 'odom')


@dataclass(frozen=True)
class ClockSkew:
    """Time-sync estimate: robot clock = local clock + ``offset_s``."""

    offset_s: float
    round_trip_s: float  # s, of the best sync exchange (0 in the kinematic model)


@dataclass(frozen=True)
class LeaseInfo:
    """A held lease: the resource, who holds it and its sequence (as Spot's Lease proto)."""

    resource: str
    epoch: str
    sequence: tuple


@dataclass(frozen=True)
class CommandResult:
    """Outcome of a command: accepted or refused, with the robot's id and a reason."""

    accepted: bool
    command_id: int
    message: str


@dataclass(frozen=True)
class RobotState:
    """Spot's state as the bridge reports it: pose and world-frame velocity in ``frame``."""

    time_s: float  # robot clock
    x: float  # m
    y: float  # m
    theta: float  # rad, wrapped into [-pi, pi)
    vx: float  # m/s, in frame
    vy: float  # m/s, in frame
    omega: float  # rad/s
    frame: str
    powered: bool
    estopped: bool
    lease_held: bool
    executing: bool  # a trajectory command is running
    safety_stop: bool  # stopped in front of a keep-out zone
    message: str  # why the last command ended or was refused ('' when none)


@dataclass(frozen=True)
class SdkSettings:
    """What a bridge hands an SDK factory (``registry.connect``); each SDK takes what it needs."""

    hostname: str  # the robot's address ('' where the SDK needs none)
    command_frame: str  # frame of the commands, one of FRAMES
    v_max: float  # m/s, the bridge's speed cap
    omega_max: float  # rad/s, the bridge's turn-rate cap
    zones: list  # safety.KeepOutZone in the command frame
    # A simulator's command outlet: timed poses (M, 4), reference time (local s) and frame; and
    # the stop (stamp s, frame).
    publish_trajectory: Callable[[np.ndarray, float, str], None]
    publish_stop: Callable[[float, str], None]


@runtime_checkable
class RobotSdk(Protocol):
    """
    The calls the bridge makes on a robot's SDK.

    ``send_se2_trajectory`` takes (M, 4) rows (time_since_reference s, x m, y m, theta rad) and a
    reference time on the local clock; the SDK converts it to robot time through its time sync
    (as bosdyn's RobotCommandClient does). A new trajectory replaces the one running. The bridge
    calls ``update`` from its control timer: the SDK sends further batches of a long trajectory
    there. Refusals (no lease, E-Stop, bad or unsafe trajectory) come back as a CommandResult
    with ``accepted=False``; transport failures raise.
    """

    def time_sync(self) -> ClockSkew:
        """Refresh and return the time-sync estimate."""

    def robot_time(self, local_time_s: float) -> float:
        """Convert a local time to the robot's clock."""

    def acquire_lease(self) -> LeaseInfo:
        """Acquire the body lease."""

    def keep_lease_alive(self) -> None:
        """Retain the held lease (call at least every lease timeout)."""

    def return_lease(self) -> None:
        """Return the lease."""

    def estop_check_in(self) -> None:
        """Check in with the E-Stop endpoint (call at least every E-Stop timeout)."""

    def power_on(self) -> None:
        """Power the motors on and stand."""

    def send_se2_trajectory(self, points: np.ndarray, reference_time_s: float,
                            frame: str) -> CommandResult:
        """Command a timed SE(2) trajectory in ``frame`` (one of FRAMES)."""

    def update(self, local_time_s: float) -> None:
        """Do periodic work due at ``local_time_s`` (send the next trajectory batch)."""

    def stop(self) -> None:
        """Stop: drop the trajectory and come to rest."""

    def robot_state(self) -> RobotState:
        """Return the latest robot state."""
