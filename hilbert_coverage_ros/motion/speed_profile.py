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
The speed profile along a path's pieces (paper, Sec. V): TOPP-RA or the forward-backward pass.

Both solvers work on one explicit grid with constant acceleration per interval, and give the
speed at every interval's start and end.
"""

from dataclasses import dataclass
import logging
import math
from typing import NamedTuple

from hilbert_coverage_ros.motion.path import ARC, LINE, TURN
import numpy as np

_LOG = logging.getLogger(__name__)

METHODS = ('toppra', 'forward_backward')
CORNERS = ('stop', 'fillet')
# Intervals of the speed-profile grid per path piece: the profile has constant acceleration on
# each interval, so these set how closely the grid solution approaches the continuous optimum.
_GRID_STOP_RAMP = 2  # intervals over each speed-up and slow-down of a 'stop' chunk
_GRID_TURN = 8
_GRID_LINE_FILLET = 4
_GRID_ARC = 6
_GRID_PER_RAMP = 2  # at least this many intervals over the distance to reach the speed bound
_BIG = 1e9  # a finite stand-in for "no limit" (TOPP-RA rejects inf)


@dataclass(frozen=True)
class Limits:
    """Speed, acceleration, turn-rate and angular-acceleration bounds; the fillet radius (m)."""

    v_max: float
    a_max: float
    omega_max: float
    alpha_max: float
    radius: float


class SpeedProfile(NamedTuple):
    """A profile's grid, the speeds at every interval's start and end, and what solved them."""

    grid: dict
    v0: np.ndarray
    v1: np.ndarray
    method: str  # 'toppra', 'forward_backward' or 'toppra+forward_backward' (see fallback)
    fallback: bool  # TOPP-RA failed on some stretches and the pass stood in there


def solve_speeds(pieces: dict, lim: Limits, corner: str, method: str) -> SpeedProfile:
    """
    Return the time-optimal speed profile over ``pieces`` (path.build_pieces) under ``lim``.

    ``corner`` is one of CORNERS and ``method`` one of METHODS (the caller validates both).
    """
    g = _grid(pieces, lim, corner)
    if method == 'toppra':
        v0, v1, failed = _toppra(g)
        used = 'toppra' if failed == 0 else 'toppra+forward_backward'
    else:
        v0, v1 = _forward_backward(g)
        failed, used = 0, 'forward_backward'
    return SpeedProfile(g, v0, v1, used, failed > 0)


def _piece_bounds(kind: np.ndarray, lim: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Speed bound and acceleration bound per piece, in the piece's own coordinate."""
    v = np.full(kind.shape, lim.v_max)
    a = np.full(kind.shape, lim.a_max)
    if lim.radius > 0:
        # On an arc: omega = v / r and centripetal v^2 / r; split a_max between tangential and
        # centripetal so the total acceleration never exceeds a_max.
        v_arc = min(lim.v_max, lim.omega_max * lim.radius,
                    math.sqrt(lim.a_max * lim.radius / math.sqrt(2.0)))
        v[kind == ARC] = v_arc
        a[kind == ARC] = lim.a_max / math.sqrt(2.0)
    v[kind == TURN] = lim.omega_max
    a[kind == TURN] = lim.alpha_max
    return v, a


def _grid(pc: dict, lim: Limits, corner: str) -> dict:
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
        n_int = np.where(kind == LINE, _GRID_LINE_FILLET,
                         np.where(kind == ARC, _GRID_ARC, _GRID_TURN))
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
