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

"""Tests of robots that fail in evaluation episodes (env.episodes failures, rl.evaluate)."""

import json

from hilbert_coverage_ros.env import CoverageCore
from hilbert_coverage_ros.env import episodes as evaluation
from hilbert_coverage_ros.planners.hilbert_sweep import HilbertSweep
from hilbert_coverage_ros.planners.registry import make_baseline
from hilbert_coverage_ros.rl import evaluate as cli
import numpy as np
import pytest


def test_failure_draw_is_reproducible_and_seeded_by_the_map():
    first = evaluation.draw_failures([100, 120, 90], 4, 2, [1000, 1001, 1002])
    again = evaluation.draw_failures([100, 120, 90], 4, 2, [1000, 1001, 1002])
    assert np.array_equal(first.robots, again.robots)
    assert np.array_equal(first.steps, again.steps)
    assert first.robots.shape == first.steps.shape == (3, 2)
    assert all(len(set(row)) == 2 for row in first.robots.tolist())
    assert first.robots.min() >= 0 and first.robots.max() < 4
    assert first.steps.min() >= 1 and (first.steps.max(axis=1) <= [25, 30, 22]).all()
    draws = {tuple(evaluation.draw_failures([400], 8, 1, [s]).steps.ravel()) for s in range(8)}
    assert len(draws) > 1  # another map seed, another draw
    none = evaluation.draw_failures([100], 4, 0, [0])
    assert none.robots.shape == (1, 0)
    assert not none.down(np.array([50]), 4).any()


@pytest.mark.parametrize('failures', [4, 5, -1, 1.5, True])
def test_failures_need_a_survivor(failures):
    with pytest.raises(ValueError, match='failures'):
        evaluation.draw_failures([100], 4, failures, [0])


class RecordingSweep(HilbertSweep):
    """The Hilbert-partition sweep, recording every agent's cell and the monitor's reports."""

    def reset(self, core):
        super().reset(core)
        self.trace = []  # trace[t]: every agent's cell at step t
        self.reports = []

    def robots_lost(self, core, lost, env_ids):
        self.reports.append((core.t.copy(), lost.copy()))
        super().robots_lost(core, lost, env_ids)

    def act(self, core):
        self.trace.append(core.positions().copy())
        return super().act(core)


def test_failed_agent_never_moves_and_the_survivors_finish():
    config = evaluation.evaluation_config(12, 4)
    maps = evaluation.evaluation_maps(12, 3, seed=0, config=config)
    plan = evaluation.draw_failures([int(m.free_mask.sum()) for m in maps], 4, 1,
                                    [1000, 1001, 1002])
    sweep = RecordingSweep()
    episodes = evaluation.run_episodes(sweep, config, maps, failures=plan)
    assert episodes['completed'].all()  # 3 of 4 cover every free cell within the horizon
    trace = np.asarray(sweep.trace)  # (steps, B, N, 2)
    checked = 0
    for b in range(3):
        robot, step = int(plan.robots[b, 0]), int(plan.steps[b, 0])
        steps = int(episodes['steps'][b])
        if step >= steps:
            continue
        still = trace[step:steps, b, robot]
        assert (still == still[0]).all(), f'env {b}: agent {robot} moved after step {step}'
        checked += (trace[:step, b, robot] != still[0]).any()  # it did move before
    assert checked >= 2
    # The monitor tells the team one step after each failure, not before.
    for t, lost in sweep.reports:
        for b in np.flatnonzero(lost.any(axis=1)):
            assert t[b] >= plan.steps[b, 0] + evaluation.LOST_AFTER_STEPS


def test_survivors_resplit_the_rest_of_the_curve():
    config = evaluation.evaluation_config(16, 4)
    maps = evaluation.evaluation_maps(16, 1, seed=0, config=config)
    core = CoverageCore(config, num_envs=1, maps=maps)
    sweep = make_baseline('hilbert_sweep')
    core.reset()
    sweep.reset(core)
    for _ in range(10):
        core.step(sweep.act(core))
    lost = np.array([[False, True, False, False]])
    before = core.curve_guided_actions().copy()
    sweep.robots_lost(core, lost, np.array([0]))
    core.robots_lost(lost, np.array([0]))
    order = core.layouts[0].order
    left = np.flatnonzero(~core.is_visited(order))
    for guide in (sweep.guide, core.guide):
        pointers = guide.pointer[[0, 2, 3]]
        # Three near-equal cuts of what is left, each starting at an unvisited cell.
        assert len(set(pointers.tolist())) == 3 and np.isin(pointers, left).all()
        shares = np.diff(np.searchsorted(left, np.sort(pointers)))
        assert shares.min() >= len(left) // 3 - 1
    assert core.curve_guided_actions().shape == before.shape  # the policy input, re-split


def test_cli_failures_keep_the_keys(tmp_path, capsys):
    out = tmp_path / 'r.json'
    assert cli.main(['--baseline', 'hilbert_sweep', 'frontier', '--agents', '3', '--grid', '10',
                     '--episodes', '2', '--failures', '1', '--json', str(out)]) == 0
    results = json.loads(out.read_text())['results']
    assert [r['method'] for r in results] == ['hilbert_sweep', 'frontier']
    for r in results:
        assert set(evaluation.RESULT_KEYS) <= set(r) and r['failures'] == 1
        assert r['completed'] == 1.0
    capsys.readouterr()
    assert cli.main(['--baseline', 'random', '--agents', '2,4', '--failures', '2']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '--failures' in err


def test_the_curve_guide_goes_round_a_lost_robot():
    from hilbert_coverage_ros.core.grid import GridMap
    from hilbert_coverage_ros.env.layout import VISITED_BIT

    config = evaluation.evaluation_config(3, 2)
    open_map = GridMap(np.ones((3, 3), dtype=bool), np.zeros((3, 3), dtype=bool))
    core = CoverageCore(config, num_envs=1, maps=[open_map])
    core.reset(starts=np.array([[[0, 1], [1, 1]]]))  # agent 1 stands between 0 and (2, 1)
    layout = core.layouts[0]
    others = layout.cell_lin(np.array([[x, y] for x in range(3) for y in range(3)
                                       if (x, y) != (2, 1)]))
    core.state[others] |= VISITED_BIT  # only (2, 1) is left
    core.guide.reset()
    assert core.curve_guided_actions()[0, 0] == 2  # east, through agent 1
    core.robots_lost(np.array([[False, True]]), np.array([0]))
    assert core.curve_guided_actions()[0, 0] in (0, 1)  # north or south, round the fallen robot
