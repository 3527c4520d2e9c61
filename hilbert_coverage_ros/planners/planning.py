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
Planner logic: one robot's grid model of visited cells and policy roll-outs over it.

The planner node feeds it odometry cells and the shared coverage map; it gets back plans of cells,
with a completion guarantee (a BFS detour to the nearest unvisited cell whenever the policy
stops finding new cells) and the test for 'the robot left the plan'.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
import math
from typing import Optional

from hilbert_coverage_ros import env
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, GridMap, STAY
from hilbert_coverage_ros.core.hilbert import HilbertIndexer
from hilbert_coverage_ros.planners import baselines
from hilbert_coverage_ros.planners.curve_guide import curve_guided_action
from hilbert_coverage_ros.robots.keep_apart import Constraints, yield_route
import numpy as np

# Chooses one action (grid.ACTION_DELTAS index) for the robot standing at `cell` (x, y), given the
# visited mask of the model being rolled forward. An ActionSource with state along the way (a
# pointer into a cell order) exposes it as the attribute `pointer` (see RollOutState).
ActionSource = Callable[[np.ndarray, np.ndarray], int]


class PolicyActor:
    """
    An ActionSource that asks a policy (`act(obs) -> actions`, `.observation_spec`).

    Observations are built by env.build_observation with the policy's observation spec, over the
    model's visited mask, the map's reward zones and the obstacle-aware Hilbert index. The
    `agents` channel shows `other_agents` ((K, 2) x, y cells; the planner sets it to the other
    robots' cells before each roll-out, see keep_apart; empty when None).
    The curve-guided feature (when the spec has it) keeps its pointer into the Hilbert order
    across calls, as an environment agent does.
    """

    def __init__(self, policy, grid_map: GridMap, indexer: HilbertIndexer) -> None:
        """Act with `policy` on `grid_map`, whose free cells `indexer` orders."""
        self.policy = policy
        self.config = env.EnvConfig().with_observation_spec(policy.observation_spec)
        self.grid_map = grid_map
        self.indexer = indexer
        self.pointer: Optional[int] = None
        self.other_agents: Optional[np.ndarray] = None

    def observation(self, visited: np.ndarray, cell: np.ndarray) -> np.ndarray:
        """Return the policy's flat float32 observation of the robot at `cell`."""
        x, y = int(cell[0]), int(cell[1])
        curve_action = None
        if self.config.curve_action_obs:
            if self.pointer is None:
                self.pointer = int(self.indexer.rank[y, x])
            curve_action, self.pointer = curve_guided_action(
                self.grid_map.free_mask, visited, self.indexer.cells, (x, y), self.pointer)
        hilbert_index = self.indexer.index(x, y) if self.config.hilbert_index_obs else None
        return env.build_observation(
            self.config, self.grid_map.free_mask, visited, (x, y),
            reward_mask=self.grid_map.reward_mask, other_agents=self.other_agents,
            hilbert_index=hilbert_index, curve_action=curve_action)

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return the policy's action for the robot at `cell`."""
        actions = np.asarray(self.policy.act(self.observation(visited, cell)[None, :]))
        return int(actions.reshape(-1)[0])


class OrderActor:
    """
    An ActionSource without learning: follow a cell order (curve_guided_action).

    The robot moves toward the first unvisited cell at or after its pointer in the order
    (cyclically), directly or by BFS, and the pointer only moves on; it starts at the robot's
    first cell. The swarm's start cells (orchestrator.start_cells) begin each robot's own
    segment of the order, as baselines.OrderSweep assigns them.
    """

    def __init__(self, free_mask: np.ndarray, order_cells: np.ndarray) -> None:
        """Follow `order_cells` ((F, 2) x, y: every free cell of `free_mask` once)."""
        self.free_mask = np.asarray(free_mask, dtype=bool)
        self.order_cells = np.asarray(order_cells, dtype=np.int64)
        self.rank = np.full(self.free_mask.shape, -1, dtype=np.int64)
        self.rank[self.order_cells[:, 1], self.order_cells[:, 0]] = np.arange(len(order_cells))
        self.pointer: Optional[int] = None

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return the move toward the next unvisited cell of the order."""
        x, y = int(cell[0]), int(cell[1])
        if self.pointer is None:
            self.pointer = int(self.rank[y, x])
        action, self.pointer = curve_guided_action(
            self.free_mask, visited, self.order_cells, (x, y), self.pointer)
        return int(action)


class FrontierActor:
    """An ActionSource without learning: the first move toward the nearest unvisited cell."""

    def __init__(self, free_mask: np.ndarray) -> None:
        """Move over `free_mask`."""
        self.free_mask = np.asarray(free_mask, dtype=bool)

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return the first move of a BFS route to the nearest unvisited cell (stay if none)."""
        route = route_to_nearest_unvisited(self.free_mask, visited, cell)
        if not len(route):
            return STAY
        step = route[0] - np.asarray(cell, dtype=np.int64)
        return int(np.flatnonzero(np.all(ACTION_DELTAS == step, axis=1))[0])


class RandomActor:
    """An ActionSource without learning: a uniformly random action, seeded."""

    def __init__(self, seed: int) -> None:
        """Draw actions from a generator seeded with `seed`."""
        self.rng = np.random.default_rng(seed)

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return a random action."""
        return int(self.rng.integers(len(ACTION_DELTAS)))


BASELINE_PREFIX = 'baseline:'


def baseline_actor(name: str, grid_map: GridMap, indexer: HilbertIndexer,
                   seed: int = 0) -> ActionSource:
    """Return the one-robot form of a classical planner of baselines.BASELINES by name."""
    free = grid_map.free_mask
    if name == 'hilbert_sweep':
        return OrderActor(free, indexer.cells)
    if name == 'boustrophedon':
        layout = env.MapLayout(grid_map, pad=0)
        flat = baselines.boustrophedon_order(layout)
        return OrderActor(free, np.stack([flat % layout.row, flat // layout.row], axis=1))
    if name == 'frontier':
        return FrontierActor(free)
    if name == 'random':
        return RandomActor(seed)
    raise ValueError(f'policy {BASELINE_PREFIX + name!r}: unknown baseline, expected one of '
                     f'{[BASELINE_PREFIX + b for b in sorted(baselines.BASELINES)]}')


def make_actor(policy: str, grid_map: GridMap, indexer: HilbertIndexer,
               seed: int = 0) -> ActionSource:
    """
    Return the ActionSource a planner's `policy` parameter names.

    'baseline:<name>' is a classical planner (baseline_actor; `seed` seeds 'random'); anything
    else is a shipped policy's name in policies/ or a path to one (policy.load_policy; torch is
    imported only then). Inference runs on one torch thread: a planner acts on one observation
    at a time, and several planners share a machine (or, embedded, one process).
    """
    if policy.startswith(BASELINE_PREFIX):
        return baseline_actor(policy[len(BASELINE_PREFIX):], grid_map, indexer, seed)
    from hilbert_coverage_ros.policy import load_policy
    return PolicyActor(load_policy(policy, threads=1), grid_map, indexer)


@dataclass
class CoverageModel:
    """The robot's belief of which free cells are visited (its own entries and shared coverage)."""

    free_mask: np.ndarray  # bool [row, col]
    visited: np.ndarray  # bool [row, col], only ever True on free cells; change it via mark/merge
    unvisited: int = field(init=False)  # free cells not yet visited

    def __post_init__(self) -> None:
        """Count the unvisited free cells once; mark and merge keep the count."""
        self.unvisited = int(np.count_nonzero(self.free_mask & ~self.visited))

    @classmethod
    def empty(cls, free_mask: np.ndarray) -> 'CoverageModel':
        """Make a model with nothing visited over `free_mask`."""
        free = np.asarray(free_mask, dtype=bool)
        if free.ndim != 2 or not free.any():
            raise ValueError(
                f'free_mask must be a 2-D grid with a free cell, got shape {free.shape}')
        return cls(free_mask=free, visited=np.zeros_like(free))

    def is_free(self, cell: np.ndarray) -> bool:
        """Tell whether cell (x, y) lies inside the map on a free cell."""
        x, y = int(cell[0]), int(cell[1])
        height, width = self.free_mask.shape
        return 0 <= x < width and 0 <= y < height and bool(self.free_mask[y, x])

    def mark(self, cell: np.ndarray) -> bool:
        """Mark cell (x, y) visited; return True when it was a free, unvisited cell."""
        if not self.is_free(cell):
            return False
        x, y = int(cell[0]), int(cell[1])
        new = not self.visited[y, x]
        self.visited[y, x] = True
        self.unvisited -= int(new)
        return new

    def merge(self, visited_mask: np.ndarray) -> None:
        """Add cells another source (the shared coverage map) reports visited."""
        visited_mask = np.asarray(visited_mask, dtype=bool)
        if visited_mask.shape != self.free_mask.shape:
            raise ValueError(
                f'visited_mask shape {visited_mask.shape} != map shape {self.free_mask.shape}')
        self.visited |= visited_mask & self.free_mask
        self.unvisited = int(np.count_nonzero(self.free_mask & ~self.visited))

    def copy(self) -> 'CoverageModel':
        """Return an independent model; roll-outs mark cells on it, not on the original."""
        return CoverageModel(free_mask=self.free_mask, visited=self.visited.copy())


def route_to_nearest_unvisited(free_mask: np.ndarray, visited: np.ndarray,
                               start: np.ndarray) -> np.ndarray:
    """
    Shortest 4-connected route from `start` to the nearest free unvisited cell (BFS).

    Returns the cells after `start`, (K, 2) int (x, y), ending on the unvisited cell; (0, 2) when
    no unvisited cell is reachable. Among equally near cells the first in row-major order wins,
    so routes are deterministic.
    """
    distances = grid.bfs_distances(free_mask, start)
    candidates = (distances > 0) & ~np.asarray(visited, dtype=bool)
    if not candidates.any():
        return np.zeros((0, 2), dtype=np.int64)
    nearest = np.where(candidates, distances, np.iinfo(np.int64).max)
    goal_y, goal_x = np.unravel_index(int(np.argmin(nearest)), nearest.shape)
    return grid.bfs_path(free_mask, start, (int(goal_x), int(goal_y)))[1:]


@dataclass(frozen=True)
class RollOutState:
    """
    What a roll-out carries from cell to cell, recorded at every plan cell.

    The planner resumes the next roll-out from the state of the cell the robot really reached,
    so that a hypothetical future never leaks into the next plan and a policy that wastes moves
    (say, pacing between two visited cells) meets the BFS detour however often it re-plans.
    """

    pointer: Optional[int] = None  # the actor's `pointer` (None: stateless or not started)
    stalled: int = 0  # policy steps in a row that found no new cell (stall_steps: on a detour)


@dataclass
class Plan:
    """A roll-out: the cells to visit, starting with the robot's cell, and what it took."""

    cells: np.ndarray  # (K + 1, 2) int (x, y); cells[0] is the robot's cell, K <= horizon moves
    bfs_detours: int = 0  # times the completion guarantee routed to the nearest unvisited cell
    states: tuple = ()  # RollOutState on reaching each cell

    @property
    def moves(self) -> int:
        """Count the cell-to-cell moves in the plan."""
        return int(len(self.cells) - 1)


def roll_out(model: CoverageModel, start_cell: np.ndarray, choose_action: ActionSource, *,
             horizon: int, stall_steps: int, resume: RollOutState = RollOutState(),
             blocked: Optional[np.ndarray] = None) -> Plan:
    """
    Roll the policy forward over a copy of `model` from `start_cell` for up to `horizon` moves.

    An action into an obstacle or off the map leaves the robot in place, as in the environment.
    When `stall_steps` consecutive policy steps find no new cell, the plan takes the BFS route to
    the nearest unvisited cell and hands back to the policy (counted in `Plan.bfs_detours`). The
    roll-out ends early when every reachable free cell is visited. `resume` continues the state
    of an earlier roll-out (the actor's pointer is set from it when it has one). `blocked`
    (bool [row, col]) cells count as obstacles for this roll-out (other robots' cells and
    reservations, keep_apart); the start cell never is.
    """
    if horizon < 1:
        raise ValueError(f'horizon must be >= 1, got {horizon}')
    if stall_steps < 1:
        raise ValueError(f'stall_steps must be >= 1, got {stall_steps}')
    cell = np.asarray(start_cell, dtype=np.int64).reshape(2)
    if not model.is_free(cell):
        raise ValueError(f'start_cell {cell.tolist()} is not a free cell of the map')
    model = model.copy()
    if blocked is not None:
        free = model.free_mask & ~np.asarray(blocked, dtype=bool)
        free[cell[1], cell[0]] = True
        model = CoverageModel(free_mask=free, visited=model.visited)
    model.mark(cell)
    stateful = hasattr(choose_action, 'pointer')
    if stateful and resume.pointer is not None:
        choose_action.pointer = resume.pointer
    cells = [cell.copy()]
    stalled = resume.stalled
    states = [RollOutState(getattr(choose_action, 'pointer', None), stalled)]
    detours = 0
    while len(cells) - 1 < horizon and model.unvisited:
        if stalled >= stall_steps:
            route = route_to_nearest_unvisited(model.free_mask, model.visited, cell)
            if not len(route):
                break
            detours += 1
            for k, step in enumerate(route[:horizon - (len(cells) - 1)]):
                model.mark(step)
                cells.append(step.copy())
                # Mid-route a resumed roll-out carries the detour on; its end hands back.
                done = k == len(route) - 1
                states.append(RollOutState(states[-1].pointer, 0 if done else stall_steps))
            cell = cells[-1]
            stalled = states[-1].stalled
            continue
        action = int(choose_action(model.visited, cell))
        if not 0 <= action < len(ACTION_DELTAS):
            raise ValueError(f'policy action {action} is not one of 0..{len(ACTION_DELTAS) - 1}')
        target = cell + ACTION_DELTAS[action]
        if action == STAY or not model.is_free(target):
            stalled += 1
            continue
        stalled = 0 if model.mark(target) else stalled + 1
        cell = target
        cells.append(cell.copy())
        states.append(RollOutState(getattr(choose_action, 'pointer', None), stalled))
    return Plan(cells=np.array(cells, dtype=np.int64).reshape(-1, 2), bfs_detours=detours,
                states=tuple(states))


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
    progress_cell: Optional[tuple] = None  # the cell (x, y) `progress` was found for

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
    # grid.point_to_cell / cell_to_point for one point, in scalars: this runs on every odometry.
    res, (ox, oy) = float(grid_map.resolution), grid_map.origin
    x, y = float(point[0]), float(point[1])
    cx, cy = math.floor((x - ox) / res), math.floor((y - oy) / res)
    near = math.hypot(x - ((cx + 0.5) * res + ox), y - ((cy + 0.5) * res + oy)) <= settle_radius_m
    return np.array([cx, cy], dtype=np.int64), bool(near or abs(speed_mps) < stop_speed_mps)


# s, while other robots make every plan impossible, roll out again at most this often.
WAIT_RETRY_S = 0.5


@dataclass(frozen=True)
class PlanUpdate:
    """A plan to publish and why it was made."""

    cells: np.ndarray  # (K + 1, 2) int (x, y), starting at the robot's cell
    reason: str  # see replan_reason, or 'no_progress' (CoveragePlanner.update)
    bfs_detours: int  # completion-guarantee detours in this plan


class CoveragePlanner:
    """One robot's planner: keeps the grid model, decides when to plan, rolls the policy out."""

    def __init__(self, free_mask: np.ndarray, choose_action: ActionSource, *, horizon: int,
                 stall_steps: int, replan_period_s: float) -> None:
        """Plan over `free_mask` with `choose_action`; see roll_out and replan_reason."""
        if not replan_period_s > 0.0:
            raise ValueError(f'replan_period_s must be > 0, got {replan_period_s}')
        self.model = CoverageModel.empty(free_mask)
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

    def observe_cell(self, cell: np.ndarray, settled: bool = True) -> None:
        """
        Record the robot's cell from odometry; cells off the free map are ignored.

        `settled` (see `locate`) says the robot is at its cell's centre or stopped: only then
        may a plan that restarts motion from the cell centre replace one still being executed.
        """
        cell = np.asarray(cell, dtype=np.int64).reshape(2)
        if self.model.is_free(cell):
            self.model.mark(cell)
            self.cell = cell
        self.settled = bool(settled)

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
        without progress over a whole period it is published ('no_progress'). Periodic and
        end-of-plan re-plans wait until the robot is settled; leaving the plan re-plans at once.
        """
        if self.cell is None or self.complete:
            return None
        reason = replan_reason(self.plan, self.cell, now_s, self.replan_period_s)
        blocked = None
        if keep_apart is not None:
            blocked = keep_apart.blocked
            ahead = self.plan.remaining[1:]
            if reason is None and len(ahead) and blocked[ahead[:, 1], ahead[:, 0]].any():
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
        if plan.moves == 0 and keep_apart is not None and keep_apart.must_yield:
            route = yield_route(self.model.free_mask, blocked, self.cell)
            plan = Plan(cells=np.vstack([self.cell[None, :], route]),
                        states=(resume,) * (len(route) + 1))
        if plan.moves == 0:
            if keep_apart is not None and self.waiting_since is None:
                self.waiting_since = now_s
            return None
        if reason == 'period':
            if plans_agree(self.plan.remaining, plan.cells) and (
                    self.plan.progress > self.plan.progress_at_stamp):
                self.plan.stamp_s = now_s
                self.plan.progress_at_stamp = self.plan.progress
                return None
            if plans_agree(self.plan.remaining, plan.cells):
                reason = 'no_progress'  # stopped on the plan (a watchdog stop, say): resend
        self.plan = PlanInForce(cells=plan.cells, states=plan.states, progress=0, stamp_s=now_s)
        self.waiting_since = None
        self.bfs_detours += plan.bfs_detours
        self.plans_published += 1
        return PlanUpdate(cells=plan.cells, reason=reason, bfs_detours=plan.bfs_detours)
