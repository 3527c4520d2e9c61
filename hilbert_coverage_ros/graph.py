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
The swarm's graph in one table: every node (executable, module, classes) and every topic.

Only the standard library is imported: setup.py reads the executables from this file, so node
and parameter classes are dotted names that NodeSpec imports on demand.
"""

import importlib
from typing import Any, NamedTuple

MONITOR = 'coverage_monitor'
RECORDER = 'bag_recorder'
ROSBAG2_RECORDER = 'rosbag2_recorder'  # `ros2 bag record`'s node name

# Topics in a robot's namespace: relative names, resolved against /robot_<i>.
ODOM_TOPIC = 'odom'
GROUND_TRUTH_TOPIC = 'ground_truth'
SE2_TRAJECTORY_TOPIC = 'sdk/se2_trajectory'  # the simulated SDK's commands; no points: stop
STATUS_TOPIC = 'status'
TRAJECTORY_TOPIC = 'trajectory'
TRAJECTORY_PATH_TOPIC = 'trajectory_path'
WAYPOINTS_TOPIC = 'waypoints'
# Topics of the whole swarm.
MAP_TOPIC = '/coverage/map'
STATS_TOPIC = '/coverage/stats'
# nav_msgs/Path in frame map, poses[i] the latest odometry of robot i, each stamped with that
# odometry's stamp (0: none received yet).
SWARM_POSES_TOPIC = '/swarm/poses'
CLOCK_TOPIC = '/clock'  # published by the ros runtime's orchestrator, not by a node


class NodeSpec(NamedTuple):
    """One node executable: where its code lives and where it runs."""

    module: str  # its main() is the console script of the same name
    class_name: str  # the node class in module, built on a node handle
    params_name: str  # the parameters dataclass in module
    role: str  # 'swarm': one in '/'; 'robot': one per robot namespace; 'recorder': one, if any
    stop_wave: int  # ros runtime shutdown order, see STOP_WAVES

    def node_class(self) -> Any:
        """Import and return the node class."""
        return getattr(importlib.import_module(self.module), self.class_name)

    def params_class(self) -> Any:
        """Import and return the parameters dataclass."""
        return getattr(importlib.import_module(self.module), self.params_name)


_NODES = 'hilbert_coverage_ros.nodes.'
# Executable -> spec, in start order: the monitor, then per robot the simulator first, so
# odometry flows when the planner starts. Node names are the executables' names.
NODES = {
    MONITOR: NodeSpec(_NODES + 'coverage_monitor', 'CoverageMonitorNode',
                      'CoverageMonitorParams', 'swarm', 1),
    'kinematic_sim': NodeSpec(_NODES + 'kinematic_sim', 'KinematicSimNode',
                              'KinematicSimParams', 'robot', 1),
    'spot_bridge': NodeSpec(_NODES + 'spot_bridge', 'SpotBridgeNode', 'SpotBridgeParams',
                            'robot', 0),
    'trajectory': NodeSpec(_NODES + 'trajectory', 'TrajectoryNode', 'TrajectoryParams',
                           'robot', 0),
    'planner': NodeSpec(_NODES + 'planner', 'PlannerNode', 'PlannerParams', 'robot', 0),
    RECORDER: NodeSpec(_NODES + 'bag_recorder', 'BagRecorderNode', 'BagRecorderParams',
                       'recorder', 2),
}
SWARM_EXECUTABLES = tuple(exe for exe, spec in NODES.items() if spec.role == 'swarm')
ROBOT_EXECUTABLES = tuple(exe for exe, spec in NODES.items() if spec.role == 'robot')
# Stop order of the ros runtime: the commanding nodes first (a bridge's last stop reaches its
# simulator), then the simulators and the monitor; the recorder last, with whatever is left
# (it records everyone's final messages).
STOP_WAVES = tuple(
    tuple(exe for exe in SWARM_EXECUTABLES + ROBOT_EXECUTABLES if NODES[exe].stop_wave == wave)
    for wave in sorted({NODES[exe].stop_wave for exe in SWARM_EXECUTABLES + ROBOT_EXECUTABLES}))


class TopicSpec(NamedTuple):
    """One topic: its type, its QoS profiles (names in runtime.qos.SPECS), its endpoints."""

    msg_type: str
    qos: str  # the publisher's profile
    reader_qos: str  # the subscribers' profile
    publisher: str  # executable
    readers: tuple = ()  # executables that always subscribe (a 'swarm' node: every robot's)
    optional_readers: tuple = ()  # executables that subscribe when their parameters say so


# Name -> spec; a relative name is one topic per robot namespace.
TOPICS = {
    MAP_TOPIC: TopicSpec('nav_msgs/msg/OccupancyGrid', 'LATCHED', 'LATCHED', MONITOR,
                         optional_readers=('planner',)),  # use_shared_coverage
    STATS_TOPIC: TopicSpec('diagnostic_msgs/msg/DiagnosticArray', 'STREAM', 'STREAM', MONITOR,
                           optional_readers=('planner',)),  # keep apart: robots lost
    SWARM_POSES_TOPIC: TopicSpec('nav_msgs/msg/Path', 'STREAM', 'SENSOR', MONITOR,
                                 optional_readers=('spot_bridge', 'planner')),  # keep apart
    ODOM_TOPIC: TopicSpec('nav_msgs/msg/Odometry', 'STREAM', 'SENSOR', 'kinematic_sim',
                          ('spot_bridge', 'planner', MONITOR)),
    GROUND_TRUTH_TOPIC: TopicSpec('nav_msgs/msg/Odometry', 'STREAM', 'SENSOR', 'kinematic_sim'),
    SE2_TRAJECTORY_TOPIC: TopicSpec('trajectory_msgs/msg/MultiDOFJointTrajectory', 'PLAN',
                                    'PLAN', 'spot_bridge', ('kinematic_sim',)),
    STATUS_TOPIC: TopicSpec('diagnostic_msgs/msg/DiagnosticArray', 'STREAM', 'STREAM',
                            'spot_bridge'),
    TRAJECTORY_TOPIC: TopicSpec('trajectory_msgs/msg/MultiDOFJointTrajectory', 'PLAN', 'PLAN',
                                'trajectory', ('spot_bridge',)),
    TRAJECTORY_PATH_TOPIC: TopicSpec('nav_msgs/msg/Path', 'PLAN', 'PLAN', 'trajectory'),
    # Planners read the other robots' plans too (keep_apart).
    WAYPOINTS_TOPIC: TopicSpec('nav_msgs/msg/Path', 'PLAN', 'PLAN', 'planner', ('trajectory',),
                               ('planner',)),
}


# `--hosts`: the per-robot topics the base station records besides the swarm's own (the plans and
# the status); everything else a robot publishes stays on its host, in its own bag.
BASE_RECORDED_ROBOT_TOPICS = (STATUS_TOPIC, WAYPOINTS_TOPIC)


def robot_namespace(index: int) -> str:
    """Return the namespace of robot `index` ('/robot_0')."""
    return f'/robot_{index}'


def node_names(robots: int) -> list:
    """Return the fully qualified names of every node of the graph (no recorder)."""
    return ['/' + exe for exe in SWARM_EXECUTABLES] + [
        f'{robot_namespace(i)}/{exe}' for i in range(robots) for exe in ROBOT_EXECUTABLES]


def edges(robots: int) -> list:
    """Return (topic, publisher fqn, fqns that always subscribe) of every topic of the graph."""
    found = [(name, '/' + spec.publisher, tuple('/' + exe for exe in spec.readers))
             for name, spec in TOPICS.items() if name.startswith('/')]
    for i in range(robots):
        namespace = robot_namespace(i)
        found += [(f'{namespace}/{name}', _fqn(namespace, spec.publisher),
                   tuple(_fqn(namespace, exe) for exe in spec.readers))
                  for name, spec in TOPICS.items() if not name.startswith('/')]
    return found


def topic_names(robots: int) -> list:
    """Return every topic of the graph and /clock."""
    return [topic for topic, _, _ in edges(robots)] + [CLOCK_TOPIC]


def _fqn(namespace: str, executable: str) -> str:
    """Return the name of a node seen from a robot's namespace: there if per robot, else in '/'."""
    if NODES[executable].role == 'robot':
        return f'{namespace}/{executable}'
    return '/' + executable
