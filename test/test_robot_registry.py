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

"""Tests for the robot SDK registry and the simulation's stub SDK it names for 'sim'."""

import importlib
import math

from hilbert_coverage_ros.robots import registry
from hilbert_coverage_ros.robots.sdk import RobotSdk, SdkSettings
from hilbert_coverage_ros.robots.topic_sdk import TopicSdk
import numpy as np
import pytest


def _settings(sent):
    return SdkSettings('', 'odom', 1.0, 1.2, [],
                       lambda *args: sent.append(('trajectory',) + args),
                       lambda *args: sent.append(('stop',) + args))


def test_every_registered_factory_imports_without_its_sdk():
    for name, kind in registry.SDKS.items():
        assert callable(getattr(importlib.import_module(kind.module), kind.factory)), name
    assert registry.sdk_kind('bosdyn').needs_hostname
    assert registry.sdk_kind('sim').odometry_state and not registry.sdk_kind('sim').needs_hostname


def test_an_unknown_or_missing_sdk_is_a_value_error(monkeypatch):
    with pytest.raises(ValueError, match=r"sdk must be one of \('sim', 'bosdyn'\), got 'grpc'"):
        registry.sdk_kind('grpc')
    monkeypatch.setitem(registry.SDKS, 'absent', registry.SdkKind(
        'hilbert_coverage_ros.robots.no_such_robot', 'connect'))
    with pytest.raises(ValueError, match="sdk 'absent': No module named"):
        registry.connect('absent', _settings([]))


def test_the_sim_sdk_publishes_through_the_bridge_and_needs_the_lease():
    sent = []
    sdk = registry.connect('sim', _settings(sent))
    assert isinstance(sdk, TopicSdk) and isinstance(sdk, RobotSdk)
    poses = np.array([[0.0, 1.0, 1.0, 0.0], [1.0, 2.0, 1.0, 0.0]])
    refused = sdk.send_se2_trajectory(poses, 5.0, 'odom')
    assert not refused.accepted and refused.message == 'no lease held' and sent == []
    sdk.acquire_lease()
    assert sdk.send_se2_trajectory(poses, 5.0, 'odom').accepted and sdk.executing
    assert sent[0][0] == 'trajectory' and sent[0][2:] == (5.0, 'odom')
    sdk.stop()
    assert sent[1] == ('stop', 0.0, 'odom') and not sdk.executing


def test_the_sim_sdk_reports_odometry_with_the_twist_in_the_world_frame():
    sdk = TopicSdk(lambda *args: None, lambda *args: None, 'odom')
    with pytest.raises(ValueError, match='no odometry'):
        sdk.robot_state()
    sdk.observe_odometry(7.5, (1.0, 2.0, math.pi / 2), (1.0, 0.0, 0.3))
    state = sdk.robot_state()
    assert (state.time_s, state.x, state.y, state.omega) == (7.5, 1.0, 2.0, 0.3)
    assert state.vx == pytest.approx(0.0, abs=1e-12) and state.vy == pytest.approx(1.0)
    assert state.frame == 'odom' and not state.lease_held
