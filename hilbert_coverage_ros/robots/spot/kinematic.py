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
The kinematic model of Spot behind the SDK stub: an SE(2) holonomic base that implements RobotSdk.

It tracks timed SE(2) trajectories with feed-forward plus proportional feedback under speed,
acceleration and turn-rate limits (holding still until a trajectory's first setpoint is due),
integrates odometry with drift and noise (seeded), and refuses commands into keep-out zones and
stops in front of them, as Spot's own no-go regions do. The caller drives it with ``step(dt)``
(50 Hz by default): no wall clock, no threads.
"""

import bisect
from collections.abc import Sequence
from dataclasses import dataclass
import math

from hilbert_coverage_ros.motion.path import wrap_angle
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.robots.sdk import ClockSkew, CommandResult, FRAMES, LeaseInfo, RobotState
import numpy as np


@dataclass(frozen=True)
class KinematicConfig:
    """Limits, controller gains, odometry error model and SDK behaviour of the model."""

    v_max: float = 1.6  # m/s, Spot's hardware speed limit
    a_max: float = 1.0  # m/s^2
    omega_max: float = 1.5  # rad/s
    alpha_max: float = 3.0  # rad/s^2
    kp_position: float = 2.0  # 1/s, feedback on position error
    kp_heading: float = 2.0  # 1/s, feedback on heading error
    odom_position_noise_m: float = 0.0  # std of white noise on reported position
    odom_heading_noise_rad: float = 0.0  # std of white noise on reported heading
    odom_scale_drift: float = 0.0  # 1/sqrt(s), random-walk std of the odometry scale error
    odom_heading_drift: float = 0.0  # rad/s/sqrt(s), random-walk std of the yaw-rate bias
    seed: int = 0
    clock_offset_s: float = 0.0  # s, robot clock minus local clock
    estop_timeout_s: float = 9.0  # s, E-Stop trips without a check-in (once one has happened)
    require_lease: bool = True  # refuse commands without the lease, as Spot does
    keep_out_margin_m: float = 0.05  # m, extra distance kept in front of a zone when braking

    def __post_init__(self) -> None:
        """Refuse non-positive limits and gains, negative noise."""
        for name in ('v_max', 'a_max', 'omega_max', 'alpha_max', 'kp_position', 'kp_heading',
                     'estop_timeout_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be positive and finite, got {value}')
        for name in ('odom_position_noise_m', 'odom_heading_noise_rad', 'odom_scale_drift',
                     'odom_heading_drift', 'keep_out_margin_m'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be >= 0, got {value}')


class KinematicSpot:
    """
    A simulated Spot: implements :class:`~hilbert_coverage_ros.robots.sdk.RobotSdk`.

    Ground truth and odometry start equal at ``start_pose`` (the odom/vision frame origin is the
    world origin). Trajectories are tracked in the odometry estimate, so drift shows up as
    ground-truth error. A trajectory whose first setpoint is due later holds the base still
    until then (it does not chase points[0] early), then tracks it.

    Keep-out zones are in the world; the model guards them itself, so that no fault upstream can
    put the base inside one: a command whose poses, or the approach from the base to them,
    enter one is refused; and every step brakes (at ``a_max``) when the stopping distance ahead
    touches a zone (a safety stop: the trajectory is dropped) and never moves into one, so the
    base stops at the zone's boundary whatever it is asked to do.
    """

    def __init__(self, config: KinematicConfig = KinematicConfig(),
                 zones: Sequence[safety.KeepOutZone] = (),
                 start_pose: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        """Place the robot at ``start_pose``, powered and standing, without lease."""
        self.config = config
        self.zones = tuple(zones)
        self.now = 0.0  # s, local clock
        drift_seed, noise_seed = np.random.SeedSequence(config.seed).spawn(2)
        self._drift_rng = np.random.default_rng(drift_seed)
        self._noise_rng = np.random.default_rng(noise_seed)
        pose = np.asarray(start_pose, dtype=np.float64)
        if pose.shape != (3,) or not np.isfinite(pose).all():
            raise ValueError(f'start_pose must be finite (x, y, theta), got {start_pose!r}')
        # The state is kept in Python floats: math on three scalars is far cheaper than numpy.
        self._truth = pose.tolist()  # [x, y, theta unwrapped] in the world
        self._odom = pose.tolist()  # [x, y, theta unwrapped], the odometry estimate
        self._vel = (0.0, 0.0, 0.0)  # world-frame (vx, vy, omega) of the body
        self._scale_error = 0.0
        self._yaw_bias = 0.0
        self._traj = None  # (times on the robot clock [M], poses [M] of (x, y, theta) unwrapped)
        self._command_id = 0
        self._lease = None
        self._estop_last = None
        self._estopped = False
        self.powered = True
        self.safety_stop = False
        self._message = ''

    # --- RobotSdk ------------------------------------------------------------------------
    def time_sync(self) -> ClockSkew:
        """Return the (exact) clock offset of the model."""
        return ClockSkew(self.config.clock_offset_s, 0.0)

    def robot_time(self, local_time_s: float) -> float:
        """Convert a local time to the robot's clock."""
        return float(local_time_s) + self.config.clock_offset_s

    def acquire_lease(self) -> LeaseInfo:
        """Take the body lease (a new sequence each time)."""
        seq = 1 if self._lease is None else self._lease.sequence[0] + 1
        self._lease = LeaseInfo('body', 'kinematic', (seq,))
        return self._lease

    def keep_lease_alive(self) -> None:
        """Retain the lease; raise ValueError when none is held."""
        if self._lease is None:
            raise ValueError('lease: none held (call acquire_lease first)')

    def return_lease(self) -> None:
        """Return the lease and stop."""
        self._lease = None
        self.stop()

    def estop_check_in(self) -> None:
        """Check in with the E-Stop; the first check-in registers the endpoint."""
        if not self._estopped:
            self._estop_last = self.now

    def power_on(self) -> None:
        """Power on (the model starts powered; a tripped E-Stop keeps the motors off)."""
        if self._estopped:
            raise ValueError('E-Stop tripped: cannot power on')
        self.powered = True

    def send_se2_trajectory(self, points, reference_time_s: float,
                            frame: str) -> CommandResult:
        """Accept a timed SE(2) trajectory (M, 4), or refuse it with a reason."""
        self._command_id += 1
        refusal = self._refusal()
        if refusal is None:
            try:
                # The approach starts from the odometry pose: commands live in that frame.
                arr = safety.gate_command(
                    points, frame, self.zones, v_max=self.config.v_max,
                    omega_max=self.config.omega_max, allowed_frames=FRAMES,
                    start=(self.now - float(reference_time_s), self._odom[0], self._odom[1]))
            except ValueError as err:
                refusal = str(err)
        if refusal is not None:
            self._message = refusal
            return CommandResult(False, self._command_id, refusal)
        times = self.robot_time(reference_time_s) + arr[:, 0]
        poses = arr[:, 1:4].copy()
        poses[:, 2] = np.unwrap(poses[:, 2])
        self._traj = (times.tolist(), [tuple(pose) for pose in poses.tolist()])
        self.safety_stop = False
        self._message = ''
        return CommandResult(True, self._command_id, 'accepted')

    def update(self, local_time_s: float) -> None:
        """Nothing to send later: the model takes trajectories of any length in one command."""

    def stop(self) -> None:
        """Drop the trajectory; the base decelerates to rest."""
        self._traj = None

    def robot_state(self) -> RobotState:
        """Return the odometry pose (with noise) and velocity, and the status flags."""
        cfg = self.config
        nx = ny = nt = 0.0
        if cfg.odom_position_noise_m > 0 or cfg.odom_heading_noise_rad > 0:
            nx, ny, nt = self._noise_rng.normal(0.0, 1.0, 3).tolist()
            nx, ny = nx * cfg.odom_position_noise_m, ny * cfg.odom_position_noise_m
            nt *= cfg.odom_heading_noise_rad
        ox, oy, ot = self._odom
        rot = ot - self._truth[2]
        c, s = math.cos(rot), math.sin(rot)
        vx, vy, omega = self._vel
        scale = 1.0 + self._scale_error
        return RobotState(
            time_s=self.robot_time(self.now), x=ox + nx, y=oy + ny,
            theta=wrap_angle(ot + nt), vx=scale * (c * vx - s * vy),
            vy=scale * (s * vx + c * vy), omega=omega + self._yaw_bias,
            frame='odom', powered=self.powered, estopped=self._estopped,
            lease_held=self._lease is not None, executing=self._traj is not None,
            safety_stop=self.safety_stop, message=self._message)

    # --- simulation ----------------------------------------------------------------------
    def ground_truth(self) -> np.ndarray:
        """Return the true pose (x, y, theta) in the world."""
        x, y, theta = self._truth
        return np.array([x, y, wrap_angle(theta)])

    def ground_truth_velocity(self) -> np.ndarray:
        """Return the true world-frame velocity (vx, vy, omega)."""
        return np.array(self._vel)

    def step(self, dt: float = 0.02) -> None:
        """Advance the model by ``dt`` seconds of the caller's clock."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f'dt must be positive and finite, got {dt}')
        cfg = self.config
        self.now += dt
        if (self._estop_last is not None and not self._estopped
                and self.now - self._estop_last > cfg.estop_timeout_s):
            self._estopped = True
            self.powered = False
            self._traj = None
            self._message = 'E-Stop: check-in timed out'
        target = self._command() if self.powered else (0.0, 0.0, 0.0)
        vel = self._limit(target, dt)
        vel = self._keep_out_guard(vel, dt)
        self._integrate(vel, dt)

    def _refusal(self):
        if self._estopped:
            return 'E-Stop tripped'
        if not self.powered:
            return 'motors are off'
        if self.config.require_lease and self._lease is None:
            return 'no lease held'
        return None

    def _command(self) -> tuple:
        """World-frame velocity (vx, vy, omega) the controller asks for, from the odometry."""
        if self._traj is None:
            return (0.0, 0.0, 0.0)
        times, poses = self._traj
        t = self.robot_time(self.now)
        if t < times[0]:
            return (0.0, 0.0, 0.0)  # not due yet: hold still (the limits brake a moving base)
        if t >= times[-1]:
            (dx, dy, dt), (fx, fy, ft) = poses[-1], (0.0, 0.0, 0.0)
        else:
            k = bisect.bisect_right(times, t) - 1
            span = times[k + 1] - times[k]
            frac = (t - times[k]) / span
            (x0, y0, t0), (x1, y1, t1) = poses[k], poses[k + 1]
            dx, dy, dt = x0 + frac * (x1 - x0), y0 + frac * (y1 - y0), t0 + frac * (t1 - t0)
            fx, fy, ft = (x1 - x0) / span, (y1 - y0) / span, (t1 - t0) / span
        # The controller works in the odometry frame the trajectory lives in; the base executes
        # the body-frame command exactly, so in the world it turns by the odometry's heading
        # error (the scale error and yaw bias only corrupt what odometry measures).
        ox, oy, ot = self._odom
        kp, kh = self.config.kp_position, self.config.kp_heading
        cx, cy = fx + kp * (dx - ox), fy + kp * (dy - oy)
        ct = ft + kh * wrap_angle(dt - ot)
        rot = self._truth[2] - ot
        c, s = math.cos(rot), math.sin(rot)
        return (c * cx - s * cy, s * cx + c * cy, ct)

    def _limit(self, target: tuple, dt: float) -> tuple:
        """Saturate speed and turn rate, then rate-limit by the accelerations."""
        cfg = self.config
        lx, ly, ang = target
        speed = math.hypot(lx, ly)
        if speed > cfg.v_max:
            lx, ly = lx * (cfg.v_max / speed), ly * (cfg.v_max / speed)
        ang = min(max(ang, -cfg.omega_max), cfg.omega_max)
        vx, vy, omega = self._vel
        dvx, dvy = lx - vx, ly - vy
        norm = math.hypot(dvx, dvy)
        if norm > cfg.a_max * dt:
            dvx, dvy = dvx * (cfg.a_max * dt / norm), dvy * (cfg.a_max * dt / norm)
        dw = min(max(ang - omega, -cfg.alpha_max * dt), cfg.alpha_max * dt)
        return (vx + dvx, vy + dvy, omega + dw)

    def _keep_out_guard(self, vel: tuple, dt: float) -> tuple:
        """Brake when the stopping distance touches a zone; never step into one."""
        if not self.zones:
            return vel
        cfg = self.config
        px, py = self._truth[0], self._truth[1]
        vx, vy, omega = vel
        speed = math.hypot(vx, vy)
        if speed > 0:
            reach = speed * dt + speed * speed / (2 * cfg.a_max) + cfg.keep_out_margin_m
            ahead = (px + vx / speed * reach, py + vy / speed * reach)
            if safety.keep_out_violation(np.array([(px, py), ahead]), self.zones) is not None:
                if not self.safety_stop:
                    self._message = 'safety stop: keep-out zone ahead'
                self.safety_stop = True
                self._traj = None
                braked = max(0.0, speed - cfg.a_max * dt)
                vx, vy = vx / speed * braked, vy / speed * braked
        nxt = (px + vx * dt, py + vy * dt)
        if safety.keep_out_violation(np.array([(px, py), nxt]), self.zones) is not None:
            vx, vy = 0.0, 0.0
        return (vx, vy, omega)

    def _integrate(self, vel: tuple, dt: float) -> None:
        """Move the true base and dead-reckon the odometry with its drifting errors."""
        cfg = self.config
        self._vel = vel
        vx, vy, omega = vel
        truth, odom = self._truth, self._odom
        # Body-frame velocity, then odometry measures it with scale error and yaw-rate bias.
        c, s = math.cos(truth[2]), math.sin(truth[2])
        bx, by = c * vx + s * vy, -s * vx + c * vy
        truth[0] += vx * dt
        truth[1] += vy * dt
        truth[2] += omega * dt
        if cfg.odom_scale_drift > 0:
            self._scale_error += cfg.odom_scale_drift * math.sqrt(dt) * self._drift_rng.normal()
        if cfg.odom_heading_drift > 0:
            self._yaw_bias += cfg.odom_heading_drift * math.sqrt(dt) * self._drift_rng.normal()
        odom[2] += (omega + self._yaw_bias) * dt
        co, so = math.cos(odom[2]), math.sin(odom[2])
        scale = 1.0 + self._scale_error
        mx, my = scale * bx, scale * by
        odom[0] += (co * mx - so * my) * dt
        odom[1] += (so * mx + co * my) * dt
