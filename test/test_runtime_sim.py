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

"""Tests for runtime.sim: node names, publishing, clock and logger, parameters."""

from hilbert_coverage_ros.runtime import conversions, msgs
from hilbert_coverage_ros.runtime.names import normalize_namespace
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
import pytest


def test_invalid_node_names_and_namespaces_are_refused():
    executor = SimExecutor()
    with pytest.raises(ValueError, match='node name'):
        SimNode('my-node', '/', executor)
    with pytest.raises(ValueError, match='namespace'):
        SimNode('planner', '/robot 0', executor)
    assert normalize_namespace('') == '/'
    node = SimNode('planner', 'robot_0', executor)
    assert (node.get_name(), node.get_namespace()) == ('planner', '/robot_0')
    with pytest.raises(ValueError, match='already exists'):
        SimNode('planner', '/robot_0', executor)


def test_publishing_the_wrong_type_is_an_error_logged_and_not_delivered():
    executor = SimExecutor()
    node = SimNode('planner', '/robot_0', executor)
    pub = node.create_publisher(msgs.Path, 'waypoints', 10)
    received = []
    node.create_subscription(msgs.Path, 'waypoints', received.append, 10)
    node.create_timer(1.0, lambda: pub.publish(conversions.odometry(0, 0, 0, 0, 0, 0, 0)))
    executor.spin_for(1.0)
    assert received == []
    assert 'expected nav_msgs/msg/Path' in node.get_logger().lines('ERROR')[0]
    with pytest.raises(ValueError, match='carries nav_msgs/msg/Path'):
        node.create_subscription(msgs.Odometry, 'waypoints', received.append, 10)


def test_clock_and_logger_follow_sim_time():
    executor = SimExecutor(start_time_ns=1_500_000_000)
    node = SimNode('clock', '/robot_2', executor)
    now = node.get_clock().now()
    assert now.nanoseconds == 1_500_000_000 and now.seconds_nanoseconds() == (1, 500_000_000)
    assert conversions.time_to_ns(now.to_msg()) == 1_500_000_000
    node.create_timer(0.5, lambda: node.get_logger().info('tick', throttle_duration_sec=1.0))
    executor.spin_for(2.0)
    records = node.get_logger().records
    assert [r.time_ns for r in records] == [2_000_000_000, 3_000_000_000]
    assert records[0].logger == 'robot_2.clock'
    assert (node.get_clock().now() - now).nanoseconds == 2_000_000_000


def test_parameters_take_overrides_of_the_same_ros_type_only(tmp_path):
    params = tmp_path / 'p.yaml'
    params.write_text('/**/planner:\n  ros__parameters:\n    horizon: 12\n    rate: 2.0\n',
                      encoding='utf-8')
    executor = SimExecutor()
    node = SimNode('planner', '/robot_0', executor, params_files=[params],
                   parameter_overrides={'rate': 4.0, 'name': 'x'})
    assert node.declare_parameter('horizon', 8).value == 12
    assert not node.has_parameter('rate')
    assert node.declare_parameter('rate', 1.0).value == 4.0
    assert node.declare_parameter('unset', 'default').value == 'default'
    with pytest.raises(ValueError, match="'name'.*does not match"):
        node.declare_parameter('name', 3)
    with pytest.raises(ValueError, match='not declared'):
        node.get_parameter('missing')
    other = SimNode('planner', '/robot_1', executor, parameter_overrides={'rate': 1})
    with pytest.raises(ValueError, match='rate'):
        other.declare_parameter('rate', 1.0)


def _descriptor(lo, hi, step=0, description='limit'):
    if isinstance(lo, float):
        limits = msgs.make('rcl_interfaces/msg/FloatingPointRange', from_value=lo, to_value=hi,
                           step=float(step))
        return msgs.make('rcl_interfaces/msg/ParameterDescriptor', description=description,
                         read_only=True, floating_point_range=[limits])
    limits = msgs.make('rcl_interfaces/msg/IntegerRange', from_value=lo, to_value=hi, step=step)
    return msgs.make('rcl_interfaces/msg/ParameterDescriptor', description=description,
                     read_only=True, integer_range=[limits])


@pytest.mark.parametrize('lo, hi, step, value, accepted', [
    (0.0, 1.0, 0, 1.0, True),
    (0.0, 1.0, 0, 0.0, True),
    (0.0, 1.0, 0, 1.0 + 1e-7, True),  # rclpy's PARAM_REL_TOL (1e-6) on the bound
    (0.0, 1.0, 0, 1.0 + 1e-5, False),
    (0.0, 1.0, 0, -1e-300, False),
    (0.0, 1.0, 0, float('nan'), False),
    (0.0, 1.0, 0, float('inf'), False),
    (1.0, 0.0, 0, 0.5, True),  # from_value > to_value: rclpy takes min and max
    (0.0, 1.0, 0.25, 0.5, True),
    (0.0, 1.0, 0.25, 0.6, False),
    (1, 10, 0, 10, True),
    (1, 10, 0, 11, False),
    (1, 10, 0, 0, False),
    (1, 10, 3, 7, True),
    (1, 10, 3, 8, False),
    (1, 10, 3, 10, True),  # a bound is always valid, step or not
])
def test_declare_parameter_applies_the_descriptor_range_as_rclpy_does(
        lo, hi, step, value, accepted):
    default = lo if lo <= hi else hi
    node = SimNode('limits', '/robot_0', SimExecutor(), parameter_overrides={'limit': value})
    descriptor = _descriptor(lo, hi, step)
    if accepted:
        assert node.declare_parameter('limit', default, descriptor).value == value
        assert node.describe_parameter('limit') is descriptor
    else:
        with pytest.raises(ValueError, match='Invalid parameter value .* out of range|step'):
            node.declare_parameter('limit', default, descriptor)
        assert not node.has_parameter('limit')
        with pytest.raises(ValueError, match='not declared'):
            node.describe_parameter('limit')


def test_declare_parameter_checks_the_default_and_keeps_name_and_type_in_the_descriptor():
    node = SimNode('limits', '/', SimExecutor())
    with pytest.raises(ValueError, match='Min: 1, Max: 10, value: 0'):
        node.declare_parameter('count', 0, _descriptor(1, 10))
    descriptor = _descriptor(0.0, 1.0)
    descriptor.name, descriptor.type = 'ignored', 0
    node.declare_parameter('gain', 0.5, descriptor)
    described = node.describe_parameter('gain')
    assert (described.name, described.type, described.read_only) == ('gain', 3, True)
    # Without a descriptor: one with the type of the default, as rclpy makes it.
    node.declare_parameter('frame', 'map')
    plain = node.describe_parameter('frame')
    assert (plain.name, plain.type, plain.read_only, plain.dynamic_typing) == (
        'frame', 4, False, False)
    node.declare_parameter('anything')
    assert node.describe_parameter('anything').dynamic_typing


def test_a_range_of_the_other_number_type_does_not_apply():
    node = SimNode('limits', '/', SimExecutor())
    assert node.declare_parameter('n', 50, _descriptor(0.0, 1.0)).value == 50
    assert node.declare_parameter('x', 50.0, _descriptor(0, 1)).value == 50.0
