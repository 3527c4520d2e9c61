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

"""Tests of a robot planner's action sources: a loaded policy and every baseline's robot form."""

import sys
import types

from hilbert_coverage_ros import env
from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.planners.actions import baseline_actions, make_action_source
from hilbert_coverage_ros.planners.order_sweep import OrderActions
from hilbert_coverage_ros.planners.registry import BASELINES
from hilbert_coverage_ros.planners.rollout import CoverageModel, roll_out
import numpy as np
import pytest

EAST = 2


def test_order_actions_sweep_their_order_from_the_start_cell():
    free = np.ones((2, 3), dtype=bool)
    order = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]])
    plan = roll_out(CoverageModel.empty(free), np.array([2, 1]), OrderActions(free, order),
                    horizon=10, stall_steps=1)
    # From rank 3 on, then cyclically back to the start of the order.
    assert plan.cells.tolist() == [[2, 1], [1, 1], [0, 1], [0, 0], [1, 0], [2, 0]]
    assert plan.bfs_detours == 0


def test_a_policy_is_loaded_for_single_threaded_inference(monkeypatch):
    """make_action_source loads a named policy with threads=1 and acts with it."""
    calls = []

    class FakePolicy:
        observation_spec = env.EnvConfig().observation_spec()

        def act(self, obs):
            return np.array([EAST])

    def load_policy(name, threads=None):
        calls.append((name, threads))
        return FakePolicy()

    # The real policy module imports torch (slow); the planner only calls load_policy.
    fake = types.ModuleType('hilbert_coverage_ros.policy')
    fake.load_policy = load_policy
    monkeypatch.setitem(sys.modules, 'hilbert_coverage_ros.policy', fake)
    free = np.ones((2, 3), dtype=bool)
    grid_map = GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=2.0)
    source = make_action_source('hppo', grid_map, HilbertIndexer(free))
    assert calls == [('hppo', 1)]
    assert source(np.zeros_like(free), np.array([0, 0])) == EAST


@pytest.mark.parametrize('name', sorted(BASELINES))
def test_every_baseline_is_selectable_and_covers_a_small_map(name):
    free = np.ones((3, 4), dtype=bool)
    free[1, 1] = False
    grid_map = GridMap(free_mask=free, reward_mask=np.zeros_like(free), resolution=2.0)
    source = make_action_source('baseline:' + name, grid_map, HilbertIndexer(free), seed=1)
    plan = roll_out(CoverageModel.empty(free), np.array([0, 0]), source, horizon=60,
                    stall_steps=3)
    covered = np.zeros_like(free)
    covered[plan.cells[:, 1], plan.cells[:, 0]] = True
    assert np.array_equal(covered, free)
    assert np.all(np.abs(np.diff(plan.cells, axis=0)).sum(axis=1) == 1)
    if name in ('hilbert_sweep', 'boustrophedon', 'frontier'):
        assert plan.moves <= 2 * int(free.sum())


def test_unknown_baseline_is_refused():
    free = np.ones((2, 2), dtype=bool)
    grid_map = GridMap(free_mask=free, reward_mask=np.zeros_like(free))
    with pytest.raises(ValueError, match="unknown baseline.*'baseline:frontier'"):
        baseline_actions('nope', grid_map, HilbertIndexer(free))
