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
Coverage monitor (one per swarm): robots' odometry -> `/coverage/map` and `/coverage/stats`.

The map is a nav_msgs/OccupancyGrid in frame `map`: 100 obstacle, 0 free and not yet visited,
50 visited (coverage_tracking). Odometry poses are read as map-frame positions: the simulated
robots' `odom` frames coincide with `map` (REP 105 with an identity map -> odom transform).

It also publishes `/swarm/poses` (graph.SWARM_POSES_TOPIC), every robot's latest pose at
`poses_period_s`, for the planners and bridges that keep the robots apart. One compact message
at a few hertz rather than every robot subscribing to every other robot's 50 Hz odometry: with
N robots that is N^2 high-rate subscriptions (under `--runtime ros` on a small machine each
costs CPU in every process), where the monitor already receives each odometry once. Each pose
keeps its odometry's stamp (0: none yet), so a reader can drop stale poses; a robot that
stops reporting is not silently frozen in place.
"""

from dataclasses import dataclass
import sys
from typing import Any

from hilbert_coverage_ros.core.coverage_tracking import (
    CoverageStats, CoverageTracker, LOST, reachability, REACHABLE)
from hilbert_coverage_ros.core.visits import DEFAULT_ENTRY_MARGIN_M
from hilbert_coverage_ros.graph import MAP_TOPIC, ODOM_TOPIC, STATS_TOPIC, SWARM_POSES_TOPIC
from hilbert_coverage_ros.nodes.common import (
    check_frame, check_fresh, check_position, guarded, map_from_params, MapParams, MAX_TIME_S,
    MIN_TIME_S, now_ns, NS_PER_S)
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.runtime.node_handle import NodeHandle
from hilbert_coverage_ros.runtime.params import declare_params, param


@dataclass
class CoverageMonitorParams(MapParams):
    """Parameters of the coverage monitor (the map fields come from MapParams)."""

    robots: int = param(4, 'robots to watch: /<robot_prefix>0/odom .. /<robot_prefix>(N-1)/odom',
                        lo=1, hi=1000)
    robot_prefix: str = param('robot_', 'robot namespaces are /<robot_prefix><i>')
    publish_period_s: float = param(1.0, 's, period of /coverage/map and /coverage/stats',
                                    lo=MIN_TIME_S, hi=MAX_TIME_S)
    odom_frame: str = param('odom', 'frame the odometry must be in (coincides with map)')
    max_odom_age_s: float = param(0.5, 's, older odometry is rejected as stale',
                                  lo=0.0, hi=MAX_TIME_S)
    map_frame: str = param('map', 'frame of the published coverage map')
    poses_period_s: float = param(0.2, "s, period of /swarm/poses (every robot's latest pose)",
                                  lo=MIN_TIME_S, hi=MAX_TIME_S)
    unreachable_after_s: float = param(
        2.0, 's without odometry from a robot before /coverage/stats marks it unreachable',
        lo=MIN_TIME_S, hi=MAX_TIME_S)
    odom_history: int = param(
        0, "0: odometry best effort (the robots' own stream); N: reliable, transient local, "
        'keep-last N (relayed over a lossy link, resent after a cut: --hosts)', lo=0,
        hi=1_000_000)
    lost_after_s: float = param(
        30.0, 's without odometry before a robot is marked lost (its cells left to the others)',
        lo=MIN_TIME_S, hi=MAX_TIME_S)
    entry_margin_m: float = param(
        DEFAULT_ENTRY_MARGIN_M, 'm, a visit to a new cell counts once the robot is this '
        'far inside it (hysteresis against odometry flicker on borders; capped at a quarter '
        'cell); 0: every change of cell', lo=0.0, hi=1e3)


@dataclass(frozen=True)
class RobotLink:
    """What the monitor knows of one robot's link (core.coverage_tracking.reachability)."""

    state: str
    odom_age_s: float
    cells_left_when_lost: int = -1  # free cells unvisited when it was marked lost (-1: never)


def stats_statuses(stats: CoverageStats, robot_names: list, map_name: str,
                   links: list) -> list:
    """
    Return the DiagnosticStatus dicts of /coverage/stats: the swarm, then one per robot.

    A robot's level is OK while reachable, WARN when unreachable, ERROR when lost.
    """
    swarm = {
        'name': 'coverage', 'level': 'OK', 'hardware_id': map_name,
        'message': 'covered' if stats.covered else f'{stats.coverage_ratio:.1%} covered',
        'values': {
            'coverage_ratio': float(stats.coverage_ratio), 'redundancy': float(stats.redundancy),
            'revisits_per_cell': float(stats.revisits_per_cell),
            'coverage_time_s': float(stats.coverage_time_s),
            'covered': 'true' if stats.covered else 'false', 'visits': stats.visits,
            'unique_cells': stats.unique_cells, 'free_cells': stats.free_cells,
            'robots': len(robot_names),
            'unreachable_robots': sum(link.state != REACHABLE for link in links)}}
    robots = []
    for name, first, visits, link in zip(robot_names, stats.robot_first_visits,
                                         stats.robot_visits, links, strict=True):
        values = {'cells_first_visited': first, 'visits': visits, 'reachability': link.state,
                  'odom_age_s': round(link.odom_age_s, 3)}
        message = f'{first} cells first visited'
        if link.state != REACHABLE:
            message += f'; {link.state}: no odometry for {link.odom_age_s:.1f} s'
        if link.cells_left_when_lost >= 0:
            values['cells_left_when_lost'] = link.cells_left_when_lost
        robots.append({'name': f'coverage/{name}', 'hardware_id': name, 'message': message,
                       'level': {REACHABLE: 'OK', LOST: 'ERROR'}.get(link.state, 'WARN'),
                       'values': values})
    return [swarm] + robots


def lost_robots(statuses: list, robot_prefix: str) -> set:
    """Return the indices of the robots that /coverage/stats statuses (as above) report lost."""
    lost = set()
    for status in statuses:
        name = status['hardware_id']
        index = name[len(robot_prefix):]
        if status['name'] == f'coverage/{name}' and name.startswith(robot_prefix) \
                and index.isdigit() and status['values'].get('reachability') == LOST:
            lost.add(int(index))
    return lost


class CoverageMonitorNode:
    """Subscribes every robot's `odom`; publishes the coverage map and stats on a timer."""

    def __init__(self, node: NodeHandle) -> None:
        """Declare parameters, load the map, subscribe each robot and start the timer."""
        self.node = node
        self.params = p = declare_params(node, CoverageMonitorParams)
        self.map = map_from_params(p)
        self.tracker = CoverageTracker(self.map.free_mask, p.robots, self.map.resolution,
                                       self.map.origin, p.entry_margin_m)
        self.robot_names = [f'{p.robot_prefix}{i}' for i in range(p.robots)]
        self.map_pub = node.create_publisher(msgs.OccupancyGrid, MAP_TOPIC, qos.LATCHED)
        self.stats_pub = node.create_publisher(msgs.DiagnosticArray, STATS_TOPIC, qos.STREAM)
        for robot, name in enumerate(self.robot_names):
            node.create_subscription(
                msgs.Odometry, f'/{name}/{ODOM_TOPIC}',
                guarded(node, f'/{name}/{ODOM_TOPIC}', self._odom_callback(robot)),
                qos.link(p.odom_history) if p.odom_history else qos.SENSOR)
        node.create_timer(p.publish_period_s, guarded(node, 'publish', self.publish))
        # Latest (x, y, theta, stamp_ns) per robot; stamp 0 until its first odometry.
        self.poses = [(0.0, 0.0, 0.0, 0)] * p.robots
        self.poses_pub = node.create_publisher(msgs.Path, SWARM_POSES_TOPIC, qos.STREAM)
        node.create_timer(p.poses_period_s, guarded(node, 'poses', self.publish_poses))
        self.announced_covered = False
        self.links = [RobotLink(REACHABLE, 0.0)] * p.robots

    def _odom_callback(self, robot: int):
        def on_odom(msg: Any) -> None:
            self.on_odom(robot, msg)
        return on_odom

    def on_odom(self, robot: int, msg: Any) -> None:
        """Record where robot `robot` is (a visit: CoverageTracker.observe_position)."""
        p = self.params
        state = conversions.odometry_to_pose(msg)
        topic = f'/{self.robot_names[robot]}/{ODOM_TOPIC}'
        check_frame(topic, str(msg.header.frame_id), p.odom_frame)
        check_fresh(topic, state.stamp_ns, now_ns(self.node), p.max_odom_age_s)
        check_position(topic, state.x, state.y)
        self.tracker.observe_position(robot, state.x, state.y, state.stamp_ns / NS_PER_S)
        self.poses[robot] = (state.x, state.y, state.theta, state.stamp_ns)

    def publish_poses(self) -> None:
        """Publish every robot's latest pose, each stamped with its odometry's stamp."""
        frame = self.params.map_frame
        poses = [conversions.pose_stamped(x, y, theta, frame, stamp)
                 for x, y, theta, stamp in self.poses]
        self.poses_pub.publish(msgs.make('nav_msgs/msg/Path',
                                         header=conversions.header(now_ns(self.node), frame),
                                         poses=poses))

    def publish(self) -> None:
        """Publish the coverage map and the stats."""
        now = now_ns(self.node)
        self.map_pub.publish(conversions.occupancy_grid(
            self.tracker.coverage_grid(), self.map.resolution, self.map.origin,
            frame_id=self.params.map_frame, stamp_ns=now))
        stats = self.tracker.stats()
        self.update_links(now, stats)
        self.stats_pub.publish(conversions.diagnostic_array(
            stats_statuses(stats, self.robot_names, self.params.map_yaml or 'generated',
                           self.links), now))
        if stats.covered and not self.announced_covered:
            self.announced_covered = True
            self.node.get_logger().info(
                f'covered all {stats.free_cells} free cells in {stats.coverage_time_s:.1f} s, '
                f'redundancy {stats.redundancy:.3f}')

    def update_links(self, now: int, stats: CoverageStats) -> None:
        """Mark each robot reachable, unreachable or lost by its odometry's age; log changes."""
        p = self.params
        for robot, (_, _, _, stamp) in enumerate(self.poses):
            age = max(0.0, (now - stamp) / NS_PER_S)
            state = reachability(age, p.unreachable_after_s, p.lost_after_s)
            before = self.links[robot]
            left = before.cells_left_when_lost
            if state == LOST and before.state != LOST:
                left = stats.free_cells - stats.unique_cells
            self.links[robot] = RobotLink(state, age, left)
            if state != before.state:
                more = (f', {left} free cells left to the others' if state == LOST
                        else f' (no odometry for {age:.1f} s)' if state != REACHABLE else '')
                self.node.get_logger().warning(f'{self.robot_names[robot]} {state}{more}')


def main() -> None:
    """Run the coverage monitor (console script `coverage_monitor`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(CoverageMonitorNode, 'coverage_monitor'))


if __name__ == '__main__':
    main()
