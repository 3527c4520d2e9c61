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

"""Tests for the bridge's keep-apart hold: when it holds, what it resumes with, when it expires."""

from hilbert_coverage_ros.robots.separation_hold import SeparationHold
import numpy as np

NS = 1_000_000_000
POSES = np.column_stack([np.arange(6.0), np.arange(6.0), np.zeros(6), np.zeros(6)])  # 1 m/s in x


def _hold(member=('/robot_', 0)):
    hold = SeparationHold(member, 1.5, 2.0, 1.0 * NS)
    hold.follow(POSES, 10.0)
    return hold


def test_off_outside_a_swarm():
    hold = _hold(member=None)
    assert not hold.hold(np.zeros(2), 10.0, 10 * NS, 0.0)
    assert hold.status()['message'] == 'off' and hold.status()['level'] == 'OK'


def test_holds_short_of_a_robot_ahead_and_resumes_once_it_has_gone():
    hold = _hold()
    # robot_0 itself at the origin, robot_1 2.5 m ahead on the way.
    hold.observe_swarm(np.array([[0.0, 0.0], [2.5, 0.0]]), np.array([10 * NS, 10 * NS]), 10 * NS)
    assert hold.hold(np.zeros(2), 10.0, 10 * NS, 3.0)
    assert hold.holding and hold.held_at == 0.0 and hold.held_since_s == 3.0
    assert hold.reason == 'robot_1 2.50 m away, on the way ahead'
    status = hold.status()
    assert status['level'] == 'WARN' and status['values']['robots_seen'] == 1
    assert hold.resume(np.zeros(2), 10 * NS) is None and hold.holding  # still in the way
    hold.observe_swarm(np.array([[0.0, 0.0], [2.5, 9.0]]), np.array([11 * NS, 11 * NS]), 11 * NS)
    rest = hold.resume(np.zeros(2), 11 * NS)
    np.testing.assert_array_equal(rest, POSES)
    assert not hold.holding and hold.status()['message'] == 'clear'


def test_stale_poses_count_as_nobody_and_a_long_hold_expires():
    hold = _hold()
    hold.observe_swarm(np.array([[0.0, 0.0], [2.5, 0.0]]), np.array([8 * NS, 8 * NS]), 10 * NS)
    assert not hold.hold(np.zeros(2), 10.0, 10 * NS, 0.0)
    hold.observe_swarm(np.array([[0.0, 0.0], [2.5, 0.0]]), np.array([10 * NS, 10 * NS]), 10 * NS)
    assert hold.hold(np.zeros(2), 10.0, 10 * NS, 0.0)
    assert not hold.expired(2.0, 2.0) and hold.expired(2.5, 2.0)
    hold.drop()
    assert not hold.holding and hold.active is None
