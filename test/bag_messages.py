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
Message builders and small rosbag2 bags (MCAP, sqlite3, written by rosbags) for the bag tests.

Imported as `bag_messages` from the test modules, like node_harness.
"""

from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
STORAGES = [StoragePlugin.MCAP, StoragePlugin.SQLITE3]
NS = 1_000_000_000
DT = 20_000_000  # 50 Hz odometry


def _header(t_ns: int, frame: str):
    return T['std_msgs/msg/Header'](
        stamp=T['builtin_interfaces/msg/Time'](sec=t_ns // NS, nanosec=t_ns % NS), frame_id=frame)


def _pose(x: float, y: float):
    return T['geometry_msgs/msg/Pose'](
        position=T['geometry_msgs/msg/Point'](x=x, y=y, z=0.0),
        orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0))


def odom(t_ns: int, x: float, y: float, frame: str = 'odom', child: str = 'base_link'):
    """Build a nav_msgs/Odometry at (x, y)."""
    zero = T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
    return T['nav_msgs/msg/Odometry'](
        header=_header(t_ns, frame), child_frame_id=child,
        pose=T['geometry_msgs/msg/PoseWithCovariance'](
            pose=_pose(x, y), covariance=np.zeros(36)),
        twist=T['geometry_msgs/msg/TwistWithCovariance'](
            twist=T['geometry_msgs/msg/Twist'](linear=zero, angular=zero),
            covariance=np.zeros(36)))


def plan(t_ns: int, points) -> object:
    """Build a nav_msgs/Path of waypoints (x, y) in frame map."""
    poses = [T['geometry_msgs/msg/PoseStamped'](header=_header(t_ns, 'map'), pose=_pose(x, y))
             for x, y in points]
    return T['nav_msgs/msg/Path'](header=_header(t_ns, 'map'), poses=poses)


def occupancy(t_ns: int, free_mask: np.ndarray, resolution: float, origin=(0.0, 0.0)):
    """Build a nav_msgs/OccupancyGrid: 0 free, 100 obstacle, row 0 at the origin."""
    height, width = free_mask.shape
    info = T['nav_msgs/msg/MapMetaData'](
        map_load_time=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), resolution=resolution,
        width=width, height=height, origin=_pose(*origin))
    data = np.where(free_mask, 0, 100).astype(np.int8).ravel()
    return T['nav_msgs/msg/OccupancyGrid'](header=_header(t_ns, 'map'), info=info, data=data)


def write_bag(path: Path, storage, messages: list, custom: dict = None) -> Path:
    """
    Write (topic, t_ns, msg) messages, in time order, to a rosbag2 bag at path.

    ``custom`` maps topic -> (msgtype, msgdef, raw) for messages of a type unknown to the store.
    """
    with Writer(path, version=9, storage_plugin=storage) as writer:
        conns = {}
        for topic, _, msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=TS)
        for topic, (msgtype, msgdef, _) in (custom or {}).items():
            conns[topic] = writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01='RIHS01_'
                                                 + '0' * 64)
        for topic, t_ns, msg in sorted(messages, key=lambda m: m[1]):
            writer.write(conns[topic], t_ns, TS.serialize_cdr(msg, msg.__msgtype__))
        for topic, (_, _, raw) in (custom or {}).items():
            writer.write(conns[topic], 1, raw)
    return path


def line_run(robot: str, points: np.ndarray, start_ns: int = 0, topic: str = 'odom') -> list:
    """Odometry messages at 50 Hz through the given positions."""
    return [(f'/{robot}/{topic}', start_ns + i * DT, odom(start_ns + i * DT, float(x), float(y)))
            for i, (x, y) in enumerate(points)]


def cell_path(cells: list, dwell: int, resolution: float) -> np.ndarray:
    """Positions dwelling `dwell` samples at each cell's centre, in order."""
    return np.repeat((np.array(cells, float) + 0.5) * resolution, dwell, axis=0)


def long_bag(tmp_path: Path, storage, samples: int = 4000) -> Path:
    """Write a bag of several MCAP chunks (rosbags closes a chunk at 1 MiB)."""
    track = np.column_stack([np.linspace(0, 10, samples), np.full(samples, 0.2)])
    messages = [('/robot_0/waypoints', 0, plan(0, [(0, 0), (10, 0)]))]
    return write_bag(tmp_path / 'long', storage, messages + line_run('robot_0', track, DT))


CUSTOM_DEF = 'float64 a\nstring note\n'
