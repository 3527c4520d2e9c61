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
Structured coverage maps (rooms, corridors, doors, open halls) and the map kinds by name.

`generate_rooms` draws a floor plan at the cell level by binary space partitioning: a region is
split by a wall one obstacle cell thick (or by a corridor between two such walls) with doors of
1-2 cells in every wall, until it is a room, or stays an open hall (with pillars) or a corridor.
Walls are obstacle cells, so every policy sees them in its window; every part is reached through
a door, so the free space is one 4-connected component. `MAP_KINDS` names the generators the
environment and the CLIs take (``iid``: `grid.generate_map`, ``rooms``: this one).
"""

from typing import Optional

from hilbert_coverage_ros.core.grid import check_coordinate, check_resolution, \
    free_components, generate_map, GridMap
import numpy as np

MAP_KINDS = ('iid', 'rooms')
ROOM_MIN = 4  # cells: the smallest side of a room (a split leaves at least this either side)
ROOM_MAX = 12  # cells: a region whose sides are all <= this may stay one room
HALL_MAX = 24  # cells: a region whose sides are all <= this may stay an open hall
CORRIDOR_SPAN = 24  # cells: a region at least this long across the split may get a corridor
DOOR_SPACING = 8  # cells of wall per door on a corridor (one door on other walls)
PILLAR_SPACING = 4  # cells between the pillars of a hall
P_ROOM = 0.6  # probability that a region of room size stops splitting
P_HALL = 0.15  # probability that a region of hall size stays an open hall
P_CORRIDOR = 0.5  # probability that a long enough region is split by a corridor


def parse_map_kinds(text: str, name: str = 'maps') -> tuple:
    """Return the map kinds of 'iid,rooms' as a tuple (ValueError naming `name` and the value)."""
    kinds = tuple(part.strip() for part in str(text).split(','))
    if not kinds or any(kind not in MAP_KINDS for kind in kinds) or len(set(kinds)) < len(kinds):
        raise ValueError(f'{name} must be distinct map kinds of {", ".join(MAP_KINDS)} joined by '
                         f"',', got {text!r}")
    return kinds


def generate_kind(kind: str, width: int, height: int, obstacle_density: float = 0.1,
                  reward_zones: int = 20, seed=None) -> GridMap:
    """Generate a map of `kind` (MAP_KINDS); ``obstacle_density`` applies to ``iid`` only."""
    if kind == 'iid':
        return generate_map(width, height, obstacle_density, reward_zones, seed=seed)
    if kind == 'rooms':
        return generate_rooms(width, height, reward_zones, seed=seed)
    raise ValueError(f'map kind must be one of {", ".join(MAP_KINDS)}, got {kind!r}')


def generate_rooms(width: int, height: int, reward_zones: int = 20, seed=None,
                   resolution: float = 1.0, origin=(0.0, 0.0)) -> GridMap:
    """
    Generate a floor plan of rooms, corridors, doors and halls (see the module docstring).

    Any size is accepted (a map shorter than 2 * ROOM_MIN + 1 cells on both sides is one open
    room); the same arguments and seed give the same map. `reward_zones` free cells, drawn
    uniformly, form the reward zones.
    """
    for field, value in (('width', width), ('height', height)):
        if isinstance(value, bool) or int(value) != value or int(value) < 1:
            raise ValueError(f'{field} must be an integer >= 1, got {value!r}')
    if isinstance(reward_zones, bool) or int(reward_zones) != reward_zones or reward_zones < 0:
        raise ValueError(f'reward_zones must be an integer >= 0, got {reward_zones!r}')
    resolution = check_resolution(resolution)
    origin = (check_coordinate(origin[0], 'origin x'), check_coordinate(origin[1], 'origin y'))
    rng = np.random.default_rng(seed)
    free = room_layout(int(width), int(height), rng).free
    if free_components(free)[1] != 1:  # the construction rules this out; never hand one out
        raise RuntimeError(f'generate_rooms({width}, {height}, seed={seed!r}) is not connected')
    free_cells = np.flatnonzero(free)
    if reward_zones > len(free_cells):
        raise ValueError(f'reward_zones={reward_zones} exceeds the {len(free_cells)} free cells')
    reward = np.zeros_like(free)
    reward.flat[rng.choice(free_cells, size=int(reward_zones), replace=False)] = True
    return GridMap(free_mask=free, reward_mask=reward, resolution=resolution, origin=origin)


def room_layout(width: int, height: int, rng: np.random.Generator) -> 'RoomLayout':
    """Draw the walls and doors of a `width` x `height` floor plan from `rng`."""
    plan = RoomLayout(width, height, rng)
    plan.build()
    return plan


class RoomLayout:
    """A partition: ``free`` and ``door`` bool [row, col] (door cells are free wall gaps)."""

    def __init__(self, width: int, height: int, rng: np.random.Generator) -> None:
        """Start from one open region of `width` x `height` cells."""
        self.free = np.ones((height, width), dtype=bool)
        self.door = np.zeros((height, width), dtype=bool)
        self.rng = rng

    def build(self) -> None:
        """Split regions (x0, y0, x1, y1), ends exclusive, until each is a leaf."""
        stack = [(0, 0, self.free.shape[1], self.free.shape[0])]
        while stack:
            region = stack.pop()
            x0, y0, x1, y1 = region
            longest = max(x1 - x0, y1 - y0)
            if longest < 2 * ROOM_MIN + 1:
                continue
            if longest <= ROOM_MAX:
                if self.rng.random() < P_ROOM:
                    continue
            elif longest <= HALL_MAX and self.rng.random() < P_HALL:
                self._pillars(region)
                continue
            stack.extend(self._split(region))

    def _split(self, region: tuple) -> list:
        """Split `region` by a wall or a corridor; return the parts left to split."""
        x0, y0, x1, y1 = region
        # Across the longer side, so both parts keep at least ROOM_MIN cells.
        across_x = (x1 - x0 > y1 - y0) or (x1 - x0 == y1 - y0 and self.rng.random() < 0.5)
        lo, hi = (x0, x1) if across_x else (y0, y1)
        corridor = 0
        if hi - lo >= CORRIDOR_SPAN and self.rng.random() < P_CORRIDOR:
            corridor = int(self.rng.integers(1, 3))
        for width in dict.fromkeys((corridor, 0)):
            thickness = 1 if width == 0 else width + 2
            places = [p for p in range(lo + ROOM_MIN, hi - ROOM_MIN - thickness + 1)
                      if self._wall_fits(region, across_x, p)
                      and (width == 0 or self._wall_fits(region, across_x, p + thickness - 1))]
            if places:
                break
        else:
            return []
        p = int(self.rng.choice(places))
        walls = [p] if width == 0 else [p, p + thickness - 1]
        for wall in walls:
            self._wall(region, across_x, wall, doors=1 if width == 0 else None)
        before, after = (lo, p), (p + thickness, hi)
        if across_x:
            return [(before[0], y0, before[1], y1), (after[0], y0, after[1], y1)]
        return [(x0, before[0], x1, before[1]), (x0, after[0], x1, after[1])]

    def _line(self, region: tuple, across_x: bool, p: int) -> tuple:
        """Return the index of the wall line at `p` across `region` and its two outside ends."""
        x0, y0, x1, y1 = region
        if across_x:  # a wall along y at column p
            return (slice(y0, y1), p), ((y0 - 1, p), (y1, p))
        return (p, slice(x0, x1)), ((p, x0 - 1), (p, x1))

    def _wall_fits(self, region: tuple, across_x: bool, p: int) -> bool:
        """Whether a wall at `p` would end against no door of the walls around `region`."""
        _, ends = self._line(region, across_x, p)
        height, width = self.free.shape
        return not any(0 <= r < height and 0 <= c < width and self.door[r, c] for r, c in ends)

    def _wall(self, region: tuple, across_x: bool, p: int, doors: Optional[int]) -> None:
        """Draw the wall at `p` with `doors` doors (None: one per DOOR_SPACING cells)."""
        index, _ = self._line(region, across_x, p)
        line = self.free[index]
        length = len(line)
        count = max(1, length // DOOR_SPACING) if doors is None else doors
        line[...] = False
        door = np.zeros(length, dtype=bool)
        for k in range(count):  # door k in the k-th of `count` equal stretches of the wall
            start = k * length // count
            stop = (k + 1) * length // count - (k < count - 1)  # a wall cell between doors
            size = min(int(self.rng.integers(1, 3)), stop - start)
            at = int(self.rng.integers(start, stop - size + 1))
            door[at:at + size] = True
        line[door] = True
        self.door[index] = door

    def _pillars(self, region: tuple) -> None:
        """Put single-cell pillars in a hall, two cells clear of its walls and of each other."""
        x0, y0, x1, y1 = region
        for y in range(y0 + 2, y1 - 2, PILLAR_SPACING):
            for x in range(x0 + 2, x1 - 2, PILLAR_SPACING):
                self.free[y, x] = False
