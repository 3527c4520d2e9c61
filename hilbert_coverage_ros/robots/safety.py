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
Bridge safety logic (paper, Sec. V): keep-out zones, a stale-input watchdog, trajectory checks.

Pure functions and small classes; the spot_bridge node, the kinematic model (the robot side in
simulation) and the bosdyn adapter call them.
"""

from collections.abc import Sequence
from dataclasses import dataclass, field
import math

from hilbert_coverage_ros.motion.path import wrap_angle
from hilbert_coverage_ros.robots.sdk import FRAMES
import numpy as np

# m, default inflation of a keep-out zone: the base's half-width (footprint) plus a margin.
KEEP_OUT_MARGIN_M = 0.3


@dataclass(frozen=True)
class KeepOutZone:
    """
    A polygon the base must not enter, inflated by ``margin`` (footprint plus safety margin).

    ``vertices`` are (K, 2) metres in the command frame, K >= 3, in either winding order.
    """

    vertices: np.ndarray
    margin: float = 0.0  # m
    name: str = ''
    _edges: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Check and freeze the vertices."""
        verts = np.array(self.vertices, dtype=np.float64)
        if verts.ndim != 2 or verts.shape[1] != 2 or verts.shape[0] < 3:
            raise ValueError(f'keep-out zone {self.name!r}: vertices must be (K >= 3, 2), '
                             f'got shape {verts.shape}')
        if not np.isfinite(verts).all():
            raise ValueError(f'keep-out zone {self.name!r}: vertices must be finite')
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f'keep-out zone {self.name!r}: margin must be >= 0, '
                             f'got {self.margin}')
        verts.setflags(write=False)
        object.__setattr__(self, 'vertices', verts)
        object.__setattr__(self, '_edges', (verts, np.roll(verts, -1, axis=0)))

    @classmethod
    def rectangle(cls, x_min: float, y_min: float, x_max: float, y_max: float,
                  margin: float = 0.0, name: str = '') -> 'KeepOutZone':
        """Return the axis-aligned rectangle [x_min, x_max] x [y_min, y_max]."""
        if not (x_min < x_max and y_min < y_max):
            raise ValueError(f'keep-out zone {name!r}: need x_min < x_max and y_min < y_max, '
                             f'got ({x_min}, {y_min}, {x_max}, {y_max})')
        return cls(np.array([[x_min, y_min], [x_max, y_min], [x_max, y_max], [x_min, y_max]]),
                   margin, name)

    def _bounds(self) -> tuple:
        lo = self.vertices.min(axis=0) - self.margin
        hi = self.vertices.max(axis=0) + self.margin
        return lo, hi

    def contains(self, points) -> np.ndarray:
        """Return, per point (N, 2), whether it lies inside the zone or within its margin."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return self.hits_segments(pts, pts)

    def hits_segments(self, starts, ends) -> np.ndarray:
        """Return, per segment starts[i] -> ends[i] ((N, 2) each), whether it touches the zone."""
        a = np.atleast_2d(np.asarray(starts, dtype=np.float64))
        b = np.atleast_2d(np.asarray(ends, dtype=np.float64))
        out = np.zeros(a.shape[0], dtype=bool)
        lo, hi = self._bounds()
        near = np.nonzero(((np.minimum(a, b) <= hi) & (np.maximum(a, b) >= lo)).all(axis=1))[0]
        if near.size == 0:
            return out
        a, b = a[near], b[near]
        p, q = self._edges
        inside = _inside_polygon(a, p, q) | _inside_polygon(b, p, q)
        # Distance from each segment to each edge: zero when they cross.
        dist = _segment_distance(a[:, None, :], b[:, None, :], p[None], q[None]).min(axis=1)
        out[near] = inside | (dist <= self.margin + 1e-12)
        return out


def parse_keep_out_zones(text: str, margin_m: float) -> list:
    """
    Return the KeepOutZones of 'x_min y_min x_max y_max; ...' (metres); ValueError if bad.

    The parameter format of every node that guards zones (spot_bridge, kinematic_sim), so that
    one string describes the same rectangles to both.
    """
    zones = []
    for k, chunk in enumerate(c for c in text.split(';') if c.strip()):
        try:
            values = [float(v) for v in chunk.split()]
        except ValueError:
            raise ValueError(f'keep_out_zones[{k}]: {chunk.strip()!r} is not 4 numbers') from None
        if len(values) != 4:
            raise ValueError(f'keep_out_zones[{k}]: {chunk.strip()!r} is not 4 numbers')
        zones.append(KeepOutZone.rectangle(*values, margin=margin_m, name=f'keep_out_{k}'))
    return zones


def _inside_polygon(pts: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Even-odd ray casting of points (N, 2) against edges p[k] -> q[k]."""
    x, y = pts[:, 0:1], pts[:, 1:2]
    crosses = (p[None, :, 1] > y) != (q[None, :, 1] > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        x_at = p[None, :, 0] + (y - p[None, :, 1]) * (q[None, :, 0] - p[None, :, 0]) / (
            q[None, :, 1] - p[None, :, 1])
    return (crosses & (x < x_at)).sum(axis=1) % 2 == 1


def _point_segment_distance(pt, a, b):
    ab = b - a
    denom = (ab * ab).sum(axis=-1)
    t = np.clip(((pt - a) * ab).sum(axis=-1) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
    return np.linalg.norm(pt - (a + t[..., None] * ab), axis=-1)


def _cross(o, a, b):
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0])


def _segment_distance(a, b, c, d):
    """Distance between segments a-b and c-d (broadcast), 0 where they intersect."""
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    d3, d4 = _cross(a, b, c), _cross(a, b, d)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    dist = np.minimum(
        np.minimum(_point_segment_distance(a, c, d), _point_segment_distance(b, c, d)),
        np.minimum(_point_segment_distance(c, a, b), _point_segment_distance(d, a, b)))
    return np.where(proper, 0.0, dist)


def _xy(path) -> np.ndarray:
    if hasattr(path, 'x') and hasattr(path, 'y'):
        return np.column_stack([np.asarray(path.x, float), np.asarray(path.y, float)])
    arr = np.asarray(path, dtype=np.float64)
    if arr.ndim == 2 and arr.shape[1] == 2:
        return arr
    if arr.ndim == 2 and arr.shape[1] == 4:
        return arr[:, 1:3]
    raise ValueError(f'path must be a trajectory, (N, 2) points or (N, 4) timed poses, '
                     f'got shape {arr.shape}')


def keep_out_violation(path, zones: Sequence[KeepOutZone]):
    """
    Return the first index of ``path`` that enters a zone, or None when it stays clear.

    ``path`` is an object with ``x``/``y`` arrays (an Se2Trajectory), (N, 2) points or (N, 4)
    timed poses (t, x, y, theta). Index i counts when point i is inside a zone or the segment
    from point i - 1 to point i passes through one.
    """
    xy = _xy(path)
    if xy.shape[0] == 0 or not zones:
        return None
    first = None
    for zone in zones:
        hit = zone.contains(xy)
        if xy.shape[0] > 1:
            hit[1:] |= zone.hits_segments(xy[:-1], xy[1:])
        idx = np.nonzero(hit)[0]
        if idx.size and (first is None or idx[0] < first):
            first = int(idx[0])
    return first


class KeepOutViolation(ValueError):
    """A command whose path enters a keep-out zone (``index``: first offending point)."""

    def __init__(self, index: int, message: str) -> None:
        """Keep the offending index with the message."""
        super().__init__(message)
        self.index = index


def validate_se2_trajectory(points, frame: str, *, v_max: float, omega_max: float,
                            allowed_frames: Sequence[str] = FRAMES,
                            tolerance: float = 0.02) -> np.ndarray:
    """
    Check timed poses (M, 4) (t, x, y, theta) before sending; return them as float64.

    Raises ValueError naming the problem: shape, non-finite values, times negative or not
    strictly increasing, speed or turn rate (finite differences) above the limit by more than
    ``tolerance``, or a frame outside ``allowed_frames``.
    """
    if frame not in allowed_frames:
        raise ValueError(f'frame must be one of {tuple(allowed_frames)}, got {frame!r}')
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 4 or arr.shape[0] < 1:
        raise ValueError(f'points must be (M >= 1, 4) rows (t, x, y, theta), got {arr.shape}')
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise ValueError(f'points[{int(np.argmax(bad))}] is not finite')
    if arr[0, 0] < 0:
        raise ValueError(f'time_since_reference must be >= 0, got {arr[0, 0]}')
    dt = np.diff(arr[:, 0])
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0)) + 1
        raise ValueError(f'times must increase strictly: points[{i}] at {arr[i, 0]} s')
    if arr.shape[0] > 1:
        speed = np.hypot(np.diff(arr[:, 1]), np.diff(arr[:, 2])) / dt
        if speed.max() > v_max * (1 + tolerance):
            i = int(np.argmax(speed)) + 1
            raise ValueError(f'speed {speed.max():.3f} m/s before points[{i}] exceeds v_max '
                             f'{v_max} m/s')
        rate = np.abs(wrap_angle(np.diff(arr[:, 3]))) / dt
        if rate.max() > omega_max * (1 + tolerance):
            i = int(np.argmax(rate)) + 1
            raise ValueError(f'turn rate {rate.max():.3f} rad/s before points[{i}] exceeds '
                             f'omega_max {omega_max} rad/s')
    return arr


class StartOffsetError(ValueError):
    """A command that does not start where the robot is (``offset_m`` away from it)."""

    def __init__(self, offset_m: float, message: str) -> None:
        """Keep the offset with the message."""
        super().__init__(message)
        self.offset_m = offset_m


# s, a command due sooner than this is due now: clocks that step in float seconds disagree by
# rounding (1e-13 s), which would otherwise read as an approach at absurd speed.
CLOCK_GRANULARITY_S = 1e-6


def entry_point(arr: np.ndarray, t: float) -> np.ndarray:
    """
    Return the (x, y) of timed poses (M, 4) the robot is asked to be at from time ``t`` on.

    That is points[0] when it is due at or after ``t``, else the position interpolated at ``t``
    (a late command: the robot tracks the setpoint due now), the last point once all are due.
    """
    if t <= arr[0, 0]:
        return arr[0, 1:3].copy()
    return np.array([np.interp(t, arr[:, 0], arr[:, 1]), np.interp(t, arr[:, 0], arr[:, 2])])


def check_approach(arr: np.ndarray, start, zones: Sequence[KeepOutZone], *, v_max: float,
                   max_start_offset_m: float = math.inf, tolerance: float = 0.02) -> None:
    """
    Check the approach from where the robot is to where a command asks it to be.

    ``start`` is the robot when the command arrives, (t, x, y): t in seconds since the
    command's reference time (negative before it), x, y in the command frame. The approach is
    the segment from (x, y) to the entry point (`entry_point` at t). Raises StartOffsetError
    when it is longer than ``max_start_offset_m``, KeepOutViolation (index 0) when it touches a
    zone, and ValueError when points[0] is due later than t and covering the approach by then
    takes more than ``v_max`` (by more than ``tolerance``). A command due now, or late, names
    no time for the approach: the robot closes that gap as tracking error, which the offset
    bound limits.
    """
    t, x, y = (float(v) for v in start)
    if not np.isfinite([t, x, y]).all():
        raise ValueError(f'start: the robot (t, x, y) must be finite, got {(t, x, y)}')
    entry = entry_point(arr, t)
    offset = float(np.hypot(entry[0] - x, entry[1] - y))
    if offset > max_start_offset_m:
        raise StartOffsetError(
            offset, f'trajectory starts {offset:.2f} m from the robot at ({x:.2f}, {y:.2f}), '
                    f'more than max_start_offset_m {max_start_offset_m} m')
    if keep_out_violation(np.array([[x, y], entry]), zones) is not None:
        raise KeepOutViolation(0, f'the approach from the robot at ({x:.2f}, {y:.2f}) to '
                                  f'({entry[0]:.2f}, {entry[1]:.2f}) enters a keep-out zone')
    lead = arr[0, 0] - t
    if lead > CLOCK_GRANULARITY_S and offset / lead > v_max * (1 + tolerance):
        raise ValueError(f'speed {offset / lead:.3f} m/s on the approach to points[0] (due in '
                         f'{lead:.2f} s, {offset:.2f} m away) exceeds v_max {v_max} m/s')


def gate_command(points, frame: str, zones: Sequence[KeepOutZone], *, v_max: float,
                 omega_max: float, allowed_frames: Sequence[str] = FRAMES, start=None,
                 max_start_offset_m: float = math.inf) -> np.ndarray:
    """
    Validate a trajectory command and drop it when it enters a keep-out zone.

    With ``start`` (the robot's (t, x, y), see `check_approach`) the approach from the robot
    to the trajectory counts too: its length is bounded by ``max_start_offset_m``, and the
    keep-out test and the speed cap cover it. Returns the checked (M, 4) array (the approach is
    checked, not added); raises ValueError (KeepOutViolation for zones, StartOffsetError for a
    command that starts away from the robot).
    """
    arr = validate_se2_trajectory(points, frame, v_max=v_max, omega_max=omega_max,
                                  allowed_frames=allowed_frames)
    if start is not None:
        check_approach(arr, start, zones, v_max=v_max, max_start_offset_m=max_start_offset_m)
    index = keep_out_violation(arr, zones)
    if index is not None:
        raise KeepOutViolation(index, f'trajectory enters a keep-out zone at points[{index}] '
                                      f'({arr[index, 1]:.2f}, {arr[index, 2]:.2f})')
    return arr


class Watchdog:
    """
    Stop the robot when setpoints or odometry go stale.

    Setpoints are stale once ``setpoint_timeout_s`` has passed since the last trajectory arrived
    *and* since the end of that trajectory (a long trajectory keeps itself fresh while it runs);
    before any setpoint there is nothing to stop. Odometry is stale when none has arrived yet or
    the last one is older than ``odom_timeout_s``. Ages are on one steady clock (``now``); a
    trajectory's end may also be given on the clock it is scheduled on (ROS time, ``ros_now``),
    and setpoints are then stale only when both clocks say so: a step of ROS time does not trip
    the watchdog, and a sim clock running slower than the steady one does not cut a trajectory
    short.
    """

    def __init__(self, setpoint_timeout_s: float, odom_timeout_s: float) -> None:
        """Set the two timeouts (seconds, > 0)."""
        for name, value in (('setpoint_timeout_s', setpoint_timeout_s),
                            ('odom_timeout_s', odom_timeout_s)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be positive and finite, got {value}')
        self.setpoint_timeout_s = float(setpoint_timeout_s)
        self.odom_timeout_s = float(odom_timeout_s)
        self._setpoint_until = None
        self._setpoint_ros_until = None
        self._odom_time = None

    def feed_setpoints(self, now: float, end_time: float | None = None, *,
                       ros_now: float | None = None, ros_end_time: float | None = None) -> None:
        """Record a trajectory arriving at ``now`` whose last setpoint is due at ``end_time``."""
        self._setpoint_until = max(now, now if end_time is None else end_time)
        self._setpoint_ros_until = None if ros_now is None else max(
            ros_now, ros_now if ros_end_time is None else ros_end_time)

    def feed_odometry(self, now: float) -> None:
        """Record an odometry message arriving at ``now``."""
        self._odom_time = now

    def reason(self, now: float, ros_now: float | None = None):
        """Return why the robot must stop at ``now`` (a short text), or None."""
        if self._odom_time is None:
            return 'no odometry received'
        if now - self._odom_time > self.odom_timeout_s:
            return f'odometry stale for {now - self._odom_time:.2f} s'
        if self._setpoint_until is not None and (
                now - self._setpoint_until > self.setpoint_timeout_s) and (
                ros_now is None or self._setpoint_ros_until is None
                or ros_now - self._setpoint_ros_until > self.setpoint_timeout_s):
            return f'setpoints stale for {now - self._setpoint_until:.2f} s'
        return None
