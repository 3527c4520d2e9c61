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
Conversions between the graph's messages and numpy arrays, in SI units (m, rad, s; ns stamps).

Each builder refuses non-finite values and wrong shapes (ValueError naming the field); each
reader returns arrays or a NamedTuple. The classes come from runtime.msgs, so both backends work.
"""

from collections.abc import Sequence
import math
from typing import Any, NamedTuple, Optional

from hilbert_coverage_ros.runtime.msgs import classes, make
import numpy as np

# The current backend's classes, built directly (every field passed: faster than make).
_C = classes
_LEVELS = {'OK': 0, 'WARN': 1, 'ERROR': 2, 'STALE': 3}
_LEVEL_NAMES = {v: k for k, v in _LEVELS.items()}


def _finite(name: str, *values: float) -> None:
    # One check on the sum (NaN and inf propagate); the loop only runs to name the culprit.
    if math.isfinite(sum(values)):
        return
    for value in values:
        if not math.isfinite(value):
            raise ValueError(f'{name}: non-finite value {value!r}')


def time_msg(stamp_ns: int) -> Any:
    """Return builtin_interfaces/Time for a time in nanoseconds."""
    stamp_ns = int(stamp_ns)
    if stamp_ns < 0:
        raise ValueError(f'stamp_ns: must be >= 0, got {stamp_ns}')
    return _C.Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)


def time_to_ns(stamp: Any) -> int:
    """Return the nanoseconds of a builtin_interfaces/Time (or Duration)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def duration_msg(duration_ns: int) -> Any:
    """Return builtin_interfaces/Duration for a duration in nanoseconds."""
    duration_ns = int(duration_ns)
    return _C.Duration(sec=duration_ns // 1_000_000_000, nanosec=duration_ns % 1_000_000_000)


def header(stamp_ns: int, frame_id: str) -> Any:
    """Return std_msgs/Header with the stamp (ns) and frame."""
    return _C.Header(stamp=time_msg(stamp_ns), frame_id=str(frame_id))


def quaternion_to_yaw(q: Any) -> float:
    """Return the yaw (rad, in (-pi, pi]) of a geometry_msgs/Quaternion."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    _finite('quaternion', x, y, z, w)
    if x * x + y * y + z * z + w * w == 0.0:
        raise ValueError('quaternion: zero norm')
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_msg(theta: float) -> Any:
    """Return geometry_msgs/Quaternion for a yaw (rad)."""
    _finite('theta', theta)
    return _C.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))


def pose(x: float, y: float, theta: float) -> Any:
    """Return geometry_msgs/Pose at (x, y) m in the plane with yaw theta (rad)."""
    x, y, theta = float(x), float(y), float(theta)
    _finite('pose', x, y, theta)
    return _C.Pose(position=_C.Point(x=x, y=y, z=0.0), orientation=quaternion_msg(theta))


def pose_stamped(x: float, y: float, theta: float, frame_id: str, stamp_ns: int) -> Any:
    """Return geometry_msgs/PoseStamped for a planar pose."""
    return _C.PoseStamped(header=header(stamp_ns, frame_id), pose=pose(x, y, theta))


def _points_array(name: str, points: Any) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f'{name}: expected shape (N, 2), got {pts.shape}')
    if not np.all(np.isfinite(pts)):
        raise ValueError(f'{name}: non-finite coordinates')
    return pts


def path_headings(points: np.ndarray) -> np.ndarray:
    """Return the heading (rad) of each point towards the next (the last keeps the previous)."""
    pts = _points_array('points', points)
    thetas = np.zeros(len(pts))
    if len(pts) > 1:
        d = np.diff(pts, axis=0)
        thetas[:-1] = np.arctan2(d[:, 1], d[:, 0])
        thetas[-1] = thetas[-2]
    return thetas


def path_from_points(points: Any, thetas: Optional[Sequence[float]] = None,
                     frame_id: str = 'map', stamp_ns: int = 0) -> Any:
    """Return nav_msgs/Path through (N, 2) points (m); thetas default to the path headings."""
    pts = _points_array('points', points)
    yaw = path_headings(pts) if thetas is None else np.asarray(thetas, dtype=np.float64)
    if yaw.shape != (len(pts),):
        raise ValueError(f'thetas: expected shape ({len(pts)},), got {yaw.shape}')
    frame_id, stamp_ns = str(frame_id), int(stamp_ns)
    if stamp_ns < 0:
        raise ValueError(f'stamp_ns: must be >= 0, got {stamp_ns}')
    sec, nanosec = stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000
    if not np.isfinite(yaw).all():
        raise ValueError('thetas: non-finite values')
    qz, qw = np.sin(0.5 * yaw).tolist(), np.cos(0.5 * yaw).tolist()
    Time, Header, Point, Quaternion = _C.Time, _C.Header, _C.Point, _C.Quaternion
    Pose, PoseStamped = _C.Pose, _C.PoseStamped
    poses = [PoseStamped(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id),
                         pose=Pose(position=Point(x=px, y=py, z=0.0),
                                   orientation=Quaternion(x=0.0, y=0.0, z=z, w=w)))
             for (px, py), z, w in zip(pts.tolist(), qz, qw, strict=True)]
    return _C.Path(header=header(stamp_ns, frame_id), poses=poses)


def points_from_path(msg: Any) -> tuple[np.ndarray, str, int]:
    """Return (points (N, 2) m, frame_id, stamp_ns) of a Path; ValueError on non-finite."""
    pts = np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses],
                   dtype=np.float64).reshape(-1, 2)
    if not np.isfinite(pts).all():
        raise ValueError('path: non-finite pose position')
    return pts, str(msg.header.frame_id), time_to_ns(msg.header.stamp)


def stamped_points_from_path(msg: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return (points (N, 2) m, stamps (N,) int ns) of a Path's poses, each its own header's."""
    pts, _, _ = points_from_path(msg)
    stamps = np.array([time_to_ns(p.header.stamp) for p in msg.poses], dtype=np.int64)
    return pts, stamps


class Odom2D(NamedTuple):
    """Planar state read from nav_msgs/Odometry (twist in the child frame, as nav_msgs says)."""

    x: float  # m
    y: float  # m
    theta: float  # rad
    vx: float  # m/s
    vy: float  # m/s
    omega: float  # rad/s
    stamp_ns: int


def odometry(x: float, y: float, theta: float, vx: float, vy: float, omega: float,
             stamp_ns: int, frame_id: str = 'odom', child_frame_id: str = 'base_link',
             position_variance: float = 0.0) -> Any:
    """Return nav_msgs/Odometry of a planar pose and twist (vx, vy in child_frame_id, m/s)."""
    vx, vy, omega, var = float(vx), float(vy), float(omega), float(position_variance)
    _finite('odometry twist', vx, vy, omega, var)
    covariance = _ZERO_COVARIANCE.copy()
    covariance[0] = covariance[7] = var
    twist = _C.Twist(linear=_C.Vector3(x=vx, y=vy, z=0.0),
                     angular=_C.Vector3(x=0.0, y=0.0, z=omega))
    return _C.Odometry(
        header=header(stamp_ns, frame_id), child_frame_id=str(child_frame_id),
        pose=_C.PoseWithCovariance(pose=pose(x, y, theta), covariance=covariance),
        twist=_C.TwistWithCovariance(twist=twist, covariance=_ZERO_COVARIANCE.copy()))


_ZERO_COVARIANCE = np.zeros(36, dtype=np.float64)


def odometry_to_pose(msg: Any) -> Odom2D:
    """Return the planar state of nav_msgs/Odometry; ValueError on non-finite values."""
    pose_msg, t, stamp = msg.pose.pose, msg.twist.twist, msg.header.stamp
    p = pose_msg.position
    x, y = float(p.x), float(p.y)
    vx, vy, omega = float(t.linear.x), float(t.linear.y), float(t.angular.z)
    _finite('odometry', x, y, vx, vy, omega)
    theta = quaternion_to_yaw(pose_msg.orientation)
    return Odom2D(x, y, theta, vx, vy, omega,
                  int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec))


class GridArrays(NamedTuple):
    """Contents of a nav_msgs/OccupancyGrid as arrays."""

    data: np.ndarray  # int8 [row, col]; -1 unknown, 0..100 occupancy
    resolution: float  # m per cell
    origin: tuple[float, float]  # m, map-frame (x, y) of the outer corner of cell (0, 0)
    frame_id: str
    stamp_ns: int


def occupancy_grid(data: Any, resolution: float, origin: Sequence[float] = (0.0, 0.0),
                   frame_id: str = 'map', stamp_ns: int = 0) -> Any:
    """Return nav_msgs/OccupancyGrid of an int8 [row, col] array (row 0 at the origin)."""
    grid = np.asarray(data)
    if grid.ndim != 2:
        raise ValueError(f'data: expected a [row, col] array, got shape {grid.shape}')
    if grid.size and (grid.min() < -1 or grid.max() > 100):
        raise ValueError('data: occupancy values must lie in -1..100')
    resolution = float(resolution)
    _finite('resolution', resolution)
    if resolution <= 0.0:
        raise ValueError(f'resolution: must be > 0, got {resolution}')
    ox, oy = float(origin[0]), float(origin[1])
    cells = np.ascontiguousarray(grid, dtype=np.int8).reshape(-1)
    info = make('nav_msgs/msg/MapMetaData', map_load_time=time_msg(stamp_ns),
                resolution=resolution, width=int(grid.shape[1]), height=int(grid.shape[0]),
                origin=pose(ox, oy, 0.0))
    return make('nav_msgs/msg/OccupancyGrid', header=header(stamp_ns, frame_id), info=info,
                data=cells)


def grid_from_occupancy(msg: Any) -> GridArrays:
    """Return the [row, col] int8 data, resolution, origin, frame and stamp of a grid."""
    width, height = int(msg.info.width), int(msg.info.height)
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != width * height:
        raise ValueError(f'data: {data.size} cells for a {width}x{height} grid')
    resolution = float(msg.info.resolution)
    ox, oy = float(msg.info.origin.position.x), float(msg.info.origin.position.y)
    _finite('occupancy grid geometry', resolution, ox, oy)
    return GridArrays(data.reshape(height, width).copy(), resolution, (ox, oy),
                      str(msg.header.frame_id), time_to_ns(msg.header.stamp))


class Se2Setpoints(NamedTuple):
    """An SE(2) trajectory as equal-length arrays; t is seconds from the reference time."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    reference_ns: int
    frame_id: str


def multi_dof_joint_trajectory(t: Any, x: Any, y: Any, theta: Any, vx: Any, vy: Any,
                               omega: Any, reference_ns: int, frame_id: str = 'map',
                               joint_name: str = 'base_link') -> Any:
    """
    Return trajectory_msgs/MultiDOFJointTrajectory of SE(2) setpoints.

    The header stamp is the reference time; each point's time_from_start is t[i] seconds.
    """
    cols = [np.asarray(a, dtype=np.float64).reshape(-1) for a in (t, x, y, theta, vx, vy, omega)]
    n = len(cols[0])
    for label, col in zip(('t', 'x', 'y', 'theta', 'vx', 'vy', 'omega'), cols, strict=True):
        if len(col) != n:
            raise ValueError(f'{label}: length {len(col)} differs from t ({n})')
        if not np.all(np.isfinite(col)):
            raise ValueError(f'{label}: non-finite values')
    if n and (cols[0][0] < 0.0 or np.any(np.diff(cols[0]) < 0.0)):
        raise ValueError('t: must be >= 0 and non-decreasing')
    t_ns = np.round(cols[0] * 1e9).astype(np.int64).tolist()
    half = 0.5 * cols[3]
    qz, qw = np.sin(half).tolist(), np.cos(half).tolist()
    Vector3, Quaternion, Twist, Transform = _C.Vector3, _C.Quaternion, _C.Twist, _C.Transform
    Point, Duration = _C.MultiDOFJointTrajectoryPoint, _C.Duration
    points = [
        Point(transforms=[Transform(translation=Vector3(x=xi, y=yi, z=0.0),
                                    rotation=Quaternion(x=0.0, y=0.0, z=zi, w=wi))],
              velocities=[Twist(linear=Vector3(x=vxi, y=vyi, z=0.0),
                                angular=Vector3(x=0.0, y=0.0, z=oi))],
              accelerations=[],
              time_from_start=Duration(sec=ti // 1_000_000_000, nanosec=ti % 1_000_000_000))
        for ti, xi, yi, zi, wi, vxi, vyi, oi in zip(
            t_ns, cols[1].tolist(), cols[2].tolist(), qz, qw, cols[4].tolist(),
            cols[5].tolist(), cols[6].tolist(), strict=True)]
    return _C.MultiDOFJointTrajectory(header=header(reference_ns, frame_id),
                                      joint_names=[str(joint_name)], points=points)


def se2_from_trajectory(msg: Any) -> Se2Setpoints:
    """Return the SE(2) setpoints of a MultiDOFJointTrajectory; ValueError if malformed."""
    rows = []
    for i, point in enumerate(msg.points):
        if not point.transforms:
            raise ValueError(f'points[{i}]: no transform')
        tr = point.transforms[0]
        q = tr.rotation
        if point.velocities:
            lin, ang = point.velocities[0].linear, point.velocities[0].angular
            vel = (lin.x, lin.y, ang.z)
        else:
            vel = (0.0, 0.0, 0.0)
        tfs = point.time_from_start
        rows.append((tfs.sec * 1_000_000_000 + tfs.nanosec, tr.translation.x, tr.translation.y,
                     q.x, q.y, q.z, q.w) + vel)
    table = np.array(rows, dtype=np.float64).reshape(-1, 10)
    if not np.isfinite(table).all():
        raise ValueError('trajectory: non-finite setpoint')
    qx, qy, qz, qw = table[:, 3], table[:, 4], table[:, 5], table[:, 6]
    if np.any(qx * qx + qy * qy + qz * qz + qw * qw == 0.0):
        raise ValueError('trajectory: zero-norm rotation')
    theta = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    t = table[:, 0] * 1e-9
    if len(t) and np.any(np.diff(t) < 0.0):
        raise ValueError('trajectory: time_from_start must be non-decreasing')
    return Se2Setpoints(t, table[:, 1].copy(), table[:, 2].copy(), theta, table[:, 7].copy(),
                        table[:, 8].copy(), table[:, 9].copy(),
                        reference_ns=time_to_ns(msg.header.stamp),
                        frame_id=str(msg.header.frame_id))


def _level_value(level: Any) -> int:
    if isinstance(level, str):
        if level.upper() not in _LEVELS:
            raise ValueError(f'level: unknown diagnostic level {level!r}')
        return _LEVELS[level.upper()]
    if isinstance(level, (bytes, bytearray)):
        level = level[0]
    value = int(level)
    if value not in _LEVEL_NAMES:
        raise ValueError(f'level: unknown diagnostic level {level!r}')
    return value


def _value_text(key: str, value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        value = float(value)
        _finite(f'values[{key!r}]', value)
        return repr(value)
    return str(value)


def diagnostic_array(statuses: Sequence[dict[str, Any]], stamp_ns: int) -> Any:
    """
    Return diagnostic_msgs/DiagnosticArray from dicts {name, level, message, hardware_id, values}.

    level is 0..3 or 'OK'/'WARN'/'ERROR'/'STALE'; values is a dict whose values become strings
    (floats via repr, so they read back exactly; non-finite floats are refused).
    """
    out = []
    for status in statuses:
        level = _level_value(status.get('level', 0))
        values = [make('diagnostic_msgs/msg/KeyValue', key=str(k), value=_value_text(str(k), v))
                  for k, v in dict(status.get('values', {})).items()]
        out.append(make('diagnostic_msgs/msg/DiagnosticStatus',
                        level=level,
                        name=str(status.get('name', '')),
                        message=str(status.get('message', '')),
                        hardware_id=str(status.get('hardware_id', '')), values=values))
    return make('diagnostic_msgs/msg/DiagnosticArray', header=header(stamp_ns, ''), status=out)


def statuses_from_diagnostic_array(msg: Any) -> list[dict[str, Any]]:
    """Return a DiagnosticArray's statuses as dicts (level as int 0..3, values as str -> str)."""
    return [{'name': str(s.name), 'level': _level_value(s.level), 'message': str(s.message),
             'hardware_id': str(s.hardware_id),
             'values': {str(kv.key): str(kv.value) for kv in s.values}}
            for s in msg.status]
