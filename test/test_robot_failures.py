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

"""Tests of robots that fail in the swarm: --fail-robot, the monitor's report, the take-over."""

import json
from pathlib import Path
import sys

from hilbert_coverage_ros import orchestrator
from hilbert_coverage_ros.bags.reader import BagStream
from hilbert_coverage_ros.core.coverage_tracking import CoverageTracker, LOST, REACHABLE
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.nodes.coverage_monitor import lost_robots, RobotLink, stats_statuses
from hilbert_coverage_ros.planners.order_sweep import OrderActions
from hilbert_coverage_ros.planners.partition import robot_share
from hilbert_coverage_ros.planners.robot_planner import RobotPlanner
from hilbert_coverage_ros.runtime import conversions, launch
from hilbert_coverage_ros.swarm.faults import (
    BridgeFailures, Fault, parse_fault, robot_failures)
import numpy as np
import pytest


def test_fail_robot_parses_and_orders_by_time():
    faults = [parse_fault('fail', '2@30.5'), parse_fault('kill', '0@1'),
              parse_fault('fail', '1@10')]
    assert faults[0] == Fault('fail', 2, 30.5)
    assert robot_failures(faults, 3) == [Fault('fail', 1, 10.0), Fault('fail', 2, 30.5)]
    with pytest.raises(ValueError, match='--fail-robot 2@30.5: robot index must be below'):
        robot_failures(faults, 2)


@pytest.mark.parametrize('text, message', [
    ('1', "--fail-robot '1': expected I@T"),
    ('x@3', "--fail-robot 'x@3': expected I@T"),
    ('1@3:2', "--fail-robot '1@3:2': expected I@T"),
    ('-1@3', 'index >= 0'),
    ('1@-3', 'times in [0, 1e6) s'),
    ('4@3', '--fail-robot 4@3: robot index must be below --robots 4'),
])
def test_bad_fail_robot_is_one_line_and_exit_2(text, message, capsys):
    code = orchestrator.main(['--runtime', 'sim', '--no-bag', '--no-plot', '--robots', '4',
                              f'--fail-robot={text}'])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err


def test_fail_robot_refuses_hosts_and_host_faults_need_hosts(capsys):
    assert orchestrator.main(['--runtime', 'sim', '--no-bag', '--no-plot',
                              '--kill-host', '1@3']) == 2
    assert capsys.readouterr().err.strip() == \
        'swarm: --cut-link and --kill-host need --runtime ros --hosts'


def test_bridge_failures_kill_the_robots_bridge_and_simulator_on_time():
    sleep = (sys.executable, '-c', 'import time; time.sleep(60)')
    plan = [launch.ProcessSpec(f'robot_{i}/{exe}', sleep)
            for i in range(2) for exe in ('spot_bridge', 'kinematic_sim', 'planner')]
    children = launch.start_children(plan)
    try:
        watched = list(children)
        failures = BridgeFailures([Fault('fail', 1, 2.0)], 2, children, watched)
        failures.on_step(int(1.98e9))
        assert failures.alive == [0, 1] and len(watched) == 6
        failures.on_step(int(2.0e9))
        for child in children:
            child.process.wait(timeout=5) if child.spec.name in (
                'robot_1/spot_bridge', 'robot_1/kinematic_sim') else None
        dead = {c.spec.name for c in children if c.process.poll() is not None}
        assert dead == {'robot_1/spot_bridge', 'robot_1/kinematic_sim'}
        assert {c.spec.name for c in watched} == {c.spec.name for c in children} - dead
        assert failures.alive == [0]
        assert failures.events == [{'t_s': 2.0, 'robot': 'robot_1', 'event': 'bridge failed'}]
    finally:
        launch.stop_children(children)


def test_lost_robots_read_back_from_the_monitors_stats():
    tracker = CoverageTracker(np.ones((3, 3), dtype=bool), 3)
    links = [RobotLink(REACHABLE, 0.1), RobotLink(LOST, 31.0, 5), RobotLink('unreachable', 3.0)]
    statuses = stats_statuses(tracker.stats(), ['robot_0', 'robot_1', 'robot_2'], 'm', links)
    msg = conversions.diagnostic_array(statuses, 0)
    assert lost_robots(conversions.statuses_from_diagnostic_array(msg), 'robot_') == {1}
    assert lost_robots(conversions.statuses_from_diagnostic_array(msg), 'spot_') == set()


def test_survivors_cut_the_same_rest_each_their_own_part():
    free = np.ones((8, 8), dtype=bool)
    indexer = HilbertIndexer(free)
    visited = np.zeros_like(free)
    cells = indexer.cells
    visited[cells[:20, 1], cells[:20, 0]] = True  # the first 20 cells of the order are done
    team = cells[[5, 30, 50]]  # three survivors; a fallen robot stands at order position 40
    pointers = [robot_share(free, cells, visited, team, me, cells[[40]]) for me in range(3)]
    assert len(set(pointers)) == 3 and min(pointers) >= 20
    left = np.flatnonzero(~visited[cells[:, 1], cells[:, 0]])
    left = left[left != 40]
    shares = np.diff(np.searchsorted(left, sorted(pointers) + [64]))
    assert shares.min() >= len(left) // 3 - 1  # near-equal parts of what is left
    everything = visited.copy()
    everything[:] = True
    assert robot_share(free, cells, everything, team, 0) is None


def test_take_over_moves_the_pointer_and_the_next_plan_follows_it():
    free = np.ones((4, 4), dtype=bool)
    indexer = HilbertIndexer(free)
    planner = RobotPlanner(free, OrderActions(free, indexer.cells), horizon=3, stall_steps=3,
                           replan_period_s=100.0)
    planner.observe_cell(indexer.cells[0])
    first = planner.update(0.0)
    assert first is not None and (first.cells[1] == indexer.cells[1]).all()
    planner.take_over(10)
    again = planner.update(1.0)  # the period is over: re-plans from the new pointer at once
    assert again is not None and again.reason == 'period'
    # Straight for cell 10 of the order (BFS), not on along 1, 2, 3.
    distance = np.abs(again.cells - indexer.cells[10]).sum(axis=1)
    assert (np.diff(distance) == -1).all(), again.cells


@pytest.mark.parametrize('robots, grid, failures', [
    (2, 6, ['1@8']), (2, 6, ['0@8']), (3, 8, ['1@10', '2@30'])])
def test_survivors_cover_every_cell_after_robots_fail_in_the_swarm(
        robots, grid, failures, tmp_path):
    """The swarm end to end: the lost robots' cells are covered, and they move no more."""
    params = tmp_path / 'params.yaml'
    text = (Path(__file__).resolve().parent.parent / 'params' / 'swarm.yaml').read_text()
    params.write_text(text.replace('lost_after_s: 30.0', 'lost_after_s: 10.0'), encoding='utf-8')
    summary_path, bag = tmp_path / 'summary.json', tmp_path / 'bag'
    args = ['--runtime', 'sim', '--robots', str(robots), '--grid', str(grid), '--density', '0',
            '--params', str(params), '--bag', str(bag), '--json', str(summary_path),
            '--no-plot', '--max-sim-time', '600']
    assert orchestrator.main(args + [f'--fail-robot={f}' for f in failures]) == 0
    summary = json.loads(summary_path.read_text(encoding='utf-8'))
    assert summary['coverage_ratio'] == 1.0
    faults = [parse_fault('fail', f) for f in failures]
    assert [(e['t_s'], e['robot']) for e in summary['failures']] == [
        (f.at_s, f'robot_{f.robot}') for f in faults]
    last_pose = {}
    for topic, _, stamp_ns, _ in BagStream(bag).messages(
            lambda topic, _: topic.endswith('/ground_truth')):
        last_pose[topic] = stamp_ns * 1e-9
    for fault in faults:  # its simulator stopped with its bridge: no ground truth after
        assert last_pose[f'/robot_{fault.robot}/ground_truth'] <= fault.at_s + 0.1
