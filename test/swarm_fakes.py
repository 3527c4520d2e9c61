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
Stand-in nodes for swarm runs (fast, no policy), and a small SwarmConfig under tmp_path.

Imported as `swarm_fakes` from the test modules (pytest puts test/ on sys.path).
"""

from hilbert_coverage_ros.runtime import conversions, msgs
from hilbert_coverage_ros.swarm.config import SwarmConfig

SPEED_MPS = 0.5


class FakeKinematicSim:
    """Drives its robot along +x at SPEED_MPS, publishing odom and ground_truth at 50 Hz."""

    def __init__(self, node):
        self.node = node
        self.odom = node.create_publisher(msgs.Odometry, 'odom', 10)
        self.truth = node.create_publisher(msgs.Odometry, 'ground_truth', 10)
        node.create_timer(0.02, self.tick)

    def tick(self):
        now = self.node.get_clock().now().nanoseconds
        x = min(now * 1e-9, 3.0) * SPEED_MPS
        for pub, frame in ((self.odom, 'odom'), (self.truth, 'map')):
            pub.publish(conversions.odometry(x, 0.5, 0.0, SPEED_MPS, 0.0, 0.0, now, frame))


class FakeMonitor:
    """Counts odometry and declares the swarm covered after 3 s."""

    def __init__(self, node):
        self.node = node
        self.robots = node.declare_parameter('robots', 4).value
        self.width = node.declare_parameter('map_width_cells', 16).value
        self.odom_count = 0
        self.stats = node.create_publisher(msgs.DiagnosticArray, '/coverage/stats', 10)
        self.map = node.create_publisher(msgs.OccupancyGrid, '/coverage/map', 1)
        for i in range(self.robots):
            node.create_subscription(msgs.Odometry, f'/robot_{i}/odom', self.on_odom, 10)
        node.create_timer(1.0, self.publish)

    def on_odom(self, msg):
        self.odom_count += 1

    def publish(self):
        now = self.node.get_clock().now().nanoseconds
        done = now >= 3_000_000_000
        statuses = [{'name': 'coverage', 'values': {
            'coverage_ratio': 1.0 if done else 0.5, 'redundancy': 1.25,
            'coverage_time_s': 2.5, 'covered': 'true' if done else 'false'}}]
        statuses += [{'name': f'coverage/robot_{i}', 'values': {'cells_first_visited': 3 + i}}
                     for i in range(self.robots)]
        self.stats.publish(conversions.diagnostic_array(statuses, now))
        self.map.publish(conversions.occupancy_grid([[0, 50], [100, 50]], 1.0, stamp_ns=now))


class FakePlanner:
    """Declares the parameters the orchestrator sets on planners."""

    def __init__(self, node):
        self.policy = node.declare_parameter('policy', 'hppo').value
        self.density = node.declare_parameter('map_obstacle_density', 0.1).value
        node.create_publisher(msgs.Path, 'waypoints', 10)


class Idle:
    """A node that only exists."""

    def __init__(self, node):
        self.node = node


FAKES = {'kinematic_sim': FakeKinematicSim, 'coverage_monitor': FakeMonitor,
         'planner': FakePlanner, 'spot_bridge': Idle, 'trajectory': Idle}


def config(tmp_path, **kwargs):
    """Return a 2-robot SwarmConfig whose params file sets the planners' policy 'from_file'."""
    params = tmp_path / 'params.yaml'
    params.write_text('/**/planner:\n  ros__parameters:\n    policy: from_file\n',
                      encoding='utf-8')
    values = {'robots': 2, 'params_file': params, 'max_sim_time_s': 30.0,
              'bag': tmp_path / 'bag'}
    values.update(kwargs)
    return SwarmConfig(**values)
