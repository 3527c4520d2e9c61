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
Bag recorder node: what `ros2 bag record -s mcap` does, on rclpy serialized subscriptions.

Subscribes to every topic it discovers (or the ones listed), with the QoS its publishers offer
(a latched map is recorded as latched), stamps each message with the node clock (sim time under
`use_sim_time`), and writes the CDR bytes to a rosbag2 MCAP directory through rosbags. The bag
is finished (summary, metadata.yaml) on every stop the runtime handles. The one node that needs
rclpy itself (serialized subscriptions, graph queries; runtime.ros is imported where they are
used, so importing this module switches no message classes): it does not run on the embedded
runtime, which has its own recorder (runtime.sim_bag.SimBagRecorder).
"""

from dataclasses import dataclass
import sys
from typing import Any

from hilbert_coverage_ros.bags.writer import BagWriter, STORAGE
from hilbert_coverage_ros.nodes.common import guarded, MIN_TIME_S, now_ns
from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.node_handle import GraphNodeHandle
from hilbert_coverage_ros.runtime.params import check_ranges, declare_params, param
from hilbert_coverage_ros.runtime.qos import spec_of


@dataclass
class BagRecorderParams:
    """Parameters of the recorder."""

    output: str = param('', 'bag directory to create (must not exist); required')
    storage: str = param('mcap', "bag storage: 'mcap' (Jazzy's default) or 'sqlite3'")
    topics: str = param('', "topic names separated by spaces; '' records every topic (-a)")
    discovery_period_s: float = param(
        0.1, 's on a steady clock, how often new topics are looked for', lo=MIN_TIME_S, hi=60.0)

    def __post_init__(self) -> None:
        """Refuse values the recorder cannot run with."""
        check_ranges(self)
        if self.storage not in STORAGE:
            raise ValueError(f'storage must be one of {sorted(STORAGE)}, got {self.storage!r}')


def is_hidden(topic: str) -> bool:
    """Return whether a topic is hidden (a name token starting with '_'), as ros2 bag skips."""
    return any(token.startswith('_') for token in topic.split('/'))


class BagRecorderNode:
    """Discovers topics on a steady timer and records each one's serialized messages."""

    def __init__(self, node: GraphNodeHandle) -> None:
        """Declare parameters, open the bag and start discovering topics."""
        from hilbert_coverage_ros.runtime.ros import steady_clock  # rclpy only here (a node)
        self.node = node
        self.params = p = declare_params(node, BagRecorderParams)
        if not p.output:
            raise ValueError('output: the bag directory to create is required')
        self.wanted = frozenset(p.topics.split()) or None
        self.bag = BagWriter(p.output, p.storage)
        self.skipped: set = set()
        self.subscriptions: dict = {}
        try:
            node.create_timer(p.discovery_period_s, guarded(node, 'discover', self.discover),
                              clock=steady_clock())
            self.discover()
        except BaseException:  # the bag is open: finish it whatever stopped the start-up
            self.bag.close()
            raise

    def discover(self) -> None:
        """Subscribe to every new topic that has a publisher (whose QoS the recording takes)."""
        from hilbert_coverage_ros.runtime.ros import endpoint_qos
        for topic, types in self.node.get_topic_names_and_types():
            if (topic in self.subscriptions or topic in self.skipped or is_hidden(topic)
                    or (self.wanted is not None and topic not in self.wanted)):
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            type_name = types[0]
            if type_name not in msgs.TYPESTORE.types:
                self.skipped.add(topic)
                self.node.get_logger().warning(
                    f'{topic}: type {type_name} is not in the Jazzy typestore: not recorded')
                continue
            try:
                cls = msgs.msg_class(type_name)
            except ValueError as exc:  # in the typestore, but its rosidl package is missing
                self.skipped.add(topic)
                self.node.get_logger().warning(f'{topic}: not recorded: {exc}')
                continue
            profile = endpoint_qos(publishers)
            self.bag.add_topic(topic, type_name, spec_of(profile))
            self.subscriptions[topic] = self.node.create_subscription(
                cls, topic, self._writer(topic), profile, raw=True)

    def _writer(self, topic: str) -> Any:
        def write(data: bytes) -> None:
            self.bag.write(topic, now_ns(self.node), data)
        return write

    def close(self) -> None:
        """Finish the bag: the runtime calls this on every stop."""
        self.bag.close()
        total = sum(self.bag.counts.values())
        self.node.get_logger().info(
            f'bag {self.bag.path}: {total} messages on {len(self.bag.counts)} topics')


def main() -> None:
    """Run the recorder (console script `bag_recorder`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(BagRecorderNode, 'bag_recorder'))


if __name__ == '__main__':
    main()
