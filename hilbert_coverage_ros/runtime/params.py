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
Node parameters as dataclasses, declared on a node handle with their ROS descriptors.

A node's dataclass is the one source of truth: each field is a `param(...)` with its default,
description and (for numbers) range; `declare_params` declares exactly those fields, with
rcl_interfaces/msg/ParameterDescriptors, on any node handle (rclpy or SimNode) and returns a
typed instance. runtime.params_file reads ROS 2 parameter files.
"""

from collections.abc import Callable
import dataclasses
import importlib
import math
import sys
from typing import Any, Optional, TypeVar, Union

from hilbert_coverage_ros.runtime import msgs

P = TypeVar('P')
Number = Union[int, float]

_SPEC_KEY = 'hilbert_coverage_ros.param'

# The bounds of a ROS integer parameter (int64): a range for values where no smaller bound is
# sensible, such as seeds.
INT64_MAX = 2**63 - 1
# rclpy.node.Node.PARAM_REL_TOL: a double within this relative distance of a range's bound is
# accepted as on the bound.
PARAM_REL_TOL = 1e-6
# rcl_interfaces/msg/ParameterType.
PARAMETER_TYPES = {'not_set': 0, 'bool': 1, 'integer': 2, 'double': 3, 'string': 4,
                   'byte_array': 5, 'bool_array': 6, 'integer_array': 7, 'double_array': 8,
                   'string_array': 9}


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """What a parameter's descriptor says: description, inclusive range, other constraints."""

    description: str
    lo: Optional[Number] = None
    hi: Optional[Number] = None
    constraints: str = ''

    def range_text(self) -> str:
        """Return the range as '[lo, hi]', or '' for a parameter without one."""
        return '' if self.lo is None else f'[{self.lo}, {self.hi}]'


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def param(default: Any, description: str, *, lo: Optional[Number] = None,
          hi: Optional[Number] = None, constraints: str = '') -> Any:
    """
    Return a dataclass field for a node parameter: its default, description and range.

    Numbers need an inclusive range [lo, hi] (ROS ranges are inclusive and both ends must be
    given; pick finite bounds that refuse absurd values); other types take none. `constraints`
    says in words what the range cannot (strictly positive, choices, rules across fields); the
    dataclass's __post_init__ enforces those. declare_params declares every parameter
    read-only: no node applies a parameter change after start-up, so `ros2 param set` is
    refused instead of silently doing nothing.
    """
    if not isinstance(description, str) or not description.strip():
        raise ValueError(f'param({default!r}): a parameter needs a description')
    if _is_number(default):
        if not (_is_number(lo) and _is_number(hi)):
            raise ValueError(f'param({default!r}, {description!r}): a number needs lo and hi')
        if isinstance(default, int) and not (isinstance(lo, int) and isinstance(hi, int)):
            raise ValueError(f'param({default!r}, {description!r}): an integer needs integer '
                             f'bounds, got [{lo!r}, {hi!r}]')
        if isinstance(default, float):
            lo, hi = float(lo), float(hi)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f'param({default!r}, {description!r}): [{lo!r}, {hi!r}] is not '
                             'a range of finite lo <= hi')
        if not in_range(default, lo, hi):
            raise ValueError(f'param({default!r}, {description!r}): the default lies outside '
                             f'[{lo}, {hi}]')
    elif lo is not None or hi is not None:
        raise ValueError(f'param({default!r}, {description!r}): only numbers take a range')
    spec = ParamSpec(description.strip(), lo, hi, constraints)
    metadata = {_SPEC_KEY: spec}
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: list(default), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def param_spec(field: 'dataclasses.Field[Any]') -> Optional[ParamSpec]:
    """Return the ParamSpec a field was declared with by `param`, or None."""
    return field.metadata.get(_SPEC_KEY)


def _on_bound(value: Any, lo: Number, hi: Number) -> bool:
    # rclpy: 'Values in the edge are always OK', a double within PARAM_REL_TOL of one included.
    if isinstance(value, float):
        return (math.isclose(value, lo, rel_tol=PARAM_REL_TOL)
                or math.isclose(value, hi, rel_tol=PARAM_REL_TOL))
    return value == lo or value == hi


def in_range(value: Any, lo: Number, hi: Number) -> bool:
    """
    Return whether value lies in the inclusive range [lo, hi] as rclpy decides it.

    As rclpy's Node._apply_floating_point_range: a float within PARAM_REL_TOL (relative) of a
    bound counts as on it; NaN lies in no range. Integers compare exactly.
    """
    lo, hi = (lo, hi) if lo <= hi else (hi, lo)
    return _on_bound(value, lo, hi) or lo < value < hi


def check_ranges(params: Any) -> None:
    """Raise ValueError naming the first field of a parameters dataclass outside its range."""
    for field in dataclasses.fields(params):
        spec = param_spec(field)
        if spec is None or spec.lo is None:
            continue
        value = getattr(params, field.name)
        if not (_is_number(value) and in_range(value, spec.lo, spec.hi)):
            raise ValueError(f'{field.name} must lie in {spec.range_text()} '
                             f'({spec.description}), got {value!r}')


def field_defaults(params_class: type[Any]) -> dict[str, Any]:
    """Return {field: default} of a parameters dataclass; every field must have a default."""
    if not dataclasses.is_dataclass(params_class):
        raise ValueError(f'params_class: {params_class!r} is not a dataclass')
    defaults = {}
    for field in dataclasses.fields(params_class):
        if field.default is not dataclasses.MISSING:
            defaults[field.name] = field.default
        elif field.default_factory is not dataclasses.MISSING:
            defaults[field.name] = field.default_factory()
        else:
            raise ValueError(f'{params_class.__name__}.{field.name}: a parameter needs a default')
    return defaults


def _ros_value(default: Any) -> Any:
    # ROS parameters know lists, not tuples.
    return list(default) if isinstance(default, tuple) else default


def _same_kind(value: Any, default: Any) -> bool:
    if isinstance(default, bool):
        return isinstance(value, bool)
    if isinstance(default, int):
        return isinstance(value, int) and not isinstance(value, bool)
    if isinstance(default, float):
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if isinstance(default, str):
        return isinstance(value, str)
    return isinstance(value, type(default))


def check_value(name: str, value: Any, default: Any) -> Any:
    """
    Return value converted to the type of default; ValueError naming the parameter if it isn't.

    Integers are accepted for float parameters; list parameters keep the default's container
    (tuple or list) and element type.
    """
    if isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f'parameter {name!r}: expected a list, got {value!r}')
        if default:
            items = [check_value(f'{name}[{i}]', v, default[0]) for i, v in enumerate(value)]
        else:
            items = list(value)
        return tuple(items) if isinstance(default, tuple) else items
    if not _same_kind(value, default):
        raise ValueError(f'parameter {name!r}: expected {type(default).__name__}, got {value!r}')
    return float(value) if isinstance(default, float) else value


class ParameterValueRefused(ValueError):
    """
    A node refused a parameter's value: SimNode's InvalidParameterValueException.

    Its text is that of rclpy.exceptions.InvalidParameterValueException, so that declare_params
    reports a refusal in the same words in both runtimes.
    """

    def __init__(self, parameter: str, value: Any, reason: str) -> None:
        """Hold the parameter, the value refused and the reason."""
        super().__init__(f'Invalid parameter value ({value}) for parameter. Reason: {reason}: '
                         f'{parameter}')
        self.parameter = parameter
        self.value = value
        self.reason = reason


def ros_type_code(value: Any) -> int:
    """Return the rcl_interfaces/msg/ParameterType of a value as rclpy infers it."""
    # As rclpy.parameter.Parameter.Type.from_parameter_value, where an empty list is a byte array.
    if value is None:
        return PARAMETER_TYPES['not_set']
    for kind, name in ((bool, 'bool'), (int, 'integer'), (float, 'double'), (str, 'string')):
        if isinstance(value, kind):
            return PARAMETER_TYPES[name]
    if isinstance(value, (bytes, bytearray)):
        return PARAMETER_TYPES['byte_array']
    if isinstance(value, (list, tuple)):
        for kind, name in ((bytes, 'byte_array'), (bool, 'bool_array'), (int, 'integer_array'),
                           (float, 'double_array'), (str, 'string_array')):
            if all(isinstance(v, kind) for v in value):
                return PARAMETER_TYPES[name]
    raise ValueError(f'{value!r} is not a ROS parameter value')


def range_refusal(name: str, value: Any, descriptor: Any) -> Optional[str]:
    """
    Return why a descriptor's range refuses a value (rclpy's reason text), or None if it doesn't.

    As rclpy's Node._apply_integer_range and _apply_floating_point_range: an integer_range
    applies to integers, a floating_point_range to doubles; bounds are inclusive (a double
    within PARAM_REL_TOL of one counts as on it) and a step of 0 means any value between.
    """
    if isinstance(value, bool):
        return None
    if isinstance(value, int) and descriptor.integer_range:
        limits, floating = descriptor.integer_range[0], False
    elif isinstance(value, float) and descriptor.floating_point_range:
        limits, floating = descriptor.floating_point_range[0], True
    else:
        return None
    lo = min(limits.from_value, limits.to_value)
    hi = max(limits.from_value, limits.to_value)
    if not in_range(value, lo, hi):
        sep = ' ' if floating else '. '  # rclpy's two reasons differ in this character
        return f'Parameter {name} out of range{sep}Min: {lo}, Max: {hi}, value: {value}'
    step = limits.step
    if step == 0 or _on_bound(value, lo, hi):
        return None
    if not floating and (value - lo) % step != 0:
        return (f'The parameter value for {name} is not a valid step. '
                f'Min: {lo}, max: {hi}, value: {value}, step: {step}')
    if floating and not math.isclose(lo + round((value - lo) / step) * step, value,
                                     rel_tol=PARAM_REL_TOL):
        return (f'The parameter value for {name} is not close enough to a valid step. '
                f'Min: {lo}, max: {hi}, value: {value}, step: {step}')
    return None


def _is_rclpy_node(node: Any) -> bool:
    # An rclpy Node (or a subclass such as LifecycleNode) can only exist once rclpy.node is
    # imported, so looking it up in sys.modules is an exact isinstance check that imports
    # nothing. Duck typing can't tell: SimNode has the same methods.
    module = sys.modules.get('rclpy.node')
    return module is not None and isinstance(node, module.Node)


def _rosidl_make(type_name: str, **fields: Any) -> Any:
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)(**fields)


def _message_factory(node: Any) -> Callable[..., Any]:
    """
    Return the builder of the descriptor messages this node takes.

    msgs.make, unless the node is an rclpy Node while msgs builds rosbags classes: rclpy refuses
    any descriptor but an rcl_interfaces.msg.ParameterDescriptor, so there the rosidl class is
    built (rcl_interfaces is installed wherever rclpy is).
    """
    if _is_rclpy_node(node):
        probe = msgs.make('rcl_interfaces/msg/IntegerRange')
        if not hasattr(type(probe), 'get_fields_and_field_types'):  # not a rosidl class
            return _rosidl_make
    return msgs.make


def parameter_descriptor(name: str, default: Any, spec: ParamSpec,
                         make: Callable[..., Any] = msgs.make) -> Any:
    """Return the read-only rcl_interfaces/msg/ParameterDescriptor of a parameter."""
    fields: dict[str, Any] = {
        'name': name, 'type': ros_type_code(default), 'description': spec.description,
        'additional_constraints': spec.constraints, 'read_only': True}
    if spec.lo is not None and isinstance(default, float):
        fields['floating_point_range'] = [make(
            'rcl_interfaces/msg/FloatingPointRange', from_value=float(spec.lo),
            to_value=float(spec.hi), step=0.0)]
    elif spec.lo is not None:
        fields['integer_range'] = [make(
            'rcl_interfaces/msg/IntegerRange', from_value=int(spec.lo), to_value=int(spec.hi),
            step=0)]
    return make('rcl_interfaces/msg/ParameterDescriptor', **fields)


def _node_name(node: Any) -> str:
    get_fqn = getattr(node, 'get_fully_qualified_name', None)
    return get_fqn() if get_fqn is not None else node.get_name()


def _is_value_refusal(exc: Exception) -> bool:
    # rclpy.exceptions.InvalidParameterValueException (a range or a callback refused the value)
    # is matched by name: this module must not import rclpy. Its type errors
    # (InvalidParameterTypeException) are not refusals of a value and pass through.
    return isinstance(exc, ParameterValueRefused) or any(
        cls.__name__ == 'InvalidParameterValueException' for cls in type(exc).__mro__)


def declare_params(node: Any, params_class: type[P]) -> P:
    """
    Declare every field of a parameters dataclass on a node and return the values read back.

    Each field is declared with its read-only descriptor (description, type, range). A value
    outside its range, from an override or a parameters file, is a ValueError naming the node,
    the parameter, the value and the range, in both runtimes; so is a value the dataclass's own
    checks refuse. A wrong-typed override raises what the node raises (rclpy:
    InvalidParameterTypeException; SimNode: ValueError).
    """
    fqn = _node_name(node)
    make = _message_factory(node)
    defaults = field_defaults(params_class)
    values = {}
    for field in dataclasses.fields(params_class):
        name, default, spec = field.name, defaults[field.name], param_spec(field)
        if spec is None:
            raise ValueError(f'{params_class.__name__}.{name}: declare the field with param() '
                             'so that it has a description (and a range)')
        ros_default = _ros_value(default)
        try:
            node.declare_parameter(name, ros_default,
                                   parameter_descriptor(name, ros_default, spec, make))
        except Exception as exc:
            if not _is_value_refusal(exc):
                raise
            raise ValueError(f'{fqn}: parameter {name!r} must lie in {spec.range_text()} '
                             f'({spec.description}): {exc}') from exc
        value = check_value(name, node.get_parameter(name).value, default)
        if spec.lo is not None and not in_range(value, spec.lo, spec.hi):
            # A node handle that ignores descriptors still gets the range checked.
            raise ValueError(f'{fqn}: parameter {name!r} must lie in {spec.range_text()} '
                             f'({spec.description}), got {value!r}')
        values[name] = value
    try:
        return params_class(**values)
    except ValueError as exc:
        raise ValueError(f'{fqn}: {exc}') from exc
