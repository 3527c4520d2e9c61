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
difference between the two. The keep-out zones (`keep_out_zones`, the bridge's format, and the
nav2 mask `keep_out_mask`, robots.keepout_mask) are the robot's own no-go regions in `map`: the
model refuses commands into them and stops at their boundary (spot.kinematic), so a bridge fault
alone cannot put the robot inside one.
"""

from dataclasses import dataclass
import math
import sys
from typing import Any, Optional

from hilbert_coverage_ros.graph import GROUND_TRUTH_TOPIC, ODOM_TOPIC, SE2_TRAJECTORY_TOPIC
from hilbert_coverage_ros.nodes.common import (
    guarded, MAX_ACCELERATION_MPS2, MAX_ANGULAR_ACCELERATION_RADPS2, MAX_MAP_COORDINATE_M,
    MAX_SPEED_MPS, MAX_TURN_RATE_RADPS, MIN_LIMIT, now_ns, NS_PER_S, world_to_body)
from hilbert_coverage_ros.robots import keepout_mask
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.robots.spot.kinematic import KinematicConfig, KinematicSpot
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.runtime.node_handle import NodeHandle
from hilbert_coverage_ros.runtime.params import check_ranges, declare_params, INT64_MAX, param
import numpy as np

_MODEL = KinematicConfig()
MAX_CATCH_UP_STEPS = 50  # steps one late timer call makes up one by one (1 s at 50 Hz)


# 1/s, tracking gains at most: a 10 ms time constant, beyond any legged robot's response.
MAX_GAIN_PER_S = 100.0


@dataclass
class KinematicSimParams:
    """Parameters of the simulator: start pose, rate, and the kinematic model's settings."""

    start_x_m: float = param(1.0, 'm, map-frame start position x (the orchestrator: a cell '
                                  'centre)', lo=-MAX_MAP_COORDINATE_M, hi=MAX_MAP_COORDINATE_M)
    start_y_m: float = param(1.0, 'm, map-frame start position y',
                             lo=-MAX_MAP_COORDINATE_M, hi=MAX_MAP_COORDINATE_M)
    start_theta_rad: float = param(0.0, 'rad, map-frame start heading (a turn either way)',
                                   lo=-2.0 * math.pi, hi=2.0 * math.pi)
    rate_hz: float = param(50.0, 'Hz, model step and odometry rate', lo=1.0, hi=1000.0)
    ground_truth_every: int = param(
        5, 'publish ground_truth every this many steps (10 Hz at 50 Hz)', lo=1, hi=100_000)
    odom_frame: str = param('odom', 'frame of the odometry (coincides with map at start)')
    base_frame: str = param('base_link', "child frame of the odometry: the robot's body")
    world_frame: str = param('map', 'frame of ground_truth')
    v_max_mps: float = param(_MODEL.v_max, "m/s, the robot's own speed limit",
                             lo=MIN_LIMIT, hi=MAX_SPEED_MPS)
    a_max_mps2: float = param(_MODEL.a_max, "m/s^2, the robot's own acceleration limit",
                              lo=MIN_LIMIT, hi=MAX_ACCELERATION_MPS2)
    omega_max_radps: float = param(_MODEL.omega_max, "rad/s, the robot's own yaw rate limit",
                                   lo=MIN_LIMIT, hi=MAX_TURN_RATE_RADPS)
    alpha_max_radps2: float = param(_MODEL.alpha_max,
                                    "rad/s^2, the robot's own angular acceleration limit",
                                    lo=MIN_LIMIT, hi=MAX_ANGULAR_ACCELERATION_RADPS2)
    kp_position_per_s: float = param(_MODEL.kp_position, '1/s, tracking feedback on position',
                                     lo=MIN_LIMIT, hi=MAX_GAIN_PER_S)
    kp_heading_per_s: float = param(_MODEL.kp_heading, '1/s, tracking feedback on heading',
                                    lo=MIN_LIMIT, hi=MAX_GAIN_PER_S)
    odom_position_noise_m: float = param(_MODEL.odom_position_noise_m,
                                         'm, white-noise std of the odometry position',
                                         lo=0.0, hi=10.0)
    odom_heading_noise_rad: float = param(_MODEL.odom_heading_noise_rad,
                                          'rad, white-noise std of the odometry heading',
                                          lo=0.0, hi=math.pi)
    odom_scale_drift: float = param(_MODEL.odom_scale_drift,
                                    '1/sqrt(s), random-walk std of the odometry scale error',
                                    lo=0.0, hi=1.0)
    odom_heading_drift: float = param(_MODEL.odom_heading_drift,
                                      'rad/s/sqrt(s), random-walk std of the yaw-rate bias',
                                      lo=0.0, hi=1.0)
    seed: int = param(_MODEL.seed, 'noise and drift seed', lo=0, hi=INT64_MAX)
    keep_out_zones: str = param(
        '', "the robot's own keep-out rectangles in the world frame, metres, in the bridge's "
        "format 'x_min y_min x_max y_max; ...' (give both nodes the same string)",
        constraints='each zone 4 numbers with x_min < x_max and y_min < y_max')
    keep_out_margin_m: float = param(safety.KEEP_OUT_MARGIN_M,
                                     'm, zones are inflated by footprint plus margin',
                                     lo=0.0, hi=100.0)
    keep_out_mask: str = param(
        '', "the robot's own nav2 keepout filter mask (map_server YAML, occupied pixels keep "
        "out) in the world frame, beside keep_out_zones (give it the bridge's file); empty: none")

    def __post_init__(self) -> None:
        """Refuse values outside their ranges, and a start pose inside a keep-out zone."""
        check_ranges(self)
        start = np.array([[self.start_x_m, self.start_y_m]])
        for zone in self.zones():
            if zone.contains(start)[0]:
                raise ValueError(f'start_x_m, start_y_m: ({self.start_x_m}, {self.start_y_m}) '
                                 f'lies in keep-out zone {zone.name}')

    def zones(self) -> list:
        """Return the robot's keep-out zones: `keep_out_zones`, then `keep_out_mask`."""
        return keepout_mask.keep_out_zones(self.keep_out_zones, self.keep_out_mask,
                                           self.keep_out_margin_m)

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

    def __init__(self, node: NodeHandle) -> None:
        """Declare parameters, place the robot, hold its lease and start stepping."""
        self.node = node
        self.params = p = declare_params(node, KinematicSimParams)
        self.spot = KinematicSpot(p.model_config(), p.zones(),
                                  start_pose=(p.start_x_m, p.start_y_m, p.start_theta_rad))
        # The robot side of the stub SDK: the bridge's commands arrive here already leased.
        self.spot.acquire_lease()
        self.odom_pub = node.create_publisher(msgs.Odometry, ODOM_TOPIC, qos.STREAM)
        self.truth_pub = node.create_publisher(msgs.Odometry, GROUND_TRUTH_TOPIC, qos.STREAM)
        node.create_subscription(msgs.MultiDOFJointTrajectory, SE2_TRAJECTORY_TOPIC,
                                 guarded(node, SE2_TRAJECTORY_TOPIC, self.on_trajectory),
                                 qos.PLAN)
        node.create_timer(1.0 / p.rate_hz, guarded(node, 'step', self.step))
        self.steps = 0  # states published
        self.period_ns = round(NS_PER_S / p.rate_hz)
        self.last_step_ns: Optional[int] = None  # sim time the model has reached

    def on_trajectory(self, msg: Any) -> None:
        """Hand a trajectory command to the model (no points: stop)."""
        setpoints = conversions.se2_from_trajectory(msg)
        if not len(setpoints.t):
            self.spot.stop()
            return
        poses = np.column_stack([setpoints.t, setpoints.x, setpoints.y, setpoints.theta])
        result = self.spot.send_se2_trajectory(poses, setpoints.reference_ns / NS_PER_S,
                                               setpoints.frame_id)
        if not result.accepted:
            self.node.get_logger().warning(f'sdk/se2_trajectory: refused: {result.message}')

    def step(self) -> None:
        """
        Advance the model in fixed steps up to the node clock, publishing each step's state.

        A timer call late by several periods (rcl skips missed periods, and under a sim clock a
        busy process sees /clock in bursts) makes the missed steps up, so the model integrates
        and reports at rate_hz of sim time whatever the scheduling. The first call only starts
        the model's clock: under sim time a node starts at 0 and /clock may begin anywhere.
        """
        now = now_ns(self.node)
        if self.last_step_ns is None:
            self.last_step_ns = now
            self.spot.now = now / NS_PER_S
            self.publish_state(now)
            return
        due = (now - self.last_step_ns) // self.period_ns
        if due > MAX_CATCH_UP_STEPS:  # a clock jump: one long step, then the last ones
            lump_ns = (due - MAX_CATCH_UP_STEPS) * self.period_ns
            self.spot.step(lump_ns / NS_PER_S)
            self.last_step_ns += lump_ns
            due = MAX_CATCH_UP_STEPS
        for _ in range(max(0, due)):
            self.spot.step(self.period_ns / NS_PER_S)
            self.last_step_ns += self.period_ns
            self.spot.now = self.last_step_ns / NS_PER_S  # no float drift over long runs
            self.publish_state(self.last_step_ns)

    def publish_state(self, stamp_ns: int) -> None:
        """Publish odometry (and every ground_truth_every steps ground truth) stamped stamp_ns."""
        p = self.params
        state = self.spot.robot_state()
        vx, vy = world_to_body(state.vx, state.vy, state.theta)
        self.odom_pub.publish(conversions.odometry(
            state.x, state.y, state.theta, vx, vy, state.omega, stamp_ns,
            frame_id=p.odom_frame, child_frame_id=p.base_frame,
            position_variance=p.odom_position_noise_m ** 2))
        self.steps += 1
        if self.steps % p.ground_truth_every:
            return
        x, y, theta = self.spot.ground_truth()
        tvx, tvy, tomega = self.spot.ground_truth_velocity()
        bvx, bvy = world_to_body(tvx, tvy, theta)
        self.truth_pub.publish(conversions.odometry(
            x, y, theta, bvx, bvy, tomega, stamp_ns, frame_id=p.world_frame,
            child_frame_id=p.base_frame))


def main() -> None:
    """Run the kinematic simulator (console script `kinematic_sim`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(KinematicSimNode, 'kinematic_sim'))


if __name__ == '__main__':
    main()
