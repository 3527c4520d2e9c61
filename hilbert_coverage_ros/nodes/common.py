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

"""What the nodes share: guarded callbacks, message acceptance checks, the clock, the map."""

from collections.abc import Callable
from dataclasses import dataclass
import functools
import math
from typing import Any

from hilbert_coverage_ros.core import coarsen
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.robots import keep_out
from hilbert_coverage_ros.robots import keepout_mask
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.runtime.node_handle import NodeHandle
from hilbert_coverage_ros.runtime.params import check_ranges, INT64_MAX, param

NS_PER_S = 1_000_000_000


class Rejected(ValueError):
    """A message that must not reach the robot; the node logs it as a warning and drops it."""


def now_ns(node: NodeHandle) -> int:
    """Return the node clock's time in nanoseconds (simulated time under SimExecutor)."""
    return int(node.get_clock().now().nanoseconds)


def steady_clock(node: NodeHandle) -> Any:
    """
    Return a clock of the node's that never steps (its .now() as the node clock's).

    On the embedded runtime that is the executor's simulated clock, which only moves forward;
    on rclpy a STEADY_TIME clock (runtime.ros, imported only then).
    """
    getter = getattr(node, 'get_steady_clock', None)
    if getter is not None:
        return getter()
    from hilbert_coverage_ros.runtime.ros import steady_clock as rclpy_steady_clock
    return rclpy_steady_clock()


def check_frame(what: str, frame_id: str, expected: str) -> None:
    """Reject a message whose header frame is not the expected one."""
    if frame_id != expected:
        raise Rejected(f'{what}: frame_id {frame_id!r}, expected {expected!r}')


def check_fresh(what: str, stamp_ns: int, now: int, max_age_s: float) -> None:
    """Reject a message stamped more than `max_age_s` before `now` (ns) or in the future."""
    age_s = (now - int(stamp_ns)) / NS_PER_S
    if age_s > max_age_s:
        raise Rejected(f'{what}: stale, stamped {age_s:.3f} s ago (max_age_s {max_age_s})')
    if age_s < -max_age_s:
        raise Rejected(f'{what}: stamped {-age_s:.3f} s in the future (max_age_s {max_age_s})')


def check_position(what: str, x: float, y: float) -> None:
    """
    Reject a pose farther than grid.MAX_COORDINATE_M from its frame's origin.

    No map cell lies there (the cell index would overflow): such odometry is a fault, dropped
    with one warning, not a number to compute with.
    """
    limit = grid.MAX_COORDINATE_M
    if not (abs(x) <= limit and abs(y) <= limit):
        raise Rejected(f'{what}: position ({x:.6g}, {y:.6g}) m lies beyond +-{limit:g} m of the '
                       f'frame origin')


def guarded(node: NodeHandle, name: str, callback: Callable[..., None]) -> Callable[..., None]:
    """
    Wrap a subscription or timer callback so that it never takes the node down.

    A ValueError (a bad message, Rejected included) is logged as a warning and the message
    dropped; any other exception is logged as an error with its type; in both cases the callback
    returns normally and the node keeps spinning.
    """
    @functools.wraps(callback)
    def run(*args: Any) -> None:
        try:
            callback(*args)
        except ValueError as exc:
            node.get_logger().warning(f'{name}: rejected: {exc}')
        except Exception as exc:  # noqa: B902 - the node must survive any callback failure
            node.get_logger().error(f'{name}: callback failed: {type(exc).__name__}: {exc}')
    return run


# Bounds of the parameter ranges that several nodes share. A map side of 100 000 cells is far
# beyond any site even at the smallest cell size; map-frame coordinates within 1000 km keep
# float64 cell arithmetic exact to well under a micrometre.
MAX_MAP_SIDE_CELLS = 100_000
MAX_MAP_COORDINATE_M = 1e6
MIN_TIME_S = 1e-3  # s, periods and timeouts that must be > 0: a millisecond at least
MAX_TIME_S = 3600.0  # s, periods, timeouts and ages: an hour at most
MAX_SPEED_MPS = 10.0  # m/s; Spot's hardware limit is 1.6
MAX_TURN_RATE_RADPS = 20.0  # rad/s, about 3 turns a second
MAX_ACCELERATION_MPS2 = 50.0  # m/s^2, about 5 g
MAX_ANGULAR_ACCELERATION_RADPS2 = 100.0  # rad/s^2
MIN_LIMIT = 1e-3  # speed, acceleration and gain limits must be > 0: this at least


@dataclass
class MapParams:
    """The coverage map, as every map-aware node (planner, coverage_monitor) declares it."""

    map_yaml: str = param('', 'nav2 map_server YAML; empty: generate the map from the map_* '
                              'fields (a YAML brings its own size and origin; one finer than '
                              'map_cell_size_m is coarsened to cells of that size, '
                              'core/coarsen.py)')
    map_width_cells: int = param(16, 'generated map: columns', lo=1, hi=MAX_MAP_SIDE_CELLS)
    map_height_cells: int = param(16, 'generated map: rows', lo=1, hi=MAX_MAP_SIDE_CELLS)
    map_obstacle_density: float = param(
        0.1, 'generated map: fraction of cells blocked (1 would leave no free cell)',
        lo=0.0, hi=0.99)
    map_reward_zones: int = param(
        0, 'generated map: reward-zone cells (an observation channel)', lo=0,
        hi=MAX_MAP_SIDE_CELLS ** 2, constraints='at most the free cells of the map')
    map_seed: int = param(0, 'generated map: random seed (same seed, same map in every node)',
                          lo=0, hi=INT64_MAX)
    map_cell_size_m: float = param(2.0, 'm, side of one cell: of a generated map, and of the '
                                   'cells a finer map_yaml is coarsened to', lo=1e-3, hi=1e3)
    map_min_free_fraction: float = param(
        0.5, 'map_yaml finer than map_cell_size_m: a cell is coverable when more than this '
        'fraction of its pixels is free', lo=0.0, hi=0.99)
    map_robot_radius_m: float = param(
        0.35, 'm, map_yaml finer than map_cell_size_m: a cell centre, and the line between two '
        'neighbouring centres, must be this far from obstacles (Spot: half its 0.5 m width plus '
        'a margin)', lo=0.0, hi=coarsen.MAX_ROBOT_RADIUS_M)
    map_speck_area_m2: float = param(
        0.01, 'm^2, map_yaml finer than map_cell_size_m: isolated non-free blobs up to this '
        'area are sensor noise, no obstacle', lo=0.0, hi=1.0)
    map_origin_x_m: float = param(
        0.0, 'm, generated map: map-frame x of the corner of cell (0, 0) (within 1000 km)',
        lo=-MAX_MAP_COORDINATE_M, hi=MAX_MAP_COORDINATE_M)
    map_origin_y_m: float = param(
        0.0, 'm, generated map: map-frame y of the corner of cell (0, 0) (within 1000 km)',
        lo=-MAX_MAP_COORDINATE_M, hi=MAX_MAP_COORDINATE_M)
    keep_out_zones: str = param(
        '', "keep-out rectangles in the map frame, metres: 'x_min y_min x_max y_max; ...', "
        "spot_bridge's format (give the planners, the monitor, the bridges and the simulators "
        'the same string); the cells they block are not coverage targets (keep_out.py)',
        constraints='each zone 4 numbers with x_min < x_max and y_min < y_max')
    keep_out_margin_m: float = param(safety.KEEP_OUT_MARGIN_M,
                                     'm, zones are inflated by footprint plus margin (the '
                                     "bridge's keep_out_margin_m)", lo=0.0, hi=100.0)
    keep_out_mask: str = param(
        '', 'nav2 keepout filter mask (map_server YAML; occupied pixels keep out, at their own '
        'resolution and origin), beside keep_out_zones; empty: none. Give every node the same '
        'file (keepout_mask.py)')

    def __post_init__(self) -> None:
        """Refuse values outside their ranges, malformed zones and an unreadable mask."""
        check_ranges(self)
        self.zones()

    def zones(self) -> list:
        """Return the keep-out zones: keep_out_zones, then keep_out_mask (ValueError if bad)."""
        return keepout_mask.keep_out_zones(self.keep_out_zones, self.keep_out_mask,
                                           self.keep_out_margin_m)


def map_from_params(params: MapParams) -> grid.GridMap:
    """
    Return the map the robots may cover (ValueError if the parameters describe none).

    The map YAML the parameters name, or the map they describe, less the cells of the keep-out
    zones (the rectangles and the mask) and the pockets they cut off (keep_out.coverable_map).
    """
    if params.map_yaml:
        grid_map = coarsen.load_coverage_map(params.map_yaml, coarsen.CoarsenSettings(
            cell_size_m=params.map_cell_size_m, min_free_fraction=params.map_min_free_fraction,
            robot_radius_m=params.map_robot_radius_m, speck_area_m2=params.map_speck_area_m2))
    else:
        grid.check_resolution(params.map_cell_size_m, 'map_cell_size_m')
        grid.check_coordinate(params.map_origin_x_m, 'map_origin_x_m')
        grid.check_coordinate(params.map_origin_y_m, 'map_origin_y_m')
        grid_map = grid.generate_map(
            params.map_width_cells, params.map_height_cells,
            obstacle_density=params.map_obstacle_density, reward_zones=params.map_reward_zones,
            seed=params.map_seed, resolution=params.map_cell_size_m,
            origin=(params.map_origin_x_m, params.map_origin_y_m))
    return keep_out.coverable_map(grid_map, params.zones())


def world_to_body(vx: float, vy: float, theta: float) -> tuple:
    """Rotate a world-frame planar velocity into the body frame of heading `theta` (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    return c * vx + s * vy, -s * vx + c * vy
