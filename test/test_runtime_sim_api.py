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

"""SimNode and rclpy's Node offer the NodeHandle the nodes call, with rclpy's argument names."""

import importlib.util
import inspect

from hilbert_coverage_ros.runtime.node_handle import GraphNodeHandle, NodeHandle
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
import pytest

METHODS = ('create_publisher', 'create_subscription', 'create_timer', 'declare_parameter',
           'describe_parameter', 'get_parameter', 'has_parameter', 'get_clock', 'get_logger',
           'get_name', 'get_namespace', 'get_fully_qualified_name', 'destroy_node')
# The arguments the nodes pass positionally.
POSITIONAL = {'create_publisher': 3, 'create_subscription': 4, 'create_timer': 2}
HAVE_RCLPY = importlib.util.find_spec('rclpy') is not None


def protocol_methods(protocol):
    """Return the names of the methods a protocol of runtime.node_handle states, bases included."""
    return sorted({name for cls in protocol.__mro__ if cls.__module__ == NodeHandle.__module__
                   for name, value in vars(cls).items()
                   if callable(value) and not name.startswith('_')})


def assert_takes(protocol, implementation, name):
    """Assert that implementation.name accepts every call protocol.name allows, as it names it."""
    ours = list(inspect.signature(getattr(protocol, name)).parameters.values())[1:]
    theirs = list(inspect.signature(getattr(implementation, name)).parameters.values())[1:]
    positional = [p for p in ours if p.kind == p.POSITIONAL_OR_KEYWORD]
    keyword = [p for p in ours if p.kind == p.KEYWORD_ONLY]
    assert [p.name for p in theirs[:len(positional)]] == [p.name for p in positional], name
    for mine, other in zip(positional, theirs, strict=False):
        assert other.kind == other.POSITIONAL_OR_KEYWORD, (name, other.name)
        assert mine.default is mine.empty or other.default is not other.empty, (name, other.name)
    for extra in theirs[len(positional):]:
        required = extra.default is extra.empty and extra.kind in (extra.POSITIONAL_OR_KEYWORD,
                                                                   extra.KEYWORD_ONLY)
        assert not required or extra.name in {p.name for p in keyword}, (name, extra.name)
    by_name = {p.name: p for p in theirs}
    for mine in keyword:
        assert mine.name in by_name and by_name[mine.name].kind in (
            mine.KEYWORD_ONLY, mine.POSITIONAL_OR_KEYWORD), (name, mine.name)
        assert by_name[mine.name].default is not mine.empty, (name, mine.name)


@pytest.mark.skipif(not HAVE_RCLPY, reason='needs rclpy')
def test_sim_node_methods_take_rclpy_node_argument_names():
    from rclpy.node import Node

    for name in METHODS:
        ours = [p for p in inspect.signature(getattr(SimNode, name)).parameters if p != 'self']
        theirs = [p for p in inspect.signature(getattr(Node, name)).parameters if p != 'self']
        assert ours == theirs[:len(ours)], name
        assert len(ours) >= POSITIONAL.get(name, 0), name


def test_the_node_handle_protocol_names_the_methods_compared_with_rclpy():
    assert set(protocol_methods(NodeHandle)) <= set(METHODS)


def test_sim_node_satisfies_the_node_handle_protocol():
    node = SimNode('handle', '/robot_0', SimExecutor())
    assert isinstance(node, NodeHandle)
    assert not isinstance(node, GraphNodeHandle)  # the graph queries are rclpy's alone
    for name in protocol_methods(NodeHandle):
        assert_takes(NodeHandle, SimNode, name)


@pytest.mark.skipif(not HAVE_RCLPY, reason='needs rclpy')
@pytest.mark.parametrize('protocol', [NodeHandle, GraphNodeHandle])
def test_rclpy_node_has_every_method_of_the_protocols_with_a_compatible_signature(protocol):
    from rclpy.node import Node

    for name in protocol_methods(protocol):
        assert callable(getattr(Node, name, None)), name
        assert_takes(protocol, Node, name)
