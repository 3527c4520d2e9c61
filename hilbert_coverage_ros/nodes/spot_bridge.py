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
Spot bridge: SE(2) setpoints -> the robot's SDK, behind a stale-input watchdog and keep-out gating.

The SDK is the one robots.registry makes for the `sdk` parameter: 'sim' is robots.topic_sdk,
whose commands go out on `sdk/se2_trajectory` to the kinematic_sim node (a trajectory without
points is a stop) and whose robot state comes from `odom`; 'bosdyn' is a real Spot. Trajectories
arrive in `map` and are commanded in `odom` (REP 105, identity map -> odom). In a numbered
namespace the bridge holds its robot short of the others (robots.separation_hold). `status`
reports lease, E-Stop, time sync, watchdog, keep-out zones, the hold and the last command.
"""

from dataclasses import dataclass
import sys
from typing import Any, Optional

from hilbert_coverage_ros.graph import (
    ODOM_TOPIC, SE2_TRAJECTORY_TOPIC, STATUS_TOPIC, SWARM_POSES_TOPIC, TRAJECTORY_TOPIC)
from hilbert_coverage_ros.nodes.common import (
    check_frame, check_fresh, check_position, guarded, MAX_SPEED_MPS, MAX_TIME_S,
    MAX_TURN_RATE_RADPS, MIN_LIMIT, MIN_TIME_S, now_ns, NS_PER_S, Rejected, steady_clock)
from hilbert_coverage_ros.robots import keep_apart
from hilbert_coverage_ros.robots import keepout_mask
from hilbert_coverage_ros.robots import registry
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.robots.keep_apart import swarm_member
from hilbert_coverage_ros.robots.sdk import RobotState, SdkSettings
from hilbert_coverage_ros.robots.separation_hold import SeparationHold
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.runtime.node_handle import NodeHandle
from hilbert_coverage_ros.runtime.params import check_ranges, declare_params, param
import numpy as np


@dataclass
class SpotBridgeParams:
    """Parameters of the bridge: frames, safety limits, keep-out zones, keep-alive periods."""

    sdk: str = param('sim', "'sim': TopicSdk for kinematic_sim; 'bosdyn': a real Spot "
                            '(robots.registry)', constraints=f'one of {tuple(registry.SDKS)}')
    robot_hostname: str = param(
        '', "bosdyn: Spot's address; the credentials come from the environment variables "
        'BOSDYN_CLIENT_USERNAME and BOSDYN_CLIENT_PASSWORD (never from a parameters file)',
        constraints="required with sdk 'bosdyn'")
    trajectory_frame: str = param('map', 'frame the incoming trajectories must be in')
    command_frame: str = param('odom', "frame of the SE(2) commands sent to Spot ('odom' or "
                                       "'vision')")
    odom_frame: str = param('odom', 'frame the odometry must be in')
    max_speed_mps: float = param(1.0, 'm/s, commands faster than this are refused (safety cap)',
                                 lo=MIN_LIMIT, hi=MAX_SPEED_MPS)
    max_turn_rate_radps: float = param(1.2, 'rad/s, commands turning faster are refused',
                                       lo=MIN_LIMIT, hi=MAX_TURN_RATE_RADPS)
    max_start_offset_m: float = param(
        0.5, 'm, a trajectory whose first setpoint (the one due now, if it is late) lies farther '
        'than this from the odometry pose is refused: the robot would lunge at it. 0.5 m holds a '
        "settled robot (settle radius 0.2 m) plus odometry noise; the kinematic model's position "
        'gain (2 /s) turns it into at most 1 m/s of catch-up, the speed cap',
        lo=MIN_LIMIT, hi=100.0)
    keep_out_zones: str = param(
        '', "keep-out rectangles in the command frame, metres: 'x_min y_min x_max y_max; ...'",
        constraints='each zone 4 numbers with x_min < x_max and y_min < y_max')
    keep_out_margin_m: float = param(safety.KEEP_OUT_MARGIN_M,
                                     'm, zones are inflated by footprint plus margin',
                                     lo=0.0, hi=100.0)
    keep_out_mask: str = param(
        '', 'nav2 keepout filter mask (map_server YAML, occupied pixels keep out) in the command '
        'frame, beside keep_out_zones; empty: none')
    setpoint_timeout_s: float = param(2.0, "s after a trajectory's end without a new one: stop",
                                      lo=MIN_TIME_S, hi=MAX_TIME_S)
    odom_timeout_s: float = param(0.5, 's without odometry: stop',
                                  lo=MIN_TIME_S, hi=MAX_TIME_S)
    control_period_s: float = param(0.1, 's, watchdog check and SDK update',
                                    lo=MIN_TIME_S, hi=MAX_TIME_S)
    time_sync_period_s: float = param(5.0, 's, period of the time-sync refresh',
                                      lo=MIN_TIME_S, hi=MAX_TIME_S)
    lease_keepalive_period_s: float = param(1.0, 's, period of the lease keep-alive',
                                            lo=MIN_TIME_S, hi=MAX_TIME_S)
    estop_keepalive_period_s: float = param(
        0.5, "s, period of the E-Stop check-in (keep it under the E-Stop endpoint's timeout)",
        lo=MIN_TIME_S, hi=MAX_TIME_S)
    status_period_s: float = param(1.0, 's, period of the status diagnostics',
                                   lo=MIN_TIME_S, hi=MAX_TIME_S)
    min_separation_m: float = param(
        keep_apart.MIN_SEPARATION_M, 'm, centre to centre: hold the robot when its next '
        'setpoints come this close to another robot (Spot is 1.1 m x 0.5 m); 0 turns the check '
        'off', lo=0.0, hi=100.0)
    separation_lookahead_s: float = param(2.0, 's of setpoints ahead checked for separation',
                                          lo=MIN_TIME_S, hi=MAX_TIME_S)
    max_pose_age_s: float = param(1.0, 's, older /swarm/poses entries are ignored',
                                  lo=0.0, hi=MAX_TIME_S)

    def __post_init__(self) -> None:
        """Refuse values the bridge cannot run with (zones are parsed here too)."""
        check_ranges(self)
        if registry.sdk_kind(self.sdk).needs_hostname and not self.robot_hostname:
            raise ValueError(f'robot_hostname is required with sdk {self.sdk!r}')
        self.zones()

    def zones(self) -> list:
        """Return the keep-out zones: keep_out_zones, then keep_out_mask (ValueError if bad)."""
        return keepout_mask.keep_out_zones(self.keep_out_zones, self.keep_out_mask,
                                           self.keep_out_margin_m)


def gate_trajectory(setpoints: conversions.Se2Setpoints, now_s: float,
                    watchdog_reason: Optional[str], zones: list, params: SpotBridgeParams,
                    pose: Optional[conversions.Odom2D] = None) -> np.ndarray:
    """
    Return the (M, 4) timed poses of a trajectory the robot may execute, else raise ValueError.

    `pose` is the robot's latest odometry. Refused: another frame than `trajectory_frame`, no
    setpoints, a reference time more than `setpoint_timeout_s` off the clock, a robot the
    watchdog holds for stale odometry, no odometry yet, a first setpoint more than
    `max_start_offset_m` from the robot (safety.StartOffsetError), speed or turn rate above the
    caps, a path into a keep-out zone (safety.KeepOutViolation); the speed cap and the zones
    cover the approach from the robot to the first setpoint too (safety.gate_command). A far
    first setpoint is refused rather than given an approach: an approach the bridge invents is
    a motion no planner checked.
    """
    check_frame(TRAJECTORY_TOPIC, setpoints.frame_id, params.trajectory_frame)
    if not len(setpoints.t):
        raise Rejected('trajectory: no setpoints')
    check_fresh(TRAJECTORY_TOPIC, setpoints.reference_ns, round(now_s * NS_PER_S),
                params.setpoint_timeout_s)
    if watchdog_reason is not None and not watchdog_reason.startswith('setpoints'):
        raise Rejected(f'trajectory: the watchdog holds the robot: {watchdog_reason}')
    if pose is None:
        raise Rejected('trajectory: no odometry received yet, the robot could be anywhere')
    return safety.gate_command(
        np.column_stack([setpoints.t, setpoints.x, setpoints.y, setpoints.theta]),
        params.command_frame, zones, v_max=params.max_speed_mps,
        omega_max=params.max_turn_rate_radps,
        start=(now_s - setpoints.reference_ns / NS_PER_S, pose.x, pose.y),
        max_start_offset_m=params.max_start_offset_m)


class SpotBridgeNode:
    """Subscribes `trajectory` and `odom`; commands Spot through its SDK; publishes `status`."""

    def __init__(self, node: NodeHandle) -> None:
        """Declare parameters, take the lease, create topics and keep-alive timers."""
        self.node = node
        self.params = p = declare_params(node, SpotBridgeParams)
        self.zones = p.zones()
        self.pose: Optional[conversions.Odom2D] = None  # latest accepted odometry
        # The watchdog ages inputs on a clock that never steps: a jump of ROS time (a
        # /clock restart, an NTP step) must neither blind it nor trip it.
        self.steady = steady_clock(node)
        self.watchdog = safety.Watchdog(p.setpoint_timeout_s, p.odom_timeout_s)
        self.executing = False  # a trajectory was sent and not stopped since
        self.stopped_for: Optional[str] = None  # watchdog reason of the stop in force
        self.last_command = 'none'
        self.counts = {'commands_sent': 0, 'commands_dropped': 0, 'keep_out_drops': 0,
                       'start_offset_drops': 0, 'stops_sent': 0}
        self.command_pub = node.create_publisher(msgs.MultiDOFJointTrajectory,
                                                 SE2_TRAJECTORY_TOPIC, qos.PLAN)
        self.sdk_kind = registry.sdk_kind(p.sdk)
        self.sdk = registry.connect(p.sdk, SdkSettings(
            p.robot_hostname, p.command_frame, p.max_speed_mps, p.max_turn_rate_radps, self.zones,
            self.publish_command, self.publish_stop))
        # Spot's order: E-Stop check-in (motor power allowed), body lease, then power on.
        self.sdk.estop_check_in()
        self.estop_check_in_s: Optional[float] = self.now_s()
        self.lease = self.sdk.acquire_lease()
        try:
            self._start(node)
        except BaseException:  # a start-up that fails holding the lease stops and returns it
            self.close()
            raise

    def _start(self, node: NodeHandle) -> None:
        """Power on, sync time, create the topics and timers (the lease is held)."""
        p = self.params
        self.sdk.power_on()
        self.skew = self.sdk.time_sync()
        self.status_pub = node.create_publisher(msgs.DiagnosticArray, STATUS_TOPIC, qos.STREAM)
        node.create_subscription(msgs.MultiDOFJointTrajectory, TRAJECTORY_TOPIC,
                                 guarded(node, TRAJECTORY_TOPIC, self.on_trajectory), qos.PLAN)
        node.create_subscription(msgs.Odometry, ODOM_TOPIC,
                                 guarded(node, ODOM_TOPIC, self.on_odom), qos.SENSOR)
        node.create_timer(p.control_period_s, guarded(node, 'watchdog', self.on_control),
                          clock=self.steady)
        node.create_timer(p.time_sync_period_s, guarded(node, 'time_sync', self.on_time_sync),
                          clock=self.steady)
        node.create_timer(p.lease_keepalive_period_s,
                          guarded(node, 'lease', self.sdk.keep_lease_alive), clock=self.steady)
        node.create_timer(p.estop_keepalive_period_s, guarded(node, 'estop', self.on_estop),
                          clock=self.steady)
        node.create_timer(p.status_period_s, guarded(node, 'status', self.publish_status),
                          clock=self.steady)
        # Keeping apart: the trajectory in force and the hold on it.
        member = swarm_member(node.get_namespace()) if p.min_separation_m > 0 else None
        self.separation = SeparationHold(member, p.min_separation_m, p.separation_lookahead_s,
                                         p.max_pose_age_s * NS_PER_S)
        if member is not None:
            node.create_subscription(msgs.Path, SWARM_POSES_TOPIC,
                                     guarded(node, SWARM_POSES_TOPIC, self.on_swarm_poses),
                                     qos.SENSOR)

    def publish_command(self, points: np.ndarray, reference_s: float, frame: str) -> None:
        """Publish timed poses (M, 4) on sdk/se2_trajectory (velocities 0: Spot's have none)."""
        zeros = np.zeros(len(points))
        self.command_pub.publish(conversions.multi_dof_joint_trajectory(
            points[:, 0], points[:, 1], points[:, 2], points[:, 3], zeros, zeros, zeros,
            reference_ns=round(reference_s * NS_PER_S), frame_id=frame))

    def publish_stop(self, stamp_s: float, frame: str) -> None:
        """Publish the stop command on sdk/se2_trajectory: a trajectory without points."""
        header = conversions.header(round(stamp_s * NS_PER_S), frame)
        self.command_pub.publish(msgs.make('trajectory_msgs/msg/MultiDOFJointTrajectory',
                                           header=header))

    def now_s(self) -> float:
        """Return the node clock (ROS time: what trajectories are scheduled on) in seconds."""
        return now_ns(self.node) / NS_PER_S

    def steady_s(self) -> float:
        """Return the steady clock in seconds (what the watchdog ages inputs on)."""
        return self.steady.now().nanoseconds / NS_PER_S

    def on_trajectory(self, msg: Any) -> None:
        """Gate a trajectory and command it; a dropped one is logged and counted."""
        p = self.params
        now = self.now_s()
        try:
            setpoints = conversions.se2_from_trajectory(msg)
            poses = gate_trajectory(setpoints, now, self.watchdog.reason(self.steady_s(), now),
                                    self.zones, p, self.pose)
        except ValueError as exc:
            self.counts['commands_dropped'] += 1
            self.counts['keep_out_drops'] += isinstance(exc, safety.KeepOutViolation)
            self.counts['start_offset_drops'] += isinstance(exc, safety.StartOffsetError)
            self.last_command = f'dropped: {exc}'
            raise
        self.separation.follow(poses, setpoints.reference_ns / NS_PER_S)
        if self.separation_hold(now):
            return
        self.send(poses, setpoints.reference_ns / NS_PER_S, now)

    def send(self, poses: np.ndarray, reference_s: float, now: float) -> None:
        """Command gated timed poses through the SDK (Rejected when it refuses them)."""
        result = self.sdk.send_se2_trajectory(poses, reference_s, self.params.command_frame)
        self.last_command = f'{"sent" if result.accepted else "refused"}: {result.message}'
        if not result.accepted:
            self.counts['commands_dropped'] += 1
            raise Rejected(f'trajectory: the SDK refused it: {result.message}')
        self.counts['commands_sent'] += 1
        steady = self.steady_s()
        end_s = reference_s + poses[-1, 0]  # ROS time of the last setpoint
        self.watchdog.feed_setpoints(steady, steady + (end_s - now), ros_now=now,
                                     ros_end_time=end_s)
        self.separation.follow(poses, reference_s)
        self.executing = True
        self.stopped_for = None

    def on_swarm_poses(self, msg: Any) -> None:
        """Keep the swarm's latest poses (aged when used: a silent monitor leaves none)."""
        points, stamps = conversions.stamped_points_from_path(msg)
        check_frame(SWARM_POSES_TOPIC, str(msg.header.frame_id), self.params.trajectory_frame)
        self.separation.observe_swarm(points, stamps, now_ns(self.node))

    def separation_hold(self, now: float) -> bool:
        """
        Hold the robot if the trajectory in force closes in on another robot; True when held.

        A robot executing it is stopped once; a new trajectory that would close in is kept, not
        sent. Both resume in on_control once the way is clear.
        """
        if self.pose is None or not self.separation.hold(
                np.array([self.pose.x, self.pose.y]), now, now_ns(self.node), self.steady_s()):
            return False
        if self.executing:
            self.stop('hold')
        self.last_command = f'hold: {self.separation.reason}'
        self.node.get_logger().info(f'separation: hold, {self.separation.reason}')
        return True

    def resume(self, now: float) -> None:
        """Resume a held trajectory from where the robot stopped, once the way is clear."""
        rest = self.separation.resume(np.array([self.pose.x, self.pose.y]), now_ns(self.node))
        if rest is None:
            return
        p = self.params
        try:
            rest = safety.gate_command(rest, p.command_frame, self.zones, v_max=p.max_speed_mps,
                                       omega_max=p.max_turn_rate_radps,
                                       start=(0.0, self.pose.x, self.pose.y),
                                       max_start_offset_m=p.max_start_offset_m)
        except ValueError as exc:  # the robot stays stopped; its planner re-plans
            self.separation.drop()
            self.counts['commands_dropped'] += 1
            self.last_command = f'dropped: resuming after a hold: {exc}'
            raise
        self.node.get_logger().info('separation: clear, resuming')
        self.send(rest, now, now)

    def stop(self, why: str) -> None:
        """Stop the robot through the SDK and count the stop."""
        self.sdk.stop()
        self.executing = False
        self.counts['stops_sent'] += 1
        self.last_command = f'stop: {why}'

    def on_odom(self, msg: Any) -> None:
        """
        Feed the watchdog and the SDK's robot state with a new odometry sample.

        New means stamped after the last one fed: the same stamp republished (a frozen driver)
        or an older one is not fed, so the watchdog stops the robot odom_timeout_s after the
        last new stamp arrived, whatever ROS time does meanwhile.
        """
        p = self.params
        state = conversions.odometry_to_pose(msg)
        check_frame(ODOM_TOPIC, str(msg.header.frame_id), p.odom_frame)
        check_position(ODOM_TOPIC, state.x, state.y)  # absurd odometry counts as none: stop
        if self.pose is not None and state.stamp_ns <= self.pose.stamp_ns:
            self.node.get_logger().warning(
                f'odom: not fed to the watchdog: stamped {state.stamp_ns} ns, not after the last '
                f'({self.pose.stamp_ns} ns): frozen or reordered odometry',
                throttle_duration_sec=1.0)
            return
        self.watchdog.feed_odometry(self.steady_s())
        self.pose = state
        if self.sdk_kind.odometry_state:  # a real robot reports its own state
            self.sdk.observe_odometry(state.stamp_ns / NS_PER_S, (state.x, state.y, state.theta),
                                      (state.vx, state.vy, state.omega))

    def on_control(self) -> None:
        """Stop the robot once when the watchdog finds setpoints or odometry stale."""
        now = self.now_s()
        reason = self.watchdog.reason(self.steady_s(), self.now_s())
        if reason is not None and self.stopped_for is None and self.executing:
            self.stop(reason)
            self.stopped_for = reason
            self.node.get_logger().warning(f'watchdog: {reason}: stop sent')
        if self.separation.expired(self.steady_s(), self.params.setpoint_timeout_s):
            # Held past the setpoint timeout: the trajectory is stale; the planner re-plans.
            self.separation.drop()
            self.last_command = 'hold dropped: held longer than setpoint_timeout_s'
            self.node.get_logger().info('separation: hold dropped, waiting for a new plan')
        if reason is None or reason.startswith('setpoints'):
            if self.separation.holding:
                self.resume(now)
            elif self.executing:
                self.separation_hold(now)
        self.sdk.update(now)

    def close(self) -> None:
        """
        Stop the robot and return the lease: the runtime calls this on every shutdown path.

        (Ctrl-C, SIGTERM, an external context shutdown), before the node is destroyed, so the
        stop still goes out. Each step runs even if the one before it fails.
        """
        logger = self.node.get_logger()
        try:
            self.stop('shutdown')
        except Exception as exc:  # noqa: B902 - the lease must still go back
            logger.error(f'shutdown: stop failed: {type(exc).__name__}: {exc}')
        try:
            self.sdk.return_lease()
        except Exception as exc:  # noqa: B902 - nothing more to do on the way out
            logger.error(f'shutdown: returning the lease failed: {type(exc).__name__}: {exc}')
        logger.info('shutdown: robot stopped, lease returned')

    def on_estop(self) -> None:
        """Check in with the E-Stop endpoint."""
        self.sdk.estop_check_in()
        self.estop_check_in_s = self.now_s()

    def on_time_sync(self) -> None:
        """Refresh the time-sync estimate."""
        self.skew = self.sdk.time_sync()

    def publish_status(self) -> None:
        """Publish lease, E-Stop, time sync, watchdog, keep-out and last-command status."""
        reason = self.watchdog.reason(self.steady_s(), self.now_s())
        try:
            state: Optional[RobotState] = self.sdk.robot_state()
        except ValueError:
            state = None
        held = state.lease_held if state is not None else self.lease is not None
        estopped = state is not None and state.estopped
        statuses = [
            {'name': 'spot_bridge/lease', 'level': 'OK' if held else 'ERROR',
             'message': 'held' if held else 'not held',
             'values': {'resource': self.lease.resource,
                        'sequence': ','.join(str(s) for s in self.lease.sequence)}},
            {'name': 'spot_bridge/estop', 'level': 'ERROR' if estopped else 'OK',
             'message': 'tripped' if estopped else 'checked in',
             'values': {'last_check_in_s': float(self.estop_check_in_s or 0.0)}},
            {'name': 'spot_bridge/time_sync', 'level': 'OK', 'message': 'synced',
             'values': {'offset_s': float(self.skew.offset_s),
                        'round_trip_s': float(self.skew.round_trip_s)}},
            {'name': 'spot_bridge/watchdog', 'level': 'OK' if reason is None else 'WARN',
             'message': 'ok' if reason is None else reason,
             'values': {'stops_sent': self.counts['stops_sent'],
                        'stopped': 'true' if self.stopped_for else 'false'}},
            {'name': 'spot_bridge/keep_out', 'level': 'OK', 'message': f'{len(self.zones)} zones',
             'values': {'zones': len(self.zones), 'drops': self.counts['keep_out_drops']}},
            {'name': 'spot_bridge/separation', **self.separation.status()},
            {'name': 'spot_bridge/last_command', 'level': 'OK', 'message': self.last_command,
             'values': dict(self.counts)},
        ]
        self.status_pub.publish(conversions.diagnostic_array(statuses, now_ns(self.node)))


def main() -> None:
    """Run the Spot bridge (console script `spot_bridge`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(SpotBridgeNode, 'spot_bridge'))


if __name__ == '__main__':
    main()
