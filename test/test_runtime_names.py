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

"""Tests for runtime.names: topic names resolve and are checked as in ROS."""

from hilbert_coverage_ros.runtime.names import resolve_topic_name
import pytest


@pytest.mark.parametrize('topic, namespace, expected', [
    ('waypoints', '/robot_0', '/robot_0/waypoints'),
    ('waypoints', 'robot_0', '/robot_0/waypoints'),
    ('sdk/se2_trajectory', '/robot_1', '/robot_1/sdk/se2_trajectory'),
    ('/coverage/map', '/robot_0', '/coverage/map'),
    ('odom', '/', '/odom'),
    ('~/debug', '/robot_0', '/robot_0/planner/debug'),
    ('~', '/', '/planner'),
])
def test_topic_names_resolve_as_in_ros(topic, namespace, expected):
    assert resolve_topic_name(topic, namespace, 'planner') == expected


@pytest.mark.parametrize('topic', ['', 'a//b', 'odom/', '1odom', 'a b', 'x~'])
def test_invalid_topic_names_are_refused(topic):
    with pytest.raises(ValueError, match='topic name'):
        resolve_topic_name(topic, '/robot_0', 'planner')
