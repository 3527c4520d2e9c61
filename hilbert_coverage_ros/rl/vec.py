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
The batched vector-environment interface DQN and PPO are written against, and an adapter.

A *slot* is one decision maker: one agent in one environment copy. A vector env with B copies of
N agents has ``num_slots = B * N``; every ``step`` takes one action per slot and yields one
transition per slot. *Steps* everywhere in ``rl/`` count these agent-transitions (samples), summed
over agents and environment copies. Episodes auto-reset: where ``done`` is set, ``obs`` already
belongs to the next episode and ``final_obs`` holds the last observation of the finished one.
"""

from dataclasses import dataclass
from typing import Optional, Protocol

import numpy as np

STEPS_DEFINITION = ('steps = agent-transitions (samples): one per agent per environment copy per '
                    'environment step, summed over agents and copies')


@dataclass
class StepResult:
    """One batched transition: arrays indexed by slot."""

    obs: np.ndarray  # (M, D) float32, next observation (already reset where done)
    reward: np.ndarray  # (M,) float32
    terminated: np.ndarray  # (M,) bool, episode ended in a terminal state
    truncated: np.ndarray  # (M,) bool, episode cut by the horizon
    final_obs: np.ndarray  # (M, D) float32, last observation of the ended episode (else obs)
    info: dict  # extra per-env diagnostics (may be empty)

    @property
    def done(self) -> np.ndarray:
        """Episode ended for the slot (terminated or truncated)."""
        return self.terminated | self.truncated


class VecEnv(Protocol):
    """What the algorithms need from an environment."""

    num_slots: int
    observation_width: int
    num_actions: int

    def reset(self, seed: int) -> np.ndarray:
        """Start all copies; return observations ``(M, D)`` float32."""

    def step(self, actions: np.ndarray) -> StepResult:
        """Apply one action per slot."""

    def guided_actions(self) -> Optional[np.ndarray]:
        """Curve-guided action per slot ``(M,)`` for the current observations, or None."""


class GymVecEnv:
    """Adapter of a Gymnasium vector env with flat Box observations (single-agent copies)."""

    def __init__(self, env_id: str, num_envs: int):
        import gymnasium as gym
        self.env = gym.make_vec(
            env_id, num_envs=num_envs, vectorization_mode='sync',
            vector_kwargs={'autoreset_mode': gym.vector.AutoresetMode.SAME_STEP})
        self.num_slots = num_envs
        self.observation_width = int(np.prod(self.env.single_observation_space.shape))
        self.num_actions = int(self.env.single_action_space.n)

    def reset(self, seed: int) -> np.ndarray:
        """Reset all copies with consecutive seeds from ``seed``."""
        obs, _ = self.env.reset(seed=seed)
        return obs.astype(np.float32).reshape(self.num_slots, -1)

    def step(self, actions: np.ndarray) -> StepResult:
        """Step all copies; gather the final observations of the ones that ended."""
        obs, reward, terminated, truncated, info = self.env.step(np.asarray(actions))
        obs = obs.astype(np.float32).reshape(self.num_slots, -1)
        final_obs = obs.copy()
        if '_final_obs' in info:
            for i in np.flatnonzero(info['_final_obs']):
                final_obs[i] = np.asarray(info['final_obs'][i], np.float32).reshape(-1)
        return StepResult(obs, reward.astype(np.float32), terminated.astype(bool),
                          truncated.astype(bool), final_obs, {})

    def guided_actions(self) -> Optional[np.ndarray]:
        """Gymnasium tasks have no curve to follow."""
        return None


class CoverageVecEnv:
    """Adapter of ``env.CoverageCore`` (B envs x N agents, auto-reset) to :class:`VecEnv`."""

    def __init__(self, config, num_envs: int, seed: int = 0, maps: Optional[list] = None):
        """Build `num_envs` copies on `maps` (a pool, see CoverageCore), else generated maps."""
        from hilbert_coverage_ros.env.core import CoverageCore
        self.config = config.replace(auto_reset=True)
        self.core = CoverageCore(self.config, num_envs=num_envs, seed=seed, maps=maps)
        self.num_envs, self.num_agents = num_envs, self.config.num_agents
        self.num_slots = num_envs * self.num_agents
        self.observation_width = self.config.observation_width
        self.num_actions = 5

    def reset(self, seed: int) -> np.ndarray:
        """Restart every env (random starts, if configured, drawn from ``seed``)."""
        self.core.rng = np.random.default_rng(seed)
        return self.core.reset().reshape(self.num_slots, -1)

    def step(self, actions: np.ndarray) -> StepResult:
        """Step all envs; per-env flags are repeated for each agent slot."""
        n = self.num_agents
        obs, reward, terminated, truncated, info = self.core.step(
            np.asarray(actions, np.int64).reshape(self.num_envs, n))
        obs = obs.reshape(self.num_slots, -1)
        final_obs = obs
        episodes = {}
        if 'final' in info:
            final = info['final']
            final_obs = obs.copy().reshape(self.num_envs, n, -1)
            final_obs[final['env_ids']] = final['observation']
            final_obs = final_obs.reshape(self.num_slots, -1)
            episodes = {k: np.asarray(final[k]) for k in
                        ('coverage_ratio', 'redundancy', 'episode_return', 'episode_length')}
        return StepResult(obs, reward.reshape(-1).astype(np.float32), np.repeat(terminated, n),
                          np.repeat(truncated, n), final_obs, {'episodes': episodes})

    def guided_actions(self) -> np.ndarray:
        """Return the env's curve-guided action of every agent slot."""
        return self.core.curve_guided_actions().reshape(-1)


class ConcatVecEnv:
    """Several vector envs of one observation width side by side (e.g. mixed map sizes)."""

    def __init__(self, parts: list):
        widths = {p.observation_width for p in parts}
        if len(widths) != 1:
            raise ValueError(f'ConcatVecEnv: parts have observation widths {sorted(widths)}')
        self.parts = parts
        self.bounds = np.cumsum([0] + [p.num_slots for p in parts])
        self.num_slots = int(self.bounds[-1])
        self.observation_width = widths.pop()
        self.num_actions = parts[0].num_actions

    def reset(self, seed: int) -> np.ndarray:
        """Reset every part (part k with seed + k)."""
        return np.concatenate([p.reset(seed + k) for k, p in enumerate(self.parts)])

    def step(self, actions: np.ndarray) -> StepResult:
        """Step every part with its slice of the actions."""
        results = [p.step(actions[a:b])
                   for p, a, b in zip(self.parts, self.bounds[:-1], self.bounds[1:], strict=True)]
        episodes = {}
        for r in results:
            for key, value in r.info.get('episodes', {}).items():
                episodes.setdefault(key, []).append(value)
        return StepResult(*(np.concatenate([getattr(r, f) for r in results]) for f in
                            ('obs', 'reward', 'terminated', 'truncated', 'final_obs')),
                          {'episodes': {k: np.concatenate(v) for k, v in episodes.items()}})

    def guided_actions(self) -> Optional[np.ndarray]:
        """Concatenated guided actions (None if any part has none)."""
        parts = [p.guided_actions() for p in self.parts]
        return None if any(g is None for g in parts) else np.concatenate(parts)
