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

"""Where a robot planner's actions come from, by its `policy` parameter: a policy or a baseline."""

from typing import Optional

from hilbert_coverage_ros import env
from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.planners.base import ActionSource
from hilbert_coverage_ros.planners.curve_guide import curve_guided_action
from hilbert_coverage_ros.planners.registry import BASELINES
import numpy as np


class PolicyActions:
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
        self.borders = grid_map.borders  # the curve-guided feature's BFS crosses only these
        self.indexer = indexer
        self.pointer: Optional[int] = None
        self.other_agents: Optional[np.ndarray] = None

    @property
    def order_cells(self) -> np.ndarray:
        """Return the order the curve-guided feature follows (the indexer's cells)."""
        return self.indexer.cells

    def observation(self, visited: np.ndarray, cell: np.ndarray) -> np.ndarray:
        """Return the policy's flat float32 observation of the robot at `cell`."""
        x, y = int(cell[0]), int(cell[1])
        curve_action = None
        if self.config.curve_action_obs:
            if self.pointer is None:
                self.pointer = int(self.indexer.rank[y, x])
            curve_action, self.pointer = curve_guided_action(
                self.grid_map.free_mask, visited, self.indexer.cells, (x, y), self.pointer,
                self.borders)
        hilbert_index = self.indexer.index(x, y) if self.config.needs_hilbert_index else None
        return env.build_observation(
            self.config, self.grid_map.free_mask, visited, (x, y),
            reward_mask=self.grid_map.reward_mask, other_agents=self.other_agents,
            hilbert_index=hilbert_index, curve_action=curve_action)

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return the policy's action for the robot at `cell`."""
        actions = np.asarray(self.policy.act(self.observation(visited, cell)[None, :]))
        return int(actions.reshape(-1)[0])


BASELINE_PREFIX = 'baseline:'


def baseline_actions(name: str, grid_map: GridMap, indexer: HilbertIndexer,
                     seed: int = 0) -> ActionSource:
    """Return the one-robot form (Baseline.robot_actions) of the baseline `name` of BASELINES."""
    if name not in BASELINES:
        raise ValueError(f'policy {BASELINE_PREFIX + name!r}: unknown baseline, expected one of '
                         f'{[BASELINE_PREFIX + b for b in sorted(BASELINES)]}')
    return BASELINES[name].robot_actions(grid_map, indexer, seed)


def make_action_source(policy: str, grid_map: GridMap, indexer: HilbertIndexer,
                       seed: int = 0) -> ActionSource:
    """
    Return the ActionSource a planner's `policy` parameter names.

    'baseline:<name>' is a baseline's one-robot form (baseline_actions; `seed` seeds 'random');
    anything else is a shipped policy's name in policies/ or a path to one (policy.load_policy;
    torch is imported only then). Inference runs on one torch thread: a planner acts on one
    observation at a time, and several planners share a machine (or, embedded, one process).
    """
    if policy.startswith(BASELINE_PREFIX):
        return baseline_actions(policy[len(BASELINE_PREFIX):], grid_map, indexer, seed)
    from hilbert_coverage_ros.policy import load_policy
    return PolicyActions(load_policy(policy, threads=1), grid_map, indexer)
