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


"""Decoding of the CDR fields the analysis reads: odometry positions, stamps, plans and maps."""

from collections.abc import Iterator
import math
import struct

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.coverage_tracking import OBSTACLE
import numpy as np
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores

ODOMETRY = 'nav_msgs/msg/Odometry'
PATH = 'nav_msgs/msg/Path'
OCCUPANCY_GRID = 'nav_msgs/msg/OccupancyGrid'
MAX_COORDINATE_M = 1.0e7  # a decoded position farther out than this is corrupt data
MAX_STAMP_NS = 2**63 - 1  # times are int64 ns; a ROS time is never negative

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_U32 = {True: struct.Struct('<I').unpack_from, False: struct.Struct('>I').unpack_from}
_XY = {True: struct.Struct('<2d').unpack_from, False: struct.Struct('>2d').unpack_from}


def _odometry_layout(raw: bytes) -> tuple:
    """Return (little_endian, offset of child_frame_id's length, offset of the position)."""
    if len(raw) < 4 or raw[0] != 0 or raw[1] > 1:
        raise ValueError(f'odometry: not a CDR message (encapsulation {bytes(raw[:2])!r})')
    little = raw[1] == 1
    u32 = _U32[little]
    try:
        child_at = (16 + u32(raw, 12)[0] + 3) & ~3  # 4 encaps. + 8 stamp + 4 length + frame_id
        end = child_at + 4 + u32(raw, child_at)[0]
    except struct.error as err:
        raise ValueError(f'odometry: truncated message ({len(raw)} bytes): {err}') from None
    position_at = ((end + 3) & ~7) + 4  # align 8 in the payload, which starts at byte 4
    if position_at + 16 > len(raw):
        raise ValueError(f'odometry: truncated message ({len(raw)} bytes)')
    return little, child_at, position_at


_STAMP = {True: struct.Struct('<iI').unpack_from, False: struct.Struct('>iI').unpack_from}


def header_stamp_ns(raw: bytes, default: int) -> int:
    """
    Return the header stamp (ns) of a CDR message that starts with a std_msgs/Header.

    `default` (the receive time) stands for the stamp of bytes that are not CDR. Raises
    ValueError for a stamp outside 0..MAX_STAMP_NS (corrupt data, like a huge receive time).
    """
    if len(raw) < 12 or raw[0] != 0 or raw[1] > 1:
        stamp = default
    else:
        sec, nanosec = _STAMP[raw[1] == 1](raw, 4)
        stamp = sec * 1_000_000_000 + nanosec
    if not 0 <= stamp <= MAX_STAMP_NS:
        raise ValueError(f'stamp: {stamp} ns is outside 0..{MAX_STAMP_NS}')
    return stamp


def odometry_xy(raw: bytes) -> tuple:
    """
    Decode pose.pose.position (x, y) of a CDR-serialised nav_msgs/Odometry without a typestore.

    Layout after the 4-byte encapsulation header: header.stamp (8 bytes), header.frame_id and
    child_frame_id (uint32 length incl. NUL, then the bytes; 4-aligned), then the pose's float64s
    aligned to 8 relative to the end of the encapsulation header. Raises ValueError on bad data.
    """
    little, _, position_at = _odometry_layout(raw)
    x, y = _XY[little](raw, position_at)
    if not (abs(x) <= MAX_COORDINATE_M and abs(y) <= MAX_COORDINATE_M):  # also catches NaN
        raise ValueError(f'odometry: implausible position ({x}, {y})')
    return x, y


def odometry_xy_batch(raws: list) -> tuple:
    """
    Decode the positions of many CDR nav_msgs/Odometry messages: ((K, 2) points, (N,) kept mask).

    Messages of one topic normally share their length and frame ids, hence one byte layout: those
    are read in one numpy pass at the first message's offsets (after checking, per message, the
    bytes that fix the layout); the others go through ``odometry_xy``. Messages that do not
    decode, or decode to an implausible position, are dropped (False in the mask).
    """
    xy = np.full((len(raws), 2), np.nan)
    others: Iterator[int] = iter(range(len(raws)))
    if raws and len(set(map(len, raws))) == 1:
        try:
            little, child_at, position_at = _odometry_layout(raws[0])
        except ValueError:
            position_at = 0
        if position_at:
            rows = np.frombuffer(b''.join(raws), np.uint8).reshape(len(raws), -1)
            layout = np.r_[0:4, 12:16, child_at:child_at + 4]
            same = (rows[:, layout] == rows[0, layout]).all(axis=1)
            dtype = np.dtype('<f8' if little else '>f8')
            values = rows[:, position_at:position_at + 16].copy().view(dtype)
            xy[same] = values[same]
            others = iter(np.flatnonzero(~same).tolist())
    for i in others:
        try:
            xy[i] = odometry_xy(raws[i])
        except ValueError:
            continue
    kept = (np.abs(xy) <= MAX_COORDINATE_M).all(axis=1)
    return xy[kept], kept


def _deserialize(raw: bytes, msgtype: str):
    """Deserialise CDR bytes with the typestore; raise ValueError for damaged bytes."""
    try:
        return _TYPESTORE.deserialize_cdr(raw, msgtype)
    except (SerdeError, struct.error, UnicodeDecodeError, IndexError, KeyError) as err:
        raise ValueError(f'{msgtype}: undecodable message: {err}') from None


def path_points(raw: bytes) -> np.ndarray:
    """Positions (M, 2) of the poses of a CDR-serialised nav_msgs/Path (ValueError if bad)."""
    msg = _deserialize(raw, PATH)
    points = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses], np.float64)
    points = points.reshape(-1, 2)
    if not (np.abs(points) <= MAX_COORDINATE_M).all():
        raise ValueError('waypoints: implausible waypoint position')
    return points


def free_mask_from_occupancy(data: np.ndarray, width: int, height: int) -> np.ndarray:
    """
    Boolean free mask [row, col] of an OccupancyGrid's data, row 0 at the map origin.

    A cell is free unless it is an obstacle (100) or unknown (-1): the coverage monitor's
    unvisited (0) and visited (50) cells are free, and so are a map_server map's 0..99 costs.
    """
    data = np.asarray(data).astype(np.int16)
    if data.size != width * height:
        raise ValueError(f'map: data has {data.size} cells, width*height is {width * height}')
    return ((data >= 0) & (data < OBSTACLE)).reshape(height, width)


def map_from_occupancy(raw: bytes) -> grid.GridMap:
    """
    Grid geometry and free cells of a CDR nav_msgs/OccupancyGrid (ValueError if bad).

    An OccupancyGrid holds no borders, so a wall that parts two free cells of a coarsened map
    (`GridMap.open_east` / `open_north`) is not in it: every border between free cells is open.
    """
    msg = _deserialize(raw, OCCUPANCY_GRID)
    info = msg.info
    if not 0.0 < info.resolution < math.inf:
        raise ValueError(f'map: resolution must be positive, got {info.resolution}')
    if not abs(info.origin.orientation.z) <= 1e-9:
        raise ValueError(f'map: origin must not be rotated, got {info.origin.orientation}')
    if not (abs(info.origin.position.x) <= MAX_COORDINATE_M
            and abs(info.origin.position.y) <= MAX_COORDINATE_M):
        raise ValueError(f'map: implausible origin {info.origin.position}')
    free = free_mask_from_occupancy(msg.data, int(info.width), int(info.height))
    return grid.GridMap(free_mask=free, reward_mask=np.zeros_like(free),
                        resolution=float(info.resolution),
                        origin=(float(info.origin.position.x), float(info.origin.position.y)))
