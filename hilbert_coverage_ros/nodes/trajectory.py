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
Trajectory node: waypoints (cell centres) -> time-parameterised SE(2) setpoints within limits.

Setpoint velocities are map-frame (vx, vy, omega), as sampling.time_parameterize gives them; the
trajectory's header stamp is its reference time (when the first setpoint is due).
"""

from dataclasses import dataclass
import math
import sys
from typing import Any

from hilbert_coverage_ros.graph import TRAJECTORY_PATH_TOPIC, TRAJECTORY_TOPIC, WAYPOINTS_TOPIC
from hilbert_coverage_ros.motion import sampling, speed_profile
from hilbert_coverage_ros.nodes.common import (
    check_frame, check_fresh, guarded, MAX_ACCELERATION_MPS2, MAX_ANGULAR_ACCELERATION_RADPS2,
    MAX_SPEED_MPS, MAX_TIME_S, MAX_TURN_RATE_RADPS, MIN_LIMIT, MIN_TIME_S, now_ns, Rejected)
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.runtime.node_handle import NodeHandle
from hilbert_coverage_ros.runtime.params import check_ranges, declare_params, param
import numpy as np


@dataclass
class TrajectoryParams:
    """Parameters of the trajectory node (the paper's conservative Spot limits by default)."""

    v_max_mps: float = param(0.8, 'm/s, linear speed limit', lo=MIN_LIMIT, hi=MAX_SPEED_MPS)
    a_max_mps2: float = param(0.5, 'm/s^2, linear acceleration limit',
                              lo=MIN_LIMIT, hi=MAX_ACCELERATION_MPS2)
    omega_max_radps: float = param(0.9, 'rad/s, yaw rate limit',
                                   lo=MIN_LIMIT, hi=MAX_TURN_RATE_RADPS)
    alpha_max_radps2: float = param(sampling.DEFAULT_ALPHA_MAX,
                                    'rad/s^2, angular acceleration of turns in place',
                                    lo=MIN_LIMIT, hi=MAX_ANGULAR_ACCELERATION_RADPS2)
    sample_period_s: float = param(
        0.02, 's, setpoint spacing in time (Spot interpolates between setpoints; a second '
        'apart is already coarse)', lo=MIN_TIME_S, hi=1.0)
    method: str = param('toppra', "speed profile: 'toppra' or 'forward_backward' (the paper's "
                                  'pass)', constraints=f'one of {speed_profile.METHODS}')
    corner: str = param('stop', "'stop' (turn in place at corners) or 'fillet' (quarter arcs)",
                        constraints=f'one of {speed_profile.CORNERS}')
    fillet_radius_m: float = param(
        0.5, "m, arc radius with corner 'fillet' (<= half a cell)", lo=0.0, hi=500.0,
        constraints="> 0 with corner 'fillet'; at most half the shortest segment")
    heading_step_deg: float = param(
        0.0, 'deg, > 0: each turn in place as rest-to-rest turns of at most this (corner '
        "'stop'; the paper's hardware: 30); 0: one continuous turn (a turn in place is at most "
        '180 degrees)', lo=0.0, hi=180.0, constraints="> 0 needs corner 'stop'")
    linear_step_m: float = param(
        0.0, "m, > 0: each segment as rest-to-rest steps of at most this (corner 'stop'; the "
        "paper's primitive: 0.25); 0: one continuous motion", lo=0.0, hi=1e3,
        constraints="> 0 needs corner 'stop'")
    frame_id: str = param('map', 'frame the waypoints must be in; the setpoints keep it')
    max_waypoints_age_s: float = param(1.0, 's, older waypoints are rejected as stale',
                                       lo=0.0, hi=MAX_TIME_S)

    def __post_init__(self) -> None:
        """Refuse limits time_parameterize would refuse, at start-up rather than per message."""
        check_ranges(self)
        self.parameterize([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])

    def parameterize(self, points: Any) -> sampling.Se2Trajectory:
        """Time-parameterise `points` ((N, 2) m) with these parameters."""
        return sampling.time_parameterize(
            points, v_max=self.v_max_mps, a_max=self.a_max_mps2, omega_max=self.omega_max_radps,
            dt=self.sample_period_s, method=self.method, corner=self.corner,
            alpha_max=self.alpha_max_radps2, fillet_radius=self.fillet_radius_m,
            heading_step_rad=math.radians(self.heading_step_deg) if self.heading_step_deg
            else None,
            linear_step_m=self.linear_step_m or None)


class TrajectoryNode:
    """Subscribes `waypoints`; publishes `trajectory` and `trajectory_path` (the same samples)."""

    def __init__(self, node: NodeHandle) -> None:
        """Declare parameters, publishers and the subscription on `node`."""
        self.node = node
        self.params = declare_params(node, TrajectoryParams)
        self.trajectory_pub = node.create_publisher(
            msgs.MultiDOFJointTrajectory, TRAJECTORY_TOPIC, qos.PLAN)
        self.path_pub = node.create_publisher(msgs.Path, TRAJECTORY_PATH_TOPIC, qos.PLAN)
        node.create_subscription(msgs.Path, WAYPOINTS_TOPIC,
                                 guarded(node, WAYPOINTS_TOPIC, self.on_waypoints), qos.PLAN)

    def on_waypoints(self, msg: Any) -> None:
        """Time-parameterise a plan and publish it with the reference time 'now'."""
        p = self.params
        points, frame_id, stamp_ns = conversions.points_from_path(msg)
        now = now_ns(self.node)
        check_frame(WAYPOINTS_TOPIC, frame_id, p.frame_id)
        check_fresh(WAYPOINTS_TOPIC, stamp_ns, now, p.max_waypoints_age_s)
        if len(points) < 2:
            raise Rejected(f'waypoints: {len(points)} pose(s), a plan needs at least 2')
        samples = p.parameterize(points)
        self.trajectory_pub.publish(conversions.multi_dof_joint_trajectory(
            samples.t, samples.x, samples.y, samples.theta, samples.vx, samples.vy,
            samples.omega, reference_ns=now, frame_id=frame_id))
        self.path_pub.publish(conversions.path_from_points(
            np.column_stack([samples.x, samples.y]), samples.theta, frame_id=frame_id,
            stamp_ns=now))


def main() -> None:
    """Run the trajectory node (console script `trajectory`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(TrajectoryNode, 'trajectory'))


if __name__ == '__main__':
    main()
