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

"""
declare_params on real rclpy Nodes: the descriptors rclpy keeps, the ranges it enforces.

Each test runs rclpy in its own Context with DDS discovery limited to this host and a random
domain id, and shuts it down afterwards. Skipped where rclpy is not installed.
"""

import dataclasses
import importlib
import inspect
import math
import random
import types

from hilbert_coverage_ros.nodes.common import MapParams
from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorParams
from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimParams
from hilbert_coverage_ros.nodes.planner import PlannerParams
from hilbert_coverage_ros.nodes.spot_bridge import SpotBridgeParams
from hilbert_coverage_ros.nodes.trajectory import TrajectoryParams
from hilbert_coverage_ros.runtime.params import (
    declare_params, param_spec, PARAMETER_TYPES, range_refusal)
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
from hypothesis import given, settings, strategies as st
import pytest

rclpy = pytest.importorskip('rclpy')
rclpy_context = pytest.importorskip('rclpy.context')
rclpy_exceptions = pytest.importorskip('rclpy.exceptions')
rclpy_node = pytest.importorskip('rclpy.node')
rclpy_parameter = pytest.importorskip('rclpy.parameter')
rcl_msgs = importlib.import_module('rcl_interfaces.msg')
Parameter = rclpy_parameter.Parameter

NODES = [('map_user', MapParams), ('planner', PlannerParams), ('trajectory', TrajectoryParams),
         ('spot_bridge', SpotBridgeParams), ('kinematic_sim', KinematicSimParams),
         ('coverage_monitor', CoverageMonitorParams)]


@pytest.fixture
def make_node(monkeypatch):
    """Return make(name, args, overrides): an rclpy Node in '/robot_0' in a Context of its own."""
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    made = []

    def make(name, args=None, overrides=None):
        context = rclpy_context.Context()
        rclpy.init(args=args, context=context)
        made.append((context, []))
        node = rclpy_node.Node(name, namespace='/robot_0', context=context,
                               parameter_overrides=overrides, start_parameter_services=False,
                               enable_rosout=False)
        made[-1][1].append(node)
        return node

    yield make
    for context, created in made:
        for node in created:
            node.destroy_node()
        context.try_shutdown()


@pytest.mark.parametrize('name, params_class', NODES, ids=[n for n, _ in NODES])
def test_rclpy_describes_every_parameter_as_declared(make_node, name, params_class):
    node = make_node(name)
    params = declare_params(node, params_class)
    assert params == params_class()
    for field in dataclasses.fields(params_class):
        spec = param_spec(field)
        descriptor = node.describe_parameter(field.name)
        assert isinstance(descriptor, rcl_msgs.ParameterDescriptor)
        assert descriptor.name == field.name and descriptor.read_only
        assert descriptor.description == spec.description
        assert descriptor.additional_constraints == spec.constraints
        expected_type = {bool: 'bool', int: 'integer', float: 'double', str: 'string'}[
            type(field.default)]
        assert descriptor.type == PARAMETER_TYPES[expected_type]
        floats = [(r.from_value, r.to_value, r.step) for r in descriptor.floating_point_range]
        ints = [(r.from_value, r.to_value, r.step) for r in descriptor.integer_range]
        if spec.lo is None:
            assert floats == [] and ints == []
        elif isinstance(field.default, float):
            assert floats == [(spec.lo, spec.hi, 0.0)] and ints == []
        else:
            assert ints == [(spec.lo, spec.hi, 0)] and floats == []
    # read-only: a later change (ros2 param set) is refused, not silently ignored.
    first = dataclasses.fields(params_class)[0].name
    result = node.set_parameters([Parameter(first, value=getattr(params, first))])[0]
    assert not result.successful and 'read-only' in result.reason


def _sim_message(name, params_class, overrides):
    node = SimNode(name, '/robot_0', SimExecutor(), parameter_overrides=overrides)
    with pytest.raises(ValueError) as info:
        declare_params(node, params_class)
    return str(info.value)


def test_an_out_of_range_command_line_override_is_a_value_error_naming_everything(make_node):
    node = make_node('spot_bridge', args=['--ros-args', '-p', 'odom_timeout_s:=-1.0'])
    with pytest.raises(ValueError) as info:
        declare_params(node, SpotBridgeParams)
    message = str(info.value)
    assert message.startswith("/robot_0/spot_bridge: parameter 'odom_timeout_s' must lie in "
                              '[0.001, 3600.0] ('), message
    assert '(-1.0)' in message and 'out of range' in message
    assert type(info.value.__cause__).__name__ == 'InvalidParameterValueException'
    # The embedded runtime refuses the same value in the same words.
    assert message == _sim_message('spot_bridge', SpotBridgeParams, {'odom_timeout_s': -1.0})


@pytest.mark.parametrize('name, params_class, parameter, value', [
    ('spot_bridge', SpotBridgeParams, 'setpoint_timeout_s', 1e300),
    ('spot_bridge', SpotBridgeParams, 'status_period_s', 0.0),
    ('planner', PlannerParams, 'settle_radius_m', math.nan),
    ('planner', PlannerParams, 'map_width_cells', 100_001),
    ('kinematic_sim', KinematicSimParams, 'seed', -1),
    ('coverage_monitor', CoverageMonitorParams, 'max_odom_age_s', -0.5),
])
def test_out_of_range_overrides_are_refused_as_on_sim_node(make_node, name, params_class,
                                                           parameter, value):
    node = make_node(name, overrides=[Parameter(parameter, value=value)])
    with pytest.raises(ValueError) as info:
        declare_params(node, params_class)
    assert str(info.value).startswith(f'/robot_0/{name}: parameter {parameter!r} must lie in ')
    assert str(info.value) == _sim_message(name, params_class, {parameter: value})
    assert not node.has_parameter(parameter)


def test_a_wrong_typed_override_is_not_swallowed(make_node):
    node = make_node('spot_bridge', args=['--ros-args', '-p', 'odom_timeout_s:=1'])
    with pytest.raises(rclpy_exceptions.InvalidParameterTypeException):
        declare_params(node, SpotBridgeParams)


ROSBAGS_DEFAULTS = {
    'rcl_interfaces/msg/ParameterDescriptor': {
        'name': '', 'type': 0, 'description': '', 'additional_constraints': '',
        'read_only': False, 'dynamic_typing': False, 'floating_point_range': [],
        'integer_range': []},
    'rcl_interfaces/msg/FloatingPointRange': {'from_value': 0.0, 'to_value': 0.0, 'step': 0.0},
    'rcl_interfaces/msg/IntegerRange': {'from_value': 0, 'to_value': 0, 'step': 0},
}


def test_descriptors_are_rosidl_messages_whatever_the_message_backend(make_node, monkeypatch):
    """With msgs building rosbags classes, an rclpy Node still gets rcl_interfaces classes."""
    from hilbert_coverage_ros.runtime import msgs

    def rosbags_make(type_name, **fields):
        return msgs.TYPESTORE.types[type_name](**{**ROSBAGS_DEFAULTS[type_name], **fields})

    assert not isinstance(rosbags_make('rcl_interfaces/msg/ParameterDescriptor'),
                          rcl_msgs.ParameterDescriptor)
    monkeypatch.setattr(msgs, 'make', rosbags_make)
    node = make_node('trajectory')
    declare_params(node, TrajectoryParams)
    descriptor = node.describe_parameter('v_max_mps')
    assert isinstance(descriptor, rcl_msgs.ParameterDescriptor)
    assert isinstance(descriptor.floating_point_range[0], rcl_msgs.FloatingPointRange)
    assert descriptor.floating_point_range[0].to_value == 10.0


_STUB = types.SimpleNamespace(PARAM_REL_TOL=rclpy_node.Node.PARAM_REL_TOL)


def _rclpy_reason(value, lo, hi, step):
    """Return rclpy's own verdict on value for a range: None if accepted, else its reason."""
    if isinstance(value, float):
        limits = rcl_msgs.FloatingPointRange(from_value=lo, to_value=hi, step=step)
        result = rclpy_node.Node._apply_floating_point_range(_STUB, Parameter('p', value=value),
                                                             limits)
    else:
        limits = rcl_msgs.IntegerRange(from_value=lo, to_value=hi, step=step)
        result = rclpy_node.Node._apply_integer_range(_STUB, Parameter('p', value=value), limits)
    return None if result.successful else result.reason


def _ours(value, lo, hi, step):
    if isinstance(value, float):
        limits = [rcl_msgs.FloatingPointRange(from_value=lo, to_value=hi, step=step)]
        descriptor = rcl_msgs.ParameterDescriptor(floating_point_range=limits)
    else:
        limits = [rcl_msgs.IntegerRange(from_value=lo, to_value=hi, step=step)]
        descriptor = rcl_msgs.ParameterDescriptor(integer_range=limits)
    return range_refusal('p', value, descriptor)


BOUND = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(lo=BOUND, hi=BOUND, step=st.sampled_from([0.0, 0.25, 1e-3]),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), BOUND,
                       st.sampled_from([0.0, 1e300, 3600.0 * (1 + 1e-7), 3600.0 * (1 + 1e-5)])))
def test_double_ranges_refuse_exactly_what_rclpy_refuses(lo, hi, step, value):
    assert _ours(value, lo, hi, step) == _rclpy_reason(value, lo, hi, step)


@settings(max_examples=300, deadline=None)
@given(lo=st.integers(-1000, 1000), hi=st.integers(-1000, 1000), step=st.sampled_from([0, 1, 3]),
       value=st.integers(-2000, 2000))
def test_integer_ranges_refuse_exactly_what_rclpy_refuses(lo, hi, step, value):
    assert _ours(value, lo, hi, step) == _rclpy_reason(value, lo, hi, step)


def test_sim_node_describe_parameter_takes_rclpy_s_arguments():
    ours = list(inspect.signature(SimNode.describe_parameter).parameters)
    theirs = list(inspect.signature(rclpy_node.Node.describe_parameter).parameters)
    assert ours == theirs
