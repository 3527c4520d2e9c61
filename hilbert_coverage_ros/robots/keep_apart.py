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
Keeping robots apart: where a planner may plan, when a bridge holds, the separation kept.

Pure logic (no ROS). Robots are ranked by index: a lower index has priority. A planner never
plans into a cell another robot occupies or has reserved (the next moves of its latest plan);
when it has waited `deadlock_timeout_s` for a plan, it stops respecting robots of lower priority
(and the cells of idle robots), and those robots yield: a robot whose cell lies on the reserved
moves of a robot of higher priority (of any robot, when it is idle itself) moves out of the way,
on ahead along those moves when no other way is open (a corridor).
"""

from dataclasses import dataclass
import re
from typing import Optional

from hilbert_coverage_ros.core import grid
import numpy as np

# m, centre to centre, that robots keep: Spot is 1.1 m x 0.5 m, so two Spots at 1.5 m have
# 0.4 m between them in the worst orientation. The default of the bridge's hold and the
# planner's clearance.
MIN_SEPARATION_M = 1.5

_MEMBER = re.compile(r'^(.*?)(\d+)$')


def swarm_member(namespace: str) -> Optional[tuple]:
    """
    Return (namespace prefix, robot index) of a robot namespace, None outside a swarm.

    '/robot_3' -> ('/robot_', 3): robot j of the same swarm lives in f'{prefix}{j}'.
    """
    match = _MEMBER.match(str(namespace).rstrip('/'))
    if match is None:
        return None
    return match.group(1), int(match.group(2))


def reserved_cells(plan_cells: np.ndarray, cell: np.ndarray, moves: int) -> np.ndarray:
    """
    Return the cells a robot has reserved: its `cell` and the next `moves` cells of its plan.

    A plan that revisits the robot's cell (out and back into a dead end) leaves its place on
    the plan ambiguous: the next moves after every occurrence are reserved, so a robot about to
    walk out and back is not taken for one at its plan's end. A robot off its plan, or at its
    end, reserves only its cell. (K, 2) int (x, y), the robot's cell first, no cell twice.
    """
    cells = np.asarray(plan_cells, dtype=np.int64).reshape(-1, 2)
    here = np.asarray(cell, dtype=np.int64).reshape(1, 2)
    hits = np.flatnonzero(np.all(cells == here, axis=1)).tolist()
    out, seen = [here[0].tolist()], {tuple(here[0].tolist())}
    for hit in hits:
        for move in cells[hit + 1:hit + 1 + int(moves)].tolist():
            if tuple(move) not in seen:
                seen.add(tuple(move))
                out.append(move)
    return np.array(out, dtype=np.int64).reshape(-1, 2)


@dataclass(frozen=True)
class Neighbour:
    """What a planner knows of another robot: its index, its cell and its reservation."""

    index: int
    cell: np.ndarray  # (2,) int (x, y)
    reserved: np.ndarray  # (K, 2) int (x, y): cell, then its next moves (reserved_cells)

    @property
    def idle(self) -> bool:
        """Tell whether the robot has no move reserved (no plan, or at its plan's end)."""
        return len(self.reserved) <= 1


@dataclass(frozen=True)
class Constraints:
    """Where one robot may plan now (see plan_constraints)."""

    blocked: np.ndarray  # bool [row, col]: cells it must not plan into (never its own)
    must_yield: bool  # its cell is reserved by a robot it gives way to
    others: np.ndarray  # (K, 2) int (x, y) cells of the other robots (the policy's agents)
    # bool [row, col]: blocked cells a robot that yields may walk through to get out of the
    # way: other robots' moves ahead, not near where a robot stands nor on the way back to a
    # robot it yields to.
    passable: Optional[np.ndarray] = None


def clearance_offsets(clearance_m: float, resolution: float) -> np.ndarray:
    """
    Return the cell offsets (K, 2) (dx, dy) whose centres lie closer than `clearance_m`.

    (0, 0) always; with 2 m cells and a 1.5 m clearance only it, with 1 m cells the 8
    neighbours too: a robot at a cell centre keeps `clearance_m` from every cell not offset so.
    """
    reach = int(np.ceil(clearance_m / resolution))
    d = np.arange(-reach, reach + 1)
    dx, dy = np.meshgrid(d, d)
    near = (np.hypot(dx, dy) * resolution < clearance_m) | ((dx == 0) & (dy == 0))
    return np.column_stack([dx[near], dy[near]]).astype(np.int64)


def _moves_before(reserved: np.ndarray, here: np.ndarray,
                  offsets: Optional[np.ndarray]) -> np.ndarray:
    """Return the reserved moves up to the first one `here` lies on (within `offsets`)."""
    moves = np.asarray(reserved, dtype=np.int64).reshape(-1, 2)
    shifts = np.zeros((1, 2), dtype=np.int64) if offsets is None else offsets
    for k in range(1, len(moves)):
        if bool(np.all(moves[k] + shifts == here, axis=1).any()):
            return moves[1:k + 1]
    return moves[1:]


def _mark(mask: np.ndarray, cells: np.ndarray, offsets: Optional[np.ndarray] = None) -> None:
    # A handful of cells (a reservation): a Python loop beats array set-up.
    height, width = mask.shape
    shifts = [(0, 0)] if offsets is None else offsets.tolist()
    for x, y in np.asarray(cells, dtype=np.int64).reshape(-1, 2).tolist():
        for dx, dy in shifts:
            if 0 <= x + dx < width and 0 <= y + dy < height:
                mask[y + dy, x + dx] = True


def plan_constraints(shape: tuple, index: int, cell: np.ndarray, neighbours: list, *,
                     waited_s: float, deadlock_timeout_s: float, idle: bool,
                     offsets: Optional[np.ndarray] = None) -> Constraints:
    """
    Return the cells robot `index` standing at `cell` must not plan into, and whether it yields.

    Blocked: every neighbour's cell and reserved moves. Once the robot has waited
    `deadlock_timeout_s` for a plan it is impatient: neighbours of lower priority (higher
    index) and idle neighbours no longer block it (they yield instead). It must yield when its
    cell lies on the reserved moves of a neighbour of higher priority, or of any neighbour when
    it is idle itself. Deterministic: the rule depends on indices, cells and plans only.
    `offsets` (clearance_offsets) widen every blocking cell to the cells too near it.
    """
    blocked = np.zeros(shape, dtype=bool)
    occupied = np.zeros(shape, dtype=bool)
    toward = np.zeros(shape, dtype=bool)  # on the way back to a robot this one yields to
    here = np.asarray(cell, dtype=np.int64).reshape(2)
    impatient = waited_s >= deadlock_timeout_s
    must_yield = False
    for other in neighbours:
        higher = other.index < index
        _mark(occupied, other.cell, offsets)
        if not impatient or (higher and not other.idle):
            _mark(blocked, other.reserved, offsets)
            _mark(blocked, other.cell, offsets)
        moves = np.asarray(other.reserved, dtype=np.int64).reshape(-1, 2)[1:]
        if offsets is not None:
            moves = (moves[:, None, :] + offsets[None, :, :]).reshape(-1, 2)
        if (higher or idle) and bool(np.all(moves == here, axis=1).any()):
            must_yield = True
            _mark(toward, _moves_before(other.reserved, here, offsets), offsets)
    height, width = shape
    if 0 <= here[0] < width and 0 <= here[1] < height:
        blocked[here[1], here[0]] = False
    others = np.array([np.asarray(o.cell, dtype=np.int64).reshape(2) for o in neighbours],
                      dtype=np.int64).reshape(-1, 2)
    return Constraints(blocked=blocked, must_yield=must_yield, others=others,
                       passable=blocked & ~occupied & ~toward)


def yield_route(free_mask: np.ndarray, blocked: np.ndarray, cell: np.ndarray,
                borders: Optional[grid.Borders] = None,
                passable: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Return the shortest route from `cell` to the nearest free cell that nobody blocks.

    The cells after `cell`, (K, 2) int (x, y); (0, 2) when there is none. Routes pass only
    unblocked free cells across open `borders` (`GridMap.borders`; default: every border
    between free cells); ties go to the first cell in row-major order (deterministic). When
    there is no such route, one may pass through `passable` blocked cells (Constraints.passable:
    a robot boxed in by another's moves ahead, in a corridor, walks on ahead of it).
    """
    free = np.asarray(free_mask, dtype=bool)
    goals = free & ~np.asarray(blocked, dtype=bool)
    here = np.asarray(cell, dtype=np.int64).reshape(2)
    route = _route_to_nearest(goals, goals, here, borders)
    if not len(route) and passable is not None:
        route = _route_to_nearest(goals | (free & np.asarray(passable, dtype=bool)), goals,
                                  here, borders)
    return route


def _route_to_nearest(open_mask: np.ndarray, goals: np.ndarray, here: np.ndarray,
                      borders: Optional[grid.Borders]) -> np.ndarray:
    open_mask = open_mask.copy()
    open_mask[here[1], here[0]] = True
    distances = grid.bfs_distances(open_mask, here, borders)
    candidates = (distances > 0) & goals
    if not candidates.any():
        return np.zeros((0, 2), dtype=np.int64)
    nearest = np.where(candidates, distances, np.iinfo(np.int64).max)
    goal_y, goal_x = np.unravel_index(int(np.argmin(nearest)), nearest.shape)
    return grid.bfs_path(open_mask, here, (int(goal_x), int(goal_y)), borders)[1:]


def separation_conflict(position: np.ndarray, ahead: np.ndarray, others: np.ndarray,
                        min_separation_m: float,
                        tolerance_m: float = 0.05) -> Optional[tuple]:
    """
    Return (k, distance) of the first robot `others[k]` the path `ahead` closes in on, or None.

    `position` (2,) is the robot now, `ahead` (M, 2) its next setpoints, `others` (K, 2) the
    other robots, all in metres. A conflict: the path comes within `min_separation_m` of the
    other robot and closer to it (by more than `tolerance_m`) than the robot is now. A path that
    moves away from a robot already too close is no conflict: holding would not help.
    """
    pts = np.asarray(ahead, dtype=np.float64).reshape(-1, 2)
    near = np.asarray(others, dtype=np.float64).reshape(-1, 2)
    if not len(pts) or not len(near) or min_separation_m <= 0.0:
        return None
    here = np.asarray(position, dtype=np.float64).reshape(2)
    now = np.hypot(*(near - here).T)
    coming = np.hypot(pts[None, :, 0] - near[:, None, 0],
                      pts[None, :, 1] - near[:, None, 1]).min(axis=1)
    hits = np.flatnonzero((coming < min_separation_m) & (coming < now - tolerance_m))
    if not len(hits):
        return None
    k = int(hits[0])
    return k, float(now[k])


def min_pairwise_distance(tracks: list) -> tuple:
    """
    Return (distance m, time s, (i, j)) of the closest approach of any two robots.

    `tracks` holds per robot (t (N,), xy (N, 2)), t increasing. Every robot's position is
    interpolated linearly at every sample time of the others (where both have samples), so
    robots sampled at different instants are compared at the same time. (inf, nan, None) for
    fewer than two tracks or no overlap.
    """
    best = (np.inf, np.nan, None)
    for i in range(len(tracks)):
        for j in range(i + 1, len(tracks)):
            ti, xi = (np.asarray(a, dtype=np.float64) for a in tracks[i])
            tj, xj = (np.asarray(a, dtype=np.float64) for a in tracks[j])
            if len(ti) < 1 or len(tj) < 1:
                continue
            t = np.union1d(ti, tj)
            t = t[(t >= max(ti[0], tj[0])) & (t <= min(ti[-1], tj[-1]))]
            if not len(t):
                continue
            d = np.hypot(np.interp(t, ti, xi[:, 0]) - np.interp(t, tj, xj[:, 0]),
                         np.interp(t, ti, xi[:, 1]) - np.interp(t, tj, xj[:, 1]))
            k = int(np.argmin(d))
            if d[k] < best[0]:
                best = (float(d[k]), float(t[k]), (i, j))
    return best


def setpoints_ahead(poses: np.ndarray, t: float, lookahead_s: float) -> np.ndarray:
    """
    Return the (K, 2) positions of timed poses (M, 4) (t, x, y, theta) due in [t, t + lookahead].

    The position due at `t` (interpolated) comes first, so a robot between two setpoints is
    checked from where it is asked to be now; after the last setpoint, that one alone.
    """
    arr = np.asarray(poses, dtype=np.float64).reshape(-1, 4)
    if t >= arr[-1, 0]:
        return arr[-1:, 1:3].copy()
    now = np.array([[np.interp(t, arr[:, 0], arr[:, 1]), np.interp(t, arr[:, 0], arr[:, 2])]])
    window = (arr[:, 0] > t) & (arr[:, 0] <= t + lookahead_s)
    return np.vstack([now, arr[window, 1:3]])


def resume_index(poses: np.ndarray, position: np.ndarray, t_hold: float,
                 window_s: float = 5.0) -> int:
    """
    Return the setpoint of timed poses (M, 4) to resume a held trajectory from.

    The one nearest the robot's `position` among those due within `window_s` after the hold at
    `t_hold` (the robot stops a little past the setpoint due at the hold); the latest setpoint
    when none is.
    """
    arr = np.asarray(poses, dtype=np.float64).reshape(-1, 4)
    first = int(np.searchsorted(arr[:, 0], t_hold - 1e-9))
    candidates = np.flatnonzero((arr[:, 0] >= arr[min(first, len(arr) - 1), 0])
                                & (arr[:, 0] <= t_hold + window_s))
    if not len(candidates):
        return len(arr) - 1
    here = np.asarray(position, dtype=np.float64).reshape(2)
    gaps = np.hypot(arr[candidates, 1] - here[0], arr[candidates, 2] - here[1])
    return int(candidates[int(np.argmin(gaps))])
