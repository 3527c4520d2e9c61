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

"""Every node parameter has a description and, if it is a number, a range that is enforced."""

import dataclasses
import importlib
import math
import pkgutil

from hilbert_coverage_ros import nodes
from hilbert_coverage_ros.nodes.planner import PlannerNode
from hilbert_coverage_ros.nodes.spot_bridge import SpotBridgeNode, SpotBridgeParams
from hilbert_coverage_ros.runtime.params import declare_params, param_spec
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
import pytest


def _params_classes() -> dict:
    """Return {name: class} of every *Params dataclass defined in hilbert_coverage_ros.nodes."""
    found = {}
    for info in pkgutil.iter_modules(nodes.__path__):
        module = importlib.import_module(f'{nodes.__name__}.{info.name}')
        for name, value in vars(module).items():
            if (name.endswith('Params') and dataclasses.is_dataclass(value)
                    and value.__module__ == module.__name__):
                found[name] = value
    return found


PARAMS_CLASSES = _params_classes()
FIELDS = [(cls, field) for cls in PARAMS_CLASSES.values() for field in dataclasses.fields(cls)]
NUMBERS = [(cls, field) for cls, field in FIELDS
           if field.type in (int, float, 'int', 'float')]
# (params class name, node name): the nodes as the swarm runs them.
NODE_NAMES = {'MapParams': 'map_user', 'PlannerParams': 'planner',
              'TrajectoryParams': 'trajectory', 'SpotBridgeParams': 'spot_bridge',
              'KinematicSimParams': 'kinematic_sim', 'CoverageMonitorParams': 'coverage_monitor',
              'BagRecorderParams': 'bag_recorder'}


def _ids(pairs):
    return [f'{cls.__name__}.{field.name}' for cls, field in pairs]


def test_every_node_params_class_is_found():
    assert set(PARAMS_CLASSES) == set(NODE_NAMES)


@pytest.mark.parametrize('cls, field', FIELDS, ids=_ids(FIELDS))
def test_every_field_has_a_description_and_every_number_a_finite_range(cls, field):
    spec = param_spec(field)
    assert spec is not None, f'{cls.__name__}.{field.name}: declare it with param()'
    assert spec.description.strip()
    if field.type in (int, float, 'int', 'float'):
        assert spec.lo is not None and math.isfinite(spec.lo) and math.isfinite(spec.hi)
        assert spec.lo <= field.default <= spec.hi
    else:
        assert spec.lo is None and spec.hi is None


def _refused_values(cls, field):
    spec = param_spec(field)
    if field.type in (int, 'int'):
        return [spec.lo - 1, spec.hi + 1]
    return [spec.lo - max(1.0, abs(spec.lo)), spec.hi * 2.0 + 1.0, math.nan, math.inf, 1e300]


@pytest.mark.parametrize('cls, field', NUMBERS, ids=_ids(NUMBERS))
def test_values_outside_the_range_are_refused_naming_node_parameter_and_range(cls, field):
    spec = param_spec(field)
    for value in _refused_values(cls, field):
        node = SimNode(NODE_NAMES[cls.__name__], '/robot_0', SimExecutor(),
                       parameter_overrides={field.name: value})
        with pytest.raises(ValueError) as info:
            declare_params(node, cls)
        message = str(info.value)
        assert message.startswith(f'/robot_0/{NODE_NAMES[cls.__name__]}: parameter '
                                  f'{field.name!r} must lie in {spec.range_text()}'), message
        assert f'({value})' in message, message
        # Building the dataclass directly refuses it too.
        with pytest.raises(ValueError, match=field.name):
            cls(**{field.name: value})


@pytest.mark.parametrize('cls, field', NUMBERS, ids=_ids(NUMBERS))
def test_both_bounds_are_accepted(cls, field):
    spec = param_spec(field)
    for value in (spec.lo, spec.hi):
        node = SimNode(NODE_NAMES[cls.__name__], '/', SimExecutor(),
                       parameter_overrides={field.name: value})
        assert getattr(declare_params(node, cls), field.name) == value


@pytest.mark.parametrize('name', sorted(PARAMS_CLASSES))
def test_sim_node_describes_every_parameter_as_declared(name):
    cls = PARAMS_CLASSES[name]
    node = SimNode(NODE_NAMES[name], '/robot_0', SimExecutor())
    declare_params(node, cls)
    for field in dataclasses.fields(cls):
        spec = param_spec(field)
        descriptor = node.describe_parameter(field.name)
        assert descriptor.read_only and descriptor.description == spec.description
        assert descriptor.additional_constraints == spec.constraints
        ranges = [(r.from_value, r.to_value, r.step)
                  for r in [*descriptor.floating_point_range, *descriptor.integer_range]]
        assert ranges == ([] if spec.lo is None else [(spec.lo, spec.hi, 0)])


@pytest.mark.parametrize('node_class, node_name, line, match', [
    (SpotBridgeNode, 'spot_bridge', 'odom_timeout_s: -1.0', r"'odom_timeout_s' must lie in "
     r'\[0.001, 3600.0\] .*\(-1.0\)'),
    (SpotBridgeNode, 'spot_bridge', 'setpoint_timeout_s: 1.0e+300', r"'setpoint_timeout_s' "
     r'must lie in \[0.001, 3600.0\] .*\(1e\+300\)'),
    (SpotBridgeNode, 'spot_bridge', 'control_period_s: 0.0', r"'control_period_s' must lie in"),
    (PlannerNode, 'planner', 'settle_radius_m: .nan', r"'settle_radius_m' must lie in "
     r'\[0.0, 1000.0\] .*\(nan\)'),
    (PlannerNode, 'planner', 'map_width_cells: 100001', r"'map_width_cells' must lie in "
     r'\[1, 100000\]'),
])
def test_a_node_refuses_to_start_from_a_params_file_with_a_value_out_of_range(
        tmp_path, node_class, node_name, line, match):
    path = tmp_path / 'params.yaml'
    path.write_text(f'/**/{node_name}:\n  ros__parameters:\n    {line}\n', encoding='utf-8')
    node = SimNode(node_name, '/robot_0', SimExecutor(), params_files=[path],
                   parameter_overrides={'policy': 'baseline:hilbert_sweep'})
    with pytest.raises(ValueError, match=rf'^/robot_0/{node_name}: parameter {match}'):
        node_class(node)


def test_rules_the_range_cannot_say_are_still_enforced():
    with pytest.raises(ValueError, match='sdk must be one of'):
        SpotBridgeParams(sdk='grpc')
    for name in ('odom_timeout_s', 'setpoint_timeout_s'):
        with pytest.raises(ValueError, match=name):
            SpotBridgeParams(**{name: 0.0})  # strictly positive: the range starts at 1 ms
