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
Message classes of the graph and conversions between messages and numpy arrays.

Two backends, same fields and same values: the `rosbags` typestore classes for ROS 2 Jazzy (the
default: the embedded runtime runs faster on them, BENCHMARKS.md) and the rosidl classes ('ros'),
which rclpy needs; runtime.ros selects those with `select_backend('ros')`. HILBERT_COVERAGE_MSGS
(`ros` or `rosbags`) forces one for the whole process. Nodes never see the difference.
"""

import array
from collections.abc import Sequence
import importlib
import importlib.util
import math
import os
import struct
import sys
from typing import Any, NamedTuple, Optional

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import get_typestore, Stores

# The Jazzy typestore is always loaded: the bag recorder and bag readers need it in both backends.
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


BACKENDS = ('ros', 'rosbags')
BACKEND_VARIABLE = 'HILBERT_COVERAGE_MSGS'
_NO_RCLPY = ('rclpy is not importable (source /opt/ros/jazzy/setup.bash, or pip install -r '
             'requirements-ros.txt)')


def rclpy_available() -> bool:
    """Return whether rclpy can be imported here (the rclpy runtime and rosidl classes need it)."""
    return importlib.util.find_spec('rclpy') is not None


def _forced_backend() -> Optional[str]:
    value = os.environ.get(BACKEND_VARIABLE, '')
    if not value:
        return None
    if value not in BACKENDS:
        raise ValueError(f'{BACKEND_VARIABLE}={value!r}: expected one of {", ".join(BACKENDS)} '
                         f'(or unset)')
    if value == 'ros' and not rclpy_available():
        raise ValueError(f'{BACKEND_VARIABLE}=ros: {_NO_RCLPY}')
    return value


# The backend HILBERT_COVERAGE_MSGS forces (None when unset), read once at import.
FORCED_BACKEND = _forced_backend()
# 'rosbags': typestore dataclasses; 'ros': rosidl-generated classes (select_backend switches).
BACKEND = FORCED_BACKEND or 'rosbags'

# Message types in the graph (DESIGN.md, "The graph"); the bag recorder accepts any type.
GRAPH_TYPE_NAMES = (
    'nav_msgs/msg/Path',
    'nav_msgs/msg/Odometry',
    'nav_msgs/msg/OccupancyGrid',
    'trajectory_msgs/msg/MultiDOFJointTrajectory',
    'diagnostic_msgs/msg/DiagnosticArray',
    'geometry_msgs/msg/PoseStamped',
)

_NUMPY_DTYPES = {
    'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'octet': np.uint8,
    'int8': np.int8, 'uint8': np.uint8, 'int16': np.int16, 'uint16': np.uint16,
    'int32': np.int32, 'uint32': np.uint32, 'int64': np.int64, 'uint64': np.uint64,
    'float32': np.float32, 'float64': np.float64,
}
_STRING_TYPES = ('string', 'bounded_string', 'wstring')
_LEVELS = {'OK': 0, 'WARN': 1, 'ERROR': 2, 'STALE': 3}
_LEVEL_NAMES = {v: k for k, v in _LEVELS.items()}
_class_cache: dict[str, type] = {}
_layout_cache: dict[str, Any] = {}


def msg_class(type_name: str) -> type:
    """Return the message class of a type name such as 'nav_msgs/msg/Path'."""
    cls = _class_cache.get(type_name)
    if cls is not None:
        return cls
    parts = type_name.split('/')
    if len(parts) != 3 or parts[1] != 'msg':
        raise ValueError(f'type_name must look like "pkg/msg/Name", got {type_name!r}')
    if BACKEND == 'ros':
        try:
            cls = getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
        except (ImportError, AttributeError) as exc:
            raise ValueError(f'type_name {type_name!r}: unknown ROS message type') from exc
    else:
        if type_name not in TYPESTORE.types:
            raise ValueError(f'type_name {type_name!r}: not in the ROS 2 Jazzy typestore')
        cls = TYPESTORE.types[type_name]
    _class_cache[type_name] = cls
    return cls


def type_name(msg_or_class: Any) -> str:
    """Return the ROS type name ('nav_msgs/msg/Path') of a message instance or class."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    name = getattr(cls, '__msgtype__', None)
    if isinstance(name, str):
        return name
    # rosidl classes live in modules such as nav_msgs.msg._path.
    package = cls.__module__.split('.')[0]
    if hasattr(cls, 'get_fields_and_field_types') and cls.__module__.split('.')[1:2] == ['msg']:
        return f'{package}/msg/{cls.__name__}'
    raise ValueError(f'message {cls!r}: not a ROS message class')


def _default_for(desc: tuple[Any, Any]) -> Any:
    kind, detail = desc
    if kind == Nodetype.BASE:
        base = detail[0]
        if base in _STRING_TYPES:
            return ''
        if base == 'bool':
            return False
        if base in ('float32', 'float64'):
            return 0.0
        return 0
    if kind == Nodetype.NAME:
        return make(detail)
    sub, length = detail
    if kind == Nodetype.ARRAY:
        if sub[0] == Nodetype.BASE and sub[1][0] in _NUMPY_DTYPES:
            return np.zeros(length, dtype=_NUMPY_DTYPES[sub[1][0]])
        return [_default_for(sub) for _ in range(length)]
    if sub[0] == Nodetype.BASE and sub[1][0] in _NUMPY_DTYPES:
        return np.zeros(0, dtype=_NUMPY_DTYPES[sub[1][0]])
    return []


def _coerce(name: str, desc: tuple[Any, Any], value: Any) -> Any:
    """Bring a value into the representation the rosbags serializer needs (numpy for numbers)."""
    kind, detail = desc
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        sub, length = detail
        if sub[0] == Nodetype.BASE and sub[1][0] in _NUMPY_DTYPES:
            value = np.asarray(value, dtype=_NUMPY_DTYPES[sub[1][0]]).reshape(-1)
        else:
            value = list(value)
        if kind == Nodetype.ARRAY and len(value) != length:
            raise ValueError(f'field {name!r}: needs {length} elements, got {len(value)}')
    return value


def _layout(type_name: str) -> tuple[type, Optional[list[tuple[str, Any, bool]]], frozenset]:
    """
    Return (class, [(field, desc, is_array)], field names) of a type, cached.

    The rows come from the Jazzy typestore in both backends (the rosidl classes have the same
    fields, less rosbags' placeholder in empty messages); they are None for a rosidl type that
    the typestore does not know.
    """
    layout = _layout_cache.get(type_name)
    if layout is None:
        cls = msg_class(type_name)
        rows: Optional[list[tuple[str, Any, bool]]] = None
        if type_name in TYPESTORE.fielddefs:
            _, fielddefs = TYPESTORE.fielddefs[type_name]
            rows = [(fname, desc, desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE))
                    for fname, desc in fielddefs]
        if BACKEND == 'ros':
            names = frozenset(cls.get_fields_and_field_types())
            rows = None if rows is None else [row for row in rows if row[0] in names]
        else:
            names = frozenset(fname for fname, _, _ in rows or ())
        layout = (cls, rows, names)
        _layout_cache[type_name] = layout
    return layout


# rosidl stores numeric sequences as array.array of these type codes (bool and byte: lists).
_ROS_TYPECODES = {
    'char': 'B', 'int8': 'b', 'uint8': 'B', 'int16': 'h', 'uint16': 'H', 'int32': 'i',
    'uint32': 'I', 'int64': 'q', 'uint64': 'Q', 'float32': 'f', 'float64': 'd',
}
_ROS_BYTES = ('byte', 'octet')


def _ros_value(desc: tuple[Any, Any], value: Any) -> Any:
    """Bring a value in the rosbags representation into the one the rosidl classes hold."""
    kind, detail = desc
    if kind == Nodetype.BASE:
        if detail[0] in _ROS_BYTES and isinstance(value, (int, np.integer)):
            return bytes([int(value)])
        return value
    if kind == Nodetype.NAME:
        return value
    base = detail[0][1][0] if detail[0][0] == Nodetype.BASE else None
    if base in _ROS_BYTES:
        return [v if isinstance(v, bytes) else bytes([int(v)]) for v in value]
    if base == 'bool':
        return [bool(v) for v in value]
    if kind == Nodetype.SEQUENCE and base in _ROS_TYPECODES:
        return array.array(_ROS_TYPECODES[base], np.ascontiguousarray(value).tobytes())
    return value  # fixed numeric arrays stay numpy (as rosidl holds them), the rest lists


def make(type_name: str, **fields: Any) -> Any:
    """
    Build any message by type name; fields left out get zeros, '' and empty sequences.

    Both backends give the same values: a .msg file's own defaults (Quaternion.w = 1) are not
    applied, so a message reads the same whichever classes built it.
    """
    cls, rows, names = _layout(type_name)
    if not names.issuperset(fields):
        raise ValueError(f'{type_name}: unknown field(s) {sorted(set(fields) - names)}')
    if BACKEND == 'ros':
        return _make_ros(cls, rows, fields)
    args = {}
    for fname, desc, is_array in rows or ():
        if fname in fields:
            args[fname] = _coerce(fname, desc, fields[fname]) if is_array else fields[fname]
        else:
            args[fname] = _default_for(desc)
    return cls(**args)


def _make_ros(cls: type, rows: Optional[list[tuple[str, Any, bool]]], fields: dict) -> Any:
    if rows is None:
        return cls(**fields)
    args = {}
    for fname, desc, is_array in rows:
        if fname in fields:
            value = _coerce(fname, desc, fields[fname]) if is_array else fields[fname]
        else:
            value = _default_for(desc)
        args[fname] = _ros_value(desc, value)
    return cls(**args)


def select_backend(name: str) -> None:
    """
    Switch the message classes to `name` ('ros': rosidl, 'rosbags': typestore) for the process.

    Every later lookup (msg_class, make, the builders, msgs.Path and the other class names)
    follows; messages built before keep their classes. Refused (ValueError) for 'ros' without
    rclpy, and for a backend other than the one HILBERT_COVERAGE_MSGS forces.
    """
    global BACKEND
    if name not in BACKENDS:
        raise ValueError(f'backend: expected one of {", ".join(BACKENDS)}, got {name!r}')
    if FORCED_BACKEND is not None and name != FORCED_BACKEND:
        raise ValueError(f'backend {name!r}: {BACKEND_VARIABLE}={FORCED_BACKEND} forces the '
                         f'{FORCED_BACKEND!r} message classes in this process; unset it to '
                         f'use {name!r}')
    if name == BACKEND:
        return
    if name == 'ros' and not rclpy_available():
        raise ValueError(f"backend 'ros': {_NO_RCLPY}")
    BACKEND = name
    _class_cache.clear()
    _layout_cache.clear()
    _ODOMETRY_LAYOUTS.clear()
    _C.__dict__.clear()


class _Classes:
    """The message classes the typed builders construct directly (every field passed)."""

    def __getattr__(self, name: str) -> type:
        cls = msg_class(_BUILDER_TYPES[name])
        setattr(self, name, cls)
        return cls


_BUILDER_TYPES = {
    'Time': 'builtin_interfaces/msg/Time', 'Duration': 'builtin_interfaces/msg/Duration',
    'Header': 'std_msgs/msg/Header', 'Point': 'geometry_msgs/msg/Point',
    'Quaternion': 'geometry_msgs/msg/Quaternion', 'Pose': 'geometry_msgs/msg/Pose',
    'PoseStamped': 'geometry_msgs/msg/PoseStamped', 'Vector3': 'geometry_msgs/msg/Vector3',
    'Twist': 'geometry_msgs/msg/Twist', 'Transform': 'geometry_msgs/msg/Transform',
    'PoseWithCovariance': 'geometry_msgs/msg/PoseWithCovariance',
    'TwistWithCovariance': 'geometry_msgs/msg/TwistWithCovariance',
    'Path': 'nav_msgs/msg/Path', 'Odometry': 'nav_msgs/msg/Odometry',
    'MultiDOFJointTrajectoryPoint': 'trajectory_msgs/msg/MultiDOFJointTrajectoryPoint',
    'MultiDOFJointTrajectory': 'trajectory_msgs/msg/MultiDOFJointTrajectory',
}
_C = _Classes()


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


def thetas_from_path(msg: Any) -> np.ndarray:
    """Return the yaw (rad) of every pose of a nav_msgs/Path."""
    return np.array([quaternion_to_yaw(p.pose.orientation) for p in msg.poses], dtype=np.float64)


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
    p = msg.pose.pose.position
    t = msg.twist.twist
    x, y = float(p.x), float(p.y)
    vx, vy, omega = float(t.linear.x), float(t.linear.y), float(t.angular.z)
    _finite('odometry', x, y, vx, vy, omega)
    theta = quaternion_to_yaw(msg.pose.pose.orientation)
    return Odom2D(x, y, theta, vx, vy, omega, time_to_ns(msg.header.stamp))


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


class _CdrWriter:
    """Little-endian CDR (as rosbag2 stores it) for the large, frequent messages of the graph."""

    __slots__ = ('buf',)

    def __init__(self) -> None:
        self.buf = bytearray(b'\x00\x01\x00\x00')  # encapsulation: CDR, little endian

    def align(self, size: int) -> None:
        pad = -(len(self.buf) - 4) % size
        if pad:
            self.buf += bytes(pad)

    def u32(self, value: int) -> None:
        self.align(4)
        self.buf += _U32.pack(value)

    def time(self, stamp: Any) -> None:
        self.align(4)
        self.buf += _TIME.pack(stamp.sec, stamp.nanosec)

    def string(self, text: str) -> None:
        data = text.encode()
        self.u32(len(data) + 1)
        self.buf += data + b'\x00'

    def float64s(self, *values: float) -> None:
        self.align(8)
        self.buf += struct.pack(f'<{len(values)}d', *values)

    def pose(self, pose: Any) -> None:
        p, q = pose.position, pose.orientation
        self.float64s(p.x, p.y, p.z, q.x, q.y, q.z, q.w)


_U32 = struct.Struct('<I')
_TIME = struct.Struct('<iI')
# A trajectory point with one transform, one velocity and no acceleration, starting at an
# offset = 4 (mod 8): every point after the first starts there, so they share one layout.
_TRAJECTORY_POINT = np.dtype({
    'names': ['transforms', 'transform', 'velocities', 'velocity', 'accelerations', 'sec',
              'nanosec'],
    'formats': ['<u4', ('<f8', 7), '<u4', ('<f8', 6), '<u4', '<i4', '<u4'],
    'offsets': [0, 4, 60, 68, 116, 120, 124], 'itemsize': 128})


def _cdr_header(out: _CdrWriter, hdr: Any) -> None:
    out.time(hdr.stamp)
    out.string(hdr.frame_id)


def _odometry_layout(frame_id: str, child_frame_id: str) -> tuple:
    """Return (Struct of header and frames, frame bytes, child bytes), cached per frame pair."""
    key = (frame_id, child_frame_id)
    layout = _ODOMETRY_LAYOUTS.get(key)
    if layout is None:
        frame, child = frame_id.encode() + b'\x00', child_frame_id.encode() + b'\x00'
        pad_child = -(12 + len(frame)) % 4
        pad_pose = -(12 + len(frame) + pad_child + 4 + len(child)) % 8
        layout = (struct.Struct(f'<iII{len(frame)}s{pad_child}xI{len(child)}s{pad_pose}x7d'),
                  frame, child)
        _ODOMETRY_LAYOUTS[key] = layout
    return layout


_ODOMETRY_LAYOUTS: dict = {}
_TWIST = struct.Struct('<6d')


def _cdr_odometry(msg: Any) -> Optional[bytes]:
    pose_cov, twist_cov = msg.pose.covariance, msg.twist.covariance
    if not (isinstance(pose_cov, np.ndarray) and isinstance(twist_cov, np.ndarray)
            and pose_cov.shape == (36,) and twist_cov.shape == (36,)):
        return None
    head, frame, child = _odometry_layout(msg.header.frame_id, msg.child_frame_id)
    stamp, p, q = msg.header.stamp, msg.pose.pose.position, msg.pose.pose.orientation
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    # The pose starts 8-aligned and every field after it is a float64: no more padding.
    return b''.join((
        b'\x00\x01\x00\x00',
        head.pack(stamp.sec, stamp.nanosec, len(frame), frame, len(child), child,
                  p.x, p.y, p.z, q.x, q.y, q.z, q.w),
        pose_cov.astype('<f8', copy=False).tobytes(),
        _TWIST.pack(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z),
        twist_cov.astype('<f8', copy=False).tobytes()))


def _cdr_path(msg: Any) -> Optional[bytearray]:
    out = _CdrWriter()
    _cdr_header(out, msg.header)
    poses = msg.poses
    out.u32(len(poses))
    if not poses:
        return out.buf
    _cdr_header(out, poses[0].header)
    out.pose(poses[0].pose)
    rest = poses[1:]
    frames = {p.header.frame_id for p in rest}
    if len(frames) > 1:
        return None
    if rest:
        # Every pose after the first starts at offset 0 (mod 8) with the same frame string.
        frame = frames.pop().encode() + b'\x00'
        at = 12 + len(frame)
        at += -at % 8
        dtype = np.dtype({'names': ['sec', 'nanosec', 'length', 'frame', 'pose'],
                          'formats': ['<i4', '<u4', '<u4', f'S{len(frame)}', ('<f8', 7)],
                          'offsets': [0, 4, 8, 12, at], 'itemsize': at + 56})
        rows = [(p.header.stamp.sec, p.header.stamp.nanosec, p.pose.position.x,
                 p.pose.position.y, p.pose.position.z, p.pose.orientation.x,
                 p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w)
                for p in rest]
        table = np.zeros(len(rest), dtype=dtype)
        values = np.array(rows, dtype=np.float64)
        table['sec'] = values[:, 0]
        table['nanosec'] = values[:, 1]
        table['length'] = len(frame)
        table['frame'] = frame
        table['pose'] = values[:, 2:]
        out.buf += table.tobytes()
    return out.buf


def _cdr_multi_dof(msg: Any) -> Optional[bytearray]:
    out = _CdrWriter()
    _cdr_header(out, msg.header)
    out.u32(len(msg.joint_names))
    for name in msg.joint_names:
        out.string(name)
    points = msg.points
    out.u32(len(points))
    rows = [(len(p.transforms), len(p.velocities), len(p.accelerations)) for p in points]
    if any(row != (1, 1, 0) for row in rows):
        return None
    first = 0
    if points and (len(out.buf) - 4) % 8 == 0:
        point = points[0]
        out.u32(1)
        tr = point.transforms[0]
        out.float64s(tr.translation.x, tr.translation.y, tr.translation.z, tr.rotation.x,
                     tr.rotation.y, tr.rotation.z, tr.rotation.w)
        out.u32(1)
        lin, ang = point.velocities[0].linear, point.velocities[0].angular
        out.float64s(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
        out.u32(0)
        out.time(point.time_from_start)
        first = 1
    rest = points[first:]
    if rest:
        values = np.array(
            [(t.translation.x, t.translation.y, t.translation.z, t.rotation.x, t.rotation.y,
              t.rotation.z, t.rotation.w, v.linear.x, v.linear.y, v.linear.z, v.angular.x,
              v.angular.y, v.angular.z, d.sec, d.nanosec)
             for t, v, d in ((p.transforms[0], p.velocities[0], p.time_from_start)
                             for p in rest)], dtype=np.float64)
        table = np.zeros(len(rest), dtype=_TRAJECTORY_POINT)
        table['transforms'] = 1
        table['velocities'] = 1
        table['transform'] = values[:, 0:7]
        table['velocity'] = values[:, 7:13]
        table['sec'] = values[:, 13]
        table['nanosec'] = values[:, 14]
        out.buf += table.tobytes()
    return out.buf


_FAST_CDR = {'nav_msgs/msg/Odometry': _cdr_odometry, 'nav_msgs/msg/Path': _cdr_path,
             'trajectory_msgs/msg/MultiDOFJointTrajectory': _cdr_multi_dof}


def serialize_cdr(msg: Any) -> bytes:
    """Serialize a message of either backend to CDR bytes, as rosbag2 stores it."""
    if not isinstance(getattr(type(msg), '__msgtype__', None), str):
        # A rosidl message: rclpy serializes it (the fast encoder reads typestore messages).
        from hilbert_coverage_ros.runtime import ros
        return ros.serialize_message(msg)
    name = type_name(msg)
    fast = _FAST_CDR.get(name) if sys.byteorder == 'little' else None
    data = fast(msg) if fast is not None else None
    if data is not None:
        return bytes(data)
    return bytes(TYPESTORE.serialize_cdr(msg, name))


def deserialize_cdr(data: bytes, name: str) -> Any:
    """Deserialize CDR bytes of type `name` into a typestore message (as bag readers see it)."""
    return TYPESTORE.deserialize_cdr(data, name)


# The classes of the graph, for create_publisher / create_subscription: msgs.Path and the others
# are looked up on each access (PEP 562), so they follow select_backend.
GRAPH_CLASSES = {
    'Time': 'builtin_interfaces/msg/Time',
    'Header': 'std_msgs/msg/Header',
    'PoseStamped': 'geometry_msgs/msg/PoseStamped',
    'Path': 'nav_msgs/msg/Path',
    'Odometry': 'nav_msgs/msg/Odometry',
    'OccupancyGrid': 'nav_msgs/msg/OccupancyGrid',
    'MultiDOFJointTrajectory': 'trajectory_msgs/msg/MultiDOFJointTrajectory',
    'DiagnosticArray': 'diagnostic_msgs/msg/DiagnosticArray',
}


def __getattr__(name: str) -> type:
    """Return the current backend's class for a name of GRAPH_CLASSES (msgs.Path, ...)."""
    graph_type = GRAPH_CLASSES.get(name)
    if graph_type is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return msg_class(graph_type)


def __dir__() -> list:
    """List the module's names, the lazily resolved graph classes included."""
    return sorted(set(globals()) | set(GRAPH_CLASSES))
