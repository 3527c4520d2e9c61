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

"""SimNode offers the rclpy Node methods the nodes call, with rclpy's argument names."""

import importlib.util
import inspect

from hilbert_coverage_ros.runtime.sim import SimNode
import pytest

METHODS = ('create_publisher', 'create_subscription', 'create_timer', 'declare_parameter',
           'describe_parameter', 'get_parameter', 'has_parameter', 'get_clock', 'get_logger',
           'get_name', 'get_namespace', 'get_fully_qualified_name', 'destroy_node')
# The arguments the nodes pass positionally.
POSITIONAL = {'create_publisher': 3, 'create_subscription': 4, 'create_timer': 2}


@pytest.mark.skipif(importlib.util.find_spec('rclpy') is None, reason='needs rclpy')
def test_sim_node_methods_take_rclpy_node_argument_names():
    from rclpy.node import Node

    for name in METHODS:
        ours = [p for p in inspect.signature(getattr(SimNode, name)).parameters if p != 'self']
        theirs = [p for p in inspect.signature(getattr(Node, name)).parameters if p != 'self']
        assert ours == theirs[:len(ours)], name
        assert len(ours) >= POSITIONAL.get(name, 0), name
