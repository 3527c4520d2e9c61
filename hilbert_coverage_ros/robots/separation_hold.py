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
A bridge's keep-apart hold: stop the robot whose next setpoints close in on another robot.

A bridge in a numbered namespace (/robot_3) reads the other robots' poses from the monitor's
`/swarm/poses` (a few hertz, one message for the whole swarm, rather than every other robot's
50 Hz odometry) and holds its robot, a stop, when its next `lookahead_s` of setpoints would
bring it within `min_separation_m` of another robot (and closer than it is: moving away is never
held, keep_apart.separation_conflict). It resumes the held trajectory from where the robot
stopped once the way is clear, re-gated like any command. Poses older than the maximum age count
as no robot there: the planners' reservations, not this check, keep robots apart when the
monitor is gone. Pure state (no ROS): the bridge sends and stops.
"""

from typing import Optional

from hilbert_coverage_ros.robots import keep_apart
import numpy as np


class SeparationHold:
    """
    The hold of robot `member` ((namespace prefix, index), keep_apart.swarm_member; None: off).

    Poses of the swarm older than `max_pose_age_ns` count as no robot there. Times: `now_s` is
    ROS time in seconds, `now_ns` the same in nanoseconds, `steady_s` the bridge's steady clock.
    """

    def __init__(self, member: Optional[tuple], min_separation_m: float, lookahead_s: float,
                 max_pose_age_ns: float) -> None:
        """Start with no trajectory in force and nobody seen."""
        self.member = member
        self.min_separation_m = min_separation_m
        self.lookahead_s = lookahead_s
        self.max_pose_age_ns = max_pose_age_ns
        self.active: Optional[tuple] = None  # the trajectory in force: (timed poses, reference s)
        self.held_at: Optional[float] = None  # s since the reference when the hold began
        self.held_since_s = 0.0  # steady s when the hold began
        self.reason = ''
        self.holds = 0
        self.swarm_poses = (np.zeros((0, 2)), np.zeros(0, np.int64))  # /swarm/poses: m, ns
        self.others = np.zeros((0, 2))  # m, the other robots' fresh positions
        self.other_indices: list = []  # their robot indices

    @property
    def holding(self) -> bool:
        """Tell whether a trajectory is held."""
        return self.held_at is not None

    def follow(self, poses: np.ndarray, reference_s: float) -> None:
        """Take timed poses (M, 4) on `reference_s` as the trajectory in force, not held."""
        self.active, self.held_at = (poses, reference_s), None

    def drop(self) -> None:
        """Forget the trajectory in force and any hold on it."""
        self.active, self.held_at = None, None

    def observe_swarm(self, points: np.ndarray, stamps: np.ndarray, now_ns: int) -> None:
        """Keep the swarm's latest poses (K, 2) m with their stamps (K,) ns."""
        self.swarm_poses = (points, stamps)
        self.refresh_others(now_ns)

    def refresh_others(self, now_ns: int) -> None:
        """Set the other robots' positions no older than max_pose_age_ns."""
        points, stamps = self.swarm_poses
        own = self.member[1]
        self.other_indices = [i for i, stamp in enumerate(stamps.tolist()) if i != own
                              and stamp > 0 and now_ns - stamp <= self.max_pose_age_ns]
        self.others = points[self.other_indices]

    def hold(self, position: np.ndarray, now_s: float, now_ns: int, steady_s: float) -> bool:
        """
        Hold the trajectory in force if it closes in on another robot; True when it is held.

        `position` (2,) m is the robot now; the next `lookahead_s` of setpoints are checked
        (keep_apart.separation_conflict). `reason` says why.
        """
        if self.member is None or self.active is None:
            return False
        self.refresh_others(now_ns)
        poses, reference = self.active
        ahead = keep_apart.setpoints_ahead(poses, now_s - reference, self.lookahead_s)
        conflict = keep_apart.separation_conflict(position, ahead, self.others,
                                                  self.min_separation_m)
        if conflict is None:
            return False
        k, distance = conflict
        name = f'{self.member[0].lstrip("/")}{self.other_indices[k]}'
        self.reason = f'{name} {distance:.2f} m away, on the way ahead'
        self.held_at = now_s - reference
        self.held_since_s = steady_s
        self.holds += 1
        return True

    def resume(self, position: np.ndarray, now_ns: int) -> Optional[np.ndarray]:
        """
        Return the rest of the held trajectory (times from 0) once the way is clear, else None.

        It starts at the setpoint nearest the robot's `position` (keep_apart.resume_index) and
        ends the hold; None while the way ahead is still blocked, or when less than two
        setpoints are left (the hold ended the trajectory: it is dropped).
        """
        self.refresh_others(now_ns)
        poses, _ = self.active
        start = keep_apart.resume_index(poses, position, self.held_at)
        rest = poses[start:].copy()
        rest[:, 0] -= rest[0, 0]
        ahead = keep_apart.setpoints_ahead(rest, 0.0, self.lookahead_s)
        if keep_apart.separation_conflict(position, ahead, self.others, self.min_separation_m):
            return None
        self.held_at = None
        if len(rest) < 2:
            self.active = None
            return None
        return rest

    def expired(self, steady_s: float, timeout_s: float) -> bool:
        """Tell whether a hold has lasted longer than `timeout_s` (its trajectory is stale)."""
        return self.held_at is not None and steady_s - self.held_since_s > timeout_s

    def status(self) -> dict:
        """Return the hold's diagnostic status: level, message and values (off, clear, holding)."""
        return {'level': 'WARN' if self.holding else 'OK',
                'message': ('off' if self.member is None else f'holding: {self.reason}'
                            if self.holding else 'clear'),
                'values': {'min_separation_m': float(self.min_separation_m),
                           'holding': 'true' if self.holding else 'false',
                           'holds': self.holds, 'robots_seen': len(self.others)}}
