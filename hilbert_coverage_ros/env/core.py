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
Multi-robot grid coverage: a batched numpy core (B envs x N agents) and a PettingZoo wrapper.

**Observation** of one agent, float32, flat, ``width = 4 * V * V + extras`` (V = ``view_size``,
default 5): first the egocentric window, channel-major ``[channel, row, col]``
(index ``c * V * V + r * V + k``), a crop of the map centred on the agent in the map's own
orientation (window row ``r`` is map row ``y + r - V // 2``, column ``k`` is ``x + k - V // 2``;
not rotated). Channels, each 0.0 / 1.0:

0. ``obstacle``: obstacle or outside the map;
1. ``visited``: visited by any agent (the shared coverage grid);
2. ``agents``: another agent stands there (the centre is always 0);
3. ``reward``: a reward-zone cell nobody has visited yet.

Then the optional extras, in this order: ``hilbert_index`` (1 value, the normalised position of
the agent's cell in the obstacle-aware Hilbert order, in [0, 1];
``EnvConfig.hilbert_index_obs``) and ``curve_action`` (5 values, one-hot of the curve-guided
action; ``EnvConfig.curve_action_obs``).
``EnvConfig.observation_spec()`` describes the layout for policy files.

**Actions**: ``grid.ACTION_DELTAS`` (0 N +y, 1 S -y, 2 E +x, 3 W -x, 4 stay).

**Moves and collisions** (all agents move simultaneously): a move into an obstacle or outside
the map is blocked. Among agents moving into the same cell the lowest agent index wins; the
others stay. Two agents trading places (a swap) both stay. A move into a cell whose occupant
stays (for any of these reasons, resolved to a fixed point) is cancelled too. Agents may follow
one another, including round a cycle of three or more. So no two agents ever share a cell. Every
move that does not happen earns the blocked penalty.

**Reward** per agent and step (``EnvConfig``): ``-step_cost``; ``-blocked_penalty`` for a move
that did not happen; ``+new_cell_reward`` for entering a cell no agent visited before;
``+reward_zone_reward`` for the first visit of a reward-zone cell; with ``hilbert_shaping``, plus
``shaping_gamma * Phi(h') - Phi(h)``, ``Phi(h) = shaping_alpha * h`` (h, h' the normalised
Hilbert index before and after the step). Start cells count as visited at step 0 (their reward
zones are spent, without reward).

**Visits** (DESIGN.md): each entry into a cell counts one visit; a start cell counts once; stay
adds none. ``first_visit`` holds the step of a cell's first entry (0 for start cells, -1 never).
An episode terminates when every free cell is visited and is truncated at the horizon
(default ``ceil(2 F / N)`` steps for F free cells, the evaluation horizon).

**Curve-guided action** (``CoverageCore.curve_guided_actions``): each agent keeps a pointer
into the obstacle-aware Hilbert order, starting at its start cell, and moves toward the first
cell at or after the pointer (cyclically) that no agent has visited yet, directly when it is
4-adjacent and along a BFS shortest path otherwise.
"""

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
import math
from pathlib import Path
from typing import Optional

import gymnasium
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, GridMap, STAY
from hilbert_coverage_ros.core.hilbert import HilbertIndexer
import numpy as np
from pettingzoo import ParallelEnv
from scipy.sparse.csgraph import breadth_first_order

CHANNELS = ('obstacle', 'visited', 'agents', 'reward')
NUM_ACTIONS = len(ACTION_DELTAS)

# Bits of the per-cell state byte the observation is gathered from (one gather per step).
_OBSTACLE = np.uint8(1)
_VISITED = np.uint8(2)
_AGENT = np.uint8(4)
_REWARD = np.uint8(8)
_SHIFTS = np.arange(len(CHANNELS), dtype=np.uint8)[:, None]


@dataclass(frozen=True)
class EnvConfig:
    """Every setting of the coverage environment (the one source of truth for its defaults)."""

    # Maps: env b's k-th episode uses pool map (b + k * num_envs) % pool size; generated pool
    # map j is grid.generate_map(width, height, obstacle_density, reward_zones, map_seed + j).
    width: int = 32  # cells
    height: int = 32  # cells
    obstacle_density: float = 0.1  # fraction of cells blocked, in [0, 1)
    reward_zones: int = 20  # reward-zone cells per generated map
    map_seed: int = 0  # seed of generated pool map 0
    map_pool: int = 0  # generated maps to cycle through; 0 = one per env (each env keeps its map)
    map_yaml: str = ''  # nav2 map_server YAML to use instead (its size overrides width/height)
    # Agents and episodes.
    num_agents: int = 4
    start: str = 'hilbert'  # 'hilbert': agent i at free cell floor(i * F / N) of the order
    horizon: int = 0  # steps per episode; 0 = the evaluation horizon ceil(2 F / N)
    auto_reset: bool = False  # reset finished envs inside step (training); else they freeze
    # Observation.
    view_size: int = 5  # side of the egocentric window, cells (odd)
    hilbert_index_obs: bool = True  # append the normalised Hilbert index (state augmentation)
    curve_action_obs: bool = False  # append the one-hot curve-guided action
    # Reward terms (per agent and step).
    reward_zone_reward: float = 1.0  # first visit of a reward-zone cell
    new_cell_reward: float = 0.05  # entering a cell no agent has visited
    step_cost: float = 0.01  # subtracted every step
    blocked_penalty: float = 0.05  # subtracted for a move that did not happen
    hilbert_shaping: bool = False  # add gamma * Phi(h') - Phi(h), Phi(h) = alpha * h
    shaping_alpha: float = 1.0  # alpha of the potential (h is in [0, 1])
    shaping_gamma: float = 0.99  # gamma of the shaping term (use the learner's discount)

    def __post_init__(self) -> None:
        """Validate the values (ValueError naming the field)."""
        for name in ('width', 'height', 'num_agents', 'view_size'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f'{name} must be an integer >= 1, got {value!r}')
        if self.view_size % 2 == 0:
            raise ValueError(f'view_size must be odd, got {self.view_size}')
        if not 0.0 <= float(self.obstacle_density) < 1.0:
            raise ValueError(f'obstacle_density must be in [0, 1), got {self.obstacle_density!r}')
        for name in ('reward_zones', 'map_pool', 'horizon'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f'{name} must be an integer >= 0, got {value!r}')
        if self.start not in ('hilbert', 'random'):
            raise ValueError(f"start must be 'hilbert' or 'random', got {self.start!r}")
        for name in ('reward_zone_reward', 'new_cell_reward', 'step_cost', 'blocked_penalty',
                     'shaping_alpha', 'shaping_gamma'):
            if not math.isfinite(float(getattr(self, name))):
                raise ValueError(f'{name} must be finite, got {getattr(self, name)!r}')

    @property
    def observation_width(self) -> int:
        """Length of one agent's flat observation."""
        return (len(CHANNELS) * self.view_size ** 2 + int(self.hilbert_index_obs)
                + NUM_ACTIONS * int(self.curve_action_obs))

    def observation_spec(self) -> dict:
        """Describe the observation layout (the `observation` entry of a policy file)."""
        features = (['hilbert_index'] if self.hilbert_index_obs else []) + \
            (['curve_action'] if self.curve_action_obs else [])
        return {'grid_channels': len(CHANNELS), 'grid_size': int(self.view_size),
                'channels': list(CHANNELS), 'features': features,
                'width': self.observation_width}

    def with_observation_spec(self, spec: dict) -> 'EnvConfig':
        """Return a copy whose observation matches `spec` (ValueError if none can)."""
        features = list(spec.get('features', []))
        unknown = [f for f in features if f not in ('hilbert_index', 'curve_action')]
        if unknown:
            raise ValueError(f'observation spec: unknown features {unknown}')
        new = self.replace(view_size=int(spec.get('grid_size', self.view_size)),
                           hilbert_index_obs='hilbert_index' in features,
                           curve_action_obs='curve_action' in features)
        mine = new.observation_spec()
        for key in ('grid_channels', 'channels', 'width', 'features'):
            if key in spec and spec[key] != mine[key]:
                raise ValueError(f'observation spec: {key} {spec[key]!r} cannot be produced '
                                 f'(this environment gives {mine[key]!r})')
        return new

    def replace(self, **changes) -> 'EnvConfig':
        """Return a copy with some fields changed."""
        values = asdict(self)
        unknown = [k for k in changes if k not in values]
        if unknown:
            raise ValueError(f'EnvConfig has no field(s) {unknown}')
        values.update(changes)
        return EnvConfig(**values)


def evaluation_horizon(free_cells: int, num_agents: int) -> int:
    """DESIGN.md's evaluation horizon: ceil(2 F / N) steps."""
    return int(math.ceil(2 * int(free_cells) / int(num_agents)))


class MapLayout:
    """One map prepared for the core: padded flat arrays, Hilbert order and the BFS graph."""

    def __init__(self, grid_map: GridMap, pad: int) -> None:
        """Pad `grid_map` by `pad` cells of obstacle on every side and precompute its tables."""
        free = np.asarray(grid_map.free_mask, dtype=bool)
        if free.ndim != 2 or not free.any():
            raise ValueError(f'map has no free cell (shape {free.shape})')
        self.grid_map = grid_map
        self.height, self.width = free.shape
        self.pad = pad
        self.row = self.width + 2 * pad  # padded row stride
        self.size = (self.height + 2 * pad) * self.row  # padded cells
        self.indexer = HilbertIndexer(free)
        self.free_count = len(self.indexer)
        padded_free = np.zeros((self.height + 2 * pad, self.row), dtype=bool)
        padded_free[pad:pad + self.height, pad:pad + self.width] = free
        self.free_pad = padded_free.ravel()
        self.obstacle_pad = (~self.free_pad).astype(np.uint8)
        reward = np.zeros_like(padded_free)
        reward[pad:pad + self.height, pad:pad + self.width] = grid_map.reward_mask & free
        self.reward_pad = reward.ravel()
        cells = self.indexer.cells
        self.order = self.cell_lin(cells)  # padded flat index of the k-th cell of the order
        self.rank_pad = np.full(self.size, -1, dtype=np.int64)
        self.rank_pad[self.order] = np.arange(self.free_count)
        self.hindex_pad = np.zeros(self.size, dtype=np.float32)
        scale = 1.0 / (self.free_count - 1) if self.free_count > 1 else 0.0
        self.hindex_pad[self.order] = np.arange(self.free_count) * scale
        graph, node = grid.grid_graph(padded_free)
        self.graph = graph
        self.node_of = node.ravel()
        self.lin_of_node = np.flatnonzero(self.free_pad)
        self.move_of = _delta_action(np.arange(-self.row - 1, self.row + 2), self.row)
        labels, _ = grid.free_components(padded_free)
        self.component = labels.ravel().astype(np.int32)

    def cell_lin(self, cells: np.ndarray) -> np.ndarray:
        """Return the padded flat index of (N, 2) (x, y) cells."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        return (cells[:, 1] + self.pad) * self.row + cells[:, 0] + self.pad

    def step_table(self, target_lin: int) -> np.ndarray:
        """Return the action toward `target_lin` from every padded cell, int8 (stay where none)."""
        table = np.full(self.size, STAY, dtype=np.int8)
        root = int(self.node_of[target_lin])
        _, pred = breadth_first_order(self.graph, root, directed=True, return_predecessors=True)
        reached = np.flatnonzero(pred >= 0)
        here = self.lin_of_node[reached]
        table[here] = self.move_of[self.lin_of_node[pred[reached]] - here + self.row + 1]
        return table


def _action_deltas(row: int) -> np.ndarray:
    """Flat-index offset of each action on a grid with row stride `row`."""
    return (ACTION_DELTAS[:, 1] * row + ACTION_DELTAS[:, 0]).astype(np.int64)


def _delta_action(diff: np.ndarray, row: int) -> np.ndarray:
    """Return the action moving by flat offset `diff` (N, S, E, W); STAY for other offsets."""
    table = np.full(2 * row + 3, STAY, dtype=np.int8)
    table[np.array([row, -row, 1, -1]) + row + 1] = np.arange(4, dtype=np.int8)
    return table[np.clip(diff, -row - 1, row + 1) + row + 1]


def window_offsets(view_size: int, row: int) -> np.ndarray:
    """Flat offsets of the egocentric window cells, [r, k] row-major (r along +y)."""
    half = view_size // 2
    d = np.arange(-half, half + 1, dtype=np.int64)
    return (d[:, None] * row + d[None, :]).ravel()


def gather_window(state: np.ndarray, centre: np.ndarray, offsets: np.ndarray,
                  out: np.ndarray) -> None:
    """
    Write the 0/1 channels of the windows around `centre` (M,) flat cells into `out`.

    `state` is a flat uint8 grid of bits (1 obstacle, 2 visited, 4 agent, 8 unvisited reward
    zone); `out` is (M, >= 4 * len(offsets)) float32 and gets the channel-major layout.
    """
    window = state[centre[:, None] + offsets]
    window[:, len(offsets) // 2] &= ~_AGENT  # the agent itself is not an 'other agent'
    bits = (window[:, None, :] >> _SHIFTS) & 1
    out[:, :len(CHANNELS) * len(offsets)] = bits.reshape(len(centre), -1)


class CurveGuide:
    """
    Follow a cell order per agent over the envs of a core: next unvisited cell, BFS transit.

    Each agent (slot) has a pointer into its env's order; `actions()` moves the pointer to the
    first cell at or after it (cyclically) that no agent has visited and that lies in the agent's
    connected component, and returns the move toward that cell: the direct move when it is
    4-adjacent, else the first step of a BFS shortest path (a per-agent table of moves toward
    its target, rebuilt only when the target changes). All of it is batched over agents; only
    table rebuilds loop. `order_of(layout)` gives an env's order as padded flat indices
    (default: the obstacle-aware Hilbert order).
    """

    def __init__(self, core: 'CoverageCore',
                 order_of: Optional[Callable[[MapLayout], np.ndarray]] = None) -> None:
        """Attach to `core`; call `reset` (the core does for its own guide) before `actions`."""
        self.core = core
        self.order_of = order_of if order_of is not None else (lambda layout: layout.order)
        m = core.num_envs * core.num_agents
        self.order = np.zeros((core.num_envs, core.max_free), dtype=np.int64)
        self.order_len = np.ones(core.num_envs, dtype=np.int64)
        self.position = np.zeros(core.num_envs * core.cells_per_env, dtype=np.int64)
        self.pointer = np.zeros(m, dtype=np.int64)
        self.tables = np.full((m, core.cells_per_env), STAY, dtype=np.int8)
        self.table_target = np.full(m, -1, dtype=np.int64)
        self.table_builds = 0  # BFS table rebuilds so far (for benchmarks)

    def reset(self, env_ids: Optional[np.ndarray] = None,
              pointers: Optional[np.ndarray] = None) -> None:
        """
        Load the orders of `env_ids` (default all) from their current maps.

        Pointers start at each agent's current cell, or at `pointers` ((len(env_ids), N)
        positions in the order) when given.
        """
        core = self.core
        env_ids = np.arange(core.num_envs) if env_ids is None else np.asarray(env_ids)
        n, s = core.num_agents, core.cells_per_env
        for j, b in enumerate(env_ids.tolist()):
            order = np.asarray(self.order_of(core.layouts[b]), dtype=np.int64)
            self.order[b, :len(order)] = order + b * s
            self.order[b, len(order):] = order[-1] + b * s
            self.order_len[b] = len(order)
            local = self.position[b * s:(b + 1) * s]
            local[:] = -1
            local[order] = np.arange(len(order))
            slots = slice(b * n, (b + 1) * n)
            if pointers is None:
                self.pointer[slots] = self.position[core.pos[slots]]
            else:
                self.pointer[slots] = np.asarray(pointers[j], dtype=np.int64)
            self.table_target[slots] = -1

    def targets(self) -> np.ndarray:
        """Target cell (flat index) of every slot after advancing pointers; -1 where none."""
        core = self.core
        env = core.slot_env
        target = self.order[env, self.pointer]
        comp = core.component[core.pos]
        stale = ((core.state[target] & _VISITED) != 0) | (core.component[target] != comp)
        result = target.copy()
        need = np.flatnonzero(stale)
        if need.size:
            result[need] = self._advance(need, env[need], comp[need])
        return result

    def _advance(self, slots: np.ndarray, env: np.ndarray, comp: np.ndarray) -> np.ndarray:
        """Move the pointers of `slots` to their next valid cell; return the cells (-1 none)."""
        state, component = self.core.state, self.core.component
        start = self.pointer[slots]
        length = self.order_len[env]
        found = np.full(len(slots), -1, dtype=np.int64)
        active = np.arange(len(slots))
        offset, width = 0, 8
        while active.size:
            steps = offset + np.arange(width, dtype=np.int64)
            cand = (start[active, None] + steps) % length[active, None]
            cells = self.order[env[active, None], cand]
            ok = ((state[cells] & _VISITED) == 0) & (component[cells] == comp[active, None])
            ok &= steps < length[active, None]
            hit = ok.any(axis=1)
            first = ok.argmax(axis=1)
            rows = active[hit]
            self.pointer[slots[rows]] = cand[hit, first[hit]]
            found[rows] = cells[hit, first[hit]]
            offset += width
            width *= 4
            active = active[~hit & (offset < length[active])]
        return found

    def _two_step(self, pos: np.ndarray, target: np.ndarray) -> np.ndarray:
        """First move of a two-move path pos -> target through a free cell; STAY if none."""
        row = self.core.row
        dy, dx = np.divmod(target, row)
        py, px = np.divmod(pos, row)
        dy, dx = dy - py, dx - px
        act = np.full(len(pos), STAY, dtype=np.int64)
        near = (np.abs(dx) + np.abs(dy)) == 2
        obstacle = self.core.obstacle
        for step_x, step_y in ((np.sign(dx), 0 * dy), (0 * dx, np.sign(dy))):
            flat = step_y * row + step_x
            ok = near & (flat != 0) & (act == STAY)
            ok &= obstacle[np.where(ok, pos + flat, pos)] == 0
            act[ok] = _delta_action(flat[ok], row)
        return act

    def actions(self) -> np.ndarray:
        """Curve-guided action of every agent, (B, N) int64 (stay where nothing is left)."""
        core = self.core
        target = self.targets()
        pos = core.pos
        diff = target - pos
        act = _delta_action(diff, core.row).astype(np.int64)
        act[target < 0] = STAY
        far = np.flatnonzero((act == STAY) & (target >= 0))
        if far.size:
            # Two cells away: a free middle cell (or corner of a diagonal) gives a shortest path.
            act[far] = self._two_step(pos[far], target[far])
            far = far[act[far] == STAY]
        if far.size:
            s = core.cells_per_env
            stale = far[self.table_target[far] != target[far]]
            for slot in stale.tolist():
                b = slot // core.num_agents
                self.tables[slot] = core.layouts[b].step_table(int(target[slot]) - b * s)
                self.table_target[slot] = target[slot]
            self.table_builds += len(stale)
            act[far] = self.tables[far, pos[far] - core.slot_env[far] * s]
        return act.reshape(core.num_envs, core.num_agents)


class CoverageCore:
    """
    B coverage environments of N agents each, stepped together with array operations.

    State is kept in flat arrays over all envs' padded grids (env b owns flat cells
    ``b * cells_per_env ... (b + 1) * cells_per_env``; the padding is ``view_size // 2`` cells of
    obstacle). Public arrays: ``pos`` (B * N,) flat cell of each agent (slot ``b * N + i``),
    ``visits`` and ``first_visit`` (flat int32; see `visit_counts`, `first_visit_times`),
    ``t`` (B,) steps taken, ``horizon``, ``free_count``, ``covered`` (cells visited),
    ``done`` (B,) finished and frozen (only without auto-reset).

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
            maps = [grid.load_map(config.map_yaml)]
            height, width = maps[0].free_mask.shape
            config = config.replace(width=width, height=height)
        self.config = config
        self.num_envs = int(num_envs)
        self.num_agents = int(config.num_agents)
        self.pad = config.view_size // 2
        if maps is None:
            pool = config.map_pool or self.num_envs
            maps = [grid.generate_map(config.width, config.height, config.obstacle_density,
                                      config.reward_zones, seed=config.map_seed + j)
                    for j in range(pool)]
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
        self.state = np.zeros(b * s, dtype=np.uint8)
        self.visits = np.zeros(b * s, dtype=np.int32)
        self.first_visit = np.full(b * s, -1, dtype=np.int32)
        self.occupant = np.full(b * s, -1, dtype=np.int64)
        self.hindex = np.zeros(b * s, dtype=np.float32)
        self.component = np.zeros(b * s, dtype=np.int32)
        self.pos = np.zeros(b * n, dtype=np.int64)
        self.t = np.zeros(b, dtype=np.int64)
        self.horizon = np.zeros(b, dtype=np.int64)
        self.free_count = np.zeros(b, dtype=np.int64)
        self.covered = np.zeros(b, dtype=np.int64)
        self.total_visits = np.zeros(b, dtype=np.int64)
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
            self.state[cells] = layout.obstacle_pad | (layout.reward_pad * _REWARD)
            self.visits[cells] = 0
            self.first_visit[cells] = -1
            self.occupant[cells] = -1
            self.hindex[cells] = layout.hindex_pad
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
            self.state[starts] = (self.state[starts] | _AGENT | _VISITED) & ~_REWARD
            self.visits[starts] = 1
            self.first_visit[starts] = 0
            self.free_count[b] = f
            self.horizon[b] = cfg.horizon or evaluation_horizon(f, n)
            self.covered[b] = n
            self.total_visits[b] = n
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
        moving = wants & (self.obstacle[target] == 0)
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
        self.state[old] &= ~_AGENT
        self.occupant[new] = movers
        self.state[new] = (before | _AGENT | _VISITED) & ~_REWARD
        self.visits[new] += 1
        fresh = (before & _VISITED) == 0
        zone = (before & _REWARD) != 0
        active = ~self.done
        self.t += active
        env_new = self.slot_env[movers[fresh]]
        self.first_visit[new[fresh]] = self.t[env_new]
        h_before = self.hindex[pos] if cfg.hilbert_shaping else None
        pos[movers] = new
        reward = np.full(b * n, -cfg.step_cost, dtype=np.float32)
        reward[wants & ~moves_now] -= cfg.blocked_penalty
        reward[movers[fresh]] += cfg.new_cell_reward
        reward[movers[zone]] += cfg.reward_zone_reward
        if cfg.hilbert_shaping:
            h_after = self.hindex[pos]
            alpha = cfg.shaping_alpha
            reward += cfg.shaping_gamma * alpha * h_after - alpha * h_before
        if frozen:
            reward[self.done[self.slot_env]] = 0.0
        new_per_env = np.bincount(env_new, minlength=b)
        self.covered += new_per_env
        self.total_visits += np.bincount(self.slot_env[movers], minlength=b)
        self.last_new = np.where(new_per_env > 0, self.t, self.last_new)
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
        """Observations, (len(env_ids) or B, N, width) float32 (layout: module docstring)."""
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
        if cfg.curve_action_obs:
            guided = self.curve_guided_actions()
            if env_ids is not None:
                guided = guided[env_ids]
            obs[:, col:col + NUM_ACTIONS] = np.eye(NUM_ACTIONS, dtype=np.float32)[
                guided.reshape(-1)]
        return obs.reshape(envs, n, -1)

    def curve_guided_actions(self) -> np.ndarray:
        """Curve-guided action of every agent, (B, N) int64 (cached until the next step)."""
        if self._guide_cache is None:
            self._guide_cache = self.guide.actions()
        return self._guide_cache

    # ------------------------------------------------------------------ views

    def is_visited(self, flat: np.ndarray) -> np.ndarray:
        """Tell whether flat cells (any shape) have been visited by any agent."""
        return (self.state[flat] & _VISITED) != 0

    def _unpad(self, flat: np.ndarray) -> np.ndarray:
        p = self.pad
        grids = flat.reshape(self.num_envs, self.height + 2 * p, self.row)
        return grids[:, p:p + self.height, p:p + self.width]

    def visit_counts(self) -> np.ndarray:
        """Visits per cell, (B, H, W) int32 (a view)."""
        return self._unpad(self.visits)

    def first_visit_times(self) -> np.ndarray:
        """Step of each cell's first entry, (B, H, W) int32, -1 never (a view)."""
        return self._unpad(self.first_visit)

    def free_masks(self) -> np.ndarray:
        """Free cells of each env's current map, (B, H, W) bool."""
        return self._unpad(self.obstacle) == 0

    def visited_masks(self) -> np.ndarray:
        """Cells visited by any agent, (B, H, W) bool."""
        return self._unpad(self.state & _VISITED) != 0

    def positions(self) -> np.ndarray:
        """Agent cells, (B, N, 2) int64 (x, y)."""
        local = self.pos - self.slot_env * self.cells_per_env
        y, x = np.divmod(local, self.row)
        return np.stack([x - self.pad, y - self.pad], axis=1).reshape(
            self.num_envs, self.num_agents, 2)

    # ----------------------------------------------------------------- render

    def render_rgb(self, env: int = 0, scale: int = 8) -> np.ndarray:
        """Image of env `env` as (H * scale, W * scale, 3) uint8, row 0 at the bottom."""
        free = self.free_masks()[env]
        visits = self.visit_counts()[env]
        img = np.empty(free.shape + (3,), dtype=np.float64)
        img[...] = (1.0, 1.0, 1.0)
        shade = np.clip(visits / 4.0, 0.0, 1.0)[..., None]
        seen = visits > 0
        img[seen] = ((0.62, 0.82, 1.0) * (1 - shade) + (0.1, 0.3, 0.75) * shade)[seen]
        zones = self.layouts[env].grid_map.reward_mask & ~seen
        img[zones] = (1.0, 0.8, 0.1)
        img[~free] = (0.15, 0.15, 0.15)
        cells = self.positions()[env]
        colours = _agent_colours(self.num_agents)
        img[cells[:, 1], cells[:, 0]] = colours
        img = np.repeat(np.repeat(img[::-1], scale, axis=0), scale, axis=1)
        return (img * 255).round().astype(np.uint8)

    def save_png(self, path, env: int = 0, scale: int = 8) -> Path:
        """Write env `env` as a PNG with a title line of its coverage figures; return the path."""
        import matplotlib
        matplotlib.use('Agg')
        from matplotlib.figure import Figure
        stats = self.episode_stats(np.array([env]))
        fig = Figure(figsize=(6, 6.4), dpi=100)
        ax = fig.add_subplot()
        ax.imshow(self.render_rgb(env, scale), interpolation='nearest',
                  extent=(0, self.width, 0, self.height))
        ax.set_title(f'step {int(self.t[env])}  coverage {stats["coverage_ratio"][0]:.3f}  '
                     f'redundancy {stats["redundancy"][0]:.3f}')
        ax.set_xlabel('x (cells)')
        ax.set_ylabel('y (cells)')
        path = Path(path)
        fig.savefig(path)
        return path


def _agent_colours(n: int) -> np.ndarray:
    """Return a distinct RGB colour in [0, 1] per agent."""
    from matplotlib import colormaps
    return np.asarray(colormaps['tab20'](np.arange(n) % 20))[:, :3] * 0.8


# ------------------------------------------------------------- single-robot pieces

def build_observation(config: EnvConfig, free_mask: np.ndarray, visited: np.ndarray,
                      cell, reward_mask: Optional[np.ndarray] = None,
                      other_agents: Optional[np.ndarray] = None,
                      hilbert_index: Optional[float] = None,
                      curve_action: Optional[int] = None) -> np.ndarray:
    """
    One agent's observation (width,) float32 on plain [row, col] masks (planner use).

    Same layout and code path as the core. `reward_mask` marks unvisited reward zones to show,
    `other_agents` is (K, 2) (x, y) cells of other agents; `hilbert_index` and `curve_action`
    are required when the config includes those features.
    """
    free = np.asarray(free_mask, dtype=bool)
    pad = config.view_size // 2
    h, w = free.shape
    row = w + 2 * pad
    state = np.full((h + 2 * pad, row), _OBSTACLE, dtype=np.uint8)
    inner = state[pad:pad + h, pad:pad + w]
    inner[free] = 0
    inner[np.asarray(visited, dtype=bool) & free] |= _VISITED
    if reward_mask is not None:
        inner[np.asarray(reward_mask, dtype=bool) & free & ~np.asarray(visited, bool)] |= _REWARD
    if other_agents is not None and len(other_agents):
        others = np.asarray(other_agents, dtype=np.int64).reshape(-1, 2)
        inner[others[:, 1], others[:, 0]] |= _AGENT
    x, y = (int(v) for v in np.asarray(cell).reshape(2))
    if not (0 <= x < w and 0 <= y < h and free[y, x]):
        raise ValueError(f'cell={(x, y)} is not a free cell of the map')
    obs = np.zeros((1, config.observation_width), dtype=np.float32)
    centre = np.array([(y + pad) * row + x + pad], dtype=np.int64)
    gather_window(state.ravel(), centre, window_offsets(config.view_size, row), obs)
    col = len(CHANNELS) * config.view_size ** 2
    if config.hilbert_index_obs:
        if hilbert_index is None:
            raise ValueError('hilbert_index is required: config.hilbert_index_obs is set')
        obs[0, col] = float(hilbert_index)
        col += 1
    if config.curve_action_obs:
        if curve_action is None or not 0 <= int(curve_action) < NUM_ACTIONS:
            raise ValueError(f'curve_action must be in 0..{NUM_ACTIONS - 1}, got {curve_action!r}')
        obs[0, col + int(curve_action)] = 1.0
    return obs[0]


def curve_guided_action(free_mask: np.ndarray, visited: np.ndarray, order_cells: np.ndarray,
                        cell, pointer: int) -> tuple:
    """
    One agent's curve-guided action on plain masks: returns (action, new pointer).

    `order_cells` is the (F, 2) order (e.g. `HilbertIndexer.cells`), `pointer` the agent's
    position in it. The target is the first cell at or after `pointer` (cyclically) that is
    unvisited and reachable; the action is the first move of a BFS shortest path to it (stay,
    with the pointer unchanged, when no such cell is left). Same rule as `CurveGuide`.
    """
    free = np.asarray(free_mask, dtype=bool)
    seen = np.asarray(visited, dtype=bool)
    cells = np.asarray(order_cells, dtype=np.int64)
    x, y = (int(v) for v in np.asarray(cell).reshape(2))
    dist = grid.bfs_distances(free, (x, y))
    ranks = (int(pointer) + np.arange(len(cells))) % len(cells)
    # The agent's own cell counts as visited: it stands there.
    ok = ~seen[cells[ranks, 1], cells[ranks, 0]] & (dist[cells[ranks, 1], cells[ranks, 0]] > 0)
    if not ok.any():
        return STAY, int(pointer)
    p = int(ranks[ok.argmax()])
    path = grid.bfs_path(free, (x, y), cells[p])
    step = path[1] - path[0]
    return int(np.flatnonzero((ACTION_DELTAS == step).all(axis=1))[0]), p


# ------------------------------------------------------------------- PettingZoo

class CoverageEnv(ParallelEnv):
    """
    PettingZoo ParallelEnv over one env of a `CoverageCore` (agents ``agent_0`` ...).

    Observation space: Box(0, 1, (width,), float32) per agent; action space Discrete(5). All
    agents end together (terminated when the map is covered, truncated at the horizon). The
    maps are the config's pool (``config.map_pool`` maps generated from ``config.map_seed``,
    one when 0), or `grid_map` when given (its size then overrides the config's). ``render()``
    returns an RGB array.

    Episodes follow Gymnasium's seeding (see `reset`): the seed draws the map from the pool
    and, with ``config.start == 'random'``, the start cells.
    """

    metadata = {'render_modes': ['rgb_array'], 'name': 'hilbert_coverage_v0',
                'is_parallelizable': True}

    def __init__(self, config: Optional[EnvConfig] = None, grid_map: Optional[GridMap] = None,
                 render_mode: Optional[str] = None) -> None:
        """Make the env; reset() must be called before step()."""
        self.config = (config or EnvConfig()).replace(auto_reset=False)
        if grid_map is not None:
            height, width = np.shape(grid_map.free_mask)
            self.config = self.config.replace(width=width, height=height)
        if render_mode not in (None, 'rgb_array'):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.core = CoverageCore(self.config, num_envs=1, seed=0,
                                 maps=None if grid_map is None else [grid_map])
        self.config = self.core.config
        self.possible_agents = [f'agent_{i}' for i in range(self.config.num_agents)]
        self.agents = []
        width = self.config.observation_width
        self._obs_space = gymnasium.spaces.Box(0.0, 1.0, (width,), np.float32)
        self._act_space = gymnasium.spaces.Discrete(NUM_ACTIONS)

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        """Box(0, 1, (width,), float32)."""
        return self._obs_space

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        """Discrete(5): N, S, E, W, stay."""
        return self._act_space

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None) -> tuple:
        """
        Start an episode; with `seed`, restart the env's RNG from it first (Gymnasium's rule).

        The RNG draws the episode: which pool map it plays (seeded resets draw it; unseeded ones
        take the next map of the pool, cyclically) and, with ``start='random'``, the start
        cells. So the same seed gives the same episode, a different seed draws another one,
        and reset() without a seed continues from the RNG's state. A config that leaves
        nothing to draw (one map, Hilbert starts) has a single episode, whatever the seed.
        """
        if seed is not None:
            self.core.rng = np.random.default_rng(seed)
            self.core.episodes[:] = self.core.rng.integers(len(self.core.pool))
        obs = self.core.reset()[0]
        self.agents = list(self.possible_agents)
        return ({a: obs[i] for i, a in enumerate(self.agents)},
                {a: {} for a in self.agents})

    def step(self, actions: dict) -> tuple:
        """Apply a dict of actions (missing agents stay)."""
        acts = np.full((1, self.config.num_agents), STAY, dtype=np.int64)
        for i, agent in enumerate(self.possible_agents):
            if agent in actions:
                acts[0, i] = int(actions[agent])
        obs, rewards, terminated, truncated, _ = self.core.step(acts)
        agents = self.agents
        observations = {a: obs[0, i] for i, a in enumerate(agents)}
        reward = {a: float(rewards[0, i]) for i, a in enumerate(agents)}
        terms = {a: bool(terminated[0]) for a in agents}
        truncs = {a: bool(truncated[0]) for a in agents}
        stats = self.core.episode_stats(np.array([0]))
        infos = {a: {'coverage_ratio': float(stats['coverage_ratio'][0])} for a in agents}
        if terminated[0] or truncated[0]:
            self.agents = []
        return observations, reward, terms, truncs, infos

    def render(self) -> Optional[np.ndarray]:
        """RGB array of the map, coverage and agents (None without render_mode)."""
        if self.render_mode is None:
            return None
        return self.core.render_rgb(0)

    def close(self) -> None:
        """Nothing to release."""
