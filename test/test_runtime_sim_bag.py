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

"""Tests for runtime.sim_bag: what SimNodes publish, recorded to a bag rosbags reads."""

from hilbert_coverage_ros.runtime import cdr, conversions, msgs
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_bag import SimBagRecorder
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
import numpy as np
import pytest
from rosbags.rosbag2 import Reader
import yaml


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_bag_recorder_writes_a_rosbag2_that_rosbags_reads(tmp_path, storage):
    executor = SimExecutor(start_time_ns=1_000)
    node = SimNode('kinematic_sim', '/robot_0', executor)
    odom = node.create_publisher(msgs.Odometry, 'odom', 10)
    grid = node.create_publisher(msgs.OccupancyGrid, '/coverage/map', 1)
    node.create_timer(0.02, lambda: odom.publish(
        conversions.odometry(executor.now_s, 0.0, 0.0, 1.0, 0.0, 0.0, executor.now_ns)))
    node.create_timer(1.0, lambda: grid.publish(
        conversions.occupancy_grid(np.zeros((2, 3), np.int8), 1.0, stamp_ns=executor.now_ns)))
    with SimBagRecorder(executor, tmp_path / 'bag', storage=storage) as recorder:
        executor.spin_for(2.0)
    assert recorder.counts == {'/robot_0/odom': 100, '/coverage/map': 2}
    metadata = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text(encoding='utf-8'))
    assert metadata['rosbag2_bagfile_information']['storage_identifier'] == storage
    with Reader(tmp_path / 'bag') as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {'/robot_0/odom': 'nav_msgs/msg/Odometry',
                         '/coverage/map': 'nav_msgs/msg/OccupancyGrid'}
        stamps = []
        for connection, timestamp, raw in reader.messages():
            msg = cdr.deserialize_cdr(raw, connection.msgtype)
            assert conversions.time_to_ns(msg.header.stamp) == timestamp
            stamps.append(timestamp)
    assert stamps == sorted(stamps) and stamps[0] == 20_001_000


def test_bag_recorder_filters_topics_and_refuses_existing_paths(tmp_path):
    executor = SimExecutor()
    node = SimNode('n', '/', executor)
    a = node.create_publisher(msgs.Header, 'a', 10)
    b = node.create_publisher(msgs.Header, 'b', 10)
    with SimBagRecorder(executor, tmp_path / 'bag', topics=['/b']) as recorder:
        a.publish(conversions.header(0, ''))
        b.publish(conversions.header(0, ''))
    assert recorder.counts == {'/b': 1}
    with pytest.raises(FileExistsError):
        SimBagRecorder(executor, tmp_path / 'bag')
