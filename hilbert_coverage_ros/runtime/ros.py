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
The rclpy runtime: a node's main(), its shutdown, and the orchestrator's own node.

The only module that imports rclpy. Importing it switches the message classes to rosidl's.
"""

from collections.abc import Callable, Iterator, Sequence
import contextlib
import dataclasses
import os
from pathlib import Path
import sys
from typing import Any, Optional

from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.launch import EXECUTOR_ENV, EXECUTORS
from hilbert_coverage_ros.runtime.names import fully_qualified_name
from hilbert_coverage_ros.runtime.params_file import (
    params_class_of, parse_ros2_params, spelling_hint, unknown_parameters)
from hilbert_coverage_ros.runtime.stop import StopRequest
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import serialize_message as _serialize_message
from rclpy.signals import SignalHandlerOptions

msgs.select_backend('ros')

SPIN_PERIOD_S = 0.1  # s, the longest a stop request waits for the executor to return
ACK_TIMEOUT_S = 0.5  # s, how long the last messages (a stop command) may take to be acked


def one_line(exc: BaseException) -> str:
    """Return an exception's message on one line (YAML and rcl errors span several)."""
    return ' '.join(str(exc).split())


def params_files(args: Sequence[str]) -> list:
    """Return the --params-file arguments of a command line's --ros-args sections."""
    files, in_ros_args = [], False
    for i, arg in enumerate(args):
        if arg == '--ros-args':
            in_ros_args = True
        elif arg == '--':
            in_ros_args = False
        elif in_ros_args and arg == '--params-file' and i + 1 < len(args):
            files.append(args[i + 1])
    return files


def init_rclpy(args: Optional[list[str]], program: str) -> Optional[list]:
    """
    Initialise rclpy without its signal handlers; return the params files' sections.

    The params files are read first (ValueError / OSError in one line, where rcl would print
    its own error beside ours); then rcl parses --ros-args. Refused: one line, None.
    """
    try:
        sections = [section for path in params_files(sys.argv if args is None else args)
                    for section in parse_ros2_params(Path(path).read_text(encoding='utf-8'),
                                                     path)]
    except (ValueError, OSError) as exc:
        print(f'{program}: cannot start: {one_line(exc)}', file=sys.stderr)
        return None
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: B902 - RCLError is not importable by a stable name
        print(f'{program}: cannot start: {one_line(exc)}', file=sys.stderr)
        return None
    return sections


def check_known(node_class: Any, fqn: str, sections: list) -> None:
    """
    Refuse (ValueError) a parameter that a section naming this node sets and it does not have.

    Checked before the node is built (nothing starts, no lease is taken): the parameters are
    the fields of the params dataclass its module defines.
    """
    known = {f.name for f in dataclasses.fields(params_class_of(
        sys.modules[node_class.__module__]))}
    unknown = unknown_parameters(sections, fqn, known)
    if unknown:
        raise ValueError(f'{unknown[0]} is not a parameter of {fqn}'
                         + spelling_hint(unknown[0], known))


def flush_publishers(node: Node, timeout_s: float = ACK_TIMEOUT_S) -> None:
    """Wait until the subscribers of every publisher of node acknowledged what it sent."""
    for publisher in node.publishers:
        if publisher.get_subscription_count() > 0:
            with contextlib.suppress(Exception):
                publisher.wait_for_all_acked(Duration(seconds=timeout_s))


def make_executor() -> Any:
    """
    Return the executor a node process spins: HILBERT_COVERAGE_EXECUTOR 'single' or 'events'.

    'single' (default) is rclpy's SingleThreadedExecutor; 'events' its experimental
    EventsExecutor (C++), which needs about 40 % less CPU per node here (BENCHMARKS.md) but is
    marked experimental upstream.
    """
    choice = os.environ.get(EXECUTOR_ENV, 'single')
    if choice == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if choice not in EXECUTORS:
        raise ValueError(f'{EXECUTOR_ENV}: expected one of {EXECUTORS}, got {choice!r}')
    return SingleThreadedExecutor()


def run_node(node_class: Callable[[Node], Any], node_name: str,
             args: Optional[list[str]] = None) -> int:
    """
    Init rclpy, wrap an rclpy Node in node_class, spin until a stop; return an exit code.

    A node whose set-up fails on a bad parameter (wrong type, out of range) or a missing file
    logs one fatal line and returns 2; any other start-up failure (a robot that does not
    answer) one fatal line and 3. SIGINT, SIGTERM, SIGHUP and an external shutdown end it
    with 0 after the node's `close()` (if it has one: the bridge stops the robot and returns the
    lease) has run and its last messages are acknowledged.
    """
    with StopRequest() as stop:
        sections = init_rclpy(args, node_name)
        if sections is None:
            return 2
        node = Node(node_name)
        wrapped = None
        try:
            try:
                executor = make_executor()
                check_known(node_class, node.get_fully_qualified_name(), sections)
                wrapped = node_class(node)
            except (ValueError, OSError, ParameterException) as exc:
                node.get_logger().fatal(f'cannot start: {type(exc).__name__}: {one_line(exc)}')
                return 2
            except Exception as exc:  # noqa: B902 - e.g. an SDK's own errors (bosdyn RPC)
                node.get_logger().fatal(f'cannot start: {type(exc).__name__}: {one_line(exc)}')
                return 3
            executor.add_node(node)
            with contextlib.suppress(ExternalShutdownException):
                while stop.signal is None and rclpy.ok():
                    executor.spin_once(timeout_sec=SPIN_PERIOD_S)
        finally:
            close = getattr(wrapped, 'close', None)
            if close is not None:  # even after an external shutdown: a bag must be finished
                close()
                if rclpy.ok():
                    flush_publishers(node)
            node.destroy_node()
            rclpy.try_shutdown()
    return 0


def serialize_message(msg: Any) -> bytes:
    """Serialize a ROS message to CDR bytes (as rosbag2 stores it)."""
    return _serialize_message(msg)


def steady_clock() -> Clock:
    """Return a monotonic clock for timers that must run whatever ROS time does."""
    return Clock(clock_type=ClockType.STEADY_TIME)


class RosSession:
    """The orchestrator's rclpy node and executor (no signal handlers: it handles Ctrl-C)."""

    def __init__(self, node_name: str, args: Optional[list[str]] = None) -> None:
        """Initialise rclpy and make the node; ValueError if rcl refuses to start."""
        if init_rclpy(args, node_name) is None:
            raise ValueError('rclpy could not be initialised (see above)')
        self.node = Node(node_name)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def spin_once(self, timeout_s: float) -> None:
        """Run at most one ready callback, waiting at most timeout_s for one."""
        self.executor.spin_once(timeout_sec=max(0.0, timeout_s))

    def node_names(self) -> set:
        """Return the fully qualified names of the nodes discovered so far."""
        return {fully_qualified_name(ns, name)
                for name, ns in self.node.get_node_names_and_namespaces()}

    def subscriber_nodes(self, topic: str) -> set:
        """Return the fully qualified names of the nodes subscribed to a topic."""
        return {fully_qualified_name(i.node_namespace, i.node_name)
                for i in self.node.get_subscriptions_info_by_topic(topic)}

    def publisher_nodes(self, topic: str) -> set:
        """Return the fully qualified names of the nodes publishing a topic."""
        return {fully_qualified_name(i.node_namespace, i.node_name)
                for i in self.node.get_publishers_info_by_topic(topic)}

    def close(self) -> None:
        """Destroy the node and shut rclpy down."""
        self.executor.shutdown(timeout_sec=0.0)
        self.node.destroy_node()
        rclpy.try_shutdown()


def endpoint_qos(infos: Iterator[Any]) -> Any:
    """
    Return the subscription profile that matches every publisher described by infos.

    As rosbag2 adapts: reliable only if every publisher is reliable, transient local only if
    every publisher is (so a latched map is recorded at once); keep-last with a deep queue.
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    infos = list(infos)
    reliable = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                                   for i in infos)
    latched = bool(infos) and all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(
        depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
