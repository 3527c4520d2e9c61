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
Waypoints to time-parameterised SE(2) trajectories (paper, Sec. V): the pipeline and its samples.

Pipeline: points -> Manhattan path (L-corners, no duplicates) -> motion chunks that start and end
at rest (straight runs and turns in place, or filleted runs) -> 1-D speed profile per chunk by
TOPP-RA or the paper's forward-backward pass -> samples every ``dt``.
"""

from dataclasses import dataclass
import math
from typing import Optional

from hilbert_coverage_ros.motion.path import ARC, build_pieces, manhattan_path, TURN, wrap_angle
from hilbert_coverage_ros.motion.speed_profile import CORNERS, Limits, METHODS, solve_speeds
import numpy as np

MAX_SAMPLES = 5_000_000
DEFAULT_ALPHA_MAX = 2.0  # rad/s^2, angular acceleration of turns in place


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
    lim = Limits(_check_limit('v_max', v_max), _check_limit('a_max', a_max),
                 _check_limit('omega_max', omega_max), _check_limit('alpha_max', alpha_max),
                 0.0)
    dt = _check_limit('dt', dt)
    if method not in METHODS:
        raise ValueError(f'method must be one of {METHODS}, got {method!r}')
    if corner not in CORNERS:
        raise ValueError(f'corner must be one of {CORNERS}, got {corner!r}')
    if corner == 'fillet':
        lim = Limits(lim.v_max, lim.a_max, lim.omega_max, lim.alpha_max,
                     _check_limit('fillet_radius', fillet_radius))
    steps = {'heading_step_rad': heading_step_rad, 'linear_step_m': linear_step_m}
    for name, step in steps.items():
        if step is not None:
            if corner != 'stop':
                raise ValueError(f"{name} needs corner 'stop', got corner {corner!r}")
            steps[name] = _check_limit(name, step)
    path = manhattan_path(points)
    pc = build_pieces(path, corner, lim.radius, steps['heading_step_rad'],
                      steps['linear_step_m'])
    prof = solve_speeds(pc, lim, corner, method)
    return _sample(path, pc, prof.grid, prof.v0, prof.v1, dt, prof.method, prof.fallback, corner)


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
    rate = pc['sign'] * np.where(kind == ARC, 1.0 / np.where(kind == ARC, pc['radius'], 1.0),
                                 np.where(kind == TURN, 1.0, 0.0))
    tangent = np.where(kind == TURN, 0.0, 1.0)
    cos_h, sin_h = tangent * np.cos(pc['h0']), tangent * np.sin(pc['h0'])
    h0 = pc['h0'][piece]
    theta = h0 + rate[piece] * u
    omega = rate[piece] * vel
    x = pc['x0'][piece] + u * cos_h[piece]
    y = pc['y0'][piece] + u * sin_h[piece]
    vx = vel * cos_h[piece]
    vy = vel * sin_h[piece]
    arc = np.nonzero(kind[piece] == ARC)[0]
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
