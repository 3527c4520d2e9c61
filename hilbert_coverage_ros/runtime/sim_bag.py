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

"""The embedded runtime's bag recorder: what a SimExecutor's nodes publish, to a rosbag2 bag."""

from collections.abc import Sequence
from typing import Any, Optional

from hilbert_coverage_ros.bags.writer import BagWriter
from hilbert_coverage_ros.runtime import cdr, msgs
from hilbert_coverage_ros.runtime.qos import spec_of
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor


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
        self._bag.write(topic, time_ns, cdr.serialize_cdr(msg))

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
