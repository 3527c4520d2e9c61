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
`CoverageCore`: B coverage environments of N agents each, simulated together with array operations.

**Actions**: ``grid.ACTION_DELTAS`` (0 N +y, 1 S -y, 2 E +x, 3 W -x, 4 stay).

**Moves and collisions** (all agents move simultaneously): a move into an obstacle, outside the map
or across a closed border (`GridMap.open_east` / `open_north`; the one move rule,
`core.grid.open_moves`) is blocked. Among agents moving into the same cell the lowest agent index
wins; the others stay. Two agents trading places (a swap) both stay. A move into a cell whose
occupant stays (for any of these reasons, resolved to a fixed point) is cancelled too. Agents may
follow one another, including round a cycle of three or more. So no two agents ever share a cell.
Every move that does not happen earns the blocked penalty.

**Reward** per agent and step (``EnvConfig``): ``-step_cost``; ``-blocked_penalty`` for a move
that did not happen; ``+new_cell_reward`` for entering a cell no agent visited before;
``+reward_zone_reward`` for the first visit of a reward-zone cell; with ``hilbert_shaping``, plus
``shaping_gamma * Phi(h') - Phi(h)``, ``Phi(h) = shaping_alpha * h`` (h, h' the normalised
Hilbert index before and after the step; `hilbert_shaping`); plus ``curve_bonus`` (the paper's
binary r_h) when the agent's rank along the order rises by exactly one (it entered the next cell
of the curve; `curve_bonus`). Start cells count as visited at
step 0 (their reward zones are spent, without reward).

**Visits** (docs/design.md), counted by one `core.visits.VisitCounter` (each env one of its
robots): each entry into a cell counts one visit; a start cell counts once; stay adds none.
`first_visit_times` gives the step of a cell's first entry (0 for start cells, -1 never). An
episode terminates when every free cell is visited and is truncated at the horizon (default
``ceil(2 F / N)`` steps for F free cells, the evaluation horizon). Observations are laid out as
`env.observation` describes; the curve-guided action is `planners.curve_guide`'s.
"""

from collections.abc import Sequence
from typing import Optional

from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, GridMap
from hilbert_coverage_ros.core.visits import VisitCounter
from hilbert_coverage_ros.env.config import CHANNELS, EnvConfig, evaluation_horizon, \
    generated_map, HILBERT_BITS, NUM_ACTIONS
from hilbert_coverage_ros.env.layout import (AGENT_BIT, gather_window, MapLayout, REWARD_BIT,
                                             VISITED_BIT, window_offsets)
from hilbert_coverage_ros.env.observation import hilbert_bits
from hilbert_coverage_ros.planners.curve_guide import CurveGuide
import numpy as np


def hilbert_shaping(h: np.ndarray, h_next: np.ndarray, gamma: float,
                    alpha: float) -> np.ndarray:
    """
    Potential-based shaping gamma * Phi(h') - Phi(h), Phi(h) = alpha * h (Ng et al.; Sec. IV-C).

    `h`, `h_next` are the normalised Hilbert indices (in [0, 1]) of the cells before and after
    the step; the result has their dtype (float32 in the core).
    """
    return gamma * alpha * h_next - alpha * h


def curve_bonus(rank: np.ndarray, rank_next: np.ndarray, bonus: float) -> np.ndarray:
    """
    Return the paper's binary r_h (Sec. IV-C): `bonus` where rank_next == rank + 1, else 0.

    `rank`, `rank_next` are the positions along the obstacle-aware Hilbert order of the cells
    before and after the step.
    """
    return np.where(np.asarray(rank_next) == np.asarray(rank) + 1, np.float32(bonus),
                    np.float32(0.0)).astype(np.float32)


def _action_deltas(row: int) -> np.ndarray:
    """Flat-index offset of each action on a grid with row stride `row`."""
    return (ACTION_DELTAS[:, 1] * row + ACTION_DELTAS[:, 0]).astype(np.int64)


class CoverageCore:
    """
    B coverage environments of N agents each, stepped together with array operations.

    State is kept in flat arrays over all envs' padded grids (env b owns flat cells
    ``b * cells_per_env ... (b + 1) * cells_per_env``; the padding is ``view_size // 2`` cells of
    obstacle). Public arrays: ``pos`` (B * N,) flat cell of each agent (slot ``b * N + i``),
    ``moves`` (B * cells_per_env * NUM_ACTIONS,) the allowed moves (`can_move`),
    ``counter`` (the `VisitCounter` of all envs' cells, env b its robot b; see `visits`,
    `visit_counts`, `first_visit_times`, `covered`, `total_visits`), ``t`` (B,) steps taken,
    ``horizon``, ``free_count``, ``done`` (B,) finished and frozen (only without auto-reset).

    `step(actions)` takes (B, N) actions and returns ``(obs, rewards, terminated, truncated,
    info)``: obs (B, N, width) float32, rewards (B, N) float32, terminated / truncated (B,) bool.
    With ``auto_reset`` the envs that ended are reset inside the step (obs are then those of the
    new episode) and ``info['final']`` holds, for those envs, ``env_ids``, ``observation``
    (K, N, width), ``coverage_ratio``, ``redundancy``, ``coverage_time`` (steps),
    ``episode_return`` (team sum), ``episode_length`` and ``terminated``. Without it, ended envs
    freeze: their agents stay, their rewards are 0, ``done`` stays set until `reset`.
    """

    def __init__(self, config: EnvConfig, num_envs: int = 1, seed: int = 0,
                 maps: Optional[Sequence[GridMap]] = None) -> None:
        """Build the envs on `maps` (a pool cycled through), else config.map_yaml or generated."""
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f'num_envs must be an integer >= 1, got {num_envs!r}')
        if maps is None and config.map_yaml:
            maps = [map_files.load_map(config.map_yaml)]
            height, width = maps[0].free_mask.shape
            config = config.replace(width=width, height=height)
        self.config = config
        self.num_envs = int(num_envs)
        self.num_agents = int(config.num_agents)
        self.pad = config.view_size // 2
        if maps is None:
            pool = config.map_pool or self.num_envs
            maps = [generated_map(config, j, config.map_seed + j) for j in range(pool)]
        maps = list(maps)
        if not maps:
            raise ValueError('maps must hold at least one GridMap')
        shape = (config.height, config.width)
        for j, m in enumerate(maps):
            if np.shape(m.free_mask) != shape:
                raise ValueError(f'maps[{j}] has shape {np.shape(m.free_mask)}, but the config '
                                 f'has (height, width) = {shape}')
            free = int(np.count_nonzero(m.free_mask))
            if free == 0:
                raise ValueError(f'maps[{j}] has no free cell')
            if self.num_agents > free:
                raise ValueError(f'num_agents={self.num_agents} exceeds the {free} free cells '
                                 f'of maps[{j}]')
        self.pool = [MapLayout(m, self.pad) for m in maps]
        first = self.pool[0]
        self.height, self.width = first.height, first.width
        self.row, self.cells_per_env = first.row, first.size
        self.max_free = max(layout.free_count for layout in self.pool)
        b, n, s = self.num_envs, self.num_agents, self.cells_per_env
        self.layouts = [self.pool[i % len(self.pool)] for i in range(b)]
        self.episodes = np.zeros(b, dtype=np.int64)  # episodes started per env
        self.rng = np.random.default_rng(seed)
        self.slot_env = np.repeat(np.arange(b, dtype=np.int64), n)
        self.offsets = window_offsets(config.view_size, self.row)
        self.deltas = _action_deltas(self.row)
        self.obstacle = np.ones(b * s, dtype=np.uint8)
        self.moves = np.zeros(b * s * NUM_ACTIONS, dtype=bool)
        self.state = np.zeros(b * s, dtype=np.uint8)
        self.counter = VisitCounter(b * s, robots=b, time_dtype=np.int64,  # times in steps
                                    in_time_order=True)
        self.occupant = np.full(b * s, -1, dtype=np.int64)
        self.hindex = np.zeros(b * s, dtype=np.float32)
        self.rank = np.full(b * s, -1, dtype=np.int64)  # position along the order, -1 blocked
        self.component = np.zeros(b * s, dtype=np.int32)
        self.pos = np.zeros(b * n, dtype=np.int64)
        self.t = np.zeros(b, dtype=np.int64)
        self.horizon = np.zeros(b, dtype=np.int64)
        self.free_count = np.zeros(b, dtype=np.int64)
        self.last_new = np.zeros(b, dtype=np.int64)  # step of the latest first entry
        self.episode_return = np.zeros(b, dtype=np.float64)
        self.done = np.zeros(b, dtype=bool)
        self._claim = np.full(b * s, np.iinfo(np.int64).max, dtype=np.int64)
        self.guide = CurveGuide(self)
        self._guide_cache = None
        self.reset()

    # ----------------------------------------------------------------- episodes

    def reset(self, env_ids: Optional[np.ndarray] = None,
              starts: Optional[np.ndarray] = None) -> np.ndarray:
        """
        Start new episodes in `env_ids` (default all); return all observations.

        `starts`, (len(env_ids), N, 2) (x, y) distinct free cells, overrides the start rule.
        """
        env_ids = np.arange(self.num_envs) if env_ids is None else np.asarray(env_ids, np.int64)
        self._reset_envs(env_ids, starts)
        return self.observations()

    def _reset_envs(self, env_ids: np.ndarray, starts_xy: Optional[np.ndarray] = None) -> None:
        n, s, cfg = self.num_agents, self.cells_per_env, self.config
        for j, b in enumerate(env_ids.tolist()):
            layout = self.pool[(b + self.episodes[b] * self.num_envs) % len(self.pool)]
            self.episodes[b] += 1
            self.layouts[b] = layout
            cells = slice(b * s, (b + 1) * s)
            self.obstacle[cells] = layout.obstacle_pad
            self.moves[b * s * NUM_ACTIONS:(b + 1) * s * NUM_ACTIONS] = layout.moves_pad
            self.state[cells] = layout.obstacle_pad | (layout.reward_pad * REWARD_BIT)
            self.counter.reset(cells, b)
            self.occupant[cells] = -1
            self.hindex[cells] = layout.hindex_pad
            self.rank[cells] = layout.rank_pad
            self.component[cells] = layout.component
            f = layout.free_count
            if starts_xy is not None:
                cells = np.asarray(starts_xy, dtype=np.int64)[j].reshape(-1, 2)
                inside = ((cells >= 0).all() and (cells[:, 0] < layout.width).all()
                          and (cells[:, 1] < layout.height).all())
                starts = layout.cell_lin(cells) if inside else np.zeros(0, dtype=np.int64)
                if len(starts) != n or len(set(starts.tolist())) != n \
                        or not layout.free_pad[starts].all():
                    raise ValueError(f'starts for env {b} must be {n} distinct free cells, got '
                                     f'{np.asarray(starts_xy)[j].tolist()}')
            elif cfg.start == 'hilbert':
                starts = layout.order[(np.arange(n) * f) // n]
            else:
                starts = self.rng.choice(layout.order, size=n, replace=False)
            starts = starts + b * s
            self.pos[b * n:(b + 1) * n] = starts
            self.occupant[starts] = np.arange(b * n, (b + 1) * n)
            self.state[starts] = (self.state[starts] | AGENT_BIT | VISITED_BIT) & ~REWARD_BIT
            self.counter.enter(starts, 0, b)  # start cells count once, at step 0
            self.free_count[b] = f
            self.horizon[b] = cfg.horizon or evaluation_horizon(f, n)
            self.last_new[b] = 0
            self.t[b] = 0
            self.episode_return[b] = 0.0
            self.done[b] = False
        self.guide.reset(env_ids)
        self._guide_cache = None

    # --------------------------------------------------------------------- step

    def step(self, actions: np.ndarray) -> tuple:
        """Advance every env one step with `actions` (B, N) ints (see the class docstring)."""
        b, n = self.num_envs, self.num_agents
        act = np.asarray(actions).reshape(-1)
        if act.shape[0] != b * n:
            raise ValueError(f'actions must have shape ({b}, {n}), got {np.shape(actions)}')
        if act.dtype.kind not in 'iu':
            raise ValueError(f'actions must be integers, got dtype {act.dtype}')
        if act.size and (act.min() < 0 or act.max() >= NUM_ACTIONS):
            raise ValueError(f'actions must be in 0..{NUM_ACTIONS - 1}, got {act.min()}..'
                             f'{act.max()}')
        cfg = self.config
        pos = self.pos
        move = self.deltas[act]
        frozen = self.done.any()
        if frozen:
            move[self.done[self.slot_env]] = 0
        target = pos + move
        wants = move != 0
        moving = wants & self.can_move(pos, act)
        mv = np.flatnonzero(moving)
        tgt = target[mv]
        # Contention: the lowest slot moving into a cell wins it.
        np.minimum.at(self._claim, tgt, mv)
        alive = self._claim[tgt] == mv
        self._claim[tgt] = np.iinfo(np.int64).max
        # Swaps, then moves into the cell of an agent that stays, to a fixed point.
        occ = self.occupant[tgt]
        has_occ = occ >= 0
        occ_slot = np.where(has_occ, occ, 0)
        moves_now = np.zeros(b * n, dtype=bool)
        moves_now[mv] = alive
        alive &= ~(has_occ & moves_now[occ_slot] & (target[occ_slot] == pos[mv]))
        moves_now[mv] = alive
        while True:
            stuck = alive & has_occ & ~moves_now[occ_slot]
            if not stuck.any():
                break
            alive &= ~stuck
            moves_now[mv] = alive
        movers = mv[alive]
        old, new = pos[movers], target[movers]
        before = self.state[new]
        self.occupant[old] = -1
        self.state[old] &= ~AGENT_BIT
        self.occupant[new] = movers
        self.state[new] = (before | AGENT_BIT | VISITED_BIT) & ~REWARD_BIT
        zone = (before & REWARD_BIT) != 0
        active = ~self.done
        self.t += active
        mover_env = self.slot_env[movers]
        covered_before = self.covered.copy()
        fresh = self.counter.enter(new, self.t[mover_env], mover_env, check=False)
        h_before = self.hindex[pos] if cfg.hilbert_shaping else None
        rank_before = self.rank[pos] if cfg.curve_bonus else None
        pos[movers] = new
        reward = np.full(b * n, -cfg.step_cost, dtype=np.float32)
        reward[wants & ~moves_now] -= cfg.blocked_penalty
        reward[movers[fresh]] += cfg.new_cell_reward
        reward[movers[zone]] += cfg.reward_zone_reward
        if cfg.hilbert_shaping:
            reward += hilbert_shaping(h_before, self.hindex[pos], cfg.shaping_gamma,
                                      cfg.shaping_alpha)
        if cfg.curve_bonus:
            reward += curve_bonus(rank_before, self.rank[pos], cfg.curve_bonus)
        if frozen:
            reward[self.done[self.slot_env]] = 0.0
        self.last_new = np.where(self.covered > covered_before, self.t, self.last_new)
        rewards = reward.reshape(b, n)
        self.episode_return += rewards.sum(axis=1)
        terminated = active & (self.covered == self.free_count)
        truncated = active & ~terminated & (self.t >= self.horizon)
        self._guide_cache = None
        info = {}
        obs = self.observations()
        ended = np.flatnonzero(terminated | truncated)
        if ended.size:
            if cfg.auto_reset:
                final = self.episode_stats(ended)
                final['observation'] = obs[ended].copy()
                final['terminated'] = terminated[ended]
                info['final'] = final
                self._reset_envs(ended)
                obs[ended] = self.observations(ended)
            else:
                self.done[ended] = True
        return obs, rewards, terminated, truncated, info

    def episode_stats(self, env_ids: Optional[np.ndarray] = None) -> dict:
        """Coverage ratio, redundancy, coverage time (steps), return, length of `env_ids`."""
        ids = np.arange(self.num_envs) if env_ids is None else np.asarray(env_ids, np.int64)
        return {'env_ids': ids,
                'coverage_ratio': self.covered[ids] / self.free_count[ids],
                'redundancy': self.total_visits[ids] / self.covered[ids],
                'coverage_time': self.last_new[ids].astype(np.float64),
                'episode_return': self.episode_return[ids].copy(),
                'episode_length': self.t[ids].copy()}

    # -------------------------------------------------------------- observation

    def observations(self, env_ids: Optional[np.ndarray] = None) -> np.ndarray:
        """Observations, (len(env_ids) or B, N, width) float32 (layout: env.observation)."""
        cfg = self.config
        n = self.num_agents
        if env_ids is None:
            pos, envs = self.pos, self.num_envs
        else:
            envs = len(env_ids)
            pos = self.pos.reshape(self.num_envs, n)[env_ids].reshape(-1)
        obs = np.empty((envs * n, cfg.observation_width), dtype=np.float32)
        gather_window(self.state, pos, self.offsets, obs)
        col = len(CHANNELS) * len(self.offsets)
        if cfg.hilbert_index_obs:
            obs[:, col] = self.hindex[pos]
            col += 1
        if cfg.hilbert_bits_obs:
            obs[:, col:col + HILBERT_BITS] = hilbert_bits(self.hindex[pos])
            col += HILBERT_BITS
        if cfg.curve_action_obs:
            guided = self.curve_guided_actions()
            if env_ids is not None:
                guided = guided[env_ids]
            obs[:, col:col + NUM_ACTIONS] = np.eye(NUM_ACTIONS, dtype=np.float32)[
                guided.reshape(-1)]
        return obs.reshape(envs, n, -1)

    def robots_lost(self, lost: np.ndarray, env_ids: np.ndarray) -> None:
        """
        Hear from the monitor of agents `lost` ((B, N) bool, all so far) in envs `env_ids`.

        They stay where they stopped: routes and components of those envs (`layouts`,
        `component`) leave their cells out until the next reset, and the curve guide cuts
        what is left among the others (CurveGuide.resplit).
        """
        n, s = self.num_agents, self.cells_per_env
        for b in np.asarray(env_ids, dtype=np.int64).tolist():
            fallen = self.pos[b * n + np.flatnonzero(lost[b])] - b * s
            self.layouts[b] = self.layouts[b].without_cells(fallen)
            self.component[b * s:(b + 1) * s] = self.layouts[b].component
        self.guide.resplit(lost, env_ids)
        self._guide_cache = None

    def curve_guided_actions(self) -> np.ndarray:
        """Curve-guided action of every agent, (B, N) int64 (cached until the next step)."""
        if self._guide_cache is None:
            self._guide_cache = self.guide.actions()
        return self._guide_cache

    # ------------------------------------------------------------------ views

    def can_move(self, flat: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Tell whether each action from flat cells (broadcast) is allowed (the move rule)."""
        return self.moves[flat * NUM_ACTIONS + actions]

    def is_visited(self, flat: np.ndarray) -> np.ndarray:
        """Tell whether flat cells (any shape) have been visited by any agent."""
        return (self.state[flat] & VISITED_BIT) != 0

    def _unpad(self, flat: np.ndarray) -> np.ndarray:
        p = self.pad
        grids = flat.reshape(self.num_envs, self.height + 2 * p, self.row)
        return grids[:, p:p + self.height, p:p + self.width]

    @property
    def visits(self) -> np.ndarray:
        """Visits per flat cell, (B * cells_per_env,) int64 (the counter's)."""
        return self.counter.visits

    @property
    def covered(self) -> np.ndarray:
        """Cells visited per env, (B,) int64 (the counter's first entries of env b)."""
        return self.counter.robot_first_visits

    @property
    def total_visits(self) -> np.ndarray:
        """Visits per env, (B,) int64 (the counter's entries of env b)."""
        return self.counter.robot_visits

    def visit_counts(self) -> np.ndarray:
        """Visits per cell, (B, H, W) int64 (a view)."""
        return self._unpad(self.visits)

    def first_visit_times(self) -> np.ndarray:
        """Step of each cell's first entry, (B, H, W) int64, -1 never."""
        return self._unpad(np.where(self.counter.visited, self.counter.first_entry, -1))

    def free_masks(self) -> np.ndarray:
        """Free cells of each env's current map, (B, H, W) bool."""
        return self._unpad(self.obstacle) == 0

    def visited_masks(self) -> np.ndarray:
        """Cells visited by any agent, (B, H, W) bool."""
        return self._unpad(self.state & VISITED_BIT) != 0

    def positions(self) -> np.ndarray:
        """Agent cells, (B, N, 2) int64 (x, y)."""
        local = self.pos - self.slot_env * self.cells_per_env
        y, x = np.divmod(local, self.row)
        return np.stack([x - self.pad, y - self.pad], axis=1).reshape(
            self.num_envs, self.num_agents, 2)
