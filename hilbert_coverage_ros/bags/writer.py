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

"""A rosbag2 bag being written (MCAP or sqlite3, through rosbags): both recorders write here."""

from pathlib import Path
from typing import Any, Optional

from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.qos import QosSpec
from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer

STORAGE = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
_UNSET = QosTime(0, 0)


def offered_qos(spec: QosSpec) -> Qos:
    """Return the rosbag2 metadata entry of a publisher's profile (so playback latches too)."""
    return Qos(
        history=QosHistory.KEEP_LAST, depth=spec.depth,
        reliability=QosReliability.RELIABLE if spec.reliable else QosReliability.BEST_EFFORT,
        durability=QosDurability.TRANSIENT_LOCAL if spec.transient_local
        else QosDurability.VOLATILE,
        deadline=_UNSET, lifespan=_UNSET, liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_UNSET, avoid_ros_namespace_conventions=False)


class BagWriter:
    """
    Writes CDR messages to a new rosbag2 directory; close() writes the index and metadata.yaml.

    Topics get a connection on their first message; types come from the Jazzy typestore.
    """

    def __init__(self, path: Any, storage: str = 'mcap') -> None:
        """Create the bag directory at path (it must not exist)."""
        if storage not in STORAGE:
            raise ValueError(f'storage: expected one of {sorted(STORAGE)}, got {storage!r}')
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f'bag {str(self.path)!r} exists already')
        self.counts: dict[str, int] = {}
        self._connections: dict[str, Any] = {}
        self._writer = Writer(self.path, version=Writer.VERSION_LATEST,
                              storage_plugin=STORAGE[storage])
        self._writer.open()
        self.closed = False

    def add_topic(self, topic: str, type_name: str, qos: Optional[QosSpec] = None) -> None:
        """Add a topic of a typestore type (ValueError if the typestore lacks it)."""
        if topic in self._connections:
            return
        if type_name not in msgs.TYPESTORE.types:
            raise ValueError(f'topic {topic}: type {type_name} is not in the Jazzy typestore')
        profiles = () if qos is None else (offered_qos(qos),)
        self._connections[topic] = self._writer.add_connection(
            topic, type_name, typestore=msgs.TYPESTORE, offered_qos_profiles=profiles)
        self.counts[topic] = 0

    def has_topic(self, topic: str) -> bool:
        """Return whether a topic has its connection."""
        return topic in self._connections

    def write(self, topic: str, time_ns: int, data: bytes) -> None:
        """Write one serialized message of an added topic, stamped time_ns."""
        self._writer.write(self._connections[topic], int(time_ns), data)
        self.counts[topic] += 1

    def close(self) -> None:
        """Finish the bag (index, summary, metadata.yaml); later calls do nothing."""
        if not self.closed:
            self.closed = True
            self._writer.close()
