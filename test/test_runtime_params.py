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

"""Tests for runtime.params (dataclass parameters) and runtime.params_file (ROS 2 YAML files)."""

import dataclasses
import math
import types

from hilbert_coverage_ros.runtime.params import (
    check_ranges, declare_params, in_range, param, param_spec, parameter_descriptor,
    ParameterValueRefused, range_refusal)
from hilbert_coverage_ros.runtime.params_file import (
    load_ros2_params_yaml, node_matches, params_file_mismatches)
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
import pytest


@dataclasses.dataclass(frozen=True)
class ExampleParams:
    """Parameters of an example node."""

    horizon: int = param(8, 'cells, moves per plan', lo=1, hi=100)
    v_max_mps: float = param(0.8, 'm/s, speed limit', lo=0.01, hi=10.0)
    policy: str = param('h_ppo', 'policy name')
    shared_coverage: bool = param(True, 'read /coverage/map')
    keep_out_xy: tuple[float, ...] = param((0.0, 0.0), 'm, keep-out corners')

    def __post_init__(self) -> None:
        """Refuse values outside their ranges."""
        check_ranges(self)


@dataclasses.dataclass(frozen=True)
class UndescribedParams:
    """A parameters dataclass with a field that is not a param()."""

    horizon: int = 8


PARAMS_FILE = """
/**:
  ros__parameters:
    v_max_mps: 0.5
    policy: h_dqn
/**/example:
  ros__parameters:
    horizon: 12
/robot_1/example:
  ros__parameters:
    horizon: 20
    nested:
      gain: 2.0
robot_2:
  example:
    ros__parameters:
      horizon: 30
example:
  ros__parameters:
    horizon: 40
"""


@pytest.fixture
def params_file(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_text(PARAMS_FILE, encoding='utf-8')
    return path


@pytest.mark.parametrize('key, fqn, expected', [
    ('/**', '/robot_0/planner', True),
    ('/**', '/planner', True),
    ('/**/planner', '/robot_0/planner', True),
    ('/**/planner', '/planner', True),
    ('/*/planner', '/robot_0/planner', True),
    ('/*/planner', '/a/b/planner', False),
    ('planner', '/planner', True),
    ('planner', '/robot_0/planner', False),
    ('/robot_0/planner', '/robot_1/planner', False),
    ('/robot_0/*', '/robot_0/trajectory', True),
])
def test_node_keys_match_as_rcl_does(key, fqn, expected):
    assert node_matches(key, fqn) is expected


def test_matching_sections_apply_in_file_order(params_file):
    assert load_ros2_params_yaml(params_file, '/robot_0/example') == {
        'v_max_mps': 0.5, 'policy': 'h_dqn', 'horizon': 12}
    robot_1 = load_ros2_params_yaml(params_file, '/robot_1/example')
    assert robot_1['horizon'] == 20 and robot_1['nested.gain'] == 2.0
    assert load_ros2_params_yaml(params_file, '/robot_2/example')['horizon'] == 30
    assert load_ros2_params_yaml(params_file, '/example')['horizon'] == 40
    assert load_ros2_params_yaml(params_file, '/robot_0/other') == {
        'v_max_mps': 0.5, 'policy': 'h_dqn'}


def test_missing_or_malformed_files_raise(tmp_path):
    with pytest.raises(FileNotFoundError, match='nope.yaml'):
        load_ros2_params_yaml(tmp_path / 'nope.yaml', '/a')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('a: [1, 2\n', encoding='utf-8')
    with pytest.raises(ValueError, match='not valid YAML'):
        load_ros2_params_yaml(bad, '/a')


def test_declare_params_declares_exactly_the_fields_and_reads_them_back(params_file):
    node = SimNode('example', '/robot_0', SimExecutor(), params_files=[params_file],
                   parameter_overrides={'keep_out_xy': [1.0, 2.0, 3.0, 4.0]})
    params = declare_params(node, ExampleParams)
    assert params == ExampleParams(horizon=12, v_max_mps=0.5, policy='h_dqn',
                                   keep_out_xy=(1.0, 2.0, 3.0, 4.0))
    assert all(node.has_parameter(f.name) for f in dataclasses.fields(ExampleParams))
    assert not node.has_parameter('nested.gain')


def test_declare_params_names_the_parameter_of_a_wrong_type():
    node = SimNode('example', '/', SimExecutor(),
                   parameter_overrides={'keep_out_xy': ['a', 'b']})
    with pytest.raises(ValueError, match='keep_out_xy'):
        declare_params(node, ExampleParams)


def test_params_file_mismatches_reports_missing_extra_and_mistyped_keys(tmp_path):
    good = tmp_path / 'good.yaml'
    good.write_text('/**/example:\n  ros__parameters:\n    horizon: 8\n    v_max_mps: 0.8\n'
                    '    policy: h_ppo\n    shared_coverage: true\n'
                    '    keep_out_xy: [0.0, 0.0]\n', encoding='utf-8')
    assert params_file_mismatches(good, '/robot_0/example', ExampleParams) == []
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**/example:\n  ros__parameters:\n    horizon: 8.5\n    v_max_mps: 1\n'
                   '    speed: 2.0\n', encoding='utf-8')
    problems = params_file_mismatches(bad, '/robot_0/example', ExampleParams)
    assert 'missing in file: policy' in problems
    assert 'not a field of ExampleParams: speed' in problems
    assert any("'horizon'" in p for p in problems)
    assert any("'v_max_mps': write 1 as a float" in p for p in problems)
    out = tmp_path / 'out.yaml'
    out.write_text(good.read_text(encoding='utf-8').replace('horizon: 8', 'horizon: 0'),
                   encoding='utf-8')
    assert params_file_mismatches(out, '/robot_0/example', ExampleParams) == [
        "parameter 'horizon': 0 lies outside [1, 100]"]


@pytest.mark.parametrize('default, description, bounds, match', [
    (1.0, ' ', {'lo': 0.0, 'hi': 2.0}, 'needs a description'),
    (1.0, 'm', {}, 'needs lo and hi'),
    (1.0, 'm', {'lo': 0.0}, 'needs lo and hi'),
    (1, 'cells', {'lo': 0.0, 'hi': 2.0}, 'integer bounds'),
    (5.0, 'm', {'lo': 0.0, 'hi': 1.0}, 'default lies outside'),
    (0.5, 'm', {'lo': 0.0, 'hi': math.inf}, 'finite lo <= hi'),
    (0.5, 'm', {'lo': 1.0, 'hi': 0.0}, 'finite lo <= hi'),
    ('a', 'name', {'lo': 0, 'hi': 1}, 'only numbers'),
    (True, 'flag', {'lo': 0, 'hi': 1}, 'only numbers'),
])
def test_param_refuses_a_field_without_description_or_range(
        default, description, bounds, match):
    with pytest.raises(ValueError, match=match):
        param(default, description, **bounds)


def test_param_keeps_description_range_and_constraints_in_the_field():
    field = {f.name: f for f in dataclasses.fields(ExampleParams)}
    spec = param_spec(field['v_max_mps'])
    assert (spec.description, spec.lo, spec.hi) == ('m/s, speed limit', 0.01, 10.0)
    assert isinstance(spec.lo, float) and param_spec(field['horizon']).lo == 1
    assert param_spec(field['policy']).lo is None
    assert param_spec(dataclasses.fields(UndescribedParams)[0]) is None
    listed = param([1, 2], 'cells', constraints='two cells')
    first, second = listed.default_factory(), listed.default_factory()
    assert first == second == [1, 2] and first is not second


def test_the_dataclass_refuses_values_outside_the_ranges():
    with pytest.raises(ValueError, match=r'horizon must lie in \[1, 100\].*got 0'):
        ExampleParams(horizon=0)
    for bad in (math.nan, math.inf, -1.0, 1e300):
        with pytest.raises(ValueError, match='v_max_mps'):
            ExampleParams(v_max_mps=bad)
    assert ExampleParams(v_max_mps=10.0, horizon=100).horizon == 100


def test_ranges_are_inclusive_with_rclpy_s_tolerance_on_doubles():
    assert in_range(0.0, 0.0, 1.0) and in_range(1.0, 0.0, 1.0) and in_range(1.0, 1.0, 0.0)
    assert in_range(1.0 + 1e-7, 0.0, 1.0) and not in_range(1.0 + 1e-5, 0.0, 1.0)
    assert not in_range(-1e-300, 0.0, 1.0)  # relative tolerance: nothing below 0.0
    assert not in_range(math.nan, 0.0, 1.0) and not in_range(math.inf, 0.0, 1.0)
    assert in_range(100, 1, 100) and not in_range(101, 1, 100) and not in_range(0, 1, 100)


def test_the_descriptor_says_description_type_range_and_read_only():
    fields = {f.name: f for f in dataclasses.fields(ExampleParams)}
    speed = parameter_descriptor('v_max_mps', 0.8, param_spec(fields['v_max_mps']))
    assert (speed.name, speed.type, speed.description, speed.read_only) == (
        'v_max_mps', 3, 'm/s, speed limit', True)
    assert [(r.from_value, r.to_value, r.step) for r in speed.floating_point_range] == [
        (0.01, 10.0, 0.0)]
    assert len(speed.integer_range) == 0
    horizon = parameter_descriptor('horizon', 8, param_spec(fields['horizon']))
    assert horizon.type == 2 and len(horizon.floating_point_range) == 0
    assert [(r.from_value, r.to_value, r.step) for r in horizon.integer_range] == [(1, 100, 0)]
    policy = parameter_descriptor('policy', 'h_ppo', param_spec(fields['policy']))
    assert policy.type == 4 and not policy.floating_point_range and not policy.integer_range


def test_declare_params_declares_every_field_with_its_descriptor():
    node = SimNode('example', '/robot_0', SimExecutor())
    declare_params(node, ExampleParams)
    for field in dataclasses.fields(ExampleParams):
        descriptor = node.describe_parameter(field.name)
        assert descriptor.name == field.name and descriptor.read_only
        assert descriptor.description == param_spec(field).description
    assert node.describe_parameter('keep_out_xy').type == 8  # double array
    assert node.describe_parameter('shared_coverage').type == 1


@pytest.mark.parametrize('name, value, shown, bounds', [
    ('horizon', '0', '0', r'\[1, 100\]'),
    ('horizon', '101', '101', r'\[1, 100\]'),
    ('v_max_mps', '-0.5', '-0.5', r'\[0.01, 10.0\]'),
    ('v_max_mps', '.nan', 'nan', r'\[0.01, 10.0\]'),
    ('v_max_mps', '1.0e+300', '1e\\+300', r'\[0.01, 10.0\]'),
])
def test_a_value_outside_its_range_in_a_params_file_names_node_parameter_value_and_range(
        tmp_path, name, value, shown, bounds):
    path = tmp_path / 'p.yaml'
    path.write_text(f'/**/example:\n  ros__parameters:\n    {name}: {value}\n', encoding='utf-8')
    node = SimNode('example', '/robot_0', SimExecutor(), params_files=[path])
    with pytest.raises(ValueError, match=rf"^/robot_0/example: parameter '{name}' must lie in "
                                         rf'{bounds} .*\({shown}\)') as info:
        declare_params(node, ExampleParams)
    assert isinstance(info.value.__cause__, ParameterValueRefused)


def test_a_node_handle_that_ignores_descriptors_still_gets_the_ranges_checked():
    class Handle:
        """Declares whatever it is given, ignoring the descriptor."""

        def __init__(self):
            self.values = {}

        def get_name(self):
            return 'bare'

        def declare_parameter(self, name, value, descriptor):
            self.values[name] = 500 if name == 'horizon' else value

        def get_parameter(self, name):
            return types.SimpleNamespace(value=self.values[name])

    with pytest.raises(ValueError, match=r"^bare: parameter 'horizon' must lie in .*got 500"):
        declare_params(Handle(), ExampleParams)


def test_declare_params_refuses_a_field_without_a_description():
    with pytest.raises(ValueError, match=r'UndescribedParams.horizon: declare the field with'):
        declare_params(SimNode('example', '/', SimExecutor()), UndescribedParams)


def test_rules_of_the_dataclass_itself_name_the_node():
    @dataclasses.dataclass
    class Pair:
        """Two limits, one above the other."""

        low: float = param(0.0, 'm, lower limit', lo=0.0, hi=10.0)
        high: float = param(1.0, 'm, upper limit', lo=0.0, hi=10.0)

        def __post_init__(self):
            if not self.low < self.high:
                raise ValueError(f'low must be < high, got {self.low} >= {self.high}')

    node = SimNode('pair', '/robot_3', SimExecutor(), parameter_overrides={'low': 2.0})
    with pytest.raises(ValueError, match='^/robot_3/pair: low must be < high'):
        declare_params(node, Pair)


def test_range_refusal_reads_the_descriptor_as_rclpy_does():
    fields = {f.name: f for f in dataclasses.fields(ExampleParams)}
    speed = parameter_descriptor('v_max_mps', 0.8, param_spec(fields['v_max_mps']))
    assert range_refusal('v_max_mps', 10.0, speed) is None
    assert range_refusal('v_max_mps', 11.0, speed) == (
        'Parameter v_max_mps out of range Min: 0.01, Max: 10.0, value: 11.0')
    assert range_refusal('v_max_mps', 11, speed) is None  # an integer: the double range is moot
    horizon = parameter_descriptor('horizon', 8, param_spec(fields['horizon']))
    assert range_refusal('horizon', 0, horizon) == (
        'Parameter horizon out of range. Min: 1, Max: 100, value: 0')
    horizon.integer_range[0].step = 3
    assert range_refusal('horizon', 4, horizon) is None  # 1 + 3
    assert range_refusal('horizon', 100, horizon) is None  # on a bound
    assert 'not a valid step' in range_refusal('horizon', 5, horizon)
