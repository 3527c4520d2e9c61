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
What a swarm run is: its configuration and bounds, the parameter overlay, the start cells.

Both runtimes read it; check_params_file refuses a params file with a parameter no node of the
graph declares before anything starts.
"""

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.core.grid import Borders, cell_to_point
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.graph import MONITOR, RECORDER, robot_namespace
from hilbert_coverage_ros.robots.keepout_mask import load_keepout_mask
from hilbert_coverage_ros.robots.safety import parse_keep_out_zones
from hilbert_coverage_ros.runtime.params_file import (
    load_ros2_params_yaml, names_node, node_matches, parse_ros2_params, RCL_PARAMETERS,
    spelling_hint)
import numpy as np
import yaml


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
    keepout_mask: Optional[str] = None  # nav2 keepout filter mask YAML for every node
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
        if self.keepout_mask is not None:
            try:
                load_keepout_mask(self.keepout_mask, 0.0)
            except ValueError as exc:
                raise ValueError(f'--keepout-mask: {exc}') from None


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
    if config.keepout_mask is not None:
        shared['keep_out_mask'] = str(Path(config.keepout_mask).resolve())
    sections: dict = {}
    if shared:
        sections['/**'] = shared
    sections['/' + MONITOR] = {'robots': int(config.robots)}
    if config.policy is not None:
        sections['/**/planner'] = {'policy': str(config.policy)}
    for key, values in config.extra.items():
        sections.setdefault(key, {}).update(values)
    return sections


def planner_map_params(config: SwarmConfig, sections: dict) -> Any:
    """Return robot 0's planner's MapParams (params file, then the command line)."""
    from hilbert_coverage_ros.nodes.common import MapParams

    fqn = robot_namespace(0) + '/planner'
    values = load_ros2_params_yaml(config.params_file, fqn) if config.params_file else {}
    values.update(overrides_for(sections, fqn))
    names = {f.name for f in dataclasses.fields(MapParams)}
    return MapParams(**{k: v for k, v in values.items() if k in names})


def swarm_map(config: SwarmConfig, sections: dict) -> Any:
    """Return the GridMap the planners cover (params file, then the command line, zones)."""
    from hilbert_coverage_ros.nodes.common import map_from_params

    return map_from_params(planner_map_params(config, sections))


def start_cells(free_mask: np.ndarray, robots: int,
                borders: Optional[Borders] = None) -> np.ndarray:
    """
    Return (robots, 2) distinct free start cells (x, y).

    Robot i starts at free cell floor(i * F / N) of the obstacle-aware Hilbert order, the
    environment's 'hilbert' start rule. `free_mask` is the map the robots may cover
    (swarm_map), so no robot starts in a keep-out zone or a pocket it cuts off.
    """
    cells = HilbertIndexer(free_mask, borders).cells
    if robots > len(cells):
        raise ValueError(f'--robots {robots}: the map has only {len(cells)} free cells')
    return cells[(np.arange(robots) * len(cells)) // robots]


def start_sections(config: SwarmConfig, sections: dict) -> dict:
    """
    Return per-robot kinematic_sim sections: the start cell centre and a noise seed per robot.

    Robot i's seed is the `seed` the params file and the command line give its simulator, plus
    i, so that no two robots draw the same odometry noise and drift.
    """
    grid_map = swarm_map(config, sections)
    cells = start_cells(grid_map.free_mask, config.robots, grid_map.borders)
    points = cell_to_point(cells, grid_map.resolution, grid_map.origin)
    base_seed = graph.NODES['kinematic_sim'].params_class().seed
    out = {}
    for i, (x, y) in enumerate(points.tolist()):
        fqn = f'{robot_namespace(i)}/kinematic_sim'
        values = load_ros2_params_yaml(config.params_file, fqn) if config.params_file else {}
        values.update(overrides_for(sections, fqn))
        seed = int(values.get('seed', base_seed)) + i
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


def node_parameters(executable: str) -> set:
    """Return the parameter names a node executable declares (its params dataclass's fields)."""
    return {f.name for f in dataclasses.fields(graph.NODES[executable].params_class())}


def check_params_file(path: Path, robots: int) -> None:
    """
    Refuse a params file that sets a parameter no node of the swarm would declare.

    A section naming a node ('/**/spot_bridge') may set only that node's parameters; a
    wildcard section ('/**') only what some node it reaches declares; a section reaching no
    node of the swarm is refused too. ValueError naming the file, the parameter, the section
    and the node, with the closest right spelling.
    """
    nodes = graph.node_names(robots) + ['/' + RECORDER]
    declared = {exe: node_parameters(exe) for exe in graph.NODES}
    for key, values in parse_ros2_params(path.read_text(encoding='utf-8'), str(path)):
        reached = {fqn.rsplit('/', 1)[-1] for fqn in nodes if node_matches(key, fqn)}
        named = names_node(key)
        if named is not None and named not in graph.NODES:
            raise ValueError(f'{path}: section {key} names no node of the swarm'
                             + spelling_hint(named, graph.NODES))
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
