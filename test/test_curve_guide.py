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

"""Tests of planners.curve_guide: the batched guide on a core and the single-robot function."""

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core.grid import STAY
from hilbert_coverage_ros.env.config import EnvConfig
from hilbert_coverage_ros.env.core import CoverageCore
from hilbert_coverage_ros.planners.curve_guide import curve_guided_action
from hypothesis import given, settings, strategies as st
import numpy as np


def test_following_the_curve_covers_the_map():
    cfg = EnvConfig(width=12, height=12, num_agents=1)
    core = CoverageCore(cfg, num_envs=2, seed=0)
    while not core.done.all():
        core.step(core.curve_guided_actions())
    assert (core.covered == core.free_count).all()
    assert (core.t < core.horizon).all()


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 1000), steps=st.integers(0, 30))
def test_batched_curve_guide_agrees_with_the_single_agent_function(seed, steps):
    cfg = EnvConfig(width=9, height=7, num_agents=2, obstacle_density=0.2, map_seed=seed)
    core = CoverageCore(cfg, num_envs=1, seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        core.step(rng.integers(0, 5, (1, 2)))
    layout = core.layouts[0]
    free, visited = core.free_masks()[0], core.visited_masks()[0]
    guided = core.curve_guided_actions()[0]
    targets = core.guide.targets()
    for i, cell in enumerate(core.positions()[0]):
        pointer = int(core.guide.pointer[i])
        action, new_pointer = curve_guided_action(free, visited, layout.indexer.cells, cell,
                                                  pointer)
        if targets[i] < 0:
            assert guided[i] == action == STAY
            continue
        assert new_pointer == pointer
        goal = layout.indexer.cells[pointer]
        dist = grid.bfs_distances(free, goal)
        for a in (guided[i], action):
            nx, ny = cell + grid.ACTION_DELTAS[a]
            assert dist[ny, nx] == dist[cell[1], cell[0]] - 1  # a shortest-path move
