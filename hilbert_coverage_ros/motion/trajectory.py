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
Waypoints to time-parameterised SE(2) trajectories (paper, Sec. V), and Spot's discrete primitives.

Pipeline: points -> Manhattan path (L-corners, no duplicates) -> motion chunks that start and end
at rest (straight runs and turns in place, or filleted runs) -> 1-D speed profile per chunk by
TOPP-RA or the paper's forward-backward pass -> samples every ``dt``.
"""

from collections.abc import Sequence
from dataclasses import dataclass
import logging
import math
from typing import NamedTuple, Optional

from hilbert_coverage_ros.core.grid import cell_to_point
import numpy as np

_LOG = logging.getLogger(__name__)

MAX_POINTS = 100_000
MAX_SAMPLES = 5_000_000
METHODS = ('toppra', 'forward_backward')
CORNERS = ('stop', 'fillet')
DEFAULT_ALPHA_MAX = 2.0  # rad/s^2, angular acceleration of turns in place
# Intervals of the speed-profile grid per path piece: the profile has constant acceleration on
# each interval, so these set how closely the grid solution approaches the continuous optimum.
_GRID_STOP_RAMP = 2  # intervals over each speed-up and slow-down of a 'stop' chunk
_GRID_TURN = 8
_GRID_LINE_FILLET = 4
_GRID_ARC = 6
_GRID_PER_RAMP = 2  # at least this many intervals over the distance to reach the speed bound
_TOL = 1e-9  # m, coordinates closer than this are equal
_BIG = 1e9  # a finite stand-in for "no limit" (TOPP-RA rejects inf)

_LINE, _ARC, _TURN = 0, 1, 2


def wrap_angle(angle):
    """Wrap angles (float or array, radians) into [-pi, pi)."""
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
    dx = np.abs(np.diff(pts[:, 0])) > _TOL
    dy = np.abs(np.diff(pts[:, 1])) > _TOL
    corners = np.column_stack([pts[1:, 0], pts[:-1, 1]])
    # Interleave: for each step an optional L-corner, then the step's end point.
    seq = np.empty((2 * (pts.shape[0] - 1) + 1, 2))
    seq[0] = pts[0]
    seq[1::2] = corners
    seq[2::2] = pts[1:]
    keep = np.ones(seq.shape[0], dtype=bool)
    keep[1::2] = dx & dy
    seq = seq[keep]
    step = np.abs(np.diff(seq, axis=0)) > _TOL
    moving = step.any(axis=1)
    path = seq[np.concatenate([[True], moving])]
    if path.shape[0] < 2:
        raise ValueError('points must hold at least two distinct points, got 1')
    # Snap the still axis of each segment so every segment is exactly axis-aligned.
    for axis in (0, 1):
        still = np.abs(np.diff(path[:, axis])) <= _TOL
        idx = np.nonzero(still)[0] + 1
        path[idx, axis] = path[idx - 1, axis]
    return path


def cells_to_path(cells, resolution: float, origin=(0.0, 0.0)) -> np.ndarray:
    """Return the Manhattan path through the centres of integer cells (N, 2) (x, y)."""
    return manhattan_path(cell_to_point(cells, resolution, origin))


def resample_path(points, spacing: float) -> np.ndarray:
    """
    Resample the Manhattan path through ``points`` by arc length, keeping every vertex.

    Each segment is split into equal parts no longer than ``spacing`` metres; L-corners are
    inserted as in :func:`manhattan_path`, so no sample lies on a diagonal chord.
    """
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f'spacing must be a positive finite number, got {spacing}')
    path = manhattan_path(points)
    seg = np.diff(path, axis=0)
    length = np.abs(seg).sum(axis=1)
    parts = np.maximum(1, np.ceil(length / spacing - 1e-9)).astype(np.int64)
    if int(parts.sum()) > MAX_POINTS:
        raise ValueError(f'spacing {spacing} gives more than {MAX_POINTS} points')
    seg_of = np.repeat(np.arange(seg.shape[0]), parts)
    first = np.cumsum(parts) - parts
    frac = (np.arange(seg_of.size) - first[seg_of]) / parts[seg_of]
    out = path[seg_of] + frac[:, None] * seg[seg_of]
    return np.vstack([out, path[-1:]])


@dataclass(frozen=True)
class Se2Trajectory:
    """
    A timed SE(2) trajectory sampled every ``dt`` (the last sample exactly at the end).

    ``t`` starts at 0 and increases strictly; ``x, y`` are map-frame metres, ``theta`` the heading
    wrapped into [-pi, pi); ``vx, vy`` (m/s) and ``omega`` (rad/s) are world-frame velocities.
    ``method`` names what produced the profile ('toppra', 'forward_backward', or
    'toppra+forward_backward' when TOPP-RA failed on some chunks and the pass stood in, in which
    case ``fallback`` is True). ``path`` is the Manhattan path that was parameterised.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    path: np.ndarray
    method: str
    fallback: bool
    corner: str

    @property
    def duration(self) -> float:
        """Total time, seconds."""
        return float(self.t[-1])

    def timed_poses(self) -> np.ndarray:
        """Return (M, 4) rows (time, x, y, theta), as sent to Spot's SE2Trajectory."""
        return np.column_stack([self.t, self.x, self.y, self.theta])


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


def _build_pieces(path: np.ndarray, corner: str, radius: float,
                  heading_step: Optional[float] = None,
                  linear_step: Optional[float] = None) -> dict:
    """
    Split the Manhattan path into pieces grouped in chunks that start and end at rest.

    With 'stop' corners, ``heading_step`` (rad) splits each turn in place into equal turns of at
    most that, and ``linear_step`` (m) each segment into equal steps of at most that, each its
    own chunk (the counts of discrete_primitives).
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
                pieces.add(_LINE, float(length[i:j + 1].sum()), path[i], float(heading[i]),
                           chunk)
                chunk += 1
            else:
                for k in range(i, j + 1):
                    parts = max(1, _step_count(float(length[k]), linear_step))
                    for m in range(parts):
                        pieces.add(_LINE, float(length[k]) / parts,
                                   path[k] + (m / parts) * seg[k], float(heading[k]), chunk)
                        chunk += 1
            if j + 1 < n:
                angle = abs(float(turn[j]))
                parts = 1 if heading_step is None else max(1, _step_count(angle, heading_step))
                sign = math.copysign(1.0, turn[j])
                for m in range(parts):
                    pieces.add(_TURN, angle / parts, path[j + 1],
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
        if rest[k] > _TOL:
            pieces.add(_LINE, float(rest[k]), start, float(heading[k]), chunk)
        if k + 1 < n:
            end = path[k + 1] - trim_end[k] * seg[k] / length[k]
            if turn[k] == 0.0:
                continue
            if is_arc[k]:
                pieces.add(_ARC, radius * np.pi / 2, end, float(heading[k]), chunk,
                           sign=math.copysign(1.0, turn[k]), radius=radius)
            else:
                chunk += 1
                pieces.add(_TURN, abs(float(turn[k])), end, float(heading[k]), chunk,
                           sign=math.copysign(1.0, turn[k]))
                chunk += 1
    return pieces.arrays()


@dataclass(frozen=True)
class _Limits:
    v_max: float
    a_max: float
    omega_max: float
    alpha_max: float
    radius: float


def _piece_bounds(kind: np.ndarray, lim: _Limits) -> tuple[np.ndarray, np.ndarray]:
    """Speed bound and acceleration bound per piece, in the piece's own coordinate."""
    v = np.full(kind.shape, lim.v_max)
    a = np.full(kind.shape, lim.a_max)
    if lim.radius > 0:
        # On an arc: omega = v / r and centripetal v^2 / r; split a_max between tangential and
        # centripetal so the total acceleration never exceeds a_max.
        v_arc = min(lim.v_max, lim.omega_max * lim.radius,
                    math.sqrt(lim.a_max * lim.radius / math.sqrt(2.0)))
        v[kind == _ARC] = v_arc
        a[kind == _ARC] = lim.a_max / math.sqrt(2.0)
    v[kind == _TURN] = lim.omega_max
    a[kind == _TURN] = lim.alpha_max
    return v, a


def _grid(pc: dict, lim: _Limits, corner: str) -> dict:
    """Gridpoints of every chunk, chunks separated by zero-length joins at rest."""
    kind = pc['kind'].astype(np.int64)
    v_piece, a_piece = _piece_bounds(kind, lim)
    ramp = v_piece ** 2 / (2.0 * a_piece)
    if corner == 'stop':
        # Every chunk is one piece under constant bounds, from rest to rest: its time-optimal
        # profile speeds up over `ramp`, cruises and slows down over `ramp` (or meets in the
        # middle), so gridpoints on those ramps and in the middle give the continuous optimum
        # with a few intervals per piece.
        trap = pc['length'] > 2.0 * ramp * (1.0 + 1e-9)
        n_int = np.where(trap, 2 * _GRID_STOP_RAMP + 1, 2 * _GRID_STOP_RAMP)
        piece_of = np.repeat(np.arange(kind.size), n_int)
        k_in = np.arange(piece_of.size) - (np.cumsum(n_int) - n_int)[piece_of]
        # Knots j and j + 1 of every interval, from the start and (trapezoids) from the end.
        j = k_in[:, None] + np.array([0, 1])
        length, rmp = pc['length'][piece_of, None], ramp[piece_of, None]
        left = j * rmp / _GRID_STOP_RAMP
        right = length - (n_int[piece_of, None] - j) * rmp / _GRID_STOP_RAMP
        even = j * length / (2 * _GRID_STOP_RAMP)
        knot = np.where(trap[piece_of, None], np.where(j <= _GRID_STOP_RAMP, left, right), even)
        u0, du = knot[:, 0], knot[:, 1] - knot[:, 0]
    else:
        # Keep intervals short against the distance it takes to reach the speed bound, so the
        # grid optimum stays close to the continuous one on long pieces too.
        n_int = np.where(kind == _LINE, _GRID_LINE_FILLET,
                         np.where(kind == _ARC, _GRID_ARC, _GRID_TURN))
        n_int = np.maximum(n_int, np.ceil(pc['length'] / (ramp / _GRID_PER_RAMP)))
        n_int = n_int.astype(np.int64)
        piece_of = np.repeat(np.arange(kind.size), n_int)
        k_in = np.arange(piece_of.size) - (np.cumsum(n_int) - n_int)[piece_of]
        du = pc['length'][piece_of] / n_int[piece_of]
        u0 = k_in * du
    chunk = pc['chunk'][piece_of].astype(np.int64)
    # A gridpoint at a piece boundary takes the tighter speed bound of its two pieces; each
    # interval lies within one piece and takes that piece's acceleration bound.
    v_left = v_piece[piece_of]
    a_int = a_piece[piece_of]
    boundary = (k_in == 0) & (piece_of > 0)
    prev = piece_of - 1
    same_chunk = boundary & (pc['chunk'][np.maximum(prev, 0)] == pc['chunk'][piece_of])
    v_left = np.where(same_chunk, np.minimum(v_left, v_piece[np.maximum(prev, 0)]), v_left)
    chunk_start = np.concatenate([[True], chunk[1:] != chunk[:-1]])
    v_left[chunk_start] = 0.0
    return {'piece': piece_of, 'u0': u0, 'du': du, 'a': a_int, 'vlim_start': v_left,
            'chunk': chunk}


def _forward_backward(g: dict) -> tuple[np.ndarray, np.ndarray]:
    """
    Speeds at every interval start and end by the forward-backward pass (dv/ds <= a/v).

    On a grid with constant acceleration per interval, v_j^2 = min_k (vlim_k^2 + 2|A_j - A_k|)
    with A the cumulative integral of a; the running minimum makes both passes vectorised, and a
    zero speed bound at every chunk end decouples the chunks.
    """
    m = g['du'].size
    # Gridpoints: interval starts, plus one end point per chunk (at rest).
    chunk_end = np.concatenate([g['chunk'][1:] != g['chunk'][:-1], [True]])
    vlim = np.empty(m + int(chunk_end.sum()))
    ends = np.nonzero(chunk_end)[0]
    pos_start = np.arange(m) + np.concatenate([[0], np.cumsum(chunk_end)[:-1]])
    pos_end = ends + np.arange(ends.size) + 1
    vlim[pos_start] = g['vlim_start']
    vlim[pos_end] = 0.0
    # Joins from a chunk end to the next chunk start keep a zero step.
    step = np.zeros(vlim.size - 1)
    step[pos_start] = 2.0 * g['a'] * g['du']
    acc = np.concatenate([[0.0], np.cumsum(step)])
    v2 = vlim ** 2
    fwd = acc + np.minimum.accumulate(v2 - acc)
    bwd = -acc + np.minimum.accumulate((v2 + acc)[::-1])[::-1]
    speed = np.sqrt(np.clip(np.minimum(fwd, bwd), 0.0, None))
    return speed[pos_start], speed[pos_start + 1]


class _Path1D:
    """The path coordinate itself as a toppra geometric path: q(u) = u on the given knots."""

    def __init__(self, knots: np.ndarray) -> None:
        self._interval = np.array([knots[0], knots[-1]])

    def __call__(self, ss, order=0):
        ss = np.atleast_1d(np.asarray(ss, dtype=np.float64))
        return (ss if order == 0 else np.full(ss.shape, float(order == 1)))[:, None]

    @property
    def dof(self) -> int:
        return 1

    @property
    def path_interval(self) -> np.ndarray:
        return self._interval


def _canonical_bounds(ubound: np.ndarray, xbound: np.ndarray):
    """
    Return a toppra constraint bounding u = u'' and x = u'^2 per gridpoint, in canonical form.

    TOPP-RA's canonical linear constraint (a u + b x + c = v, F v <= g, plus direct bounds on u
    and x at every gridpoint); only the direct bounds are used: |u| <= a_i on the interval after
    gridpoint i (collocation) and x <= vlim_i^2.
    """
    from toppra.constraint import LinearConstraint

    class _Bounds(LinearConstraint):
        """Direct bounds on u and x at every gridpoint."""

        def __init__(self) -> None:
            super().__init__()
            self.dof = 1

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            return None, None, None, None, None, ubound, xbound

    return _Bounds()


def _toppra_solve(du: np.ndarray, a: np.ndarray, vlim: np.ndarray,
                  n_int: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Run ONE TOPP-RA over stretches laid end to end; return their speeds and which failed.

    Stretch j has n_int[j] consecutive intervals of ``du`` (lengths in the stretch's own
    coordinate, m or rad) with acceleration bounds ``a``. ``vlim`` holds the speed bound at
    every gridpoint, stretch by stretch (n_int[j] + 1 points each, its first and last ones
    are the stretch's boundary speeds). Stretches are joined by a spacer interval without an
    acceleration bound, and rest points open and close the problem, so toppra's solution on
    each stretch is that stretch's own time-optimal profile. Returns the speeds in the layout
    of ``vlim`` and a mask of the stretches where TOPP-RA found none.
    """
    # Imported here: toppra pulls in scipy and matplotlib (~0.8 s), which the forward-backward
    # method and every other user of this module do without.
    import toppra.algorithm as algo

    m = n_int.size
    first = np.concatenate([[0], np.cumsum(n_int + 1)[:-1]])  # stretch starts in vlim
    pos = np.arange(du.size) + np.repeat(np.arange(m), n_int) + 1  # interval starts, inside
    n_pts = vlim.size + 2
    step = np.ones(n_pts - 1)
    step[pos] = du
    knots = np.concatenate([[0.0], np.cumsum(step)])
    ub = np.full(n_pts, _BIG)
    ub[pos] = a
    xmax = np.concatenate([[0.0], vlim ** 2, [0.0]])
    failed = np.ones(m, dtype=bool)
    try:
        cons = _canonical_bounds(np.column_stack([-ub, ub]),
                                 np.column_stack([np.zeros(n_pts), xmax]))
        # A list: toppra checks the grid element by element, which is slow on an array.
        inst = algo.TOPPRA([cons], _Path1D(knots), gridpoints=knots.tolist(),
                           solver_wrapper='seidel')
        _, sd, _ = inst.compute_parameterization(0.0, 0.0)
    except (ValueError, RuntimeError, ArithmeticError) as err:
        _LOG.warning('TOPP-RA failed on %d gridpoints: %s', n_pts, err)
        return np.zeros(vlim.size), failed
    if sd is None:
        _LOG.warning('TOPP-RA found no parameterisation for %d gridpoints', n_pts)
        return np.zeros(vlim.size), failed
    # toppra's passes can leave a squared speed of -1e-17 where the bound is 0 (sqrt: nan).
    sd = np.where((xmax == 0.0) & np.isnan(sd), 0.0, sd)[1:-1]
    bad = np.concatenate([[0], np.cumsum(~np.isfinite(sd))])
    failed = bad[first + n_int + 1] > bad[first]
    if failed.any():
        _LOG.warning('TOPP-RA found no parameterisation for %d of %d stretches',
                     int(failed.sum()), m)
    return np.clip(np.nan_to_num(sd), 0.0, None), failed


def _toppra(g: dict) -> tuple[np.ndarray, np.ndarray, int]:
    """
    Speeds at interval starts and ends by TOPP-RA, one toppra problem for the whole path.

    All constraints here bound the path acceleration u and the squared speed x separately, so
    feasible profiles are closed under the pointwise maximum and the time-optimal profile is
    the largest feasible one: wherever a feasible profile (the forward-backward one) touches
    the speed bound, the optimum does too, and at chunk ends both are at rest. The path is cut
    into stretches between such fixed points, with those speeds as the stretch's end bounds;
    equal stretches (same intervals, bounds and end speeds) are kept once, and all distinct
    stretches are laid end to end in ONE TOPP-RA problem (toppra costs ~20 us per gridpoint
    plus ~0.5 ms per problem). A stretch where TOPP-RA fails keeps the forward-backward
    profile; the number of those is returned.
    """
    fb0, fb1 = _forward_backward(g)
    v0, v1 = fb0.copy(), fb1.copy()
    chunk = g['chunk']
    chunk_end = np.concatenate([chunk[1:] != chunk[:-1], [True]])
    vlim_end = np.where(chunk_end, 0.0, np.roll(g['vlim_start'], -1))
    fixed_end = chunk_end | (fb1 >= vlim_end * (1.0 - 1e-9))
    stops = np.nonzero(fixed_end)[0] + 1
    starts = np.concatenate([[0], stops[:-1]])
    # A stretch of one interval has no free gridpoint: both its ends are fixed.
    free = stops - starts >= 2
    starts, stops = starts[free], stops[free]
    if starts.size == 0:
        return v0, v1, 0
    # Boundary speeds sit on the speed bound, often exactly at the end of a full-acceleration
    # ramp (a tight instance toppra's passes can fail on numerically): aim a hair below.
    shave = 1.0 - 1e-6
    keys = {}
    which = np.empty(starts.size, dtype=np.int64)
    du_key, a_key = np.round(g['du'], 12), np.round(g['a'], 12)
    vl_key = np.round(g['vlim_start'], 12)
    for j, (lo, hi) in enumerate(zip(starts.tolist(), stops.tolist(), strict=True)):
        key = (du_key[lo:hi].tobytes(), a_key[lo:hi].tobytes(), vl_key[lo + 1:hi].tobytes(),
               round(float(fb0[lo]), 12), round(float(fb1[hi - 1]), 12))
        which[j] = keys.setdefault(key, len(keys))
    first = np.full(len(keys), -1, dtype=np.int64)
    first[which[::-1]] = np.arange(starts.size)[::-1]
    u_lo, u_hi = starts[first], stops[first]
    # The distinct stretches' intervals, end to end; their gridpoint speed bounds with the
    # boundary speeds (the fixed points) at both ends.
    n_int = u_hi - u_lo
    offset = np.cumsum(n_int) - n_int
    idx = np.repeat(u_lo - offset, n_int) + np.arange(int(n_int.sum()))
    first_pt = offset + np.arange(n_int.size)
    vlim = np.empty(idx.size + n_int.size)
    vlim[np.arange(idx.size) + np.repeat(np.arange(n_int.size), n_int)] = g['vlim_start'][idx]
    vlim[first_pt] = fb0[u_lo] * shave
    vlim[first_pt + n_int] = fb1[u_hi - 1] * shave
    sd, failed = _toppra_solve(g['du'][idx], g['a'][idx], vlim, n_int)
    for j, (s_lo, s_hi) in enumerate(zip(starts.tolist(), stops.tolist(), strict=True)):
        k = int(which[j])
        if failed[k]:
            continue
        # Inside the stretch TOPP-RA's speeds; at its ends the fixed speeds themselves (toppra
        # meets them within the shave), which the neighbouring intervals share.
        sdk = sd[first_pt[k] + 1:first_pt[k] + n_int[k]]
        v0[s_lo + 1:s_hi] = sdk
        v1[s_lo:s_hi - 1] = sdk
    return v0, v1, int(failed[which].sum())


def _check_limit(name: str, value) -> float:
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not (math.isfinite(val) and val > 0):
        raise ValueError(f'{name} must be positive and finite, got {value!r}')
    return val


def time_parameterize(points, *, v_max: float, a_max: float, omega_max: float,
                      dt: float = 0.02, method: str = 'toppra', corner: str = 'stop',
                      alpha_max: float = DEFAULT_ALPHA_MAX, fillet_radius: float = 0.0,
                      heading_step_rad: Optional[float] = None,
                      linear_step_m: Optional[float] = None) -> Se2Trajectory:
    """
    Time-parameterise the Manhattan path through ``points`` ((N, 2) map-frame metres).

    Limits: speed ``v_max`` (m/s, 2-norm), acceleration ``a_max`` (m/s^2, 2-norm, tangential plus
    centripetal), turn rate ``omega_max`` (rad/s) and, for turns in place, ``alpha_max``
    (rad/s^2). The heading follows the path tangent. ``corner='stop'`` stops at every heading
    change and turns in place, so the heading only changes at zero speed.
    ``corner='fillet'`` rounds each 90-degree corner with a quarter arc of ``fillet_radius``
    (metres; keep it at most half a cell so the path stays inside the plan's cells), where
    v <= min(v_max, omega_max * r, sqrt(a_max * r / sqrt 2)); reversals still stop and turn.

    Spot's discrete primitives on hardware (paper, Sec. VI), with 'stop' corners only:
    ``heading_step_rad`` executes each turn in place by dtheta as ceil(|dtheta| / step) equal
    turns, each from rest to rest (30 degrees on hardware); ``linear_step_m`` likewise walks each
    segment of length d as ceil(d / step) equal steps from rest to rest (the paper's 0.25 m).
    None (the default) keeps one continuous motion.

    Both methods work on one explicit grid (several intervals per path piece, constant
    acceleration on each; with 'stop' corners two over each speed-up and slow-down, one for the
    cruise). ``method='forward_backward'`` runs the paper's pass (dv/ds <= a/v,
    v <= v_lim(s), v(0) = v(S) = 0, dt = ds/v), vectorised over the whole path.
    ``method='toppra'`` runs TOPP-RA (toppra, seidel solver, the bounds in its canonical form)
    on the stretches between points where the speed is fixed (rest at chunk ends, the speed
    bound where the profile touches it): every distinct stretch once, all of them laid end to
    end in one toppra problem (toppra costs ~20 us per gridpoint in its Python loop and ~0.5 ms
    per problem). The pass stands in wherever TOPP-RA fails (see
    ``Se2Trajectory.method``/``fallback``). Raises ValueError on bad input, naming it, and when
    the result would exceed MAX_SAMPLES samples (pass a larger ``dt``); nothing partial is
    returned.
    """
    lim = _Limits(_check_limit('v_max', v_max), _check_limit('a_max', a_max),
                  _check_limit('omega_max', omega_max), _check_limit('alpha_max', alpha_max),
                  0.0)
    dt = _check_limit('dt', dt)
    if method not in METHODS:
        raise ValueError(f'method must be one of {METHODS}, got {method!r}')
    if corner not in CORNERS:
        raise ValueError(f'corner must be one of {CORNERS}, got {corner!r}')
    if corner == 'fillet':
        lim = _Limits(lim.v_max, lim.a_max, lim.omega_max, lim.alpha_max,
                      _check_limit('fillet_radius', fillet_radius))
    steps = {'heading_step_rad': heading_step_rad, 'linear_step_m': linear_step_m}
    for name, step in steps.items():
        if step is not None:
            if corner != 'stop':
                raise ValueError(f"{name} needs corner 'stop', got corner {corner!r}")
            steps[name] = _check_limit(name, step)
    path = manhattan_path(points)
    pc = _build_pieces(path, corner, lim.radius, steps['heading_step_rad'],
                       steps['linear_step_m'])
    g = _grid(pc, lim, corner)
    if method == 'toppra':
        v0, v1, failed = _toppra(g)
        used = 'toppra' if failed == 0 else 'toppra+forward_backward'
    else:
        v0, v1 = _forward_backward(g)
        failed, used = 0, 'forward_backward'
    return _sample(path, pc, g, v0, v1, dt, used, failed > 0, corner)


def _sample(path, pc, g, v0, v1, dt, method, fallback, corner) -> Se2Trajectory:
    du = g['du']
    # Every interval has du > 0 and a > 0, so v0 + v1 > 0.
    span = 2.0 * du / (v0 + v1)
    acc = (v1 ** 2 - v0 ** 2) / (2.0 * du)
    t_start = np.concatenate([[0.0], np.cumsum(span)[:-1]])
    total = float(t_start[-1] + span[-1])
    # Regular samples up to the last one at least dt/2 before the end, then the end itself.
    n_regular = max(1, int(np.ceil(total / dt - 0.5)))
    if n_regular >= MAX_SAMPLES:
        raise ValueError(f'the trajectory lasts {total:.1f} s: more than {MAX_SAMPLES} '
                         f'samples at dt={dt}')
    t = np.concatenate([np.arange(n_regular) * dt, [total]])
    k = np.clip(np.searchsorted(t_start, t, side='right') - 1, 0, span.size - 1)
    tau = np.minimum(t - t_start[k], span[k])
    v0k = v0[k]
    acck = acc[k]
    vel = np.maximum(v0k + acck * tau, 0.0)
    piece = g['piece'][k]
    u = np.minimum(g['u0'][k] + (v0k + 0.5 * acck * tau) * tau, pc['length'][piece])
    # Per piece: heading rate d(theta)/du (0 on lines, +-1/r on arcs, +-1 in turns), and the
    # unit tangent of lines (arcs overwrite theirs below, turns do not translate).
    kind = pc['kind']
    rate = pc['sign'] * np.where(kind == _ARC, 1.0 / np.where(kind == _ARC, pc['radius'], 1.0),
                                 np.where(kind == _TURN, 1.0, 0.0))
    tangent = np.where(kind == _TURN, 0.0, 1.0)
    cos_h, sin_h = tangent * np.cos(pc['h0']), tangent * np.sin(pc['h0'])
    h0 = pc['h0'][piece]
    theta = h0 + rate[piece] * u
    omega = rate[piece] * vel
    x = pc['x0'][piece] + u * cos_h[piece]
    y = pc['y0'][piece] + u * sin_h[piece]
    vx = vel * cos_h[piece]
    vy = vel * sin_h[piece]
    arc = np.nonzero(kind[piece] == _ARC)[0]
    if arc.size:
        pa = piece[arc]
        s_r = pc['sign'][pa] * pc['radius'][pa]
        cos_t, sin_t = np.cos(theta[arc]), np.sin(theta[arc])
        x[arc] = pc['x0'][pa] + s_r * (sin_t - np.sin(h0[arc]))
        y[arc] = pc['y0'][pa] + s_r * (np.cos(h0[arc]) - cos_t)
        vx[arc] = vel[arc] * cos_t
        vy[arc] = vel[arc] * sin_t
    # Exact rest at both ends.
    x[0], y[0], x[-1], y[-1] = path[0, 0], path[0, 1], path[-1, 0], path[-1, 1]
    for arr in (vx, vy, omega):
        arr[0] = arr[-1] = 0.0
    fields = {'t': t, 'x': x, 'y': y, 'theta': wrap_angle(theta), 'vx': vx, 'vy': vy,
              'omega': omega, 'path': path}
    for arr in fields.values():
        arr.setflags(write=False)
    return Se2Trajectory(**fields, method=method, fallback=fallback, corner=corner)


class Primitive(NamedTuple):
    """One of Spot's discrete commands: ('turn', radians) or ('step', metres)."""

    kind: str
    value: float


def discrete_primitives(points, start_pose: Sequence[float], step_m: float = 0.25,
                        turn_rad: float = math.radians(30.0)) -> list[Primitive]:
    """
    Convert waypoints to the paper's discrete Spot commands (Sec. VI).

    For each waypoint from the current pose: turn by dtheta = wrap(bearing - theta) in
    ceil(|dtheta| / turn_rad) equal turns, then walk the Euclidean distance d in
    ceil(d / step_m) equal steps (each at most ``step_m``), so the pose lands on the waypoint.
    A waypoint at the current position adds nothing.
    """
    pts = _as_points(points)
    step_m = _check_limit('step_m', step_m)
    turn_rad = _check_limit('turn_rad', turn_rad)
    pose = np.asarray(start_pose, dtype=np.float64)
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ValueError(f'start_pose must be finite (x, y, theta), got {start_pose!r}')
    x, y, theta = (float(v) for v in pose)
    out: list[Primitive] = []
    for wx, wy in pts:
        dist = math.hypot(wx - x, wy - y)
        if dist <= _TOL:
            continue
        dtheta = wrap_angle(math.atan2(wy - y, wx - x) - theta)
        n_turns = max(0, _step_count(abs(dtheta), turn_rad))
        if n_turns:
            out.extend([Primitive('turn', dtheta / n_turns)] * n_turns)
        theta = wrap_angle(theta + dtheta)
        n_steps = max(1, _step_count(dist, step_m))
        out.extend([Primitive('step', dist / n_steps)] * n_steps)
        x, y = float(wx), float(wy)
    return out


def rollout_primitives(start_pose: Sequence[float], primitives) -> np.ndarray:
    """Return the poses (K + 1, 3) (x, y, theta) visited by executing ``primitives`` in order."""
    poses = np.empty((len(primitives) + 1, 3))
    poses[0] = np.asarray(start_pose, dtype=np.float64)
    for i, (kind, value) in enumerate(primitives):
        x, y, theta = poses[i]
        if kind == 'turn':
            poses[i + 1] = (x, y, wrap_angle(theta + value))
        elif kind == 'step':
            poses[i + 1] = (x + value * math.cos(theta), y + value * math.sin(theta), theta)
        else:
            raise ValueError(f'primitive kind must be turn or step, got {kind!r}')
    return poses
