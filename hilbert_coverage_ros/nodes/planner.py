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
`replan_period_s` (see planning.CoveragePlanner).
"""

from dataclasses import dataclass
import sys
from typing import Any

from hilbert_coverage_ros import grid
from hilbert_coverage_ros.coverage_tracking import decode_coverage
from hilbert_coverage_ros.hilbert import HilbertIndexer
from hilbert_coverage_ros.nodes.common import (
    check_frame, check_fresh, check_position, guarded, map_from_params, MapParams, MAX_SPEED_MPS,
    MAX_TIME_S, MIN_TIME_S, now_ns, NS_PER_S, Rejected)
from hilbert_coverage_ros.planning import CoveragePlanner, locate, make_actor
from hilbert_coverage_ros.runtime import msgs, qos
from hilbert_coverage_ros.runtime.params import declare_params, INT64_MAX, param
import numpy as np

COVERAGE_TOPIC = '/coverage/map'


# Moves per plan at most: 10 000 cells of 2 m take Spot (0.8 m/s) about 7 hours to drive.
MAX_PLAN_CELLS = 10_000


@dataclass
class PlannerParams(MapParams):
    """Parameters of the planner (the map fields come from MapParams)."""

    policy: str = param(
        'hppo_dir', "shipped policy name or path, or 'baseline:<name>' (planning.make_actor); "
        "the default is H-PPO with the curve-direction feature (policies/hppo_dir), 'hppo' the "
        "paper's variant")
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
    use_shared_coverage: bool = param(True, 'merge /coverage/map into the grid model')
    odom_frame: str = param('odom', 'frame the odometry must be in (coincides with map)')
    map_frame: str = param('map', 'frame of the waypoints and of /coverage/map')
    max_odom_age_s: float = param(0.5, 's, older odometry is rejected as stale',
                                  lo=0.0, hi=MAX_TIME_S)


class PlannerNode:
    """Subscribes `odom` and `/coverage/map`; publishes `waypoints` (cell centres, frame map)."""

    def __init__(self, node: Any) -> None:
        """Declare parameters, load the map and the policy, create the topics."""
        self.node = node
        self.params = p = declare_params(node, PlannerParams)
        self.map = map_from_params(p)
        indexer = HilbertIndexer(self.map.free_mask)
        self.planner = CoveragePlanner(
            self.map.free_mask, make_actor(p.policy, self.map, indexer, p.policy_seed),
            horizon=p.horizon_cells, stall_steps=p.stall_steps, replan_period_s=p.replan_period_s)
        self.waypoints_pub = node.create_publisher(msgs.Path, 'waypoints', qos.PLAN)
        node.create_subscription(msgs.Odometry, 'odom', guarded(node, 'odom', self.on_odom),
                                 qos.SENSOR)
        if p.use_shared_coverage:
            node.create_subscription(msgs.OccupancyGrid, COVERAGE_TOPIC,
                                     guarded(node, COVERAGE_TOPIC, self.on_coverage), qos.LATCHED)
        self.announced_complete = False
        node.get_logger().info(
            f'policy {p.policy!r} on a {self.map.width}x{self.map.height} map of '
            f'{self.map.resolution} m cells, {len(indexer)} free')

    def on_odom(self, msg: Any) -> None:
        """Update the grid model from the robot's pose; publish a new plan when one is due."""
        p = self.params
        state = msgs.odometry_to_pose(msg)
        now = now_ns(self.node)
        check_frame('odom', str(msg.header.frame_id), p.odom_frame)
        check_fresh('odom', state.stamp_ns, now, p.max_odom_age_s)
        check_position('odom', state.x, state.y)
        cell, settled = locate(np.array([state.x, state.y]), float(np.hypot(state.vx, state.vy)),
                               self.map, p.settle_radius_m, p.stop_speed_mps)
        self.planner.observe_cell(cell, settled)
        self.publish_plan(now)

    def on_coverage(self, msg: Any) -> None:
        """Merge the swarm's coverage map into the grid model."""
        grid_arrays = msgs.grid_from_occupancy(msg)
        check_frame(COVERAGE_TOPIC, grid_arrays.frame_id, self.params.map_frame)
        if (grid_arrays.data.shape != self.map.free_mask.shape
                or not np.isclose(grid_arrays.resolution, self.map.resolution)
                or not np.allclose(grid_arrays.origin, self.map.origin)):
            raise Rejected(
                f'{COVERAGE_TOPIC}: a {grid_arrays.data.shape[1]}x{grid_arrays.data.shape[0]} '
                f'map of {grid_arrays.resolution} m cells at {grid_arrays.origin} is not this '
                f"planner's {self.map.width}x{self.map.height} map of {self.map.resolution} m "
                f'cells at {self.map.origin}')
        self.planner.observe_coverage(decode_coverage(grid_arrays.data))

    def publish_plan(self, now: int) -> None:
        """Publish the planner's new plan, if any, as cell centres in the map frame."""
        update = self.planner.update(now / NS_PER_S)
        logger = self.node.get_logger()
        if update is None:
            if self.planner.complete and not self.announced_complete:
                self.announced_complete = True
                logger.info('every free cell is visited: no more plans')
            return
        if update.bfs_detours:
            logger.info(f'completion guarantee: the policy found no new cell, BFS route to the '
                        f'nearest unvisited cell ({update.bfs_detours} in this plan, '
                        f'{self.planner.bfs_detours} so far)')
        points = grid.cell_to_point(update.cells, self.map.resolution, self.map.origin)
        self.waypoints_pub.publish(msgs.path_from_points(points, frame_id=self.params.map_frame,
                                                         stamp_ns=now))
        logger.debug(f'plan {self.planner.plans_published} ({update.reason}): '
                     f'{len(update.cells) - 1} moves from cell {update.cells[0].tolist()}')


def main() -> None:
    """Run the planner node (console script `planner`)."""
    from hilbert_coverage_ros.runtime.ros import run_node  # rclpy is imported only here
    sys.exit(run_node(PlannerNode, 'planner'))


if __name__ == '__main__':
    main()
