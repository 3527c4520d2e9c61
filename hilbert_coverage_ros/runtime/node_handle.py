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
The node handle a node class takes: the part of rclpy.node.Node that the nodes call.

rclpy.node.Node and runtime.sim.SimNode both satisfy `NodeHandle` (test_runtime_sim_api.py checks
the names and signatures against rclpy); the bag recorder, the one node that runs on rclpy only,
takes a `GraphNodeHandle`.
"""

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class NodeHandle(Protocol):
    """Publishers, subscriptions, timers, parameters, clock and logger of one node."""

    def create_publisher(self, msg_type: type, topic: str, qos_profile: Any) -> Any:
        """Return a publisher (.publish(msg)) of msg_type on topic; qos_profile or a depth."""

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos_profile: Any) -> Any:
        """Call callback with every msg_type message on topic; return the subscription."""

    def create_timer(self, timer_period_sec: float, callback: Callable[[], None],
                     callback_group: Any = None, clock: Any = None) -> Any:
        """Call callback every timer_period_sec s of clock (the node clock if None)."""

    def declare_parameter(self, name: str, value: Any = None, descriptor: Any = None) -> Any:
        """Declare a parameter with its default and rcl_interfaces/msg/ParameterDescriptor."""

    def get_parameter(self, name: str) -> Any:
        """Return a declared parameter (.value)."""

    def get_clock(self) -> Any:
        """Return the node clock (.now().nanoseconds: simulated time under SimExecutor)."""

    def get_logger(self) -> Any:
        """Return the node's logger (.debug, .info, .warning, .error, .fatal)."""

    def get_name(self) -> str:
        """Return the node's name."""

    def get_namespace(self) -> str:
        """Return the node's namespace ('/robot_0')."""

    def get_fully_qualified_name(self) -> str:
        """Return '/namespace/name'."""


@runtime_checkable
class GraphNodeHandle(NodeHandle, Protocol):
    """A NodeHandle that also queries the ROS graph and takes serialized messages (rclpy's)."""

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos_profile: Any, *, raw: bool = False) -> Any:
        """Subscribe as NodeHandle does; with raw=True callback receives CDR bytes."""

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        """Return [(topic, [type name, ...]), ...] of the topics discovered so far."""

    def get_publishers_info_by_topic(self, topic_name: str) -> list[Any]:
        """Return the endpoint information (.qos_profile, ...) of a topic's publishers."""
