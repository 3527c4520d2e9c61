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
Start a simulated Spot swarm: every node of DESIGN.md's graph per robot, plus the monitor.

`--runtime sim` runs them all on SimNodes in one process on a simulated clock (faster than real
time) and records every topic to an MCAP bag; `--runtime ros` runs every node as its own rclpy
process over DDS on a sim clock that this process publishes, records the bag with a recorder node
(or `ros2 bag record`), watches the swarm and stops every child cleanly. Both give the same
summary, JSON and plot.
"""

import argparse
from collections.abc import Callable, Sequence
import dataclasses
from dataclasses import dataclass, field
import datetime
import importlib
import importlib.util
import json
import logging
import math
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any, Optional

from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core.grid import cell_to_point
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.robots.safety import parse_keep_out_zones
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.runtime.launch import EXECUTORS, NODE_MODULES
from hilbert_coverage_ros.runtime.names import fully_qualified_name
from hilbert_coverage_ros.runtime.params_file import (
    load_ros2_params_yaml, names_node, node_matches, params_class_of, parse_ros2_params,
    RCL_PARAMETERS, spelling_hint)
from hilbert_coverage_ros.runtime.ros_swarm import ClockSettings
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_bag import SimBagRecorder
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
from hilbert_coverage_ros.runtime.stop import StopRequest
import numpy as np
import yaml

STATS_TOPIC = '/coverage/stats'
MAP_TOPIC = '/coverage/map'
MONITOR = 'coverage_monitor'
# Per robot, in start order: the simulator first, so odometry flows when the planner starts.
ROBOT_EXECUTABLES = ('kinematic_sim', 'spot_bridge', 'trajectory', 'planner')
NODE_CLASSES = {
    'kinematic_sim': ('hilbert_coverage_ros.nodes.kinematic_sim', 'KinematicSimNode'),
    'spot_bridge': ('hilbert_coverage_ros.nodes.spot_bridge', 'SpotBridgeNode'),
    'trajectory': ('hilbert_coverage_ros.nodes.trajectory', 'TrajectoryNode'),
    'planner': ('hilbert_coverage_ros.nodes.planner', 'PlannerNode'),
    MONITOR: ('hilbert_coverage_ros.nodes.coverage_monitor', 'CoverageMonitorNode'),
}
JSON_KEYS = ('robots', 'coverage_ratio', 'redundancy', 'coverage_time_s', 'sim_time_s',
             'wall_time_s', 'real_time_factor', 'bag')


def robot_namespace(index: int) -> str:
    """Return the namespace of robot `index` ('/robot_0')."""
    return f'/robot_{index}'


def default_params_file(name: str = 'swarm.yaml') -> Path:
    """Return the first params/<name> in package_files.share_dirs() (else the first candidate)."""
    from hilbert_coverage_ros.package_files import share_dirs
    candidates = [directory / 'params' / name for directory in share_dirs()]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    return candidates[0]


# Bounds of the command line, stated in --help: beyond them a run cannot be useful here (a
# 1024 x 1024 map is a million cells, the coverage monitor's robots parameter stops at 1000).
MAX_ROBOTS = 1000
MAX_GRID_SIDE = 1024
MAX_SIM_TIME_S = 1e6


@dataclass
class SwarmConfig:
    """What to run; map fields left as None keep the params file's (or the nodes') values."""

    robots: int
    params_file: Path
    max_sim_time_s: float
    bag: Optional[Path]
    map_yaml: Optional[str] = None
    grid_width: Optional[int] = None
    grid_height: Optional[int] = None
    density: Optional[float] = None
    map_seed: Optional[int] = None
    cell_size_m: Optional[float] = None
    policy: Optional[str] = None
    keep_out_zones: Optional[str] = None  # 'x_min y_min x_max y_max; ...' for every node
    extra: dict = field(default_factory=dict)  # more overlay sections {node key: {name: value}}

    def __post_init__(self) -> None:
        """Refuse values no run can use (LIMITS: the bounds --help states)."""
        if not 1 <= self.robots <= MAX_ROBOTS:
            raise ValueError(f'--robots must lie in [1, {MAX_ROBOTS}], got {self.robots}')
        if not 0.0 < self.max_sim_time_s <= MAX_SIM_TIME_S:  # also refuses nan and inf
            raise ValueError(f'--max-sim-time must lie in (0, {MAX_SIM_TIME_S:g}] s, got '
                             f'{self.max_sim_time_s}')
        if self.density is not None and not 0.0 <= self.density < 1.0:
            raise ValueError(f'--density must lie in [0, 1), got {self.density}')
        if self.cell_size_m is not None and not self.cell_size_m > 0.0:
            raise ValueError(f'--cell-size must be > 0, got {self.cell_size_m}')
        for name in ('grid_width', 'grid_height'):
            value = getattr(self, name)
            if value is not None and not 1 <= value <= MAX_GRID_SIDE:
                raise ValueError(f'--grid sides must lie in [1, {MAX_GRID_SIDE}], got {value}')
        if self.keep_out_zones is not None:
            try:
                parse_keep_out_zones(self.keep_out_zones, 0.0)
            except ValueError as exc:
                raise ValueError(f'--keep-out: {exc}') from None


def overlay_sections(config: SwarmConfig) -> dict:
    """
    Return the parameters the command line sets, as parameters-file sections.

    Keys are node keys as in a ROS 2 parameters file; they apply on top of the params file,
    in both runtimes (sim: as overrides; ros: as a second --params-file).
    """
    shared: dict = {}
    if config.map_yaml is not None:
        shared['map_yaml'] = str(Path(config.map_yaml).resolve())
    if config.grid_width is not None:
        shared['map_yaml'] = ''
        shared['map_width_cells'] = int(config.grid_width)
        shared['map_height_cells'] = int(config.grid_height or config.grid_width)
    if config.density is not None:
        shared['map_obstacle_density'] = float(config.density)
    if config.map_seed is not None:
        shared['map_seed'] = int(config.map_seed)
    if config.cell_size_m is not None:
        shared['map_cell_size_m'] = float(config.cell_size_m)
    if config.keep_out_zones is not None:
        # One string for the planners, the monitor, the bridges and the simulators.
        shared['keep_out_zones'] = str(config.keep_out_zones)
    sections: dict = {}
    if shared:
        sections['/**'] = shared
    sections['/' + MONITOR] = {'robots': int(config.robots)}
    if config.policy is not None:
        sections['/**/planner'] = {'policy': str(config.policy)}
    for key, values in config.extra.items():
        sections.setdefault(key, {}).update(values)
    return sections


def swarm_map(config: SwarmConfig, sections: dict) -> Any:
    """Return the GridMap the planners cover (params file, then the command line, zones)."""
    from hilbert_coverage_ros.nodes.common import map_from_params, MapParams

    fqn = robot_namespace(0) + '/planner'
    values = load_ros2_params_yaml(config.params_file, fqn) if config.params_file else {}
    values.update(overrides_for(sections, fqn))
    names = {f.name for f in dataclasses.fields(MapParams)}
    return map_from_params(MapParams(**{k: v for k, v in values.items() if k in names}))


def start_cells(free_mask: np.ndarray, robots: int) -> np.ndarray:
    """
    Return (robots, 2) distinct free start cells (x, y).

    Robot i starts at free cell floor(i * F / N) of the obstacle-aware Hilbert order, the
    environment's 'hilbert' start rule. `free_mask` is the map the robots may cover
    (swarm_map), so no robot starts in a keep-out zone or a pocket it cuts off.
    """
    cells = HilbertIndexer(free_mask).cells
    if robots > len(cells):
        raise ValueError(f'--robots {robots}: the map has only {len(cells)} free cells')
    return cells[(np.arange(robots) * len(cells)) // robots]


def start_sections(config: SwarmConfig, sections: dict) -> dict:
    """
    Return per-robot kinematic_sim sections: the start cell centre and a noise seed per robot.

    Robot i's seed is the `seed` the params file and the command line give its simulator, plus
    i, so that no two robots draw the same odometry noise and drift.
    """
    from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimParams

    grid_map = swarm_map(config, sections)
    points = cell_to_point(start_cells(grid_map.free_mask, config.robots), grid_map.resolution,
                           grid_map.origin)
    out = {}
    for i, (x, y) in enumerate(points.tolist()):
        fqn = f'{robot_namespace(i)}/kinematic_sim'
        values = load_ros2_params_yaml(config.params_file, fqn) if config.params_file else {}
        values.update(overrides_for(sections, fqn))
        seed = int(values.get('seed', KinematicSimParams.seed)) + i
        out[fqn] = {'start_x_m': float(x), 'start_y_m': float(y), 'seed': seed}
    return out


def run_sections(config: SwarmConfig) -> dict:
    """Return every overlay section of a run: the command line's and the start poses."""
    sections = overlay_sections(config)
    sections.update(start_sections(config, sections))
    return sections


def overrides_for(sections: dict, node_fqn: str) -> dict:
    """Return the overlay parameters that apply to one node (sections in order)."""
    merged: dict = {}
    for key, values in sections.items():
        if node_matches(key, node_fqn):
            merged.update(values)
    return merged


def write_overlay(sections: dict, path: Path) -> Path:
    """Write overlay sections as a ROS 2 parameters file."""
    tree = {key: {'ros__parameters': values} for key, values in sections.items()}
    path.write_text(yaml.safe_dump(tree, sort_keys=False), encoding='utf-8')
    return path


# --------------------------------------------------------------------------- sim runtime


def load_node_class(executable: str) -> Callable[[Any], Any]:
    """Import the node class of an executable (nodes/<executable>.py)."""
    module, name = NODE_CLASSES[executable]
    return getattr(importlib.import_module(module), name)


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

    def __init__(self, node: Any, robots: int) -> None:
        """Subscribe on `node` (a SimNode in '/')."""
        self.node = node
        self.swarm: dict = {}
        self.per_robot: dict = {}
        self.covered = False
        self.coverage_map: Any = None
        self.tracks = [RobotTrack() for _ in range(robots)]  # ground truth
        self.odom_tracks = [RobotTrack() for _ in range(robots)]  # what the robot believes
        node.create_subscription(msgs.DiagnosticArray, STATS_TOPIC, self.on_stats, qos.STREAM)
        node.create_subscription(msgs.OccupancyGrid, MAP_TOPIC, self.on_map, qos.LATCHED)
        for i in range(robots):
            node.create_subscription(msgs.Odometry, f'{robot_namespace(i)}/ground_truth',
                                     self._track(self.tracks[i]), qos.SENSOR)
            node.create_subscription(msgs.Odometry, f'{robot_namespace(i)}/odom',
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

    def lagging_robot(self, t_ns: int) -> Optional[str]:
        """Return the first robot whose latest odometry is stamped before t_ns, or None."""
        for i, track in enumerate(self.odom_tracks):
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
    callback_errors: int = 0
    extra: dict = field(default_factory=dict)  # runtime-specific keys added to the JSON

    def summary(self) -> dict:
        """Return the JSON summary: DESIGN.md's keys, then the runtime's own."""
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
        coverage_time_s=float(swarm.get('coverage_time_s', 0.0)),
        sim_time_s=round(sim_time_s, 3), wall_time_s=round(wall_s, 3),
        real_time_factor=round(sim_time_s / wall_s, 2) if wall_s > 0 else 0.0,
        bag=str(config.bag) if config.bag is not None else None, rows=rows, **fields)


def build_sim_swarm(config: SwarmConfig, executor: SimExecutor,
                    node_class: Optional[Callable[[str], Callable[[Any], Any]]] = None) -> list:
    """
    Create every node of the graph on SimNodes of one executor; return (fqn, node) pairs.

    node_class(executable) gives the class to build (default: load_node_class).
    """
    node_class = node_class or load_node_class
    sections = run_sections(config)
    params_files = [config.params_file] if config.params_file else []
    built = []

    def add(executable: str, namespace: str) -> None:
        node = SimNode(executable, namespace, executor, params_files=params_files,
                       parameter_overrides=overrides_for(
                           sections, fully_qualified_name(namespace, executable)))
        built.append((node.get_fully_qualified_name(), node_class(executable)(node)))

    add(MONITOR, '/')
    for i in range(config.robots):
        for executable in ROBOT_EXECUTABLES:
            add(executable, robot_namespace(i))
    return built


def run_sim(config: SwarmConfig,
            node_class: Optional[Callable[[str], Callable[[Any], Any]]] = None,
            stop: Optional[StopRequest] = None) -> tuple:
    """
    Run the swarm on the embedded runtime until covered, max_sim_time_s or a stop signal.

    The bag is finished on every way out (a signal in `stop`, an exception). Returns
    (SwarmResult, SwarmObserver).
    """
    wall_start = time.perf_counter()
    executor = SimExecutor()
    observer = SwarmObserver(SimNode('swarm_observer', '/', executor), config.robots)
    build_sim_swarm(config, executor, node_class)
    # The bag opens once every node is built, so a node that fails to start leaves no bag.
    if config.bag is not None:
        config.bag.parent.mkdir(parents=True, exist_ok=True)
    recorder = SimBagRecorder(executor, config.bag) if config.bag is not None else None
    stopped = (lambda: False) if stop is None else (lambda: stop.signal is not None)
    try:
        executor.spin_until(lambda: observer.covered or stopped(), config.max_sim_time_s)
    finally:
        if recorder is not None:
            recorder.close()
    wall = time.perf_counter() - wall_start
    result = swarm_result(config, observer, executor.now_s, wall,
                          callback_errors=len(executor.callback_errors))
    return result, observer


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


def write_plot(observer: SwarmObserver, path: Path) -> None:
    """Write a PNG of the robots' ground-truth paths over the final coverage map."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6))
    if observer.coverage_map is not None:
        grid = conversions.grid_from_occupancy(observer.coverage_map)
        h, w = grid.data.shape
        extent = (grid.origin[0], grid.origin[0] + w * grid.resolution,
                  grid.origin[1], grid.origin[1] + h * grid.resolution)
        ax.imshow(grid.data, origin='lower', extent=extent, cmap='Greys', vmin=0, vmax=100)
    for i, (track, odom) in enumerate(zip(observer.tracks, observer.odom_tracks, strict=True)):
        if track.xy:
            xy = np.asarray(track.xy)
            ax.plot(xy[:, 0], xy[:, 1], lw=1.2, label=robot_namespace(i)[1:])
            colour = ax.lines[-1].get_color()
            ax.plot(xy[0, 0], xy[0, 1], 'o', ms=4, color=colour)
            if odom.xy:
                oxy = np.asarray(odom.xy)
                ax.plot(oxy[:, 0], oxy[:, 1], ls=':', lw=0.8, color=colour)
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_aspect('equal')
    ax.set_title('Paths over the coverage map: ground truth (solid), odometry (dotted)',
                 fontsize=9)
    if len(observer.tracks) <= 16:
        ax.legend(fontsize=7, loc='upper right')
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches='tight')
    plt.close(fig)


# --------------------------------------------------------------------------- ros runtime


RECORDER = 'bag_recorder'
ROSBAG2_RECORDER = 'rosbag2_recorder'  # `ros2 bag record`'s node name
# Stop order: the commanding nodes first (a bridge's last stop reaches its simulator), then
# the simulators and the monitor, the recorder last (it records everyone's final messages).
STOP_WAVES = (('planner', 'trajectory', 'spot_bridge'), ('kinematic_sim', MONITOR))
# Per robot: topic -> (publishing executable, subscribing executables) that always exist
# (the planner's /coverage/map subscription is optional: use_shared_coverage).
ROBOT_EDGES = {
    'odom': ('kinematic_sim', ('spot_bridge', 'planner')),
    'ground_truth': ('kinematic_sim', ()),
    'sdk/se2_trajectory': ('spot_bridge', ('kinematic_sim',)),
    'status': ('spot_bridge', ()),
    'trajectory': ('trajectory', ('spot_bridge',)),
    'trajectory_path': ('trajectory', ()),
    'waypoints': ('planner', ('trajectory',)),
}


def graph_edges(robots: int) -> list:
    """Return (topic, publisher fqn, subscriber fqns) of every topic of the graph."""
    from hilbert_coverage_ros.robots.keep_apart import SWARM_POSES_TOPIC

    monitor = '/' + MONITOR
    # Readers of /swarm/poses are optional (keep_apart, min_separation_m), as is /coverage/map.
    edges = [(MAP_TOPIC, monitor, ()), (STATS_TOPIC, monitor, ()),
             (SWARM_POSES_TOPIC, monitor, ())]
    for i in range(robots):
        ns = robot_namespace(i)
        for name, (publisher, subscribers) in ROBOT_EDGES.items():
            readers = tuple(f'{ns}/{s}' for s in subscribers)
            edges.append((f'{ns}/{name}', f'{ns}/{publisher}',
                          readers + ((monitor,) if name == 'odom' else ())))
    return edges


def graph_topics(robots: int) -> list:
    """Return every topic of the graph (DESIGN.md, 'The graph') and /clock."""
    from hilbert_coverage_ros.runtime.ros_swarm import CLOCK_TOPIC

    return [topic for topic, _, _ in graph_edges(robots)] + [CLOCK_TOPIC]


def graph_nodes(robots: int) -> list:
    """Return the fully qualified names of every node of the graph."""
    return ['/' + MONITOR] + [f'{robot_namespace(i)}/{exe}' for i in range(robots)
                              for exe in ROBOT_EXECUTABLES]


def process_plan(config: SwarmConfig, overlay_file: Path, verbose: bool = False) -> list:
    """
    Return the child processes of the ros runtime, in start order.

    The bag recorder first (ours, or `ros2 bag record` where rosbag2 is installed), then the
    monitor, then per robot the simulator, bridge, trajectory and planner, each its installed
    executable (launch.node_command) in its namespace with the params file and the overlay.
    """
    from hilbert_coverage_ros.runtime.launch import node_command, ProcessSpec, rosbag2_available

    ros_args = ['--ros-args', '--params-file', str(Path(config.params_file).resolve()),
                '--params-file', str(Path(overlay_file).resolve())]
    if not verbose:
        ros_args += ['--log-level', 'WARN']
    plan = []
    if config.bag is not None:
        bag = str(Path(config.bag).resolve())
        if rosbag2_available():
            argv = ['ros2', 'bag', 'record', '-s', 'mcap', '-a', '--use-sim-time', '-o', bag]
        else:
            argv = node_command(RECORDER) + ros_args + ['-p', f'output:={bag}']
        plan.append(ProcessSpec('bag', tuple(argv)))
    plan.append(ProcessSpec(MONITOR, tuple(node_command(MONITOR) + ros_args)))
    for i in range(config.robots):
        ns = robot_namespace(i)
        for executable in ROBOT_EXECUTABLES:
            plan.append(ProcessSpec(f'{ns[1:]}/{executable}', tuple(
                node_command(executable) + ros_args[:1] + ['-r', f'__ns:={ns}'] + ros_args[1:])))
    return plan


def missing_from_graph(session: Any, config: SwarmConfig, recorder: Optional[str]) -> Any:
    """
    Return a function naming the first node or endpoint not yet discovered (None: ready).

    Ready: every node of the graph subscribed to /clock, every publisher and subscription of
    the graph's topics in place (a node makes them after its start-up work: a planner loads
    its policy), and the recorder (if any) subscribed to every topic.
    """
    from hilbert_coverage_ros.runtime.ros_swarm import CLOCK_TOPIC

    nodes = graph_nodes(config.robots)
    edges = graph_edges(config.robots)

    def missing() -> Optional[str]:
        found = session.node_names()
        absent = [n for n in nodes + ([recorder] if recorder else []) if n not in found]
        if absent:
            more = f' and {len(absent) - 1} more' if len(absent) > 1 else ''
            return f'node {absent[0]}{more}'
        clock_subscribers = session.subscriber_nodes(CLOCK_TOPIC)
        for node in nodes:
            if node not in clock_subscribers:
                return f'{node} on {CLOCK_TOPIC}'
        for topic, publisher, subscribers in edges:
            if publisher not in session.publisher_nodes(topic):
                return f'{publisher} publishing {topic}'
            readers = session.subscriber_nodes(topic)
            for node in subscribers + ((recorder,) if recorder else ()):
                if node not in readers:
                    return f'{node} on {topic}'
        return None
    return missing


def run_ros(config: SwarmConfig, settings: Any, stop: StopRequest, verbose: bool = False,
            executor: str = 'single') -> tuple:
    """
    Run the swarm as one rclpy process per node over DDS on a sim clock; return as run_sim.

    stop ends it on a signal; executor is the rclpy executor every node spins
    (launch.EXECUTORS). Returns (SwarmResult,
    SwarmObserver, RunOutcome). The JSON gains `runtime`, `exit_code`, `outcome`, `startup_s`,
    `clock_rate`, `executor`, `orchestrator_cpu_s` and `processes` ({name: {pid, exit,
    cpu_s}}).
    """
    from hilbert_coverage_ros.runtime import launch
    from hilbert_coverage_ros.runtime.ros import RosSession
    from hilbert_coverage_ros.runtime.ros_swarm import (
        drive_clock, SimClockPublisher, wait_for_graph)

    launch.limit_discovery(os.environ)
    sections = run_sections(config)
    sections.setdefault('/**', {})['use_sim_time'] = True
    if config.bag is not None:
        config.bag.parent.mkdir(parents=True, exist_ok=True)
    recorder = None
    cpu_start = time.process_time()
    with tempfile.TemporaryDirectory(prefix='swarm_') as tmp:
        plan = process_plan(config, write_overlay(sections, Path(tmp) / 'overlay.yaml'), verbose)
        if config.bag is not None:
            recorder = '/' + (ROSBAG2_RECORDER if plan[0].argv[0] == 'ros2' else RECORDER)
        session = RosSession('swarm_orchestrator')
        children: list = []
        try:
            observer = SwarmObserver(session.node, config.robots)
            clock = SimClockPublisher(session.node, settings.step_s)
            started = time.monotonic()
            env = launch.child_environment()
            env[launch.EXECUTOR_ENV] = executor
            children = launch.start_children(plan, env=env)
            outcome = wait_for_graph(session, children,
                                     missing_from_graph(session, config, recorder), settings,
                                     stop)
            startup = time.monotonic() - started
            if outcome is None:
                clocked = time.monotonic()
                outcome = drive_clock(session, children, clock, observer.lagging_robot,
                                      lambda: observer.covered, config.max_sim_time_s,
                                      settings, stop)
                outcome.wall_s = time.monotonic() - clocked
            outcome.startup_s = startup
        finally:
            launch.stop_in_waves(children, STOP_WAVES)
            session.close()
    processes = {c.spec.name: {'pid': c.process.pid, 'exit': c.process.returncode,
                               'cpu_s': None if c.cpu_s is None else round(c.cpu_s, 2)}
                 for c in children}
    result = swarm_result(config, observer, clock.now_ns * 1e-9, outcome.wall_s, extra={
        'runtime': 'ros', 'exit_code': outcome.code, 'outcome': outcome.message,
        'startup_s': round(outcome.startup_s, 2), 'clock_rate': settings.rate,
        'executor': executor,
        'orchestrator_cpu_s': round(time.process_time() - cpu_start, 2), 'processes': processes})
    return result, observer, outcome


# --------------------------------------------------------------------------- command line


def parse_grid(text: str) -> tuple:
    """Parse '32' or '32x24' (width x height, cells)."""
    parts = text.lower().split('x')
    try:
        sides = [int(p) for p in parts]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f'--grid {text!r}: expected W or WxH') from exc
    if len(sides) not in (1, 2) or not 1 <= min(sides) <= max(sides) <= MAX_GRID_SIDE:
        raise argparse.ArgumentTypeError(
            f'--grid {text!r}: expected W or WxH, sides in [1, {MAX_GRID_SIDE}]')
    return sides[0], sides[-1]


def build_parser() -> argparse.ArgumentParser:
    """Return the command-line parser of `swarm`."""
    parser = OneLineErrorParser(
        prog='swarm', description=__doc__.strip().splitlines()[0])
    parser.add_argument('--robots', type=int, default=None,
                        help=f'robots, 1-{MAX_ROBOTS} and at most the free cells '
                        '(default: coverage_monitor.robots in --params)')
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--map', dest='map_yaml', default=None,
                        help='nav2 map_server YAML (default: the params file map)')
    source.add_argument('--grid', type=parse_grid, default=None,
                        help=f'generate a W or WxH cell map instead (sides 1-{MAX_GRID_SIDE})')
    parser.add_argument('--density', type=float, default=None,
                        help='generated map: obstacle fraction in [0, 1)')
    parser.add_argument('--map-seed', type=int, default=None, help='generated map: seed')
    parser.add_argument('--cell-size', type=float, default=None,
                        help='m, generated map cells, in [0.001, 1000]')
    parser.add_argument('--policy', default=None,
                        help="planner policy: shipped name, path or 'baseline:<name>'")
    parser.add_argument('--keep-out', dest='keep_out_zones', default=None,
                        metavar="'X0 Y0 X1 Y1; ...'",
                        help='keep-out rectangles, map-frame metres, for every planner, bridge, '
                        "simulator and the monitor (default: the params file's)")
    parser.add_argument('--params', type=Path, default=default_params_file(),
                        help='ROS 2 parameters file for every node (default: %(default)s)')
    parser.add_argument('--bag', type=Path, default=None,
                        help='bag directory to create (default: out/swarm_<time>)')
    parser.add_argument('--no-bag', action='store_true', help='do not record a bag')
    parser.add_argument('--max-sim-time', type=float, default=1800.0,
                        help='s of sim time, stop here if not covered, in '
                        f'(0, {MAX_SIM_TIME_S:g}] (default: %(default)s)')
    parser.add_argument('--json', type=Path, default=None, help='write the summary JSON here')
    parser.add_argument('--plot', type=Path, default=None,
                        help='PNG of paths over the coverage map (default: out/swarm_<time>.png)')
    parser.add_argument('--no-plot', action='store_true', help='do not write the PNG')
    parser.add_argument('--runtime', choices=('sim', 'ros'), default='sim',
                        help='sim: embedded, one process (default); ros: every node its own '
                        'rclpy process over DDS, on a sim clock')
    parser.add_argument('--rate', type=float, default=ClockSettings.rate,
                        help='ros runtime: sim seconds per wall second at most, in [0.01, 1000] '
                        '(default: %(default)s)')
    parser.add_argument('--executor', choices=EXECUTORS, default='events',
                        help="ros runtime: the nodes' rclpy executor: 'events' (rclpy's "
                        "EventsExecutor, experimental upstream, 40 %% less CPU here) or 'single' "
                        '(SingleThreadedExecutor, what a node started alone spins; '
                        'default: %(default)s)')
    parser.add_argument('-v', '--verbose', action='store_true', help="show nodes' INFO lines")
    return parser


def config_from_args(args: argparse.Namespace) -> SwarmConfig:
    """Turn parsed arguments into a SwarmConfig (reads --params for the default robot count)."""
    params_file = Path(args.params)
    if not params_file.is_file():
        raise FileNotFoundError(f'--params {str(params_file)!r} not found')
    robots = args.robots
    if robots is None:
        robots = load_ros2_params_yaml(params_file, '/' + MONITOR).get('robots')
        if robots is None:
            monitor = importlib.import_module(NODE_CLASSES[MONITOR][0])
            robots = monitor.CoverageMonitorParams.robots
    check_params_file(params_file, int(robots))
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    bag = None if args.no_bag else (args.bag or Path('out') / f'swarm_{stamp}')
    if bag is not None and bag.exists():
        raise FileExistsError(f'--bag {str(bag)!r} exists already')
    width, height = args.grid if args.grid else (None, None)
    return SwarmConfig(robots=int(robots), params_file=params_file,
                       max_sim_time_s=float(args.max_sim_time), bag=bag,
                       map_yaml=args.map_yaml, grid_width=width, grid_height=height,
                       density=args.density, map_seed=args.map_seed,
                       cell_size_m=args.cell_size, policy=args.policy,
                       keep_out_zones=args.keep_out_zones)


def node_parameters(executable: str) -> set:
    """Return the parameter names a node executable declares (its params dataclass's fields)."""
    module = importlib.import_module(NODE_MODULES[executable])
    return {f.name for f in dataclasses.fields(params_class_of(module))}


def check_params_file(path: Path, robots: int) -> None:
    """
    Refuse a params file that sets a parameter no node of the swarm would declare.

    A section naming a node ('/**/spot_bridge') may set only that node's parameters; a
    wildcard section ('/**') only what some node it reaches declares; a section reaching no
    node of the swarm is refused too. ValueError naming the file, the parameter, the section
    and the node, with the closest right spelling.
    """
    nodes = graph_nodes(robots) + ['/' + RECORDER]
    declared = {exe: node_parameters(exe) for exe in NODE_MODULES}
    for key, values in parse_ros2_params(path.read_text(encoding='utf-8'), str(path)):
        reached = {fqn.rsplit('/', 1)[-1] for fqn in nodes if node_matches(key, fqn)}
        named = names_node(key)
        if named is not None and named not in NODE_MODULES:
            raise ValueError(f'{path}: section {key} names no node of the swarm'
                             + spelling_hint(named, NODE_MODULES))
        if not reached:
            continue  # e.g. a robot index beyond --robots
        for executable in ([named] if named else sorted(reached)):
            known = set().union(*(declared[e] for e in reached)) if named is None \
                else declared[executable]
            unknown = sorted(set(values) - known - RCL_PARAMETERS)
            if unknown:
                who = executable if named else 'any node it reaches'
                raise ValueError(f'{path}: {unknown[0]} (section {key}) is not a parameter of '
                                 f'{who}{spelling_hint(unknown[0], known)}')


def single_threaded_inference() -> None:
    """
    Keep policy inference on one thread unless the user chose otherwise (OMP_NUM_THREADS).

    The embedded runtime runs every node on one thread; intra-op threads for single-sample
    inference only contend with it (measured: 2.6x the CPU per simulated second on 2 cores).
    Must run before torch is imported.
    """
    os.environ.setdefault('OMP_NUM_THREADS', '1')


def write_outputs(args: argparse.Namespace, result: SwarmResult,
                  observer: SwarmObserver) -> None:
    """Print the summary table; write the plot and the JSON the arguments ask for."""
    print(format_summary(result))
    if not args.no_plot:
        stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
        plot = args.plot or Path('out') / f'swarm_{stamp}.png'
        write_plot(observer, plot)
        print(f'plot {plot}')
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result.summary(), indent=2) + '\n', encoding='utf-8')


def run(args: argparse.Namespace, stop: StopRequest) -> int:
    """Run the swarm the arguments describe until done or stopped; return the exit code."""
    config = config_from_args(args)
    settings = ClockSettings(rate=float(args.rate))
    if args.runtime == 'sim':
        result, observer = run_sim(config, stop=stop)
        write_outputs(args, result, observer)
        if stop.signal is not None:
            print(f'swarm: stopped by {stop.name} at {result.sim_time_s:.1f} s of sim time'
                  + (f'; bag {result.bag} finished' if result.bag else ''), file=sys.stderr)
            return stop.exit_code
        return 0 if result.covered else 1
    if not msgs.rclpy_available():
        raise ValueError('--runtime ros needs rclpy: install requirements-ros.txt '
                         '(or source a ROS 2 Jazzy installation)')
    result, observer, outcome = run_ros(config, settings, stop, args.verbose, args.executor)
    write_outputs(args, result, observer)
    if outcome.code:
        print(f'swarm (ros): {outcome.message}', file=sys.stderr)
    return outcome.code


def main(argv: Optional[Sequence[str]] = None) -> int:
    """
    Run `swarm` (console script).

    Exit 0 covered, 1 time limit, 2 bad input, 3 a node failed (ros runtime), 128 + the signal
    on SIGINT (130), SIGTERM (143) or SIGHUP (129), with the bag finished.
    """
    args = build_parser().parse_args(argv)
    if args.runtime == 'sim':
        single_threaded_inference()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format='%(levelname)s %(message)s')
    try:
        with StopRequest() as stop:
            return run(args, stop)
    except (ValueError, OSError) as exc:
        print(f'swarm: {exc}', file=sys.stderr)
        return 2
    except RuntimeError as exc:  # the embedded executor's own failure (a message storm)
        print(f'swarm: {exc} (the bag is finished)', file=sys.stderr)
        return 3


if __name__ == '__main__':
    sys.exit(main())
