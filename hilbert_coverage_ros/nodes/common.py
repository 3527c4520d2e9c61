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

from hilbert_coverage_ros import grid

NS_PER_S = 1_000_000_000


class Rejected(ValueError):
    """A message that must not reach the robot; the node logs it as a warning and drops it."""


def now_ns(node: Any) -> int:
    """Return the node clock's time in nanoseconds (simulated time under SimExecutor)."""
    return int(node.get_clock().now().nanoseconds)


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


def guarded(node: Any, name: str, callback: Callable[..., None]) -> Callable[..., None]:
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


@dataclass
class MapParams:
    """The coverage map, as every map-aware node (planner, coverage_monitor) declares it."""

    map_yaml: str = ''  # nav2 map_server YAML; empty: generate the map from the fields below
    map_width_cells: int = 16  # generated map: columns
    map_height_cells: int = 16  # generated map: rows
    map_obstacle_density: float = 0.1  # generated map: fraction of cells blocked, [0, 1)
    map_reward_zones: int = 0  # generated map: reward-zone cells (an observation channel)
    map_seed: int = 0  # generated map: random seed (same seed, same map in every node)
    map_cell_size_m: float = 2.0  # m, generated map: side of one cell (a YAML brings its own)
    map_origin_x_m: float = 0.0  # m, generated map: map-frame x of the corner of cell (0, 0)
    map_origin_y_m: float = 0.0  # m, generated map: map-frame y of the corner of cell (0, 0)


def map_from_params(params: MapParams) -> grid.GridMap:
    """Load the map YAML the parameters name, or generate the map they describe (ValueError)."""
    if params.map_yaml:
        return grid.load_map(params.map_yaml)
    grid.check_resolution(params.map_cell_size_m, 'map_cell_size_m')
    grid.check_coordinate(params.map_origin_x_m, 'map_origin_x_m')
    grid.check_coordinate(params.map_origin_y_m, 'map_origin_y_m')
    return grid.generate_map(
        params.map_width_cells, params.map_height_cells,
        obstacle_density=params.map_obstacle_density, reward_zones=params.map_reward_zones,
        seed=params.map_seed, resolution=params.map_cell_size_m,
        origin=(params.map_origin_x_m, params.map_origin_y_m))


def world_to_body(vx: float, vy: float, theta: float) -> tuple:
    """Rotate a world-frame planar velocity into the body frame of heading `theta` (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    return c * vx + s * vy, -s * vx + c * vy
