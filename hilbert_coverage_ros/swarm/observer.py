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
What a run saw and how it ended, for either runtime.

The observer of the coverage topics and each robot's odometry, the result, its JSON summary
and the readable table.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
import math
from typing import Any, Optional

from hilbert_coverage_ros.graph import (
    GROUND_TRUTH_TOPIC, MAP_TOPIC, ODOM_TOPIC, robot_namespace, STATS_TOPIC)
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.swarm.config import SwarmConfig

JSON_KEYS = ('robots', 'coverage_ratio', 'redundancy', 'coverage_time_s', 'sim_time_s',
             'wall_time_s', 'real_time_factor', 'bag', 'coverable_cells')


@dataclass
class RobotTrack:
    """What the observer saw of one robot: its path length and a thinned path for the plot."""

    xy: list = field(default_factory=list)  # m, (x, y) samples at least PLOT_STEP_M apart
    length_m: float = 0.0
    last_motion_s: float = 0.0
    last_t: float = 0.0  # s, stamp of the latest sample (sim time starts at 0)
    _last: Optional[tuple] = None

    PLOT_STEP_M = 0.05

    def add(self, t: float, x: float, y: float) -> None:
        """Add a sample stamped t seconds at (x, y) m."""
        self.last_t = t
        if self._last is not None:
            step = math.hypot(x - self._last[0], y - self._last[1])
            if step > 1e-6:
                self.last_motion_s = t
                self.length_m += step
        self._last = (x, y)
        if not self.xy or math.hypot(x - self.xy[-1][0], y - self.xy[-1][1]) >= self.PLOT_STEP_M:
            self.xy.append((x, y))

    def path_length_m(self) -> float:
        """Return the length of the sampled path."""
        return self.length_m


class SwarmObserver:
    """Watches /coverage/stats, /coverage/map and each robot's ground truth for the summary."""

    def __init__(self, node: Any, robots: int, track_robots: bool = True) -> None:
        """
        Subscribe on `node` (a SimNode in '/').

        track_robots=False leaves the robots' topics alone (`--hosts`: their tracks come from
        their own hosts, nothing of the observer's crosses a robot's link).
        """
        self.node = node
        self.swarm: dict = {}
        self.per_robot: dict = {}
        self.covered = False
        self.coverage_map: Any = None
        self.tracks = [RobotTrack() for _ in range(robots)]  # ground truth
        self.odom_tracks = [RobotTrack() for _ in range(robots)]  # what the robot believes
        node.create_subscription(msgs.DiagnosticArray, STATS_TOPIC, self.on_stats, qos.STREAM)
        node.create_subscription(msgs.OccupancyGrid, MAP_TOPIC, self.on_map, qos.LATCHED)
        for i in range(robots if track_robots else 0):
            node.create_subscription(msgs.Odometry, f'{robot_namespace(i)}/{GROUND_TRUTH_TOPIC}',
                                     self._track(self.tracks[i]), qos.SENSOR)
            node.create_subscription(msgs.Odometry, f'{robot_namespace(i)}/{ODOM_TOPIC}',
                                     self._track(self.odom_tracks[i]), qos.SENSOR)

    @staticmethod
    def _track(track: RobotTrack) -> Callable[[Any], None]:
        def on_odometry(msg: Any) -> None:
            state = conversions.odometry_to_pose(msg)
            track.add(state.stamp_ns * 1e-9, state.x, state.y)
        return on_odometry

    def on_stats(self, msg: Any) -> None:
        """Keep the latest swarm and per-robot coverage statistics."""
        for status in conversions.statuses_from_diagnostic_array(msg):
            if status['name'] == 'coverage':
                self.swarm = status['values']
                self.covered = self.swarm.get('covered') == 'true'
            elif status['name'].startswith('coverage/'):
                self.per_robot[status['name'].split('/', 1)[1]] = status['values']

    def on_map(self, msg: Any) -> None:
        """Keep the latest coverage map."""
        self.coverage_map = msg

    def lagging_robot(self, t_ns: int, robots: Optional[Sequence[int]] = None) -> Optional[str]:
        """Return the first robot (of `robots`, default all) whose odometry is older than t_ns."""
        for i, track in enumerate(self.odom_tracks):
            if robots is not None and i not in robots:
                continue
            if track.last_t * 1e9 < t_ns - 0.5:
                return robot_namespace(i)[1:]
        return None


@dataclass
class SwarmResult:
    """Outcome of a run: the summary figures, per-robot rows and what was written."""

    robots: int
    covered: bool
    coverage_ratio: float
    redundancy: float
    coverage_time_s: float
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    bag: Optional[str]
    rows: list  # per robot: {robot, cells_first_visited, path_length_m, time_s}
    coverable_cells: int = 0  # the monitor's free cells: the map less keep-out areas, pockets
    callback_errors: int = 0
    extra: dict = field(default_factory=dict)  # runtime-specific keys added to the JSON

    def summary(self) -> dict:
        """Return the JSON summary: docs/design.md's keys, then the runtime's own."""
        return {**{key: getattr(self, key) for key in JSON_KEYS}, **self.extra}


def swarm_result(config: SwarmConfig, observer: SwarmObserver, sim_time_s: float,
                 wall_s: float, **fields: Any) -> SwarmResult:
    """Return the result of a run from what its observer saw (either runtime)."""
    rows = []
    for i, track in enumerate(observer.tracks):
        name = robot_namespace(i)[1:]
        stats = observer.per_robot.get(name, {})
        rows.append({'robot': name,
                     'cells_first_visited': int(stats.get('cells_first_visited', 0)),
                     'path_length_m': round(track.path_length_m(), 3),
                     'time_s': round(track.last_motion_s, 3)})
    swarm = observer.swarm
    return SwarmResult(
        robots=config.robots, covered=observer.covered,
        coverage_ratio=float(swarm.get('coverage_ratio', 0.0)),
        redundancy=float(swarm.get('redundancy', 0.0)),
        coverable_cells=int(swarm.get('free_cells', 0)),
        coverage_time_s=float(swarm.get('coverage_time_s', 0.0)),
        sim_time_s=round(sim_time_s, 3), wall_time_s=round(wall_s, 3),
        real_time_factor=round(sim_time_s / wall_s, 2) if wall_s > 0 else 0.0,
        bag=str(config.bag) if config.bag is not None else None, rows=rows, **fields)


def format_summary(result: SwarmResult) -> str:
    """Return the readable summary table."""
    lines = [f'{"robot":<10} {"cells first-visited":>20} {"path length m":>14} {"time s":>9}']
    for row in result.rows:
        lines.append(f'{row["robot"]:<10} {row["cells_first_visited"]:>20d} '
                     f'{row["path_length_m"]:>14.2f} {row["time_s"]:>9.1f}')
    lines.append(f'swarm: coverage ratio {result.coverage_ratio:.3f}, redundancy '
                 f'{result.redundancy:.3f}, coverage time {result.coverage_time_s:.1f} s'
                 + ('' if result.covered else '  (NOT fully covered at the time limit)'))
    lines.append(f'simulated {result.sim_time_s:.1f} s in {result.wall_time_s:.2f} s wall: '
                 f'real-time factor {result.real_time_factor:.1f}x'
                 + (f'; bag {result.bag}' if result.bag else ''))
    if result.callback_errors:
        lines.append(f'{result.callback_errors} node callback(s) raised (see the log above)')
    return '\n'.join(lines)
