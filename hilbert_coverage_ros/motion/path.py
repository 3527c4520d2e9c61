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
Path geometry: the axis-aligned (Manhattan) path through waypoints, its pieces, wrapped angles.

Pieces are straight runs, quarter arcs and turns in place, grouped in chunks that start and end
at rest; each piece has one generalised coordinate (m, or rad for a turn in place).
"""

import math
from typing import Optional

import numpy as np

MAX_POINTS = 100_000
TOL_M = 1e-9  # m, coordinates closer than this are equal
LINE, ARC, TURN = 0, 1, 2  # kinds of path piece
_TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """Wrap angles (float or array, radians) into [-pi, pi)."""
    if isinstance(angle, float):  # one angle (the controllers' case): math, no array
        return float((angle + math.pi) % _TWO_PI - math.pi)  # Python %: np.mod on floats
    wrapped = np.mod(np.asarray(angle, dtype=np.float64) + np.pi, 2.0 * np.pi) - np.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def _as_points(points, name: str = 'points') -> np.ndarray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f'{name} must have shape (N, 2), got {arr.shape}')
    if arr.shape[0] > MAX_POINTS:
        raise ValueError(f'{name} has {arr.shape[0]} points, more than {MAX_POINTS}')
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise ValueError(f'{name}[{int(np.argmax(bad))}] is not finite: {arr[np.argmax(bad)]}')
    return arr


def manhattan_path(points) -> np.ndarray:
    """
    Return the axis-aligned path through ``points``: (K, 2) float64 metres.

    Consecutive duplicates (within 1 nm) are dropped. Where two consecutive points differ in both
    x and y, an L-corner is inserted and the x leg goes first: (x0, y0) -> (x1, y0) -> (x1, y1).
    Every input vertex is kept, so Hilbert turns survive. Raises ValueError when fewer than two
    distinct points remain.
    """
    pts = _as_points(points)
    if pts.shape[0] < 2:
        raise ValueError(f'points must hold at least two distinct points, got {pts.shape[0]}')
    dx = np.abs(np.diff(pts[:, 0])) > TOL_M
    dy = np.abs(np.diff(pts[:, 1])) > TOL_M
    corners = np.column_stack([pts[1:, 0], pts[:-1, 1]])
    # Interleave: for each step an optional L-corner, then the step's end point.
    seq = np.empty((2 * (pts.shape[0] - 1) + 1, 2))
    seq[0] = pts[0]
    seq[1::2] = corners
    seq[2::2] = pts[1:]
    keep = np.ones(seq.shape[0], dtype=bool)
    keep[1::2] = dx & dy
    seq = seq[keep]
    step = np.abs(np.diff(seq, axis=0)) > TOL_M
    moving = step.any(axis=1)
    path = seq[np.concatenate([[True], moving])]
    if path.shape[0] < 2:
        raise ValueError('points must hold at least two distinct points, got 1')
    # Snap the still axis of each segment so every segment is exactly axis-aligned.
    for axis in (0, 1):
        still = np.abs(np.diff(path[:, axis])) <= TOL_M
        idx = np.nonzero(still)[0] + 1
        path[idx, axis] = path[idx - 1, axis]
    return path


class _Pieces:
    """Geometric pieces of the motion in one generalised coordinate per piece (m or rad)."""

    def __init__(self) -> None:
        self.kind: list[int] = []
        self.length: list[float] = []
        self.x0: list[float] = []
        self.y0: list[float] = []
        self.h0: list[float] = []
        self.sign: list[float] = []
        self.radius: list[float] = []
        self.chunk: list[int] = []

    def add(self, kind, length, start, heading, chunk, sign=0.0, radius=0.0) -> None:
        self.kind.append(kind)
        self.length.append(length)
        self.x0.append(float(start[0]))
        self.y0.append(float(start[1]))
        self.h0.append(heading)
        self.sign.append(sign)
        self.radius.append(radius)
        self.chunk.append(chunk)

    def arrays(self) -> dict:
        return {name: np.asarray(getattr(self, name), dtype=np.float64)
                for name in ('kind', 'length', 'x0', 'y0', 'h0', 'sign', 'radius', 'chunk')}


def _step_count(amount: float, step: float) -> int:
    """Return ceil(amount / step), forgiving rounding: the equal steps covering ``amount``."""
    return math.ceil(amount / step - 1e-9)


def build_pieces(path: np.ndarray, corner: str, radius: float,
                 heading_step: Optional[float] = None,
                 linear_step: Optional[float] = None) -> dict:
    """
    Split the Manhattan path into pieces grouped in chunks that start and end at rest.

    With 'stop' corners, ``heading_step`` (rad) splits each turn in place into equal turns of at
    most that, and ``linear_step`` (m) each segment into equal steps of at most that, each its
    own chunk (Spot's discrete primitives, paper Sec. VI). With 'fillet' corners, quarter arcs
    of ``radius`` (m) round the 90-degree corners. Returns one array per field of the pieces.
    """
    seg = np.diff(path, axis=0)
    length = np.abs(seg).sum(axis=1)
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    turn = wrap_angle(heading[1:] - heading[:-1])
    pieces = _Pieces()
    chunk = 0
    n = seg.shape[0]
    if corner == 'stop':
        i = 0
        while i < n:
            j = i
            while j + 1 < n and turn[j] == 0.0:
                j += 1
            if linear_step is None:
                pieces.add(LINE, float(length[i:j + 1].sum()), path[i], float(heading[i]),
                           chunk)
                chunk += 1
            else:
                for k in range(i, j + 1):
                    parts = max(1, _step_count(float(length[k]), linear_step))
                    for m in range(parts):
                        pieces.add(LINE, float(length[k]) / parts,
                                   path[k] + (m / parts) * seg[k], float(heading[k]), chunk)
                        chunk += 1
            if j + 1 < n:
                angle = abs(float(turn[j]))
                parts = 1 if heading_step is None else max(1, _step_count(angle, heading_step))
                sign = math.copysign(1.0, turn[j])
                for m in range(parts):
                    pieces.add(TURN, angle / parts, path[j + 1],
                               float(heading[j]) + sign * angle * m / parts, chunk, sign=sign)
                    chunk += 1
            i = j + 1
        return pieces.arrays()
    # Fillet: quarter arcs of `radius` at 90-degree corners; reversals stop and turn in place.
    is_arc = np.abs(np.abs(turn) - np.pi / 2) < 1e-6
    trim_start = np.concatenate([[0.0], np.where(is_arc, radius, 0.0)])
    trim_end = np.concatenate([np.where(is_arc, radius, 0.0), [0.0]])
    rest = length - trim_start - trim_end
    if (rest < -1e-9).any():
        k = int(np.argmax(rest < -1e-9))
        raise ValueError(f'fillet_radius {radius} is too large for segment {k} of length '
                         f'{length[k]:.6g} m (at most half a segment between two corners)')
    for k in range(n):
        start = path[k] + trim_start[k] * seg[k] / length[k]
        if rest[k] > TOL_M:
            pieces.add(LINE, float(rest[k]), start, float(heading[k]), chunk)
        if k + 1 < n:
            end = path[k + 1] - trim_end[k] * seg[k] / length[k]
            if turn[k] == 0.0:
                continue
            if is_arc[k]:
                pieces.add(ARC, radius * np.pi / 2, end, float(heading[k]), chunk,
                           sign=math.copysign(1.0, turn[k]), radius=radius)
            else:
                chunk += 1
                pieces.add(TURN, abs(float(turn[k])), end, float(heading[k]), chunk,
                           sign=math.copysign(1.0, turn[k]))
                chunk += 1
    return pieces.arrays()
