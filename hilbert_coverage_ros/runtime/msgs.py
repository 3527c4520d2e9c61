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
Message classes of the graph: the backend that provides them, lookup by type name and `make`.

Two backends, same fields and same values: the `rosbags` typestore classes for ROS 2 Jazzy (the
default: the embedded runtime runs faster on them, BENCHMARKS.md) and the rosidl classes ('ros'),
which rclpy needs; runtime.ros selects those with `select_backend('ros')`. HILBERT_COVERAGE_MSGS
(`ros` or `rosbags`) forces one for the whole process. Nodes never see the difference: they take
classes from here (msgs.Path) and convert with runtime.conversions.
"""

import array
import importlib
import importlib.util
import os
from typing import Any, Optional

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

# Message types in the graph (docs/design.md, "The graph"); the bag recorder accepts any type.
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

    Every later lookup (msg_class, make, runtime.conversions' builders, msgs.Path and the other
    class names) follows; messages built before keep their classes. Refused (ValueError) for
    'ros' without rclpy, and for a backend other than the one HILBERT_COVERAGE_MSGS forces.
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
    classes.__dict__.clear()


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
# The graph's classes and their parts, which runtime.conversions builds directly (every field
# passed, which is faster than make).
CLASS_NAMES = {
    **GRAPH_CLASSES,
    'Duration': 'builtin_interfaces/msg/Duration', 'Point': 'geometry_msgs/msg/Point',
    'Quaternion': 'geometry_msgs/msg/Quaternion', 'Pose': 'geometry_msgs/msg/Pose',
    'Vector3': 'geometry_msgs/msg/Vector3', 'Twist': 'geometry_msgs/msg/Twist',
    'Transform': 'geometry_msgs/msg/Transform',
    'PoseWithCovariance': 'geometry_msgs/msg/PoseWithCovariance',
    'TwistWithCovariance': 'geometry_msgs/msg/TwistWithCovariance',
    'MultiDOFJointTrajectoryPoint': 'trajectory_msgs/msg/MultiDOFJointTrajectoryPoint',
}


class _Classes:
    """The current backend's classes of CLASS_NAMES as attributes, cached until select_backend."""

    def __getattr__(self, name: str) -> type:
        if name not in CLASS_NAMES:
            raise AttributeError(f'no message class {name!r} (known: {sorted(CLASS_NAMES)})')
        cls = msg_class(CLASS_NAMES[name])
        setattr(self, name, cls)
        return cls


# classes.Pose and the others: what the hot builders read, one attribute lookup each.
classes = _Classes()


def __getattr__(name: str) -> type:
    """Return the current backend's class for a name of GRAPH_CLASSES (msgs.Path, ...)."""
    if name not in GRAPH_CLASSES:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return getattr(classes, name)


def __dir__() -> list:
    """List the module's names, the lazily resolved graph classes included."""
    return sorted(set(globals()) | set(GRAPH_CLASSES))
