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
One robot's planner: it decides when to re-plan and rolls its action source out over its model.

The planner node feeds it odometry cells and the shared coverage map; it gets back plans of
cells (rollout.roll_out) and the test for 'the robot left the plan'.
"""

import dataclasses
from dataclasses import dataclass, field
import math
from typing import Optional

from hilbert_coverage_ros.core.grid import Borders, GridMap, point_cell
from hilbert_coverage_ros.planners.base import ActionSource
from hilbert_coverage_ros.planners.rollout import CoverageModel, Plan, roll_out, RollOutState
from hilbert_coverage_ros.robots.keep_apart import Constraints, yield_route
import numpy as np


def progress_on_plan(plan_cells: np.ndarray, progress: int, cell: np.ndarray) -> Optional[int]:
    """
    Index of the robot's `cell` along the plan, never going back; None when it left the plan.

    `progress` is the index reached so far. The robot passes cells one at a time, so the cell at
    `progress` or the next one match first; the cell before `progress` still counts as on the
    plan (odometry flickering across a cell border does not trigger a re-plan); otherwise the
    first match further on (a gap in odometry) is taken.
    """
    cell = np.asarray(cell, dtype=np.int64).reshape(2)
    same = np.all(plan_cells == cell, axis=1)
    for index in (progress, progress + 1):
        if index < len(plan_cells) and same[index]:
            return index
    if progress >= 1 and same[progress - 1]:
        return progress
    hits = np.flatnonzero(same[progress + 2:])
    return progress + 2 + int(hits[0]) if len(hits) else None


def plans_agree(remaining: np.ndarray, new: np.ndarray) -> bool:
    """
    Tell whether the `new` plan keeps the `remaining` part of the plan in force.

    Both start at the robot's cell; they agree when one is a prefix of the other, in which case
    re-publishing would only restart the motion the robot is already executing.
    """
    overlap = min(len(remaining), len(new))
    return overlap > 0 and bool(np.array_equal(remaining[:overlap], new[:overlap]))


@dataclass
class PlanInForce:
    """The plan being executed and how far along it the robot is."""

    cells: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    states: tuple = ()  # RollOutState at each cell (Plan.states)
    progress: int = 0  # index into cells of the robot's latest cell
    stamp_s: float = -np.inf  # when it was published or last confirmed by a periodic re-plan
    progress_at_stamp: int = 0  # progress at stamp_s
    moved_since_stamp: bool = False  # the robot was seen driving or turning since stamp_s
    progress_cell: Optional[tuple] = None  # the cell (x, y) `progress` was found for
    # A yield route on ahead through other robots' moves (keep_apart.Constraints.passable):
    # only cells blocked and not passable ahead replace it.
    yielding: bool = False

    @property
    def remaining(self) -> np.ndarray:
        """Return the cells still ahead, starting with the robot's cell."""
        return self.cells[self.progress:]


def replan_reason(plan: PlanInForce, cell: np.ndarray, now_s: float,
                  replan_period_s: float) -> Optional[str]:
    """
    Why the planner should plan now: 'no_plan', 'left_plan', 'plan_done', 'period', or None.

    Updates `plan.progress` from the robot's `cell` as a side effect.
    """
    if not len(plan.cells):
        return 'no_plan'
    here = (int(cell[0]), int(cell[1]))
    if here != plan.progress_cell:  # the progress only changes with the cell
        progress = progress_on_plan(plan.cells, plan.progress, cell)
        if progress is None:
            return 'left_plan'
        plan.progress, plan.progress_cell = progress, here
    if plan.progress >= len(plan.cells) - 1:
        return 'plan_done'
    if now_s - plan.stamp_s >= replan_period_s:
        return 'period'
    return None


def locate(point: np.ndarray, speed_mps: float, grid_map: GridMap, settle_radius_m: float,
           stop_speed_mps: float) -> tuple:
    """
    Return (cell (x, y), settled) of a map-frame position.

    Settled: within `settle_radius_m` of the cell centre, or moving slower than `stop_speed_mps`
    (so a robot that stopped off-centre, say after a watchdog stop, still gets a new plan).
    """
    # In scalars (grid.point_cell): this runs on every odometry.
    res, (ox, oy) = float(grid_map.resolution), grid_map.origin
    x, y = float(point[0]), float(point[1])
    cx, cy = point_cell(x, y, res, grid_map.origin)
    near = math.hypot(x - ((cx + 0.5) * res + ox), y - ((cy + 0.5) * res + oy)) <= settle_radius_m
    return np.array([cx, cy], dtype=np.int64), bool(near or abs(speed_mps) < stop_speed_mps)


# s, while other robots make every plan impossible, roll out again at most this often.
WAIT_RETRY_S = 0.5


@dataclass(frozen=True)
class PlanUpdate:
    """A plan to publish and why it was made."""

    cells: np.ndarray  # (K + 1, 2) int (x, y), starting at the robot's cell
    reason: str  # see replan_reason, or 'no_progress' (RobotPlanner.update)
    bfs_detours: int  # completion-guarantee detours in this plan


class RobotPlanner:
    """One robot's planner: keeps the grid model, decides when to plan, rolls the policy out."""

    def __init__(self, free_mask: np.ndarray, choose_action: ActionSource, *, horizon: int,
                 stall_steps: int, replan_period_s: float,
                 borders: Optional[Borders] = None) -> None:
        """
        Plan over `free_mask` with `choose_action`; see roll_out and replan_reason.

        Plans cross only the open `borders` (`GridMap.borders`; default: every border between
        two free cells).
        """
        if not replan_period_s > 0.0:
            raise ValueError(f'replan_period_s must be > 0, got {replan_period_s}')
        self.model = CoverageModel.empty(free_mask, borders)
        self.choose_action = choose_action
        self.horizon = int(horizon)
        self.stall_steps = int(stall_steps)
        self.replan_period_s = float(replan_period_s)
        self.plan = PlanInForce()
        self.cell: Optional[np.ndarray] = None  # latest free cell the robot stood in
        self.settled = True
        self.bfs_detours = 0  # completion-guarantee detours in published plans, in total
        self.plans_published = 0
        self.waiting_since: Optional[float] = None  # s, since a plan was due and none possible
        self.last_attempt_s = -np.inf  # s, the latest roll-out

    def waited_s(self, now_s: float) -> float:
        """Return how long a due plan has been impossible (other robots in the way), else 0."""
        return 0.0 if self.waiting_since is None else now_s - self.waiting_since

    @property
    def idle(self) -> bool:
        """Tell whether the robot has no move left on a plan (none yet, or at its end)."""
        return self.plan.progress >= len(self.plan.cells) - 1

    def observe_cell(self, cell: np.ndarray, settled: bool = True,
                     moving: Optional[bool] = None) -> None:
        """
        Record the robot's cell from odometry; cells off the free map are ignored.

        `settled` (see `locate`) says the robot is at its cell's centre or stopped: only then
        may a plan that restarts motion from the cell centre replace one still being executed.
        `moving` (default: not settled) says it drives or turns: progress on the plan in force.
        """
        cell = np.asarray(cell, dtype=np.int64).reshape(2)
        if self.model.is_free(cell):
            self.model.mark(cell)
            self.cell = cell
        self.settled = bool(settled)
        if (not self.settled) if moving is None else moving:
            self.plan.moved_since_stamp = True

    def take_over(self, pointer: int) -> None:
        """
        Sweep on from `pointer` in the source's order (partition.robot_share: robots lost).

        The plan in force runs on, but its states carry the new pointer and its period is over,
        so the next roll-out (once the robot is settled) starts from the pointer.
        """
        self.choose_action.pointer = int(pointer)
        self.plan.states = tuple(dataclasses.replace(state, pointer=int(pointer))
                                 for state in self.plan.states)
        self.plan.stamp_s = -np.inf

    def observe_coverage(self, visited_mask: np.ndarray) -> None:
        """Merge the shared coverage map's visited cells into the model."""
        self.model.merge(visited_mask)

    @property
    def complete(self) -> bool:
        """Tell whether the model has every free cell visited."""
        return self.model.unvisited == 0

    def update(self, now_s: float,
               keep_apart: Optional[Constraints] = None) -> Optional[PlanUpdate]:
        """
        Return a new plan to publish at `now_s`, or None when the plan in force stands.

        With `keep_apart` (keep_apart.plan_constraints) roll-outs avoid its blocked cells and
        see the other robots; a plan in force whose cells ahead became blocked is replaced
        ('blocked'), a robot that must yield gets a plan out of the way ('yield': the
        roll-out, else keep_apart.yield_route), and a due plan that is impossible starts the
        wait (`waited_s`) that makes the robot impatient.

        A periodic re-plan that only extends the plan in force is not published while the robot
        progresses along it (it keeps executing without a restart), but it restarts the period;
        progress is a new cell of the plan or motion (a robot walking rest-to-rest steps may
        need longer than a period per cell). A robot that stood still on the plan for a whole
        period (a watchdog stop, say) gets it again ('no_progress'). Periodic and
        end-of-plan re-plans wait until the robot is settled; leaving the plan re-plans at once.
        """
        if self.cell is None or self.complete:
            return None
        reason = replan_reason(self.plan, self.cell, now_s, self.replan_period_s)
        blocked = None
        if keep_apart is not None:
            blocked = keep_apart.blocked
            ahead = self.plan.remaining[1:]
            closed = blocked[ahead[:, 1], ahead[:, 0]]
            if self.plan.yielding and keep_apart.passable is not None:
                closed &= ~keep_apart.passable[ahead[:, 1], ahead[:, 0]]
            if reason is None and closed.any():
                reason = 'blocked'
            if reason is None and keep_apart.must_yield and self.idle:
                reason = 'yield'
            if hasattr(self.choose_action, 'other_agents'):
                self.choose_action.other_agents = keep_apart.others
        if reason is None or (reason in ('period', 'plan_done', 'blocked', 'yield')
                              and not self.settled):
            return None
        if self.waiting_since is not None and now_s - self.last_attempt_s < WAIT_RETRY_S:
            return None  # other robots in the way: try again shortly, not on every odometry
        self.last_attempt_s = now_s
        # Resume from where the robot really is along the plan in force.
        resume = self.plan.states[self.plan.progress] if self.plan.states else RollOutState()
        plan = roll_out(self.model, self.cell, self.choose_action, horizon=self.horizon,
                        stall_steps=self.stall_steps, resume=resume, blocked=blocked)
        yielding = False
        if plan.moves == 0 and keep_apart is not None and keep_apart.must_yield:
            route = yield_route(self.model.free_mask, blocked, self.cell, self.model.borders,
                                keep_apart.passable)
            plan = Plan(cells=np.vstack([self.cell[None, :], route]),
                        states=(resume,) * (len(route) + 1))
            yielding = bool(blocked[route[:, 1], route[:, 0]].any())
        if plan.moves == 0:
            if keep_apart is not None and self.waiting_since is None:
                self.waiting_since = now_s
            return None
        if reason == 'period':
            if plans_agree(self.plan.remaining, plan.cells) and (
                    self.plan.progress > self.plan.progress_at_stamp
                    or self.plan.moved_since_stamp):
                self.plan.stamp_s = now_s
                self.plan.progress_at_stamp = self.plan.progress
                self.plan.moved_since_stamp = False
                return None
            if plans_agree(self.plan.remaining, plan.cells):
                reason = 'no_progress'  # stopped on the plan (a watchdog stop, say): resend
        self.plan = PlanInForce(cells=plan.cells, states=plan.states, progress=0, stamp_s=now_s,
                                yielding=yielding)
        self.waiting_since = None
        self.bfs_detours += plan.bfs_detours
        self.plans_published += 1
        return PlanUpdate(cells=plan.cells, reason=reason, bfs_detours=plan.bfs_detours)
