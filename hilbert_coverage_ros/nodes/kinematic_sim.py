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
Kinematic simulator: the stubbed Spot SDK layer, a spot.kinematic.KinematicSpot behind topics.

Takes `sdk/se2_trajectory` (the bridge's stub SDK: poses with a reference time in the header
stamp, frame 'odom'; a message without points means stop) and publishes `odom` (frame 'odom',
child 'base_link', twist in the child frame, with the model's drift and noise) at `rate_hz` and
`ground_truth` (the true pose, frame 'map') every `ground_truth_every` steps. For the 2-D
coverage simulation the `odom` frame coincides with `map` at start (REP 105 with an identity
map -> odom transform), so the start pose parameters are map-frame metres and drift is the only
difference between the two. The keep-out zones (`keep_out_zones`, the bridge's format) are the
robot's own no-go regions in `map`: the model refuses commands into them and stops at their
boundary (spot.kinematic), so a bridge fault alone cannot put the robot inside one.
"""

from dataclasses import dataclass
import math
import sys
from typing import Any

from hilbert_coverage_ros.nodes.common import guarded, now_ns, NS_PER_S, world_to_body
from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.params import declare_params
from hilbert_coverage_ros.spot import safety
from hilbert_coverage_ros.spot.kinematic import KinematicConfig, KinematicSpot
import numpy as np

QOS_DEPTH = 10
_MODEL = KinematicConfig()


@dataclass
class KinematicSimParams:
    """Parameters of the simulator: start pose, rate, and the kinematic model's settings."""

    start_x_m: float = 1.0  # m, map-frame start position (the orchestrator: a cell centre)
    start_y_m: float = 1.0  # m
    start_theta_rad: float = 0.0  # rad
    rate_hz: float = 50.0  # Hz, model step and odometry rate
    ground_truth_every: int = 5  # publish ground_truth every this many steps (10 Hz at 50 Hz)
    odom_frame: str = 'odom'
    base_frame: str = 'base_link'
    world_frame: str = 'map'  # frame of ground_truth
    v_max_mps: float = _MODEL.v_max  # m/s, the robot's own speed limit
    a_max_mps2: float = _MODEL.a_max  # m/s^2
    omega_max_radps: float = _MODEL.omega_max  # rad/s
    alpha_max_radps2: float = _MODEL.alpha_max  # rad/s^2
    kp_position_per_s: float = _MODEL.kp_position  # 1/s, tracking feedback on position
    kp_heading_per_s: float = _MODEL.kp_heading  # 1/s, tracking feedback on heading
    odom_position_noise_m: float = _MODEL.odom_position_noise_m  # m, white-noise std
    odom_heading_noise_rad: float = _MODEL.odom_heading_noise_rad  # rad, white-noise std
    odom_scale_drift: float = _MODEL.odom_scale_drift  # 1/sqrt(s), scale-error random walk
    odom_heading_drift: float = _MODEL.odom_heading_drift  # rad/s/sqrt(s), yaw-bias random walk
    seed: int = _MODEL.seed  # noise and drift seed
    # The robot's own keep-out rectangles in the world frame, metres, in the bridge's format
    # 'x_min y_min x_max y_max; ...' (give both nodes the same string).
    keep_out_zones: str = ''
    keep_out_margin_m: float = safety.KEEP_OUT_MARGIN_M  # m, zones: footprint plus margin

    def __post_init__(self) -> None:
        """Refuse a rate, start pose or keep-out zones the simulator cannot run with."""
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0.0):
            raise ValueError(f'rate_hz must be > 0, got {self.rate_hz}')
        if self.ground_truth_every < 1:
            raise ValueError(f'ground_truth_every must be >= 1, got {self.ground_truth_every}')
        start = np.array([[self.start_x_m, self.start_y_m]])
        for zone in self.zones():
            if zone.contains(start)[0]:
                raise ValueError(f'start_x_m, start_y_m: ({self.start_x_m}, {self.start_y_m}) '
                                 f'lies in keep-out zone {zone.name}')

    def zones(self) -> list:
        """Parse `keep_out_zones` into the robot's KeepOutZones (ValueError if malformed)."""
        return safety.parse_keep_out_zones(self.keep_out_zones, self.keep_out_margin_m)

    def model_config(self) -> KinematicConfig:
        """Return the kinematic model's configuration (it validates the values)."""
        return KinematicConfig(
            v_max=self.v_max_mps, a_max=self.a_max_mps2, omega_max=self.omega_max_radps,
            alpha_max=self.alpha_max_radps2, kp_position=self.kp_position_per_s,
            kp_heading=self.kp_heading_per_s, odom_position_noise_m=self.odom_position_noise_m,
            odom_heading_noise_rad=self.odom_heading_noise_rad,
            odom_scale_drift=self.odom_scale_drift, odom_heading_drift=self.odom_heading_drift,
            seed=self.seed)


class KinematicSimNode:
    """Subscribes `sdk/se2_trajectory`; publishes `odom` and `ground_truth` on a timer."""

    def __init__(self, node: Any) -> None:
        """Declare parameters, place the robot, hold its lease and start stepping."""
        self.node = node
        self.params = p = declare_params(node, KinematicSimParams)
        self.spot = KinematicSpot(p.model_config(), p.zones(),
                                  start_pose=(p.start_x_m, p.start_y_m, p.start_theta_rad))
        self.spot.now = now_ns(node) / NS_PER_S  # the model's clock is the node clock
        # The robot side of the stub SDK: the bridge's commands arrive here already leased.
        self.spot.acquire_lease()
        self.odom_pub = node.create_publisher(msgs.Odometry, 'odom', QOS_DEPTH)
        self.truth_pub = node.create_publisher(msgs.Odometry, 'ground_truth', QOS_DEPTH)
        node.create_subscription(msgs.MultiDOFJointTrajectory, 'sdk/se2_trajectory',
                                 guarded(node, 'sdk/se2_trajectory', self.on_trajectory),
                                 QOS_DEPTH)
        node.create_timer(1.0 / p.rate_hz, guarded(node, 'step', self.step))
        self.steps = 0

    def on_trajectory(self, msg: Any) -> None:
        """Hand a trajectory command to the model (no points: stop)."""
        setpoints = msgs.se2_from_trajectory(msg)
        if not len(setpoints.t):
            self.spot.stop()
            return
        poses = np.column_stack([setpoints.t, setpoints.x, setpoints.y, setpoints.theta])
        result = self.spot.send_se2_trajectory(poses, setpoints.reference_ns / NS_PER_S,
                                               setpoints.frame_id)
        if not result.accepted:
            self.node.get_logger().warning(f'sdk/se2_trajectory: refused: {result.message}')

    def step(self) -> None:
        """Advance the model to the node clock and publish odometry and ground truth."""
        p = self.params
        now = now_ns(self.node)
        dt = now / NS_PER_S - self.spot.now
        if dt > 0.0:
            self.spot.step(dt)
        state = self.spot.robot_state()
        vx, vy = world_to_body(state.vx, state.vy, state.theta)
        self.odom_pub.publish(msgs.odometry(
            state.x, state.y, state.theta, vx, vy, state.omega, now, frame_id=p.odom_frame,
            child_frame_id=p.base_frame, position_variance=p.odom_position_noise_m ** 2))
        self.steps += 1
        if self.steps % p.ground_truth_every:
            return
        x, y, theta = self.spot.ground_truth()
        tvx, tvy, tomega = self.spot.ground_truth_velocity()
        bvx, bvy = world_to_body(tvx, tvy, theta)
        self.truth_pub.publish(msgs.odometry(
            x, y, theta, bvx, bvy, tomega, now, frame_id=p.world_frame,
            child_frame_id=p.base_frame))


def main() -> None:
    """Run the kinematic simulator (console script `kinematic_sim`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(KinematicSimNode, 'kinematic_sim'))
