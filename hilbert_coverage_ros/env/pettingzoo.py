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

"""`CoverageEnv`: the PettingZoo ParallelEnv over one env of the batched coverage core."""

from typing import Optional

import gymnasium
from hilbert_coverage_ros.core.grid import GridMap, STAY
from hilbert_coverage_ros.env.config import EnvConfig, NUM_ACTIONS
from hilbert_coverage_ros.env.core import CoverageCore
from hilbert_coverage_ros.env.render import render_rgb
import numpy as np
from pettingzoo import ParallelEnv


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
        return render_rgb(self.core, 0)

    def close(self) -> None:
        """Nothing to release."""
