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

"""The random-walk baseline: uniformly random moves, for a team and for one robot."""

from hilbert_coverage_ros.core.grid import ACTION_DELTAS, GridMap
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env import CoverageCore
from hilbert_coverage_ros.planners.base import ActionSource, Baseline
import numpy as np


class RandomWalk(Baseline):
    """Each agent moves N, S, E or W uniformly at random (never stays); knows nothing."""

    name = 'random'

    def __init__(self, seed: int = 0) -> None:
        """Seed the walk."""
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def reset(self, core: CoverageCore) -> None:
        """Restart the random stream (same seed, same walk)."""
        self.rng = np.random.default_rng(self.seed)

    def act(self, core: CoverageCore) -> np.ndarray:
        """Draw one move per agent."""
        return self.rng.integers(0, 4, size=(core.num_envs, core.num_agents))

    @classmethod
    def robot_actions(cls, grid_map: GridMap, indexer: HilbertIndexer,
                      seed: int = 0) -> ActionSource:
        """Draw uniformly random actions, seeded with `seed`."""
        return RandomActions(seed)


class RandomActions:
    """An ActionSource without learning: a uniformly random action, seeded."""

    def __init__(self, seed: int) -> None:
        """Draw actions from a generator seeded with `seed`."""
        self.rng = np.random.default_rng(seed)

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return a random action."""
        return int(self.rng.integers(len(ACTION_DELTAS)))
