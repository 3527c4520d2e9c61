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

"""The settings of the coverage environment (`EnvConfig`), its discount and its horizon rule."""

from dataclasses import asdict, dataclass
import math

from hilbert_coverage_ros.core.grid import ACTION_DELTAS, GridMap
from hilbert_coverage_ros.core.structured_maps import generate_kind, parse_map_kinds
import numpy as np

CHANNELS = ('obstacle', 'visited', 'agents', 'reward')
NUM_ACTIONS = len(ACTION_DELTAS)
HILBERT_BITS = 12  # binary digits of the multi-scale index encoding (2**12 >= 64 x 64 cells)
# The paper gives no discount. At 0.99 DQN's Q-values on this task overestimate the collected
# return ~3x, the +0.05 new-cell action gap drowns in TD noise and 'stay' wins; PPO covers
# 0.16-0.22 more at 0.9 too (5 seeds, docs/results.md). The default for every learner.
GAMMA = 0.9


@dataclass(frozen=True)
class EnvConfig:
    """Every setting of the coverage environment (the one source of truth for its defaults)."""

    # Maps: env b's k-th episode uses pool map (b + k * num_envs) % pool size; generated pool
    # map j is generated_map(config, j, map_seed + j): of kind map_kinds[j % len(map_kinds)].
    width: int = 32  # cells
    height: int = 32  # cells
    obstacle_density: float = 0.1  # fraction of cells blocked, in [0, 1)
    reward_zones: int = 20  # reward-zone cells per generated map
    map_seed: int = 0  # seed of generated pool map 0
    map_pool: int = 0  # generated maps to cycle through; 0 = one per env (each env keeps its map)
    map_yaml: str = ''  # nav2 map_server YAML to use instead (its size overrides width/height)
    map_kinds: str = 'iid'  # generated maps: 'iid', 'rooms' or both, 'iid,rooms' (alternating)
    # Agents and episodes.
    num_agents: int = 4
    start: str = 'hilbert'  # 'hilbert': agent i at free cell floor(i * F / N) of the order
    horizon: int = 0  # steps per episode; 0 = the evaluation horizon ceil(2 F / N)
    auto_reset: bool = False  # reset finished envs inside step (training); else they freeze
    # Observation.
    view_size: int = 5  # side of the egocentric window, cells (odd)
    hilbert_index_obs: bool = True  # append the normalised Hilbert index (state augmentation)
    hilbert_bits_obs: bool = False  # append its HILBERT_BITS binary digits (env.observation)
    curve_action_obs: bool = False  # append the one-hot curve-guided action
    # Reward terms (per agent and step).
    reward_zone_reward: float = 1.0  # first visit of a reward-zone cell
    new_cell_reward: float = 0.05  # entering a cell no agent has visited
    step_cost: float = 0.01  # subtracted every step
    blocked_penalty: float = 0.05  # subtracted for a move that did not happen
    hilbert_shaping: bool = False  # add gamma * Phi(h') - Phi(h), Phi(h) = alpha * h
    shaping_alpha: float = 1.0  # alpha of the potential (h is in [0, 1])
    shaping_gamma: float = GAMMA  # gamma of the shaping term (use the learner's discount)
    curve_bonus: float = 0.0  # the paper's r_h: paid when the rank along the order rises by 1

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
        parse_map_kinds(self.map_kinds, 'map_kinds')
        if self.start not in ('hilbert', 'random'):
            raise ValueError(f"start must be 'hilbert' or 'random', got {self.start!r}")
        for name in ('reward_zone_reward', 'new_cell_reward', 'step_cost', 'blocked_penalty',
                     'shaping_alpha', 'shaping_gamma', 'curve_bonus'):
            if not math.isfinite(float(getattr(self, name))):
                raise ValueError(f'{name} must be finite, got {getattr(self, name)!r}')

    @property
    def observation_width(self) -> int:
        """Length of one agent's flat observation."""
        return (len(CHANNELS) * self.view_size ** 2 + int(self.hilbert_index_obs)
                + HILBERT_BITS * int(self.hilbert_bits_obs)
                + NUM_ACTIONS * int(self.curve_action_obs))

    def observation_spec(self) -> dict:
        """Describe the observation layout (the `observation` entry of a policy file)."""
        features = [name for name, on in (('hilbert_index', self.hilbert_index_obs),
                                          ('hilbert_bits', self.hilbert_bits_obs),
                                          ('curve_action', self.curve_action_obs)) if on]
        return {'grid_channels': len(CHANNELS), 'grid_size': int(self.view_size),
                'channels': list(CHANNELS), 'features': features,
                'width': self.observation_width}

    def with_observation_spec(self, spec: dict) -> 'EnvConfig':
        """Return a copy whose observation matches `spec` (ValueError if none can)."""
        features = list(spec.get('features', []))
        unknown = [f for f in features
                   if f not in ('hilbert_index', 'hilbert_bits', 'curve_action')]
        if unknown:
            raise ValueError(f'observation spec: unknown features {unknown}')
        new = self.replace(view_size=int(spec.get('grid_size', self.view_size)),
                           hilbert_index_obs='hilbert_index' in features,
                           hilbert_bits_obs='hilbert_bits' in features,
                           curve_action_obs='curve_action' in features)
        mine = new.observation_spec()
        for key in ('grid_channels', 'channels', 'width', 'features'):
            if key in spec and spec[key] != mine[key]:
                raise ValueError(f'observation spec: {key} {spec[key]!r} cannot be produced '
                                 f'(this environment gives {mine[key]!r})')
        return new

    @property
    def needs_hilbert_index(self) -> bool:
        """Whether the observation carries the Hilbert index in some encoding."""
        return self.hilbert_index_obs or self.hilbert_bits_obs

    def replace(self, **changes) -> 'EnvConfig':
        """Return a copy with some fields changed."""
        values = asdict(self)
        unknown = [k for k in changes if k not in values]
        if unknown:
            raise ValueError(f'EnvConfig has no field(s) {unknown}')
        values.update(changes)
        return EnvConfig(**values)


def evaluation_horizon(free_cells: int, num_agents: int) -> int:
    """docs/design.md's evaluation horizon: ceil(2 F / N) steps."""
    return int(math.ceil(2 * int(free_cells) / int(num_agents)))


def generated_map(config: EnvConfig, index: int, seed: int) -> GridMap:
    """Return map `index` of a generated pool or evaluation: kind map_kinds[index % K], `seed`."""
    kinds = parse_map_kinds(config.map_kinds, 'map_kinds')
    return generate_kind(kinds[int(index) % len(kinds)], config.width, config.height,
                         config.obstacle_density, config.reward_zones, seed=seed)
