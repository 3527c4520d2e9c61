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
The embedded runtime's node handle: rclpy's Node subset on a simulated clock, no ROS needed.

`SimNode` offers what the nodes call on a node handle (runtime.node_handle.NodeHandle;
docs/design.md, "Two runtimes, one node code"), with its publishers, subscriptions and
parameters; a runtime.sim_executor.SimExecutor runs it.
"""

import collections
from collections.abc import Callable, Sequence
from typing import Any, Optional

from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.names import (
    fully_qualified_name, normalize_namespace, resolve_topic_name, validate_node_name)
from hilbert_coverage_ros.runtime.params import (
    ParameterValueRefused, range_refusal, ros_type_code)
from hilbert_coverage_ros.runtime.params_file import load_ros2_params_yaml
from hilbert_coverage_ros.runtime.qos import spec_of
from hilbert_coverage_ros.runtime.sim_clock import SimClock
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor, SimTimer
from hilbert_coverage_ros.runtime.sim_logger import SimLogger


class SimParameter:
    """A declared parameter (.name, .value), like rclpy.parameter.Parameter."""

    __slots__ = ('name', 'value')

    def __init__(self, name: str, value: Any) -> None:
        """Hold a parameter's name and value."""
        self.name = name
        self.value = value

    def __repr__(self) -> str:
        """Show name and value."""
        return f'SimParameter({self.name!r}, {self.value!r})'


def ros_parameter_type(name: str, value: Any) -> str:
    """Return the ROS parameter type of a value ('double', 'integer_array', ...) or raise."""
    scalar = {bool: 'bool', int: 'integer', float: 'double', str: 'string'}
    if value is None:
        return 'not_set'
    if type(value) in scalar:
        return scalar[type(value)]
    if isinstance(value, (bytes, bytearray)):
        return 'byte_array'
    if isinstance(value, (list, tuple)):
        kinds = {type(v) for v in value}
        if len(kinds) == 1 and next(iter(kinds)) in scalar:
            return scalar[next(iter(kinds))] + '_array'
        if not value:
            return 'empty_array'
    raise ValueError(f'parameter {name!r}: {value!r} is not a ROS parameter value')


class SimPublisher:
    """Publisher returned by SimNode.create_publisher; publish() queues delivery."""

    def __init__(self, node: 'SimNode', msg_type: type, topic_name: str, qos: Any) -> None:
        """Publish msg_type on a resolved topic."""
        self.node = node
        self.msg_type = msg_type
        self.topic_name = topic_name
        self.qos = qos
        spec = spec_of(qos)
        # What a transient-local publisher keeps for subscribers that join later.
        self.latched: Optional[collections.deque] = (
            collections.deque(maxlen=spec.depth) if spec.transient_local else None)

    def publish(self, msg: Any) -> None:
        """Publish a message; TypeError (as in rclpy) if it is not of the publisher's type."""
        if not isinstance(msg, self.msg_type):
            raise TypeError(f'publisher on {self.topic_name}: expected '
                            f'{msgs.type_name(self.msg_type)}, got {type(msg).__name__}')
        self.node.executor.publish(self, msg)

    def get_subscription_count(self) -> int:
        """Return how many subscriptions listen on this topic."""
        return len(self.node.executor.subscriptions(self.topic_name))


class SimSubscription:
    """Subscription returned by SimNode.create_subscription."""

    def __init__(self, node: 'SimNode', msg_type: type, topic_name: str,
                 callback: Callable[[Any], None], qos: Any) -> None:
        """Call callback with every msg_type message on a resolved topic."""
        self.node = node
        self.msg_type = msg_type
        self.topic_name = topic_name
        self.callback = callback
        self.qos = qos


class SimNode:
    """The rclpy Node subset the nodes use, running on a SimExecutor."""

    def __init__(self, node_name: str, namespace: str = '/',
                 executor: Optional['SimExecutor'] = None, *,
                 parameter_overrides: Optional[dict[str, Any]] = None,
                 params_files: Sequence[Any] = ()) -> None:
        """
        Make a node in namespace on executor (a new one if None).

        Parameters come from params_files (ROS 2 YAML, as `--params-file`) and then
        parameter_overrides ({name: value}), which win.
        """
        self._name = validate_node_name(node_name)
        self._namespace = normalize_namespace(namespace)
        self.executor = executor if executor is not None else SimExecutor()
        fqn = self.get_fully_qualified_name()
        self._overrides: dict[str, Any] = {}
        for path in params_files:
            self._overrides.update(load_ros2_params_yaml(path, fqn))
        self._overrides.update(dict(parameter_overrides or {}))
        self._parameters: dict[str, SimParameter] = {}
        self._descriptors: dict[str, Any] = {}  # rcl_interfaces/msg/ParameterDescriptor
        logger_name = '.'.join([t for t in self._namespace.split('/') if t] + [self._name])
        self._logger = SimLogger(logger_name, self.executor)
        self._clock = SimClock(self.executor)
        self.publishers: list[SimPublisher] = []
        self.subscriptions: list[SimSubscription] = []
        self.timers: list[SimTimer] = []
        self.executor.add_node(self)

    def get_name(self) -> str:
        """Return the node's name."""
        return self._name

    def get_namespace(self) -> str:
        """Return the node's namespace ('/robot_0')."""
        return self._namespace

    def get_fully_qualified_name(self) -> str:
        """Return '/namespace/name'."""
        return fully_qualified_name(self._namespace, self._name)

    def get_logger(self) -> SimLogger:
        """Return the node's logger."""
        return self._logger

    def get_clock(self) -> SimClock:
        """Return the simulated clock."""
        return self._clock

    def get_steady_clock(self) -> SimClock:
        """Return a clock that never steps: the executor's simulated clock only moves forward."""
        return self._clock

    def resolve_topic_name(self, topic: str) -> str:
        """Resolve a topic name against this node's namespace and name."""
        return resolve_topic_name(topic, self._namespace, self._name)

    def create_publisher(self, msg_type: type, topic: str, qos_profile: Any) -> SimPublisher:
        """Create a publisher of msg_type on topic (qos_profile: a depth or a profile)."""
        publisher = SimPublisher(self, msg_type, self.resolve_topic_name(topic), qos_profile)
        self.executor.add_publisher(publisher)
        self.publishers.append(publisher)
        return publisher

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos_profile: Any) -> SimSubscription:
        """Subscribe callback to msg_type messages on topic."""
        subscription = SimSubscription(self, msg_type, self.resolve_topic_name(topic), callback,
                                       qos_profile)
        self.executor.add_subscription(subscription)
        self.subscriptions.append(subscription)
        return subscription

    def create_timer(self, timer_period_sec: float, callback: Callable[[], None],
                     callback_group: Any = None, clock: Any = None) -> SimTimer:
        """
        Call callback every timer_period_sec of simulated time.

        callback_group is ignored (one thread); every clock of a SimNode is the executor's.
        """
        period_ns = int(round(float(timer_period_sec) * 1e9))
        if period_ns <= 0:
            raise ValueError(f'timer_period_sec: must be > 0, got {timer_period_sec!r}')
        timer = self.executor.add_timer(self, period_ns, callback)
        self.timers.append(timer)
        return timer

    def declare_parameter(self, name: str, value: Any = None, descriptor: Any = None,
                          ignore_override: bool = False) -> SimParameter:
        """
        Declare a parameter with a default and a descriptor, as rclpy does.

        An override of another ROS type is a ValueError; a value (override or default) outside
        the descriptor's integer_range or floating_point_range is refused as rclpy refuses it
        (params.range_refusal), with a ParameterValueRefused (a ValueError). The descriptor is
        kept, its name and type set from the declaration, for describe_parameter.
        """
        if name in self._parameters:
            raise ValueError(f'parameter {name!r} of {self.get_fully_qualified_name()} '
                             'is already declared')
        default = value
        declared_type = ros_parameter_type(name, value)
        if not ignore_override and name in self._overrides:
            override = self._overrides[name]
            override_type = ros_parameter_type(name, override)
            compatible = (override_type == declared_type or declared_type == 'not_set'
                          or (declared_type.endswith('_array') and override_type == 'empty_array')
                          or (declared_type == 'empty_array' and override_type.endswith('_array')))
            if not compatible:
                raise ValueError(
                    f'parameter {name!r} of {self.get_fully_qualified_name()}: override '
                    f'{override!r} ({override_type}) does not match the declared type '
                    f'{declared_type}')
            value = override
        if descriptor is None:
            descriptor = msgs.make('rcl_interfaces/msg/ParameterDescriptor',
                                   dynamic_typing=declared_type == 'not_set')
        descriptor.name = name
        # As rclpy: the type is the default's, or with dynamic typing the value's.
        descriptor.type = ros_type_code(value if descriptor.dynamic_typing else default)
        reason = range_refusal(name, value, descriptor)
        if reason is not None:
            raise ParameterValueRefused(name, value, reason)
        parameter = SimParameter(name, value)
        self._parameters[name] = parameter
        self._descriptors[name] = descriptor
        return parameter

    def describe_parameter(self, name: str) -> Any:
        """Return a declared parameter's rcl_interfaces/msg/ParameterDescriptor, as rclpy does."""
        if name not in self._descriptors:
            raise ValueError(f'parameter {name!r} of {self.get_fully_qualified_name()} '
                             'is not declared')
        return self._descriptors[name]

    def has_parameter(self, name: str) -> bool:
        """Return whether a parameter is declared."""
        return name in self._parameters

    def get_parameter(self, name: str) -> SimParameter:
        """Return a declared parameter; ValueError if it was never declared."""
        if name not in self._parameters:
            raise ValueError(f'parameter {name!r} of {self.get_fully_qualified_name()} '
                             'is not declared')
        return self._parameters[name]

    def destroy_node(self) -> None:
        """Stop this node's timers and subscriptions."""
        self.executor.remove_node(self)
