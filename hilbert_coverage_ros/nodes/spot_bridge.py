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
Spot bridge: SE(2) setpoints -> Spot's SDK, behind a stale-input watchdog and keep-out gating.

The bridge talks to a spot.sdk.SpotSdk. In simulation (`sdk: 'sim'`) that is TopicSpotSdk, a
stub adapter that publishes each command on `sdk/se2_trajectory` for the kinematic_sim node (a
trajectory without points is a stop) and reads the robot state from `odom`; `sdk: 'bosdyn'`
drives a real Spot through spot.bosdyn_sdk (the optional bosdyn-client extra). Trajectories
arrive in `map`; they are commanded in `odom`, the two frames coinciding (REP 105 with an
identity map -> odom transform). A trajectory must start where the odometry says the robot is
(within `max_start_offset_m`): one that does not is refused rather than given an approach,
because an approach the bridge invents is a motion no planner checked. Time sync, lease and
E-Stop keep-alives run on timers; `status` reports them with the watchdog, the keep-out zones
and the last command as diagnostic_msgs/DiagnosticArray.

Keeping apart: a bridge in a numbered namespace (/robot_3) reads the other robots' poses from the
monitor's `/swarm/poses` (a few hertz, one message for the whole swarm, rather than every other
robot's 50 Hz odometry) and holds its robot, a stop, when its next `separation_lookahead_s` of
setpoints would bring it within `min_separation_m` of another robot (and closer than it is:
moving away is never held, keep_apart.separation_conflict). It resumes the held trajectory from
where the robot stopped once the way is clear, re-gated like any command; `status` reports the
hold (`spot_bridge/separation`). Poses older than `max_pose_age_s` count as no robot there:
the planners' reservations, not this check, keep robots apart when the monitor is gone.
"""

from dataclasses import dataclass
import math
import os
import sys
from typing import Any, Optional

from hilbert_coverage_ros.graph import (
    ODOM_TOPIC, SE2_TRAJECTORY_TOPIC, STATUS_TOPIC, SWARM_POSES_TOPIC, TRAJECTORY_TOPIC)
from hilbert_coverage_ros.nodes.common import (
    check_frame, check_fresh, check_position, guarded, MAX_SPEED_MPS, MAX_TIME_S,
    MAX_TURN_RATE_RADPS, MIN_LIMIT, MIN_TIME_S, now_ns, NS_PER_S, Rejected, steady_clock)
from hilbert_coverage_ros.robots import keep_apart
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.robots.keep_apart import swarm_member
from hilbert_coverage_ros.robots.sdk import ClockSkew, CommandResult, LeaseInfo, RobotState
from hilbert_coverage_ros.runtime import msgs, qos
from hilbert_coverage_ros.runtime.params import check_ranges, declare_params, param
import numpy as np

SDKS = ('sim', 'bosdyn')


@dataclass
class SpotBridgeParams:
    """Parameters of the bridge: frames, safety limits, keep-out zones, keep-alive periods."""

    sdk: str = param('sim', "'sim': TopicSpotSdk for kinematic_sim; 'bosdyn': a real Spot",
                     constraints=f'one of {SDKS}')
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
        if self.sdk not in SDKS:
            raise ValueError(f'sdk must be one of {SDKS}, got {self.sdk!r}')
        if self.sdk == 'bosdyn' and not self.robot_hostname:
            raise ValueError("robot_hostname is required with sdk 'bosdyn'")
        safety.parse_keep_out_zones(self.keep_out_zones, self.keep_out_margin_m)


def gate_trajectory(setpoints: msgs.Se2Setpoints, now_s: float, watchdog_reason: Optional[str],
                    zones: list, params: SpotBridgeParams,
                    pose: Optional[msgs.Odom2D] = None) -> np.ndarray:
    """
    Return the (M, 4) timed poses of a trajectory the robot may execute, else raise ValueError.

    `pose` is the robot's latest odometry. Refused: another frame than `trajectory_frame`, no
    setpoints, a reference time more than `setpoint_timeout_s` off the clock, a robot the
    watchdog holds for stale odometry, no odometry yet, a first setpoint more than
    `max_start_offset_m` from the robot (safety.StartOffsetError), speed or turn rate above the
    caps, a path into a keep-out zone (safety.KeepOutViolation); the speed cap and the zones
    cover the approach from the robot to the first setpoint too (safety.gate_command).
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


class TopicSpotSdk:
    """
    The stub SpotSdk of the simulation: commands go out on a topic, state comes from odometry.

    Lease, E-Stop and time sync are kept locally (the kinematic model holds the robot-side
    lease); the clock skew is zero because simulator and bridge share one clock.
    """

    def __init__(self, publisher: Any, frame_id: str) -> None:
        """Publish commands with `publisher` (sdk/se2_trajectory) in `frame_id`."""
        self.publisher = publisher
        self.frame_id = frame_id
        self.lease: Optional[LeaseInfo] = None
        self.commands = 0
        self.executing = False
        self.state: Optional[RobotState] = None

    def observe_odometry(self, state: msgs.Odom2D) -> None:
        """Take the robot state from an odometry sample (twist rotated back to the frame)."""
        c, s = math.cos(state.theta), math.sin(state.theta)
        self.state = RobotState(
            time_s=state.stamp_ns / NS_PER_S, x=state.x, y=state.y, theta=state.theta,
            vx=c * state.vx - s * state.vy, vy=s * state.vx + c * state.vy, omega=state.omega,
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
        """Publish timed poses (M, 4); Spot's SE2 trajectory has no velocities (sent as 0)."""
        self.commands += 1
        if self.lease is None:
            return CommandResult(False, self.commands, 'no lease held')
        zeros = np.zeros(len(points))
        self.publisher.publish(msgs.multi_dof_joint_trajectory(
            points[:, 0], points[:, 1], points[:, 2], points[:, 3], zeros, zeros, zeros,
            reference_ns=round(reference_time_s * NS_PER_S), frame_id=frame))
        self.executing = True
        return CommandResult(True, self.commands, 'sent')

    def update(self, local_time_s: float) -> None:
        """Nothing to send later: whole trajectories go out in one message."""

    def stop(self) -> None:
        """Publish the stop command (a trajectory without points)."""
        self.publisher.publish(msgs.make(
            'trajectory_msgs/msg/MultiDOFJointTrajectory',
            header=msgs.header(0 if self.state is None else round(self.state.time_s * NS_PER_S),
                               self.frame_id)))
        self.executing = False

    def robot_state(self) -> RobotState:
        """Return the latest state (ValueError before any odometry)."""
        if self.state is None:
            raise ValueError('robot state: no odometry received yet')
        return self.state


def connect_sdk(params: SpotBridgeParams, command_pub: Any, zones: list) -> Any:
    """Return the SpotSdk the parameters select (bosdyn: connected, authenticated, synced)."""
    if params.sdk == 'sim':
        return TopicSpotSdk(command_pub, params.command_frame)
    username = os.environ.get('BOSDYN_CLIENT_USERNAME', '')
    password = os.environ.get('BOSDYN_CLIENT_PASSWORD', '')
    if not username or not password:
        raise ValueError("sdk 'bosdyn': set BOSDYN_CLIENT_USERNAME and BOSDYN_CLIENT_PASSWORD")
    from hilbert_coverage_ros.robots.spot import bosdyn_sdk
    try:
        return bosdyn_sdk.BosdynSdk.connect(
            params.robot_hostname, username, password,
            bosdyn_sdk.BosdynConfig(v_max=params.max_speed_mps,
                                    omega_max=params.max_turn_rate_radps), zones)
    except ImportError as exc:
        raise ValueError(f"sdk 'bosdyn': {exc}") from exc


class SpotBridgeNode:
    """Subscribes `trajectory` and `odom`; commands Spot through its SDK; publishes `status`."""

    def __init__(self, node: Any) -> None:
        """Declare parameters, take the lease, create topics and keep-alive timers."""
        self.node = node
        self.params = p = declare_params(node, SpotBridgeParams)
        self.zones = safety.parse_keep_out_zones(p.keep_out_zones, p.keep_out_margin_m)
        self.pose: Optional[msgs.Odom2D] = None  # latest accepted odometry
        # The watchdog ages inputs on a clock that never steps: a jump of ROS time (a
        # /clock restart, an NTP step) must neither blind it nor trip it.
        self.steady = steady_clock(node)
        self.watchdog = safety.Watchdog(p.setpoint_timeout_s, p.odom_timeout_s)
        self.executing = False  # a trajectory was sent and not stopped since
        self.stopped_for: Optional[str] = None  # watchdog reason of the stop in force
        self.last_command = 'none'
        self.counts = {'commands_sent': 0, 'commands_dropped': 0, 'keep_out_drops': 0,
                       'start_offset_drops': 0, 'stops_sent': 0}
        command_pub = node.create_publisher(msgs.MultiDOFJointTrajectory, SE2_TRAJECTORY_TOPIC,
                                            qos.PLAN)
        self.sdk = connect_sdk(p, command_pub, self.zones)
        # Spot's order: E-Stop check-in (motor power allowed), body lease, then power on.
        self.sdk.estop_check_in()
        self.estop_check_in_s: Optional[float] = self.now_s()
        self.lease = self.sdk.acquire_lease()
        try:
            self._start(node)
        except BaseException:  # a start-up that fails holding the lease stops and returns it
            self.close()
            raise

    def _start(self, node: Any) -> None:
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
        # Keeping apart: the trajectory in force (timed poses, reference s) and the hold on it.
        self.active: Optional[tuple] = None
        self.held_at: Optional[float] = None  # s since the reference when the hold began
        self.held_since_s = 0.0  # steady s when the hold began
        self.hold_reason = ''
        self.holds = 0
        self.swarm_poses = (np.zeros((0, 2)), np.zeros(0, np.int64))  # /swarm/poses: m, ns
        self.others = np.zeros((0, 2))  # m, the other robots' fresh positions
        self.other_names: list = []
        self.member = swarm_member(node.get_namespace()) if p.min_separation_m > 0 else None
        if self.member is not None:
            node.create_subscription(msgs.Path, SWARM_POSES_TOPIC,
                                     guarded(node, SWARM_POSES_TOPIC, self.on_swarm_poses),
                                     qos.SENSOR)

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
            setpoints = msgs.se2_from_trajectory(msg)
            poses = gate_trajectory(setpoints, now, self.watchdog.reason(self.steady_s(), now),
                                    self.zones, p, self.pose)
        except ValueError as exc:
            self.counts['commands_dropped'] += 1
            self.counts['keep_out_drops'] += isinstance(exc, safety.KeepOutViolation)
            self.counts['start_offset_drops'] += isinstance(exc, safety.StartOffsetError)
            self.last_command = f'dropped: {exc}'
            raise
        self.active, self.held_at = (poses, setpoints.reference_ns / NS_PER_S), None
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
        self.active = (poses, reference_s)
        self.executing = True
        self.stopped_for = None

    def on_swarm_poses(self, msg: Any) -> None:
        """Keep the swarm's latest poses (aged when used: a silent monitor leaves none)."""
        points, stamps = msgs.stamped_points_from_path(msg)
        check_frame(SWARM_POSES_TOPIC, str(msg.header.frame_id), self.params.trajectory_frame)
        self.swarm_poses = (points, stamps)
        self.refresh_others()

    def refresh_others(self) -> None:
        """Set the other robots' positions no older than max_pose_age_s (now, on ROS time)."""
        points, stamps = self.swarm_poses
        now = now_ns(self.node)
        fresh = (stamps > 0) & (now - stamps <= self.params.max_pose_age_s * NS_PER_S)
        fresh[np.arange(len(fresh)) == self.member[1]] = False
        self.others = points[fresh]
        self.other_names = [f'{self.member[0].lstrip("/")}{i}' for i in np.flatnonzero(fresh)]

    def separation_hold(self, now: float) -> bool:
        """
        Hold the robot if the trajectory in force closes in on another robot; True when held.

        A robot executing it is stopped once; a new trajectory that would close in is kept, not
        sent. Both resume in on_control once the way is clear.
        """
        if self.member is None or self.active is None or self.pose is None:
            return False
        self.refresh_others()
        poses, reference = self.active
        ahead = keep_apart.setpoints_ahead(poses, now - reference,
                                           self.params.separation_lookahead_s)
        conflict = keep_apart.separation_conflict(
            np.array([self.pose.x, self.pose.y]), ahead, self.others, self.params.min_separation_m)
        if conflict is None:
            return False
        k, distance = conflict
        self.hold_reason = f'{self.other_names[k]} {distance:.2f} m away, on the way ahead'
        self.held_at = now - reference
        self.held_since_s = self.steady_s()
        self.holds += 1
        if self.executing:
            self.sdk.stop()
            self.executing = False
            self.counts['stops_sent'] += 1
        self.last_command = f'hold: {self.hold_reason}'
        self.node.get_logger().info(f'separation: hold, {self.hold_reason}')
        return True

    def resume(self, now: float) -> None:
        """Resume a held trajectory from where the robot stopped, once the way is clear."""
        self.refresh_others()
        poses, reference = self.active
        start = keep_apart.resume_index(poses, np.array([self.pose.x, self.pose.y]),
                                        self.held_at)
        rest = poses[start:].copy()
        rest[:, 0] -= rest[0, 0]
        ahead = keep_apart.setpoints_ahead(rest, 0.0, self.params.separation_lookahead_s)
        if keep_apart.separation_conflict(np.array([self.pose.x, self.pose.y]), ahead,
                                          self.others, self.params.min_separation_m):
            return
        p = self.params
        self.held_at = None
        if len(rest) < 2:  # nothing left to drive: the hold ended the trajectory
            self.active = None
            return
        try:
            rest = safety.gate_command(rest, p.command_frame, self.zones, v_max=p.max_speed_mps,
                                       omega_max=p.max_turn_rate_radps,
                                       start=(0.0, self.pose.x, self.pose.y),
                                       max_start_offset_m=p.max_start_offset_m)
        except ValueError as exc:  # the robot stays stopped; its planner re-plans
            self.active = None
            self.counts['commands_dropped'] += 1
            self.last_command = f'dropped: resuming after a hold: {exc}'
            raise
        self.node.get_logger().info('separation: clear, resuming')
        self.send(rest, now, now)

    def on_odom(self, msg: Any) -> None:
        """
        Feed the watchdog and the SDK's robot state with a new odometry sample.

        New means stamped after the last one fed: the same stamp republished (a frozen driver)
        or an older one is not fed, so the watchdog stops the robot odom_timeout_s after the
        last new stamp arrived, whatever ROS time does meanwhile.
        """
        p = self.params
        state = msgs.odometry_to_pose(msg)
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
        if isinstance(self.sdk, TopicSpotSdk):  # a real Spot reports its own state
            self.sdk.observe_odometry(state)

    def on_control(self) -> None:
        """Stop the robot once when the watchdog finds setpoints or odometry stale."""
        now = self.now_s()
        reason = self.watchdog.reason(self.steady_s(), self.now_s())
        if reason is not None and self.stopped_for is None and self.executing:
            self.sdk.stop()
            self.executing = False
            self.stopped_for = reason
            self.counts['stops_sent'] += 1
            self.last_command = f'stop: {reason}'
            self.node.get_logger().warning(f'watchdog: {reason}: stop sent')
        if self.held_at is not None and (
                self.steady_s() - self.held_since_s > self.params.setpoint_timeout_s):
            # Held past the setpoint timeout: the trajectory is stale; the planner re-plans.
            self.active, self.held_at = None, None
            self.last_command = 'hold dropped: held longer than setpoint_timeout_s'
            self.node.get_logger().info('separation: hold dropped, waiting for a new plan')
        if reason is None or reason.startswith('setpoints'):
            if self.held_at is not None:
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
            self.sdk.stop()
            self.counts['stops_sent'] += 1
            self.executing = False
            self.last_command = 'stop: shutdown'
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
            {'name': 'spot_bridge/separation',
             'level': 'OK' if self.held_at is None else 'WARN',
             'message': ('off' if self.member is None else 'clear' if self.held_at is None
                         else f'holding: {self.hold_reason}'),
             'values': {'min_separation_m': float(self.params.min_separation_m),
                        'holding': 'true' if self.held_at is not None else 'false',
                        'holds': self.holds, 'robots_seen': len(self.others)}},
            {'name': 'spot_bridge/last_command', 'level': 'OK', 'message': self.last_command,
             'values': dict(self.counts)},
        ]
        self.status_pub.publish(msgs.diagnostic_array(statuses, now_ns(self.node)))


def main() -> None:
    """Run the Spot bridge (console script `spot_bridge`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(SpotBridgeNode, 'spot_bridge'))


if __name__ == '__main__':
    main()
