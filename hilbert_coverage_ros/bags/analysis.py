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
Rosbag replay of a coverage run: path fidelity, coverage time, redundancy and plots.

Reads any rosbag2 bag (MCAP or sqlite3) through ``rosbags`` in one streaming pass over the needed
topics in receive-time order, holding only per-robot accumulators, so memory does not grow with
the bag. Robots are the namespaces with an ``odom`` topic. Definitions (DESIGN.md):

- plan in force: the latest ``waypoints`` of the robot received (bag timestamp) before a sample;
  samples before the first plan are skipped and counted (``samples_without_plan``);
- lateral deviation of a sample: distance from its position to the closest point of the plan's
  polyline (segments between consecutive waypoints; a one-waypoint plan is that point). Odometry
  positions are read in the plan's frame (``odom`` coincides with ``map`` in the simulation);
- visit: an entry into a free cell of the map (``/coverage/map`` in the bag or ``--map``), the
  start cell counting once; coverage time runs from a robot's (the swarm's) first odometry sample
  to its last first entry of a cell. A sample's time is its header stamp (when it was measured,
  as the coverage monitor counts it; on the embedded runtime it equals the bag's receive time,
  over DDS receive times lag it); messages are taken in receive order.
"""

import argparse
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
import json
import math
from pathlib import Path
import re
import struct
import sys
from typing import Optional

from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.coverage_tracking import OBSTACLE
import numpy as np
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.typesys import get_typestore, Stores

ODOMETRY = 'nav_msgs/msg/Odometry'
PATH = 'nav_msgs/msg/Path'
OCCUPANCY_GRID = 'nav_msgs/msg/OccupancyGrid'
MAP_TOPIC = '/coverage/map'
# Robot topics, relative to the robot's namespace, and the one type each must have.
ROBOT_TOPICS = {'odom': ODOMETRY, 'ground_truth': ODOMETRY, 'waypoints': PATH}
MAX_COORDINATE_M = 1.0e7  # a decoded position farther out than this is corrupt data

FLUSH_SAMPLES = 4096  # samples buffered per track before the vectorised update
DISTANCE_BLOCK = 1 << 18  # samples x segments evaluated at once (bounds the scratch memory)
TRACE_POINTS = 20000  # most executed positions kept per robot for plots
TRACE_PLANS = 256  # most plans kept per robot for plots

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_MCAP_MAGIC = b'\x89MCAP0\r\n'
MAX_CUT_BYTES = 1 << 26  # most bytes read of a record cut by the end of a damaged MCAP file


class BagError(ValueError):
    """A bag that cannot be analysed: unreadable, wrong topics or unknown message types."""


# --- geometry ----------------------------------------------------------------------------------

def distance_to_polyline(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """
    Lateral distance (m) of each point (N, 2) to the polyline through vertices (M, 2).

    The polyline is the chain of segments between consecutive vertices; the lateral distance of a
    point is its Euclidean distance to the closest point on any segment (a perpendicular foot, or a
    segment end). A single vertex is a degenerate polyline: the distance to that point.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    if len(vertices) == 0:
        raise ValueError('vertices: a plan needs at least one waypoint, got 0')
    starts = vertices[:-1] if len(vertices) > 1 else vertices
    spans = np.diff(vertices, axis=0) if len(vertices) > 1 else np.zeros((1, 2))
    span_sq = np.einsum('ij,ij->i', spans, spans)
    inv_sq = np.divide(1.0, span_sq, out=np.zeros_like(span_sq), where=span_sq > 0.0)
    out = np.empty(len(points))
    block = max(1, DISTANCE_BLOCK // len(starts))
    for lo in range(0, len(points), block):
        rel = points[lo:lo + block, None, :] - starts[None, :, :]  # (K, S, 2)
        along = np.clip(np.einsum('ksj,sj->ks', rel, spans) * inv_sq, 0.0, 1.0)
        off = rel - along[:, :, None] * spans[None, :, :]
        out[lo:lo + block] = np.sqrt(np.einsum('ksj,ksj->ks', off, off).min(axis=1))
    return out


# --- message decoding --------------------------------------------------------------------------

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
    """Return the header stamp (ns) of a CDR message that starts with a std_msgs/Header."""
    if len(raw) < 12 or raw[0] != 0 or raw[1] > 1:
        return default
    sec, nanosec = _STAMP[raw[1] == 1](raw, 4)
    return sec * 1_000_000_000 + nanosec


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


def path_points(raw: bytes) -> np.ndarray:
    """Positions (M, 2) of the poses of a CDR-serialised nav_msgs/Path."""
    msg = _TYPESTORE.deserialize_cdr(raw, PATH)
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
    """Grid geometry and free cells of a CDR-serialised nav_msgs/OccupancyGrid."""
    msg = _TYPESTORE.deserialize_cdr(raw, OCCUPANCY_GRID)
    info = msg.info
    if not info.resolution > 0.0:
        raise ValueError(f'map: resolution must be positive, got {info.resolution}')
    if abs(info.origin.orientation.z) > 1e-9:
        raise ValueError(f'map: origin must not be rotated, got {info.origin.orientation}')
    free = free_mask_from_occupancy(msg.data, int(info.width), int(info.height))
    return grid.GridMap(free_mask=free, reward_mask=np.zeros_like(free),
                        resolution=float(info.resolution),
                        origin=(float(info.origin.position.x), float(info.origin.position.y)))


# --- reading bags ------------------------------------------------------------------------------

@dataclass
class BagStream:
    """Messages of one bag in receive-time order, with what went wrong while reading them."""

    path: Path
    problems: list = field(default_factory=list)  # one line per damage seen; non-empty = partial

    def messages(self, wanted: Callable[[str, str], bool]) -> Iterator[tuple]:
        """
        Yield (topic, msgtype, timestamp_ns, raw) of the topics ``wanted(topic, type)`` keeps.

        A bag that rosbags cannot open is salvaged file by file where possible (an MCAP without
        summary or footer is scanned record by record); read errors after the first message end
        the stream and are recorded in ``problems`` instead of raising.
        """
        try:
            yield from _read_with_rosbags(self.path, wanted, self.problems)
        except _Unopenable as err:
            files = self._storage_files()
            if not files:
                raise BagError(f'cannot read bag {self.path}: {err}') from None
            self.problems.append(f'bag damaged ({err}); salvaged what could be read')
            for path in files:
                if path.suffix == '.mcap':
                    yield from _salvage_mcap(path, wanted, self.problems)
                elif path != self.path:
                    try:
                        yield from _read_with_rosbags(path, wanted, self.problems)
                    except _Unopenable as file_err:
                        self.problems.append(f'{path.name}: {file_err}')

    def _storage_files(self) -> list:
        if self.path.is_dir():
            return sorted(self.path.glob('*.mcap')) + sorted(self.path.glob('*.db3'))
        return [self.path] if self.path.suffix in ('.mcap', '.db3') else []


class _Unopenable(Exception):
    """rosbags could not open the bag or storage file (the message says why)."""


def _read_with_rosbags(path: Path, wanted, problems: list) -> Iterator[tuple]:
    try:
        reader = Reader(path)
        reader.open()
    except (ReaderError, OSError, ValueError, KeyError, struct.error) as err:
        raise _Unopenable(_one_line(err)) from None
    try:
        conns = [c for c in reader.connections if wanted(c.topic, c.msgtype)]
        if conns:
            for conn, stamp, raw in reader.messages(conns):
                yield conn.topic, conn.msgtype, stamp, raw
    except BagError:
        raise
    except (ReaderError, OSError, ValueError, KeyError, IndexError, struct.error) as err:
        problems.append(f'read stopped: {_one_line(err)}')
    except Exception as err:  # noqa: BLE001 the sqlite driver's own errors (apsw or sqlite3)
        problems.append(f'read stopped: {type(err).__name__}: {_one_line(err)}')
    finally:
        reader.close()


def _one_line(err: BaseException) -> str:
    return ' '.join(str(err).split()) or type(err).__name__


def _zstd_decompress(data: bytes) -> bytes:
    try:
        from compression import zstd  # Python >= 3.14
    except ImportError:
        try:
            from backports import zstd
        except ImportError:
            import zstandard
            return zstandard.ZstdDecompressor().decompressobj().decompress(data)
    return zstd.decompress(data)


def _lz4_decompress(data: bytes) -> bytes:
    from lz4.frame import decompress
    return decompress(data)


_DECOMPRESS = {'': bytes, 'zstd': _zstd_decompress, 'lz4': _lz4_decompress}


class _CutRecord(ValueError):
    """An MCAP record runs past the end of the data; ``body`` holds the bytes that are there."""

    def __init__(self, message: str, opcode: int, body) -> None:
        super().__init__(message)
        self.opcode = opcode
        self.body = body


def _mcap_records(buf, start: int, end: int) -> Iterator[tuple]:
    """Yield (opcode, body) of the MCAP records in buf[start:end]; _CutRecord at a cut."""
    pos = start
    while pos < end:
        if pos + 9 > end:
            raise _CutRecord(f'record header cut at byte {pos}', -1, buf[0:0])
        size = int.from_bytes(buf[pos + 1:pos + 9], 'little')
        if pos + 9 + size > end:
            raise _CutRecord(f'record of {size} bytes cut at byte {pos}', buf[pos],
                             buf[pos + 9:end])
        yield buf[pos], buf[pos + 9:pos + 9 + size]
        pos += 9 + size


def _file_records(stream, size: int) -> Iterator[tuple]:
    """Yield (opcode, body) of the MCAP records read from a file; _CutRecord at a cut."""
    while stream.tell() < size:
        pos = stream.tell()
        head = stream.read(9)
        if len(head) < 9:
            raise _CutRecord(f'record header cut at byte {pos}', -1, memoryview(b''))
        length = int.from_bytes(head[1:], 'little')
        # A cut record is read only up to the end of the file (and at most MAX_CUT_BYTES).
        body = stream.read(min(length, size - pos - 9, MAX_CUT_BYTES))
        if len(body) < length:
            raise _CutRecord(f'record of {length} bytes cut at byte {pos}', head[0],
                             memoryview(body))
        yield head[0], memoryview(body)


def _mcap_string(body, pos: int) -> tuple:
    size = int.from_bytes(body[pos:pos + 4], 'little')
    if pos + 4 + size > len(body):
        raise ValueError(f'string of {size} bytes cut at byte {pos}')
    return bytes(body[pos + 4:pos + 4 + size]).decode(), pos + 4 + size


def _salvage_mcap(path: Path, wanted, problems: list) -> Iterator[tuple]:
    """
    Scan an MCAP file record by record (no summary or footer needed) until it ends or breaks.

    rosbag2 writes chunks in time order; inside a chunk messages are ordered by receive time. An
    uncompressed chunk cut by the end of the file still gives the messages before the cut. Only
    one record is held in memory at a time.
    """
    schemas: dict = {}
    channels: dict = {}  # id -> (topic, msgtype), only the channels `wanted` keeps

    def chunk_messages(body, complete: bool) -> list:
        compression, pos = _mcap_string(body, 28)
        size = int.from_bytes(body[pos:pos + 8], 'little')
        if complete:
            inner = memoryview(_DECOMPRESS[compression](bytes(body[pos + 8:pos + 8 + size])))
        elif compression == '':
            inner = body[pos + 8:pos + 8 + size]
        else:
            return []
        found: list = []
        try:
            for message in body_messages(_mcap_records(inner, 0, len(inner))):
                found.append(message)
        except _CutRecord:
            if complete:
                raise
        return sorted(found, key=lambda m: m[2])

    def body_messages(records) -> Iterator[tuple]:
        for opcode, body in records:
            if opcode == 0x03:
                name, _ = _mcap_string(body, 2)
                schemas[int.from_bytes(body[:2], 'little')] = name
            elif opcode == 0x04:
                topic, _ = _mcap_string(body, 4)
                msgtype = schemas.get(int.from_bytes(body[2:4], 'little'), '')
                if wanted(topic, msgtype):
                    channels[int.from_bytes(body[:2], 'little')] = (topic, msgtype)
            elif opcode == 0x05:
                channel = channels.get(int.from_bytes(body[:2], 'little'))
                if channel is not None and len(body) >= 22:
                    stamp = int.from_bytes(body[6:14], 'little')
                    yield channel[0], channel[1], stamp, bytes(body[22:])
            elif opcode == 0x06:
                yield from chunk_messages(body, complete=True)
            elif opcode in (0x02, 0x0F):  # footer, data end
                return

    with path.open('rb') as stream:
        if stream.read(8) != _MCAP_MAGIC:
            empty = path.stat().st_size == 0
            problems.append(f'{path.name}: ' + ('empty file' if empty else 'not an MCAP file'))
            return
        try:
            yield from body_messages(_file_records(stream, path.stat().st_size))
        except BagError:
            raise
        except _CutRecord as cut:
            if cut.opcode == 0x06:
                yield from chunk_messages(cut.body, complete=False)
            problems.append(f'{path.name}: file ends inside a record ({cut})')
        except (ValueError, KeyError, IndexError, ImportError, UnicodeDecodeError) as err:
            problems.append(f'{path.name}: stopped at damaged data: {_one_line(err)}')
        except Exception as err:  # noqa: BLE001 a decompressor's own error class
            problems.append(f'{path.name}: stopped at damaged chunk: {_one_line(err)}')


# --- accumulation ------------------------------------------------------------------------------

class _Trace:
    """A bounded, uniformly decimated copy of a stream of points (for plots)."""

    def __init__(self, cap: int = TRACE_POINTS) -> None:
        self.cap = cap
        self.stride = 1
        self.seen = 0
        self.parts: list = []
        self.size = 0

    def add(self, xy: np.ndarray) -> None:
        first = (-self.seen) % self.stride
        kept = xy[first::self.stride]
        self.seen += len(xy)
        self.parts.append(kept)
        self.size += len(kept)
        if self.size > self.cap:
            merged = np.concatenate(self.parts)[::2]
            self.parts, self.size, self.stride = [merged], len(merged), self.stride * 2

    def points(self) -> np.ndarray:
        return np.concatenate(self.parts) if self.parts else np.zeros((0, 2))


class _Track:
    """Path fidelity of one position source (odom or ground truth) against the plan in force."""

    def __init__(self) -> None:
        self.raws: list = []  # CDR odometry messages not decoded yet
        self.stamps: list = []
        self.undecodable = 0
        self.samples = 0
        self.without_plan = 0
        self.deviation_sum = 0.0
        self.deviation_max = 0.0
        self.scored = 0

    def take(self) -> tuple:
        """Decode the buffer into (points (N, 2), times (N,) ns) and empty it."""
        xy, kept = odometry_xy_batch(self.raws)
        stamps = np.array(self.stamps, np.int64)[kept]
        self.raws, self.stamps = [], []
        self.samples += len(stamps)
        self.undecodable += int(len(kept) - len(stamps))
        return xy, stamps

    def score(self, xy: np.ndarray, plan: Optional[np.ndarray]) -> None:
        if len(xy) == 0:
            return
        if plan is None or len(plan) == 0:
            self.without_plan += len(xy)
            return
        deviation = distance_to_polyline(xy, plan)
        self.deviation_sum += float(deviation.sum())
        self.deviation_max = max(self.deviation_max, float(deviation.max()))
        self.scored += len(xy)

    def summary(self, prefix: str) -> dict:
        scored = self.scored > 0
        return {
            f'{prefix}mean_lateral_deviation_m':
                self.deviation_sum / self.scored if scored else None,
            f'{prefix}max_lateral_deviation_m': self.deviation_max if scored else None,
            f'{prefix}samples': self.samples,
            f'{prefix}samples_without_plan': self.without_plan,
        }


class _Coverage:
    """Visits (entries into cells) over a grid, per robot and for the swarm."""

    def __init__(self, world: grid.GridMap) -> None:
        self.world = world
        self.free = world.free_mask.ravel()
        cells = self.free.size
        self.first_entry_ns = np.full(cells, np.iinfo(np.int64).max, np.int64)
        self.visits = np.zeros(cells, np.int64)

    def cell_keys(self, xy: np.ndarray) -> np.ndarray:
        """Flat [row, col] index of the free cell under each point, -1 outside or on obstacles."""
        cells = grid.point_to_cell(xy, self.world.resolution, self.world.origin)
        inside = ((cells[:, 0] >= 0) & (cells[:, 0] < self.world.width)
                  & (cells[:, 1] >= 0) & (cells[:, 1] < self.world.height))
        keys = np.where(inside, cells[:, 1] * self.world.width + cells[:, 0], -1)
        keys[inside] = np.where(self.free[keys[inside]], keys[inside], -1)
        return keys


class _Robot:
    """Everything accumulated for one robot namespace."""

    def __init__(self, name: str, coverage: Optional[_Coverage], keep_trace: bool) -> None:
        self.name = name
        self.coverage = coverage
        self.has_odom = False
        self.odom = _Track()
        self.truth: Optional[_Track] = None
        self.plan: Optional[np.ndarray] = None
        self.plans = 0
        self.first_ns: Optional[int] = None
        self.last_ns: Optional[int] = None
        self.last_xy: Optional[np.ndarray] = None
        self.path_length = 0.0
        self.previous_key = -2  # no sample yet (-1: outside the free cells)
        self.visits = 0
        self.visited = None if coverage is None else np.zeros(coverage.free.size, bool)
        self.last_first_entry_ns: Optional[int] = None
        self.odom_trace = _Trace() if keep_trace else None
        self.truth_trace = _Trace() if keep_trace else None
        self.plan_trace: Optional[list] = [] if keep_trace else None

    def add_plan(self, points: np.ndarray) -> None:
        self.flush()
        self.plan = points
        self.plans += 1
        if self.plan_trace is not None:
            self.plan_trace.append(points)
            if len(self.plan_trace) > TRACE_PLANS:
                self.plan_trace = self.plan_trace[::2]

    def flush(self) -> None:
        if self.odom.stamps:
            self._flush_odom()
        if self.truth is not None and self.truth.stamps:
            xy, _ = self.truth.take()
            self.truth.score(xy, self.plan)
            if self.truth_trace is not None:
                self.truth_trace.add(xy)

    def _flush_odom(self) -> None:
        xy, stamps = self.odom.take()
        if len(stamps) == 0:
            return
        self.odom.score(xy, self.plan)
        if self.first_ns is None:
            self.first_ns = int(stamps[0])
        self.last_ns = int(stamps[-1])
        path = xy if self.last_xy is None else np.vstack([self.last_xy, xy])
        self.path_length += float(np.hypot(*np.diff(path, axis=0).T).sum())
        self.last_xy = xy[-1:].copy()
        if self.odom_trace is not None:
            self.odom_trace.add(xy)
        if self.coverage is not None:
            self._count_visits(self.coverage.cell_keys(xy), stamps)

    def _count_visits(self, keys: np.ndarray, stamps: np.ndarray) -> None:
        previous = np.concatenate([[self.previous_key], keys[:-1]])
        entries = np.flatnonzero((keys != previous) & (keys >= 0))
        self.previous_key = int(keys[-1])
        coverage = self.coverage
        for i in entries:
            key, stamp = int(keys[i]), int(stamps[i])
            self.visits += 1
            coverage.visits[key] += 1
            if not self.visited[key]:
                self.visited[key] = True
                self.last_first_entry_ns = stamp
            if stamp < coverage.first_entry_ns[key]:
                coverage.first_entry_ns[key] = stamp

    def summary(self) -> dict:
        self.flush()
        out = self.odom.summary('')
        out['odom_samples'] = out.pop('samples')
        unique = int(self.visited.sum()) if self.visited is not None else 0
        free = int(self.coverage.free.sum()) if self.coverage is not None else 0
        covered = self.coverage is not None and self.first_ns is not None
        out.update({
            'coverage_time_s': _seconds(self.last_first_entry_ns, self.first_ns)
            if covered else None,
            'coverage_ratio': unique / free if covered and free else None,
            'redundancy': self.visits / unique if unique else None,
            'revisits_per_cell': (self.visits - unique) / unique if unique else None,
            'visits': self.visits,
            'unique_cells': unique,
            'path_length_m': self.path_length,
            'duration_s': _seconds(self.last_ns, self.first_ns),
            'plans': self.plans,
            'replans': max(0, self.plans - 1),
        })
        if self.truth is not None:
            out.update(self.truth.summary('ground_truth_'))
        return out


def _seconds(end_ns: Optional[int], start_ns: Optional[int]) -> Optional[float]:
    if end_ns is None or start_ns is None:
        return None
    return (end_ns - start_ns) * 1e-9


# --- analysis ----------------------------------------------------------------------------------

def _robot_topic(topic: str) -> Optional[tuple]:
    """(namespace, role) of a robot topic such as ``/robot_0/odom``; None for other topics."""
    namespace, _, role = topic.rpartition('/')
    if role in ROBOT_TOPICS and topic.startswith('/'):
        return namespace, role
    return None


def _check_type(topic: str, msgtype: str, expected: str) -> None:
    if msgtype != expected:
        raise BagError(f'topic {topic} has message type {msgtype!r}, expected {expected}')


def robot_positions(bag: str, role: str = 'ground_truth') -> dict:
    """
    Return each robot's positions in a bag, {namespace: (N, 2) metres in receive order}.

    ``role`` is 'ground_truth' (where the simulator put the robot) or 'odom'; undecodable
    messages are skipped. Raises BagError for an unreadable bag or a topic of another type.
    """
    if role not in ('odom', 'ground_truth'):
        raise ValueError(f"role must be 'odom' or 'ground_truth', got {role!r}")
    raws: dict = {}

    def wanted(topic: str, msgtype: str) -> bool:
        found = _robot_topic(topic)
        if found is None or found[1] != role:
            return False
        _check_type(topic, msgtype, ODOMETRY)
        return True

    for topic, _, _, raw in BagStream(Path(bag)).messages(wanted):
        raws.setdefault(_robot_topic(topic)[0], []).append(raw)
    return {namespace: odometry_xy_batch(batch)[0] for namespace, batch in raws.items()}


@dataclass
class Analysis:
    """The outcome of analysing one bag (``as_dict`` is the ``--json`` document)."""

    bag: str
    partial: bool
    problems: list
    robots: dict
    swarm: dict
    map_source: Optional[str]
    world: Optional[grid.GridMap] = None
    traces: dict = field(default_factory=dict)
    visit_counts: Optional[np.ndarray] = None

    def as_dict(self) -> dict:
        """Return the machine-readable result (the keys DESIGN.md fixes first)."""
        return _finite({'partial': self.partial, 'robots': self.robots, 'swarm': self.swarm,
                        'bag': self.bag, 'map_source': self.map_source,
                        'problems': self.problems})


def _finite(value):
    """Replace non-finite floats by None, recursively, so the JSON stays standard."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _bag_map(path: Path) -> Optional[grid.GridMap]:
    """Read ahead to the first /coverage/map of the bag and decode it."""
    stream = BagStream(path)
    try:
        for _, _, _, raw in stream.messages(lambda t, m: t == MAP_TOPIC and m == OCCUPANCY_GRID):
            try:
                return map_from_occupancy(raw)
            except (ValueError, KeyError, IndexError, struct.error):
                continue
    except BagError:  # unreadable: the main pass reports it
        return None
    return None


def analyse(bag: str, world: Optional[grid.GridMap] = None, keep_traces: bool = False,
            map_source: Optional[str] = None) -> Analysis:
    """
    Analyse a bag in one streaming pass; ``world`` overrides the bag's /coverage/map.

    Raises BagError when nothing can be analysed (unreadable bag, no robot odometry, a needed
    topic of an unexpected type); FileNotFoundError when the bag does not exist.
    """
    path = Path(bag)
    if not path.exists():
        raise FileNotFoundError(f'bag: no such file or directory: {bag}')
    if world is None:
        world = _bag_map(path)
        map_source = MAP_TOPIC if world is not None else None
    coverage = _Coverage(world) if world is not None else None
    robots: dict = {}
    corrupt: dict = {}
    stream = BagStream(path)

    def robot(namespace: str) -> _Robot:
        if namespace not in robots:
            robots[namespace] = _Robot(namespace.lstrip('/') or '/', coverage, keep_traces)
        return robots[namespace]

    def wanted(topic: str, msgtype: str) -> bool:
        if topic == MAP_TOPIC:
            _check_type(topic, msgtype, OCCUPANCY_GRID)
        found = _robot_topic(topic)
        if found is None:
            return False
        _check_type(topic, msgtype, ROBOT_TOPICS[found[1]])
        if found[1] == 'odom':
            robot(found[0]).has_odom = True
        return True

    flush_at = FLUSH_SAMPLES
    routes: dict = {}
    for topic, _, stamp, raw in stream.messages(wanted):
        route = routes.get(topic)
        if route is None:
            namespace, role = _robot_topic(topic)
            state = robot(namespace)
            if role == 'ground_truth' and state.truth is None:
                state.truth = _Track()
            route = routes[topic] = (state, role)
        state, role = route
        if role == 'waypoints':
            try:
                state.add_plan(path_points(raw))
            except (ValueError, KeyError, IndexError, struct.error, UnicodeDecodeError):
                corrupt[topic] = corrupt.get(topic, 0) + 1
            continue
        track = state.odom if role == 'odom' else state.truth
        track.raws.append(raw)
        track.stamps.append(header_stamp_ns(raw, stamp))
        if len(track.stamps) >= flush_at:
            state.flush()

    with_odom = {ns: r for ns, r in robots.items() if r.has_odom}
    summaries = {r.name: r.summary() for r in sorted(with_odom.values(), key=_natural_key)}
    for namespace, state in robots.items():  # summary() decoded every buffered sample
        for role, track in (('odom', state.odom), ('ground_truth', state.truth)):
            if track is not None and track.undecodable:
                corrupt[f'{namespace}/{role}'] = track.undecodable
    problems = list(stream.problems)
    problems += [f'{topic}: {n} undecodable message(s) skipped' for topic, n in corrupt.items()]
    if not any(r['odom_samples'] for r in summaries.values()):
        if problems:
            raise BagError(f'cannot analyse bag {bag}: {problems[-1]}')
        found = 'odom topics without messages' if with_odom else 'no <namespace>/odom topic'
        raise BagError(f'bag {bag} has no robot odometry ({found}; expected {ODOMETRY})')
    swarm = _swarm_summary(list(with_odom.values()), coverage)
    traces = {}
    if keep_traces:
        traces = {r.name: (r.odom_trace.points(),
                           r.truth_trace.points() if r.truth is not None else None,
                           r.plan_trace) for r in with_odom.values()}
    return Analysis(bag=str(bag), partial=bool(problems), problems=problems, robots=summaries,
                    swarm=swarm, map_source=map_source, world=world, traces=traces,
                    visit_counts=None if coverage is None else coverage.visits.copy())


def _natural_key(robot: '_Robot') -> list:
    """Sort robot_2 before robot_10."""
    return [int(part) if part.isdigit() else part for part in re.split(r'(\d+)', robot.name)]


def _swarm_summary(robots: list, coverage: Optional[_Coverage]) -> dict:
    scored = sum(r.odom.scored for r in robots)
    out = {
        'robots': len(robots),
        'mean_lateral_deviation_m':
            sum(r.odom.deviation_sum for r in robots) / scored if scored else None,
        'max_lateral_deviation_m': max(r.odom.deviation_max for r in robots) if scored else None,
        'coverage_ratio': None, 'redundancy': None, 'revisits_per_cell': None,
        'coverage_time_s': None, 'visits': 0, 'unique_cells': 0,
        'free_cells': None if coverage is None else int(coverage.free.sum()),
    }
    starts = [r.first_ns for r in robots if r.first_ns is not None]
    if coverage is None or not starts:
        return out
    entered = coverage.first_entry_ns[coverage.visits > 0]
    unique = int(len(entered))
    visits = int(coverage.visits.sum())
    out.update({
        'coverage_ratio': unique / out['free_cells'] if out['free_cells'] else None,
        'redundancy': visits / unique if unique else None,
        'revisits_per_cell': (visits - unique) / unique if unique else None,
        'coverage_time_s': _seconds(int(entered.max()), min(starts)) if unique else None,
        'visits': visits, 'unique_cells': unique,
    })
    return out


# --- output ------------------------------------------------------------------------------------

def format_table(result: Analysis) -> str:
    """Format a readable per-robot table with the swarm totals."""
    def num(value, spec: str) -> str:
        return 'n/a' if value is None else format(value, spec)

    head = (f'{"robot":<12} {"mean dev m":>10} {"max dev m":>10} {"cov time s":>10} '
            f'{"coverage":>8} {"redund.":>7} {"path m":>9} {"dur s":>8} {"replans":>7}')
    lines = [f'bag: {result.bag}' + ('  (PARTIAL)' if result.partial else ''),
             f'map: {result.map_source or "none (coverage not computed)"}', head,
             '-' * len(head)]
    for name, r in result.robots.items():
        lines.append(
            f'{name:<12} {num(r["mean_lateral_deviation_m"], ".4f"):>10} '
            f'{num(r["max_lateral_deviation_m"], ".4f"):>10} '
            f'{num(r["coverage_time_s"], ".2f"):>10} '
            f'{num(r["coverage_ratio"], ".3f"):>8} {num(r["redundancy"], ".3f"):>7} '
            f'{r["path_length_m"]:>9.2f} {num(r["duration_s"], ".2f"):>8} {r["replans"]:>7}')
        if 'ground_truth_mean_lateral_deviation_m' in r:
            lines.append(
                f'{"  truth":<12} {num(r["ground_truth_mean_lateral_deviation_m"], ".4f"):>10} '
                f'{num(r["ground_truth_max_lateral_deviation_m"], ".4f"):>10}')
    s = result.swarm
    lines += ['-' * len(head),
              f'{"swarm":<12} {num(s["mean_lateral_deviation_m"], ".4f"):>10} '
              f'{num(s["max_lateral_deviation_m"], ".4f"):>10} '
              f'{num(s["coverage_time_s"], ".2f"):>10} '
              f'{num(s["coverage_ratio"], ".3f"):>8} {num(s["redundancy"], ".3f"):>7}']
    lines += [f'note: {p}' for p in result.problems]
    return '\n'.join(lines)


def write_plots(result: Analysis, out_dir: str) -> list:
    """Write planned-vs-executed PNGs per robot and a coverage heat map; return their paths."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    world = result.world
    extent = None
    if world is not None:
        x0, y0 = world.origin
        side = world.resolution
        extent = (x0, x0 + world.width * side, y0, y0 + world.height * side)
    written = []
    for name, (odom, truth, plans) in result.traces.items():
        fig, ax = plt.subplots(figsize=(6, 6))
        if world is not None:
            ax.imshow(~world.free_mask, origin='lower', extent=extent, cmap='Greys', vmin=0,
                      vmax=1.5, alpha=0.6)
            ax.set_xticks(np.arange(extent[0], extent[1] + 1e-9, world.resolution), minor=True)
            ax.set_yticks(np.arange(extent[2], extent[3] + 1e-9, world.resolution), minor=True)
            ax.grid(which='minor', color='0.8', linewidth=0.5)
        for i, plan in enumerate(plans):
            ax.plot(plan[:, 0], plan[:, 1], 'o--', color='tab:orange', markersize=4,
                    linewidth=1, alpha=0.5, label='planned waypoints' if i == 0 else None)
        if truth is not None and len(truth):
            ax.plot(truth[:, 0], truth[:, 1], color='tab:green', linewidth=1, label='ground truth')
        if len(odom):
            ax.plot(odom[:, 0], odom[:, 1], color='tab:blue', linewidth=1.5, label='odometry')
            ax.plot(odom[0, 0], odom[0, 1], 'k^', markersize=8, label='start')
        r = result.robots[name]
        dev = r['mean_lateral_deviation_m']
        ax.set_title(f'{name}: planned vs executed'
                     + ('' if dev is None else f' (mean lateral dev. {dev:.3f} m)'))
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        ax.set_aspect('equal')
        ax.legend(loc='best', fontsize=8)
        target = out / f'{name.replace("/", "_")}_path.png'
        fig.savefig(target, dpi=120, bbox_inches='tight')
        plt.close(fig)
        written.append(str(target))
    if world is not None and result.visit_counts is not None:
        counts = result.visit_counts.reshape(world.height, world.width).astype(float)
        counts[~world.free_mask] = np.nan
        fig, ax = plt.subplots(figsize=(6, 5))
        image = ax.imshow(counts, origin='lower', extent=extent, cmap='viridis')
        fig.colorbar(image, ax=ax, label='visits (entries) per cell')
        s = result.swarm
        ax.set_title('coverage heat map' + ('' if s['redundancy'] is None else
                     f' (coverage {s["coverage_ratio"]:.2f}, redundancy {s["redundancy"]:.2f})'))
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        target = out / 'coverage_heatmap.png'
        fig.savefig(target, dpi=120, bbox_inches='tight')
        plt.close(fig)
        written.append(str(target))
    return written


def build_parser() -> argparse.ArgumentParser:
    """Build the ``fidelity`` command line."""
    parser = OneLineErrorParser(
        prog='fidelity',
        description='Replay a rosbag2 bag (MCAP or sqlite3) of a coverage run: path fidelity '
                    '(lateral deviation of odom from the plan in force), coverage time, coverage '
                    'ratio and redundancy per robot and for the swarm.')
    parser.add_argument('bag', help='bag directory, .mcap or .db3 file')
    parser.add_argument('--json', action='store_true', help='print the result as one JSON object')
    parser.add_argument('--map', metavar='FILE',
                        help='nav2 map_server YAML map (default: /coverage/map in the bag)')
    parser.add_argument('--plot', metavar='DIR', help='write PNG figures to DIR')
    return parser


def main(argv: Optional[list] = None) -> int:
    """Run the CLI; exit code 0 on a (possibly partial) result, 2 when nothing can be analysed."""
    args = build_parser().parse_args(argv)
    try:
        world = grid.load_map(args.map) if args.map else None
        result = analyse(args.bag, world=world, keep_traces=bool(args.plot),
                         map_source=args.map)
        if args.plot:
            write_plots(result, args.plot)
    except (ValueError, OSError) as err:
        print(f'fidelity: error: {_one_line(err)}', file=sys.stderr)
        return 2
    if result.partial:
        print(f'fidelity: warning: partial result: {"; ".join(result.problems)}', file=sys.stderr)
    if args.json:
        print(json.dumps(result.as_dict(), allow_nan=False))
    else:
        print(format_table(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())


def ground_truth_tracks(bag: str) -> dict:
    """
    Return {robot namespace: (t (N,) s, xy (N, 2) m)} of every `<ns>/ground_truth` in a bag.

    Times are the messages' header stamps (sim time), sorted; for keep_apart.min_pairwise_distance.
    """
    samples: dict = {}
    stream = BagStream(Path(bag))
    for topic, _, time_ns, raw in stream.messages(
            lambda topic, _: topic.endswith('/ground_truth')):
        samples.setdefault(topic.rpartition('/')[0], []).append(
            (header_stamp_ns(raw, time_ns) * 1e-9, *odometry_xy(raw)))
    tracks = {}
    for namespace, rows in sorted(samples.items(), key=lambda kv: _natural_key_text(kv[0])):
        arr = np.array(sorted(rows), dtype=np.float64).reshape(-1, 3)
        tracks[namespace] = (arr[:, 0], arr[:, 1:])
    return tracks


def _natural_key_text(text: str) -> list:
    return [int(part) if part.isdigit() else part for part in re.split(r'(\d+)', text)]
