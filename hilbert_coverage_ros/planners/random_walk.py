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

"""The random-walk baseline: every agent moves N, S, E or W uniformly at random."""

from hilbert_coverage_ros.env import CoverageCore
from hilbert_coverage_ros.planners.base import Baseline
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
