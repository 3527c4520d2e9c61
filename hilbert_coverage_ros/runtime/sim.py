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
The embedded runtime: rclpy's Node subset on a simulated clock, in one process, no ROS needed.

`SimNode` offers what the nodes call on a node handle (DESIGN.md, "Two runtimes, one node code");
`SimExecutor` fires timers in time order and delivers messages by resolved topic name;
`SimBagRecorder` writes what is published to a rosbag2 bag (MCAP or sqlite3) through rosbags.
"""

import collections
from collections.abc import Callable, Sequence
import heapq
import logging
from pathlib import Path
import re
import traceback
from typing import Any, NamedTuple, Optional

from hilbert_coverage_ros.bags.writer import BagWriter
from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.params import (
    load_ros2_params_yaml, ParameterValueRefused, range_refusal, ros_type_code)
from hilbert_coverage_ros.runtime.qos import spec_of

_TOKEN = r'[A-Za-z_][A-Za-z0-9_]*'
_NODE_NAME_RE = re.compile(rf'^{_TOKEN}$')
_NAMESPACE_RE = re.compile(rf'^(/|(/{_TOKEN})+)$')
_TOPIC_RE = re.compile(rf'^(~|~/{_TOKEN}(/{_TOKEN})*|/?{_TOKEN}(/{_TOKEN})*)$')

# Deliveries allowed at one instant before the executor calls it a message storm (a cycle of
# callbacks that publish to each other without time advancing).
MAX_DELIVERIES_PER_INSTANT = 200_000

_PY_LEVELS = {'DEBUG': logging.DEBUG, 'INFO': logging.INFO, 'WARN': logging.WARNING,
              'ERROR': logging.ERROR, 'FATAL': logging.CRITICAL}


def validate_node_name(name: str) -> str:
    """Return a valid node name or raise ValueError (letters, digits, '_'; no leading digit)."""
    if not isinstance(name, str) or not _NODE_NAME_RE.match(name):
        raise ValueError(f'node name {name!r} is invalid')
    return name


def normalize_namespace(namespace: str) -> str:
    """Return an absolute, validated namespace ('' -> '/', 'robot_0' -> '/robot_0')."""
    if not isinstance(namespace, str):
        raise ValueError(f'namespace {namespace!r} is invalid')
    ns = namespace if namespace.startswith('/') else '/' + namespace
    if len(ns) > 1 and ns.endswith('/'):
        ns = ns[:-1]
    if not _NAMESPACE_RE.match(ns):
        raise ValueError(f'namespace {namespace!r} is invalid')
    return ns


def fully_qualified_name(namespace: str, node_name: str) -> str:
    """Return '/namespace/name' of a node ('/' + name in the root namespace)."""
    return ('' if namespace == '/' else namespace) + '/' + node_name


def resolve_topic_name(topic: str, namespace: str, node_name: str) -> str:
    """Resolve a topic name as ROS does: relative in the namespace, '~' the node's private one."""
    if not isinstance(topic, str) or not _TOPIC_RE.match(topic):
        raise ValueError(f'topic name {topic!r} is invalid')
    ns = normalize_namespace(namespace)
    base = ns if ns != '/' else ''
    if topic.startswith('/'):
        return topic
    if topic.startswith('~'):
        return f'{base}/{validate_node_name(node_name)}{topic[1:]}'
    return f'{base}/{topic}'


class SimDuration:
    """A span of simulated time, like rclpy.duration.Duration."""

    __slots__ = ('nanoseconds',)

    def __init__(self, *, seconds: float = 0.0, nanoseconds: int = 0) -> None:
        """Make a duration of seconds + nanoseconds."""
        self.nanoseconds = int(round(seconds * 1e9)) + int(nanoseconds)

    def to_msg(self) -> Any:
        """Return builtin_interfaces/Duration."""
        return msgs.duration_msg(self.nanoseconds)

    def __eq__(self, other: object) -> bool:
        """Compare equal to a duration of the same length."""
        return isinstance(other, SimDuration) and other.nanoseconds == self.nanoseconds

    def __lt__(self, other: 'SimDuration') -> bool:
        """Order by length."""
        return self.nanoseconds < other.nanoseconds

    def __hash__(self) -> int:
        """Hash by length."""
        return hash(self.nanoseconds)

    def __repr__(self) -> str:
        """Show the length."""
        return f'SimDuration(nanoseconds={self.nanoseconds})'


class SimTime:
    """A point in simulated time, like rclpy.time.Time."""

    __slots__ = ('nanoseconds',)

    def __init__(self, *, seconds: float = 0.0, nanoseconds: int = 0) -> None:
        """Make a time of seconds + nanoseconds since the simulation epoch."""
        self.nanoseconds = int(round(seconds * 1e9)) + int(nanoseconds)

    def to_msg(self) -> Any:
        """Return builtin_interfaces/Time."""
        return msgs.time_msg(self.nanoseconds)

    def seconds_nanoseconds(self) -> tuple[int, int]:
        """Return (seconds, nanoseconds) as rclpy does."""
        return self.nanoseconds // 1_000_000_000, self.nanoseconds % 1_000_000_000

    def __sub__(self, other: Any) -> Any:
        """Time - Time is a SimDuration; Time - Duration is a SimTime."""
        if isinstance(other, SimTime):
            return SimDuration(nanoseconds=self.nanoseconds - other.nanoseconds)
        if isinstance(other, SimDuration):
            return SimTime(nanoseconds=self.nanoseconds - other.nanoseconds)
        return NotImplemented

    def __add__(self, other: Any) -> 'SimTime':
        """Time + Duration is a SimTime."""
        if isinstance(other, SimDuration):
            return SimTime(nanoseconds=self.nanoseconds + other.nanoseconds)
        return NotImplemented

    def __eq__(self, other: object) -> bool:
        """Compare equal to the same instant."""
        return isinstance(other, SimTime) and other.nanoseconds == self.nanoseconds

    def __lt__(self, other: 'SimTime') -> bool:
        """Order by instant."""
        return self.nanoseconds < other.nanoseconds

    def __le__(self, other: 'SimTime') -> bool:
        """Order by instant."""
        return self.nanoseconds <= other.nanoseconds

    def __hash__(self) -> int:
        """Hash by instant."""
        return hash(self.nanoseconds)

    def __repr__(self) -> str:
        """Show the instant."""
        return f'SimTime(nanoseconds={self.nanoseconds})'


class SimClock:
    """The executor's clock as a node sees it (get_clock())."""

    def __init__(self, executor: 'SimExecutor') -> None:
        """Read time from this executor."""
        self._executor = executor

    def now(self) -> SimTime:
        """Return the current simulated time."""
        return SimTime(nanoseconds=self._executor.now_ns)


class LogRecord(NamedTuple):
    """One log line: simulated time, level, logger name and message."""

    time_ns: int
    level: str
    logger: str
    message: str


class SimLogger:
    """rclpy-style logger that records every line (for tests) and echoes to Python logging."""

    def __init__(self, name: str, executor: 'SimExecutor') -> None:
        """Log as `name` (ROS style: 'robot_0.planner') with the executor's time."""
        self.name = name
        self._executor = executor
        self._py = logging.getLogger(f'hilbert_coverage_ros.sim.{name}')
        self.records: list[LogRecord] = []
        self._once: set = set()
        self._last_ns: dict[tuple[str, str], int] = {}
        self._seen: set = set()

    def _log(self, level: str, message: Any, once: bool = False,
             throttle_duration_sec: Optional[float] = None, skip_first: bool = False) -> bool:
        text = str(message)
        key = (level, text)
        if once:
            if key in self._once:
                return False
            self._once.add(key)
        if skip_first and key not in self._seen:
            self._seen.add(key)
            return False
        now = self._executor.now_ns
        if throttle_duration_sec is not None:
            last = self._last_ns.get(key)
            if last is not None and now - last < throttle_duration_sec * 1e9:
                return False
            self._last_ns[key] = now
        record = LogRecord(now, level, self.name, text)
        self.records.append(record)
        self._executor.log_records.append(record)
        self._py.log(_PY_LEVELS[level], '[%.3f] [%s] %s', now * 1e-9, self.name, text)
        return True

    def debug(self, message: Any, **kwargs: Any) -> bool:
        """Log at DEBUG."""
        return self._log('DEBUG', message, **kwargs)

    def info(self, message: Any, **kwargs: Any) -> bool:
        """Log at INFO."""
        return self._log('INFO', message, **kwargs)

    def warning(self, message: Any, **kwargs: Any) -> bool:
        """Log at WARN."""
        return self._log('WARN', message, **kwargs)

    def warn(self, message: Any, **kwargs: Any) -> bool:
        """Log at WARN (rclpy's older spelling)."""
        return self._log('WARN', message, **kwargs)

    def error(self, message: Any, **kwargs: Any) -> bool:
        """Log at ERROR."""
        return self._log('ERROR', message, **kwargs)

    def fatal(self, message: Any, **kwargs: Any) -> bool:
        """Log at FATAL."""
        return self._log('FATAL', message, **kwargs)

    def lines(self, level: Optional[str] = None) -> list[str]:
        """Return the recorded messages, optionally of one level ('WARN', 'ERROR', ...)."""
        return [r.message for r in self.records if level is None or r.level == level]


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


class SimTimer:
    """Timer returned by SimNode.create_timer; first fires one period after creation."""

    def __init__(self, node: 'SimNode', period_ns: int, callback: Callable[[], None],
                 order: int) -> None:
        """Fire callback every period_ns of simulated time."""
        self.node = node
        self.timer_period_ns = period_ns
        self.callback = callback
        self.order = order
        self._canceled = False
        self._generation = 0
        self.next_call_ns = 0

    def cancel(self) -> None:
        """Stop firing."""
        self._canceled = True
        self._generation += 1

    def is_canceled(self) -> bool:
        """Return whether the timer was cancelled."""
        return self._canceled

    def reset(self) -> None:
        """Restart: fire one period from now (also after cancel)."""
        self._canceled = False
        self._generation += 1
        self.node.executor.schedule(self, self.node.executor.now_ns + self.timer_period_ns)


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


class SimExecutor:
    """
    Simulated clock and message bus for SimNodes in one process.

    Timers fire in time order (ties in creation order). A published message is queued and
    delivered, at the same simulated time, to every subscription of its resolved topic after
    the running callback returns, in publish order. A callback that raises is logged through
    its node's logger and the executor carries on.
    """

    def __init__(self, start_time_ns: int = 0) -> None:
        """Start the clock at start_time_ns."""
        self.now_ns = int(start_time_ns)
        self.nodes: list[SimNode] = []
        self.log_records: list[LogRecord] = []
        self.callback_errors: list[tuple[str, str]] = []  # (node fqn, error summary)
        self._timers: list[tuple[int, int, int, SimTimer]] = []
        self._timer_count = 0
        self._queue: collections.deque[tuple[SimSubscription, Any]] = collections.deque()
        self._subscriptions: dict[str, list[SimSubscription]] = {}
        self._publishers: dict[str, list[SimPublisher]] = {}
        self._topic_types: dict[str, type] = {}
        self._publish_hooks: list[Callable[[str, Any, int], None]] = []
        self._deliveries_at_instant = 0
        self.message_count = 0
        self.callback_count = 0

    @property
    def now_s(self) -> float:
        """Return the simulated time in seconds."""
        return self.now_ns * 1e-9

    def create_node(self, node_name: str, namespace: str = '/', **kwargs: Any) -> SimNode:
        """Make a SimNode on this executor."""
        return SimNode(node_name, namespace, self, **kwargs)

    def add_node(self, node: SimNode) -> None:
        """Register a node (SimNode does this itself); fully qualified names must be unique."""
        fqn = node.get_fully_qualified_name()
        if any(n.get_fully_qualified_name() == fqn for n in self.nodes):
            raise ValueError(f'node {fqn} already exists on this executor')
        self.nodes.append(node)

    def remove_node(self, node: SimNode) -> None:
        """Unregister a node: its timers stop and its subscriptions receive nothing more."""
        for timer in node.timers:
            timer.cancel()
        for subscription in node.subscriptions:
            self._subscriptions[subscription.topic_name].remove(subscription)
        node.subscriptions.clear()
        for publisher in node.publishers:
            self._publishers[publisher.topic_name].remove(publisher)
        node.publishers.clear()
        self._queue = collections.deque(item for item in self._queue if item[0].node is not node)
        if node in self.nodes:
            self.nodes.remove(node)

    def _check_type(self, node: SimNode, topic: str, msg_type: type) -> None:
        known = self._topic_types.setdefault(topic, msg_type)
        if known is not msg_type:
            raise ValueError(f'topic {topic}: {node.get_fully_qualified_name()} uses '
                             f'{msgs.type_name(msg_type)}, but the topic carries '
                             f'{msgs.type_name(known)}')

    def add_publisher(self, publisher: SimPublisher) -> None:
        """Register a publisher; one message type per topic, as in ROS."""
        self._check_type(publisher.node, publisher.topic_name, publisher.msg_type)
        self._publishers.setdefault(publisher.topic_name, []).append(publisher)

    def add_subscription(self, subscription: SimSubscription) -> None:
        """
        Register a subscription.

        A transient-local subscription receives what the topic's transient-local publishers
        keep (their last `depth` messages), as a late joiner does over DDS.
        """
        self._check_type(subscription.node, subscription.topic_name, subscription.msg_type)
        self._subscriptions.setdefault(subscription.topic_name, []).append(subscription)
        if spec_of(subscription.qos).transient_local:
            for publisher in self._publishers.get(subscription.topic_name, ()):
                for msg in publisher.latched or ():
                    self._queue.append((subscription, msg))

    def subscriptions(self, topic: str) -> list[SimSubscription]:
        """Return the subscriptions of a resolved topic."""
        return list(self._subscriptions.get(topic, ()))

    def publishers(self, topic: str) -> list[SimPublisher]:
        """Return the publishers of a resolved topic."""
        return list(self._publishers.get(topic, ()))

    def topic_types(self) -> dict[str, str]:
        """Return {topic: type name} of every topic with a publisher or subscription."""
        return {topic: msgs.type_name(cls) for topic, cls in sorted(self._topic_types.items())}

    def add_publish_hook(self, hook: Callable[[str, Any, int], None]) -> None:
        """Call hook(topic, msg, time_ns) on every publish (the bag recorder uses this)."""
        self._publish_hooks.append(hook)

    def remove_publish_hook(self, hook: Callable[[str, Any, int], None]) -> None:
        """Stop calling a publish hook."""
        self._publish_hooks.remove(hook)

    def add_timer(self, node: SimNode, period_ns: int, callback: Callable[[], None]) -> SimTimer:
        """Create a timer whose first call is one period from now."""
        self._timer_count += 1
        timer = SimTimer(node, period_ns, callback, self._timer_count)
        self.schedule(timer, self.now_ns + period_ns)
        return timer

    def schedule(self, timer: SimTimer, due_ns: int) -> None:
        """Schedule a timer's next call."""
        timer.next_call_ns = due_ns
        heapq.heappush(self._timers, (due_ns, timer.order, timer._generation, timer))

    def publish(self, publisher: SimPublisher, msg: Any) -> None:
        """Queue msg for the subscriptions of the publisher's topic (SimPublisher calls this)."""
        topic = publisher.topic_name
        self.message_count += 1
        if publisher.latched is not None:
            publisher.latched.append(msg)
        for hook in self._publish_hooks:
            hook(topic, msg, self.now_ns)
        for subscription in self._subscriptions.get(topic, ()):
            self._queue.append((subscription, msg))

    def _invoke(self, node: SimNode, callback: Callable[..., None], *args: Any) -> None:
        self.callback_count += 1
        try:
            callback(*args)
        except Exception as exc:  # noqa: BLE001 - a failing callback must not stop the swarm
            frames = traceback.extract_tb(exc.__traceback__)[1:]
            where = ' <- '.join(f'{Path(f.filename).name}:{f.lineno} in {f.name}'
                                for f in reversed(frames[-3:]))
            name = getattr(callback, '__qualname__', repr(callback))
            summary = f'{type(exc).__name__}: {exc}'
            self.callback_errors.append((node.get_fully_qualified_name(), summary))
            node.get_logger().error(f'callback {name} raised {summary} (at {where})')

    def _deliver_one(self) -> None:
        subscription, msg = self._queue.popleft()
        self._deliveries_at_instant += 1
        if self._deliveries_at_instant > MAX_DELIVERIES_PER_INSTANT:
            self._queue.clear()
            raise RuntimeError(f'message storm: over {MAX_DELIVERIES_PER_INSTANT} deliveries at '
                               f't={self.now_s:.9f} s without time advancing')
        self._invoke(subscription.node, subscription.callback, msg)

    def _next_timer(self) -> Optional[tuple[int, SimTimer]]:
        # Drop heap entries of cancelled or rescheduled timers.
        while self._timers:
            due, _, generation, timer = self._timers[0]
            if timer.is_canceled() or generation != timer._generation:
                heapq.heappop(self._timers)
                continue
            return due, timer
        return None

    def spin_once(self, until_ns: Optional[int] = None) -> bool:
        """
        Deliver one queued message, else fire the next timer due by until_ns.

        Returns False when there was nothing to do (the clock then moves to until_ns).
        """
        if self._queue:
            self._deliver_one()
            return True
        nxt = self._next_timer()
        if nxt is None or (until_ns is not None and nxt[0] > until_ns):
            if until_ns is not None:
                self.now_ns = max(self.now_ns, until_ns)
            return False
        due, timer = nxt
        heapq.heappop(self._timers)
        if due > self.now_ns:
            self.now_ns = due
            self._deliveries_at_instant = 0
        self.schedule(timer, due + timer.timer_period_ns)
        self._invoke(timer.node, timer.callback)
        return True

    def spin_until(self, predicate: Callable[[], bool], max_sim_time_s: float) -> bool:
        """
        Run until predicate() is true or max_sim_time_s more seconds have passed.

        Returns whether the predicate became true; the predicate is checked after each callback.
        """
        until_ns = self.now_ns + int(round(float(max_sim_time_s) * 1e9))
        if predicate():
            return True
        while self.spin_once(until_ns):
            if predicate():
                return True
        return bool(predicate())

    def spin_for(self, seconds: float) -> None:
        """Run for `seconds` of simulated time."""
        until_ns = self.now_ns + int(round(float(seconds) * 1e9))
        while self.spin_once(until_ns):
            pass


class SimBagRecorder:
    """
    Writes every message published on an executor to a rosbag2 bag, stamped with sim time.

    Storage is MCAP (ROS 2 Jazzy's default) or sqlite3; messages are CDR-serialized when
    published. Use as a context manager or call close().
    """

    def __init__(self, executor: SimExecutor, path: Any, topics: Optional[Sequence[str]] = None,
                 storage: str = 'mcap') -> None:
        """Record topics (all if None) to a new bag directory at path."""
        self._bag = BagWriter(path, storage)
        self.path = self._bag.path
        self.topics = None if topics is None else frozenset(topics)
        self.counts = self._bag.counts
        self._executor = executor
        executor.add_publish_hook(self._on_publish)

    def _on_publish(self, topic: str, msg: Any, time_ns: int) -> None:
        if self.topics is not None and topic not in self.topics:
            return
        if not self._bag.has_topic(topic):
            publisher = self._executor.publishers(topic)[0]
            self._bag.add_topic(topic, msgs.type_name(msg), spec_of(publisher.qos))
        self._bag.write(topic, time_ns, msgs.serialize_cdr(msg))

    def close(self) -> None:
        """Stop recording and finish the bag (index and metadata.yaml)."""
        if self._bag.closed:
            return
        self._executor.remove_publish_hook(self._on_publish)
        self._bag.close()

    def __enter__(self) -> 'SimBagRecorder':
        """Return self."""
        return self

    def __exit__(self, *exc: Any) -> None:
        """Close the bag."""
        self.close()
