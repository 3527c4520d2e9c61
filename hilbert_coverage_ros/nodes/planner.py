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
Planner node: odometry and shared coverage -> a plan of cell centres from the coverage policy.

Odometry poses are read as map-frame positions: the simulated robots' `odom` frames coincide with
`map` (REP 105 with an identity map -> odom transform). Re-planning is driven by odometry: on the
first pose, when the robot leaves the plan, when it reaches the plan's end, and every
`replan_period_s` (see robot_planner.RobotPlanner).

Keeping apart (`keep_apart`, for a robot in a numbered namespace such as /robot_3): the planner
reads the other robots' poses from the monitor's `/swarm/poses` (a few hertz, one message for the
swarm) and their plans from their own `waypoints` (latched, published only when they re-plan:
cheap to subscribe to), never plans into a cell another robot occupies or has reserved (its next
`reserve_moves` cells), shows the others to the policy in its agents channel, and breaks
deadlocks by robot index after `deadlock_timeout_s` (keep_apart.plan_constraints).

Robots lost (`/coverage/stats` reports them so after their silence, coverage_monitor): a robot
that failed stays where it stopped, so its last pose stays blocked; a planner whose source
sweeps an order (a pointer: the Hilbert sweep, the policies' curve input) cuts the unvisited
rest among the survivors it knows from `/swarm/poses` and sweeps on from its part
(partition.robot_share); the others work on the shared coverage map anyway.
"""

from dataclasses import dataclass
import sys
from typing import Any, Optional

from hilbert_coverage_ros.core import grid, visits
from hilbert_coverage_ros.core.coverage_tracking import decode_coverage
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.graph import (
    MAP_TOPIC, ODOM_TOPIC, STATS_TOPIC, SWARM_POSES_TOPIC, WAYPOINTS_TOPIC)
from hilbert_coverage_ros.nodes.common import (
    check_frame, check_fresh, check_position, guarded, map_from_params, MapParams, MAX_SPEED_MPS,
    MAX_TIME_S, MAX_TURN_RATE_RADPS, MIN_TIME_S, now_ns, NS_PER_S, Rejected)
from hilbert_coverage_ros.nodes.coverage_monitor import lost_robots
from hilbert_coverage_ros.planners.actions import make_action_source
from hilbert_coverage_ros.planners.partition import robot_share
from hilbert_coverage_ros.planners.robot_planner import locate, RobotPlanner
from hilbert_coverage_ros.robots.keep_apart import (
    clearance_offsets, Constraints, MIN_SEPARATION_M, Neighbour, plan_constraints,
    reserved_cells, swarm_member)
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.runtime.node_handle import NodeHandle
from hilbert_coverage_ros.runtime.params import declare_params, INT64_MAX, param
import numpy as np

# Moves per plan at most: 10 000 cells of 2 m take Spot (0.8 m/s) about 7 hours to drive.
MAX_PLAN_CELLS = 10_000


@dataclass
class PlannerParams(MapParams):
    """Parameters of the planner (the map fields come from MapParams)."""

    policy: str = param(
        'hppo_dir_give_way', "shipped policy name or path, or 'baseline:<name>' "
        '(actions.make_action_source); the default is H-PPO with the curve-direction feature '
        "acting by the give-way rule (policies/hppo_dir_give_way: hppo_dir's recipe, seed 6), "
        "'hppo' the paper's variant")
    policy_seed: int = param(0, "seed of the 'baseline:random' walk", lo=0, hi=INT64_MAX)
    horizon_cells: int = param(8, 'moves per plan', lo=1, hi=MAX_PLAN_CELLS)
    stall_steps: int = param(3, 'policy steps without a new cell before the BFS detour',
                             lo=1, hi=MAX_PLAN_CELLS)
    replan_period_s: float = param(5.0, 's, re-plan at least this often',
                                   lo=MIN_TIME_S, hi=MAX_TIME_S)
    settle_radius_m: float = param(
        0.2, "m, 'at the cell centre' for end-of-plan and periodic re-plans (at most the "
        'largest cell side)', lo=0.0, hi=1e3)
    stop_speed_mps: float = param(0.05, 'm/s, slower than this counts as stopped (settled)',
                                  lo=0.0, hi=MAX_SPEED_MPS)
    stop_turn_rate_rps: float = param(
        0.05, 'rad/s, stopped and turning slower than this: standing still, no progress on '
        'the plan (a turn in place in rest-to-rest steps is progress)',
        lo=0.0, hi=MAX_TURN_RATE_RADPS)
    use_shared_coverage: bool = param(True, 'merge /coverage/map into the grid model')
    odom_frame: str = param('odom', 'frame the odometry must be in (coincides with map)')
    map_frame: str = param('map', 'frame of the waypoints and of /coverage/map')
    max_odom_age_s: float = param(0.5, 's, older odometry is rejected as stale',
                                  lo=0.0, hi=MAX_TIME_S)
    keep_apart: bool = param(True, "avoid the other robots' cells and reservations "
                                   '(/swarm/poses and their waypoints)')
    reserve_moves: int = param(3, "moves of another robot's plan ahead of it that count as "
                                  'reserved', lo=0, hi=MAX_PLAN_CELLS)
    deadlock_timeout_s: float = param(
        10.0, 's without a possible plan before robots of lower index give way',
        lo=MIN_TIME_S, hi=MAX_TIME_S)
    max_pose_age_s: float = param(1.0, 's, older poses of other robots are ignored',
                                  lo=0.0, hi=MAX_TIME_S)
    clearance_m: float = param(
        MIN_SEPARATION_M, "m, cells whose centres lie closer than this to another robot's cell "
        'or reservation are blocked too (with 2 m cells: none; keep it the bridge '
        'min_separation_m)', lo=0.0, hi=100.0)
    entry_margin_m: float = param(
        visits.DEFAULT_ENTRY_MARGIN_M, "m, the robot's cell changes once it is this far inside "
        "the new one (the coverage monitor's hysteresis: no flicker on borders); 0: at once",
        lo=0.0, hi=1e3)


class PlannerNode:
    """Subscribes `odom` and `/coverage/map`; publishes `waypoints` (cell centres, frame map)."""

    def __init__(self, node: NodeHandle) -> None:
        """Declare parameters, load the map and the policy, create the topics."""
        self.node = node
        self.params = p = declare_params(node, PlannerParams)
        self.map = map_from_params(p)
        self.indexer = indexer = HilbertIndexer(self.map.free_mask, self.map.borders)
        self.planner = RobotPlanner(
            self.map.free_mask, make_action_source(p.policy, self.map, indexer, p.policy_seed),
            horizon=p.horizon_cells, stall_steps=p.stall_steps, replan_period_s=p.replan_period_s,
            borders=self.map.borders)
        self.waypoints_pub = node.create_publisher(msgs.Path, WAYPOINTS_TOPIC, qos.PLAN)
        node.create_subscription(msgs.Odometry, ODOM_TOPIC,
                                 guarded(node, ODOM_TOPIC, self.on_odom), qos.SENSOR)
        if p.use_shared_coverage:
            node.create_subscription(msgs.OccupancyGrid, MAP_TOPIC,
                                     guarded(node, MAP_TOPIC, self.on_coverage), qos.LATCHED)
        self.announced_complete = False
        self.position = np.zeros(2)  # m, latest odometry
        self.stopped = False
        # Keeping apart: robot index -> latest pose (x, y, stamp_ns) and plan cells.
        self.member = swarm_member(node.get_namespace()) if p.keep_apart else None
        self.neighbour_poses: dict = {}
        self.neighbour_plans: dict = {}
        self._constraints: tuple = (None, None)  # (inputs, Constraints) of the latest call
        self._inputs_version = 0
        self.clearance = clearance_offsets(p.clearance_m, self.map.resolution)
        self.lost: set = set()  # robots /coverage/stats reports lost
        if self.member is not None:
            node.create_subscription(msgs.Path, SWARM_POSES_TOPIC,
                                     guarded(node, SWARM_POSES_TOPIC, self.on_swarm_poses),
                                     qos.SENSOR)
            node.create_subscription(msgs.DiagnosticArray, STATS_TOPIC,
                                     guarded(node, STATS_TOPIC, self.on_stats), qos.STREAM)
        node.get_logger().info(
            f'policy {p.policy!r} on a {self.map.width}x{self.map.height} map of '
            f'{self.map.resolution} m cells, {len(indexer)} free')

    def on_odom(self, msg: Any) -> None:
        """Update the grid model from the robot's pose; publish a new plan when one is due."""
        p = self.params
        state = conversions.odometry_to_pose(msg)
        now = now_ns(self.node)
        check_frame(ODOM_TOPIC, str(msg.header.frame_id), p.odom_frame)
        check_fresh(ODOM_TOPIC, state.stamp_ns, now, p.max_odom_age_s)
        check_position(ODOM_TOPIC, state.x, state.y)
        speed = float(np.hypot(state.vx, state.vy))
        cell, settled = locate((state.x, state.y), speed, self.map, p.settle_radius_m,
                               p.stop_speed_mps)
        _, inside = visits.point_key(state.x, state.y, self.map.free_mask, self.map.resolution,
                                     self.map.origin, p.entry_margin_m)
        if not inside and self.planner.cell is not None:
            cell = self.planner.cell  # near a border: still in its cell (core.visits.entries)
        self.stopped = speed < p.stop_speed_mps
        moving = not self.stopped or abs(state.omega) >= p.stop_turn_rate_rps
        self.planner.observe_cell(cell, settled, moving)
        self.position = np.array([state.x, state.y])
        self.publish_plan(now)

    def on_swarm_poses(self, msg: Any) -> None:
        """Keep the other robots' poses; subscribe to the plans of robots not seen before."""
        points, stamps = conversions.stamped_points_from_path(msg)
        check_frame(SWARM_POSES_TOPIC, str(msg.header.frame_id), self.params.map_frame)
        prefix, own = self.member
        for index, (point, stamp) in enumerate(zip(points.tolist(), stamps.tolist(), strict=True)):
            if index == own:
                continue
            if index not in self.neighbour_plans:
                self.neighbour_plans[index] = np.zeros((0, 2), dtype=np.int64)
                topic = f'{prefix}{index}/{WAYPOINTS_TOPIC}'
                self.node.create_subscription(msgs.Path, topic, guarded(
                    self.node, topic, self._plan_callback(index)), qos.PLAN)
            check_position(SWARM_POSES_TOPIC, *point)
            self.neighbour_poses[index] = (point[0], point[1], stamp)
        self._inputs_version += 1

    def _plan_callback(self, index: int):
        def on_plan(msg: Any) -> None:
            points, frame_id, _ = conversions.points_from_path(msg)
            check_frame(f'robot {index} waypoints', frame_id, self.params.map_frame)
            self.neighbour_plans[index] = grid.point_to_cell(points, self.map.resolution,
                                                             self.map.origin)
            self._inputs_version += 1
        return on_plan

    def keep_apart(self, now: int) -> Optional[Constraints]:
        """Return where the robot may plan (keep_apart.plan_constraints), None when off."""
        if self.member is None or self.planner.cell is None:
            return None
        p = self.params
        waited = self.planner.waited_s(now / NS_PER_S)
        key = (self._inputs_version, tuple(self.planner.cell.tolist()), self.planner.idle,
               waited >= p.deadlock_timeout_s, now // round(p.max_pose_age_s * NS_PER_S + 1))
        if self._constraints[0] == key:
            return self._constraints[1]
        fresh = [(i, x, y) for i, (x, y, stamp) in sorted(self.neighbour_poses.items())
                 if stamp > 0 and (now - stamp <= p.max_pose_age_s * NS_PER_S
                                   or i in self.lost)]  # a lost robot stays where it fell
        neighbours = []
        for index, x, y in fresh:
            cell = np.array(grid.point_cell(x, y, self.map.resolution, self.map.origin),
                            dtype=np.int64)
            # A lost robot's last plan is void: it holds only the cell where it fell.
            plan = cell[None, :] if index in self.lost else self.neighbour_plans.get(
                index, cell[None, :])
            neighbours.append(Neighbour(index, cell, reserved_cells(plan, cell, p.reserve_moves)))
        constraints = plan_constraints(
            self.map.free_mask.shape, self.member[1], self.planner.cell, neighbours,
            waited_s=waited, deadlock_timeout_s=p.deadlock_timeout_s, idle=self.planner.idle,
            offsets=self.clearance)
        self._constraints = (key, constraints)
        return constraints

    def on_stats(self, msg: Any) -> None:
        """Take over the cells of robots newly reported lost."""
        lost = lost_robots(conversions.statuses_from_diagnostic_array(msg),
                           self.member[0].lstrip('/'))
        if lost - self.lost:
            self.lost |= lost
            self._inputs_version += 1
            self.take_over()

    def take_over(self) -> None:
        """Re-split the unvisited rest of the source's order among the survivors (robot_share)."""
        source = self.planner.choose_action
        own = self.member[1]
        if self.planner.cell is None or own in self.lost or not hasattr(source, 'pointer'):
            return
        poses = {i: (x, y) for i, (x, y, stamp) in self.neighbour_poses.items() if stamp > 0}
        # Every survivor orders the team by index, so all of them make the same cut.
        team = sorted({i for i in poses if i not in self.lost} | {own})
        fallen = sorted(self.lost & set(poses))
        points = np.array([poses.get(i, (0.0, 0.0)) for i in team + fallen],
                          dtype=np.float64).reshape(-1, 2)
        cells = grid.point_to_cell(points, self.map.resolution, self.map.origin)
        cells[team.index(own)] = self.planner.cell
        order = getattr(source, 'order_cells', self.indexer.cells)
        pointer = robot_share(self.map.free_mask, order, self.planner.model.visited,
                              cells[:len(team)], team.index(own), cells[len(team):],
                              self.map.borders)
        if pointer is not None:
            self.planner.take_over(pointer)
            self.node.get_logger().warning(
                f'robots {sorted(self.lost)} lost: {self.planner.model.unvisited} cells left '
                f'to robots {team}, this one sweeps on from position {pointer}')

    def on_coverage(self, msg: Any) -> None:
        """Merge the swarm's coverage map into the grid model."""
        grid_arrays = conversions.grid_from_occupancy(msg)
        check_frame(MAP_TOPIC, grid_arrays.frame_id, self.params.map_frame)
        if (grid_arrays.data.shape != self.map.free_mask.shape
                or not np.isclose(grid_arrays.resolution, self.map.resolution)
                or not np.allclose(grid_arrays.origin, self.map.origin)):
            raise Rejected(
                f'{MAP_TOPIC}: a {grid_arrays.data.shape[1]}x{grid_arrays.data.shape[0]} '
                f'map of {grid_arrays.resolution} m cells at {grid_arrays.origin} is not this '
                f"planner's {self.map.width}x{self.map.height} map of {self.map.resolution} m "
                f'cells at {self.map.origin}')
        self.planner.observe_coverage(decode_coverage(grid_arrays.data))

    def publish_plan(self, now: int) -> None:
        """Publish the planner's new plan, if any, as cell centres in the map frame."""
        update = self.planner.update(now / NS_PER_S, self.keep_apart(now))
        logger = self.node.get_logger()
        if update is None:
            if self.planner.complete and not self.announced_complete:
                self.announced_complete = True
                logger.info('every free cell is visited: no more plans')
            return
        if update.bfs_detours:
            logger.info(f'completion guarantee: the policy found no new cell, BFS route to its '
                        f'curve target or the nearest unvisited cell ({update.bfs_detours} in '
                        f'this plan, {self.planner.bfs_detours} so far)')
        points = grid.waypoints(self.map, update.cells)
        if self.stopped and np.hypot(*(points[0] - self.position)) > self.params.settle_radius_m:
            # Stopped off its cell centre (between rest-to-rest steps, or held by the bridge):
            # start where it stands, or the bridge would refuse a trajectory that begins away
            # from the robot, then on to the centre, so every leg stays on a centre line.
            points = np.vstack([self.position[None, :], points])
        self.waypoints_pub.publish(conversions.path_from_points(
            points, frame_id=self.params.map_frame, stamp_ns=now))
        logger.debug(f'plan {self.planner.plans_published} ({update.reason}): '
                     f'{len(update.cells) - 1} moves from cell {update.cells[0].tolist()}')


def main() -> None:
    """Run the planner node (console script `planner`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(PlannerNode, 'planner'))


if __name__ == '__main__':
    main()
