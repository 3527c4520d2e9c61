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
The planners' two seams, a team's Baseline and one robot's ActionSource, and the baselines' loop.

A Baseline acts on a batched `CoverageCore`; Unjam and run_baseline serve every baseline.
"""

from typing import Optional, Protocol

from hilbert_coverage_ros.core.grid import GridMap, STAY
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env import CoverageCore
import numpy as np


class ActionSource(Protocol):
    """
    Chooses one action (grid.ACTION_DELTAS index) for the robot standing at `cell` (x, y).

    `visited` is the visited mask of the model being rolled forward. A source with state along
    the way (a pointer into a cell order) exposes it as the attribute `pointer` (see
    rollout.RollOutState).
    """

    def __call__(self, visited: np.ndarray, cell: np.ndarray) -> int:
        """Return the action for the robot at `cell`."""


class Baseline:
    """
    A non-learned team controller: `reset(core)` per episode batch, then `act(core)` per step.

    It acts for all envs and agents of a `CoverageCore` at once. What each agent knows: the
    static map, its own cell and, for the sweeps and the frontier baseline, the shared visited
    grid (what the coverage monitor publishes on ``/coverage/map``). No agent knows another's
    position, plan or target: there is no other communication.
    """

    name = 'baseline'

    def reset(self, core: CoverageCore) -> None:
        """Prepare for the current episodes of `core`."""

    def act(self, core: CoverageCore) -> np.ndarray:
        """Return the actions (B, N) int64 for the current state of `core`."""
        raise NotImplementedError

    def robots_lost(self, core: CoverageCore, lost: np.ndarray, env_ids: np.ndarray) -> None:
        """
        Hear from the monitor that the agents `lost` ((B, N) bool, all so far) stopped reporting.

        `env_ids` are the envs with news. The default does nothing: a baseline that works on
        the shared visited grid alone (frontier, random) takes over lost cells by itself.
        """

    @classmethod
    def robot_actions(cls, grid_map: GridMap, indexer: HilbertIndexer,
                      seed: int = 0) -> ActionSource:
        """Return the one-robot form (a planner's ``baseline:NAME``) on `grid_map`, `indexer`."""
        raise NotImplementedError


class Unjam:
    """
    Break head-on deadlocks: an agent whose move was cancelled steps aside at random.

    The collision rule cancels swaps and moves into a cell whose occupant stays, so two agents
    heading for each other's cells would wait forever. An agent that wanted to move but did not
    takes, with probability 1/2, a random move it may make (core.can_move) into a neighbour no
    agent stands in (what it senses in its own window), then resumes its plan.
    """

    def __init__(self, seed: int) -> None:
        """Seed the side-steps."""
        self.rng = np.random.default_rng(seed)
        self.prev_pos = None
        self.prev_act = None

    def __call__(self, core: CoverageCore, act: np.ndarray) -> np.ndarray:
        """Return `act` (M,) with side-steps for the jammed agents."""
        pos = core.pos
        if self.prev_pos is not None and len(self.prev_pos) == len(pos):
            jammed = (pos == self.prev_pos) & (self.prev_act != STAY) & (act != STAY)
            jammed &= self.rng.random(len(pos)) < 0.5
            slots = np.flatnonzero(jammed)
            if slots.size:
                moves = np.arange(4)
                nbr = pos[slots, None] + core.deltas[None, moves]
                ok = core.can_move(pos[slots, None], moves[None, :]) & (core.occupant[nbr] < 0)
                score = np.where(ok, self.rng.random(ok.shape), -1.0)
                pick = score.argmax(axis=1)
                act = act.copy()
                act[slots] = np.where(ok.any(axis=1), pick, act[slots])
        self.prev_pos = pos.copy()
        self.prev_act = act.copy()
        return act


def run_baseline(core: CoverageCore, baseline: Baseline, max_steps: Optional[int] = None
                 ) -> int:
    """Reset `core` and `baseline`, step until every env is done; return the steps taken."""
    core.reset()
    baseline.reset(core)
    steps = 0
    limit = int(core.horizon.max()) if max_steps is None else max_steps
    while not core.done.all() and steps < limit:
        core.step(baseline.act(core))
        steps += 1
    return steps
