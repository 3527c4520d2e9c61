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
CDR bytes of messages, as rosbag2 stores them, for the embedded runtime's bag recorder.

Typestore messages of the three large, frequent types (Odometry, Path, MultiDOFJointTrajectory)
go through a hand-written encoder, about 3x faster than rosbags' serializer (bench/cdr.py) and
byte for byte the same; every other type, and any message the encoder declines, through
`TYPESTORE.serialize_cdr`; rosidl messages through rclpy.
"""

import struct
import sys
from typing import Any, Optional

from hilbert_coverage_ros.runtime.msgs import type_name, TYPESTORE
import numpy as np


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
