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
Fine floor plans we make ourselves: a seeded room/corridor layout rendered as a SLAM-like map.

The layout (its ground truth: rooms, corridors, halls and the doors between them) is drawn
in the map frame; render_floor_plan rasterises it at 3-5 cm with thin walls, doors of varying
width and position, sensor-like noise and unknown space outside the building, plus a nav2
keepout-filter mask (occupied = keep out) over part of the largest room or hall.
"""

from dataclasses import dataclass
import math
from pathlib import Path

from hilbert_coverage_ros.core.map_files import OccupancyImage, save_occupancy
import numpy as np
from scipy import ndimage

NARROW_DOOR_M = (0.5, 0.65)  # door widths a Spot (0.7 m with its margin) cannot pass
SINGLE_DOOR_M = (0.8, 1.1)
DOUBLE_DOOR_M = (1.2, 1.8)
CORRIDOR_M = (2.0, 3.0)  # corridor widths
ROOM_WIDTH_M = (3.0, 7.0)
WALL_M = (0.1, 0.2)  # wall thickness
# Sensor noise: isolated occupied returns (dust, people) and unobserved pixels in open floor.
OCCUPIED_SPECKLE_PER_M2 = 0.04
UNKNOWN_SPECKLE_PER_M2 = 0.1


@dataclass(frozen=True)
class FloorPlanSpec:
    """What to draw: building size, pixel size, map origin, noise and the seed."""

    width_m: float = 30.0  # building outside, x
    height_m: float = 20.0  # building outside, y
    resolution: float = 0.05  # m per pixel (SLAM maps: 0.03-0.05)
    origin: tuple = (-4.0, -3.0)  # m, map-frame corner of pixel (0, 0)
    margin_m: float = 1.0  # unknown space around the building
    cell_size_m: float = 2.0  # coverage cell the aligned doors are centred for
    aligned_fraction: float = 0.5  # doors centred, corridors placed, on cells' centre lines
    narrow_door_fraction: float = 0.2  # doors narrower than the robot
    noise: bool = True  # speckle, ragged wall edges, false obstacles, unknown patches
    seed: int = 0

    def __post_init__(self) -> None:
        """Refuse a building too small for one room and corridor, or a bad pixel size."""
        if not (self.width_m >= 8.0 and self.height_m >= 8.0):
            raise ValueError(f'width_m and height_m must be >= 8 m, got {self.width_m!r}, '
                             f'{self.height_m!r}')
        if not 0.01 <= self.resolution <= 0.2:
            raise ValueError(f'resolution must lie in [0.01, 0.2] m, got {self.resolution!r}')


@dataclass(frozen=True)
class Room:
    """A free rectangle of the layout between wall faces, metres in the map frame."""

    name: str
    kind: str  # 'room', 'hall' or 'corridor'
    box: tuple  # (x_min, y_min, x_max, y_max)


@dataclass(frozen=True)
class Door:
    """An opening through a wall between two rooms (corridor junctions included)."""

    rooms: tuple  # (name, name)
    centre: tuple  # (x, y) m, the middle of the opening
    width_m: float  # clear width along the wall
    crossing: str  # 'x': the wall runs along y and is crossed along x; 'y': the reverse
    box: tuple  # (x_min, y_min, x_max, y_max) of the opening cut through the wall

    def span(self) -> tuple:
        """Return the opening's extent along the wall (y range for 'x' crossings, else x)."""
        x0, y0, x1, y1 = self.box
        return (y0, y1) if self.crossing == 'x' else (x0, x1)


@dataclass(frozen=True)
class FloorPlan:
    """A rendered floor plan: the map, its keep-out mask and the layout's ground truth."""

    image: OccupancyImage
    keep_out_mask: OccupancyImage  # occupied pixels are the keep-out area
    rooms: tuple  # Room, ...
    doors: tuple  # Door, ...
    keep_out_box: tuple  # (x_min, y_min, x_max, y_max) m, the mask's keep-out rectangle
    building: tuple  # (x_min, y_min, x_max, y_max) m, the outer faces of the outer walls

    def room(self, name: str) -> Room:
        """Return the room of that name."""
        return next(r for r in self.rooms if r.name == name)

    def reachable(self, min_door_m: float, start: str = 'spine') -> set:
        """Return the names of the rooms reachable from `start` through doors wider than this."""
        seen, todo = {start}, [start]
        while todo:
            here = todo.pop()
            for door in self.doors:
                if door.width_m > min_door_m and here in door.rooms:
                    other = door.rooms[1] if door.rooms[0] == here else door.rooms[0]
                    if other not in seen:
                        seen.add(other)
                        todo.append(other)
        return seen


class _Layout:
    """The layout being drawn: rooms, walls and doors in metres."""

    def __init__(self, spec: FloorPlanSpec, rng: np.random.Generator) -> None:
        self.spec, self.rng = spec, rng
        self.rooms: list = []
        self.walls: list = []
        self.doors: list = []
        self.building: tuple = ()

    def wall(self) -> float:
        return float(self.rng.uniform(*WALL_M))

    def door_width(self) -> float:
        draw = self.rng.random()
        if draw < self.spec.narrow_door_fraction:
            return float(self.rng.uniform(*NARROW_DOOR_M))
        bounds = SINGLE_DOOR_M if draw < 0.65 else DOUBLE_DOOR_M
        return float(self.rng.uniform(*bounds))

    def first_line(self, lo: float, origin: float) -> float:
        """Return the first coverage cell centre line at or above `lo` (one axis)."""
        cell = self.spec.cell_size_m
        return origin + (math.ceil((lo - origin) / cell - 0.5) + 0.5) * cell

    def door_middle(self, lo: float, hi: float, width: float, origin: float) -> float:
        """Return where along a wall stretch [lo, hi] a door of `width` goes (or NaN)."""
        lo, hi = lo + width / 2 + 0.15, hi - width / 2 - 0.15
        if hi < lo:
            return math.nan
        cell = self.spec.cell_size_m
        if self.rng.random() < self.spec.aligned_fraction:
            first = math.ceil((lo - origin) / cell - 0.5)
            last = math.floor((hi - origin) / cell - 0.5)
            if first <= last:
                return origin + (int(self.rng.integers(first, last + 1)) + 0.5) * cell
        return float(self.rng.uniform(lo, hi))

    def door(self, a: str, b: str, crossing: str, wall_box: tuple, width: float = 0.0) -> None:
        """Cut a door between rooms a and b through the wall `wall_box`."""
        x0, y0, x1, y1 = wall_box
        width = width or self.door_width()
        ox, oy = self.spec.origin
        if crossing == 'y':
            mid = self.door_middle(x0, x1, width, ox)
            box = (mid - width / 2, y0, mid + width / 2, y1)
            centre = (mid, (y0 + y1) / 2)
        else:
            mid = self.door_middle(y0, y1, width, oy)
            box = (x0, mid - width / 2, x1, mid + width / 2)
            centre = ((x0 + x1) / 2, mid)
        if not math.isnan(mid):
            self.doors.append(Door((a, b), centre, width, crossing, box))

    def row_of_rooms(self, x0: float, x1: float, y0: float, y1: float, corridor: str,
                     corridor_below: bool, tag: str) -> str:
        """Split the band [x0, x1] x [y0, y1] beside a corridor into rooms, one door each."""
        splits, x = [x0], x0
        while x1 - x > 2 * ROOM_WIDTH_M[0]:
            x += float(self.rng.uniform(*ROOM_WIDTH_M))
            if x1 - x < ROOM_WIDTH_M[0]:
                break
            splits.append(x)
        splits.append(x1)
        hall = -1
        if len(splits) > 3 and self.rng.random() < 0.5:  # two or three rooms as one hall
            at = int(self.rng.integers(1, len(splits) - 1))
            del splits[at:at + min(int(self.rng.integers(1, 3)), len(splits) - 1 - at)]
            hall = at - 1
        t_face = self.wall()  # the wall between the row and its corridor
        face = (y0, y0 + t_face) if corridor_below else (y1 - t_face, y1)
        y0, y1 = (face[1], y1) if corridor_below else (y0, face[0])
        self.walls.append((x0, face[0], x1, face[1]))
        half = [0.0] + [self.wall() / 2 for _ in splits[1:-1]] + [0.0]
        for k in range(len(splits) - 1):
            a, b = splits[k] + half[k], splits[k + 1] - half[k + 1]
            name = f'{tag}{k}'
            self.rooms.append(Room(name, 'hall' if k == hall else 'room', (a, y0, b, y1)))
            if k:
                divider = (splits[k] - half[k], y0, a, y1)
                self.walls.append(divider)
                if self.rng.random() < 0.3:
                    self.door(f'{tag}{k - 1}', name, 'x', divider)
            width = float(self.rng.uniform(2.4, 4.0)) if k == hall else 0.0
            self.door(name, corridor, 'y', (a, face[0], b, face[1]), width)
        return f'{tag}0'


def _draw_layout(spec: FloorPlanSpec, rng: np.random.Generator) -> _Layout:
    """Draw the building: a vertical spine corridor, units of rooms | corridor | rooms."""
    layout = _Layout(spec, rng)
    bx0, by0 = spec.origin[0] + spec.margin_m, spec.origin[1] + spec.margin_m
    bx1, by1 = bx0 + spec.width_m, by0 + spec.height_m
    t = layout.wall()
    layout.walls += [(bx0, by0, bx1, by0 + t), (bx0, by1 - t, bx1, by1),
                     (bx0, by0, bx0 + t, by1), (bx1 - t, by0, bx1, by1)]
    ix0, iy0, ix1, iy1 = bx0 + t, by0 + t, bx1 - t, by1 - t
    spine_w = float(rng.uniform(*CORRIDOR_M))
    if rng.random() < spec.aligned_fraction:  # a cell's centre line 0.5 m inside the spine
        line = layout.first_line(ix0 + 0.5, spec.origin[0])
        spine_w = float(rng.uniform(max(CORRIDOR_M[0], line - ix0 + 0.5), CORRIDOR_M[1]))
    layout.rooms.append(Room('spine', 'corridor', (ix0, iy0, ix0 + spine_w, iy1)))
    t_spine = layout.wall()
    rx0 = ix0 + spine_w + t_spine  # rooms and corridors start right of the spine's wall
    layout.walls.append((rx0 - t_spine, iy0, rx0, iy1))
    units = max(1, round((iy1 - iy0) / 12.0))
    cuts = iy0 + (iy1 - iy0) * np.arange(units + 1) / units
    backs = [0.0] + [layout.wall() / 2 for _ in range(units - 1)] + [0.0]
    for u in range(units):
        ya, yb = cuts[u] + backs[u], cuts[u + 1] - backs[u + 1]
        if u:
            layout.walls.append((rx0, cuts[u] - backs[u], ix1, ya))
        cw = min(float(rng.uniform(*CORRIDOR_M)), (yb - ya) / 3)
        cy0 = ya + (yb - ya - cw) / 2 + float(rng.uniform(-0.5, 0.5))
        if cw > 1.0 and rng.random() < spec.aligned_fraction:  # a centre line 0.5 m inside
            line = layout.first_line(cy0 + 0.5, spec.origin[1])
            cy0 = line - float(rng.uniform(0.5, cw - 0.5))
        corridor = f'corridor{u}'
        layout.rooms.append(Room(corridor, 'corridor', (rx0, cy0, ix1, cy0 + cw)))
        layout.doors.append(Door((corridor, 'spine'), (rx0 - t_spine / 2, cy0 + cw / 2), cw,
                                 'x', (rx0 - t_spine, cy0, rx0, cy0 + cw)))
        for below, y0, y1, tag in ((True, cy0 + cw, yb, f'u{u}a'), (False, ya, cy0, f'u{u}b')):
            first = layout.row_of_rooms(rx0, ix1, y0, y1, corridor, below, tag)
            if rng.random() < 0.5:
                _, ry0, _, ry1 = next(r.box for r in layout.rooms if r.name == first)
                layout.door(first, 'spine', 'x', (rx0 - t_spine, ry0, rx0, ry1))
    layout.building = (bx0, by0, bx1, by1)
    return layout


def _pixels(box: tuple, spec: FloorPlanSpec, shape: tuple) -> tuple:
    """Return the (row slice, col slice) of the pixels whose centres lie in a box."""
    ox, oy = spec.origin
    r = spec.resolution
    c0, c1 = (max(0, round((v - o) / r)) for v, o in ((box[0], ox), (box[2], ox)))
    r0, r1 = (max(0, round((v - o) / r)) for v, o in ((box[1], oy), (box[3], oy)))
    return slice(min(r0, shape[0]), min(r1, shape[0])), slice(min(c0, shape[1]), min(c1, shape[1]))


def _add_noise(free: np.ndarray, occupied: np.ndarray, layout: _Layout,
               rng: np.random.Generator) -> None:
    """Speckle, ragged wall edges, false obstacles and unmapped patches, away from doors."""
    spec = layout.spec
    near_door = np.zeros_like(free)
    for door in layout.doors:
        x0, y0, x1, y1 = door.box
        near_door[_pixels((x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0), spec, free.shape)] = True
    edge = ndimage.binary_dilation(occupied) & free
    ragged = edge & (rng.random(free.shape) < 0.3)
    free &= ~ragged
    occupied |= ragged & (rng.random(free.shape) < 0.8)  # the rest unknown
    per_pixel = spec.resolution ** 2
    speckle = free & (rng.random(free.shape) < OCCUPIED_SPECKLE_PER_M2 * per_pixel)
    occupied |= speckle
    free &= ~speckle
    free &= ~(rng.random(free.shape) < UNKNOWN_SPECKLE_PER_M2 * per_pixel)
    area = spec.width_m * spec.height_m
    for k in range(int(area / 40)):
        room = layout.rooms[int(rng.integers(len(layout.rooms)))]
        x0, y0, x1, y1 = room.box
        side = rng.uniform(0.15, 0.6 if k % 3 else 1.0, size=2)
        cx, cy = rng.uniform(x0, max(x0, x1 - side[0])), rng.uniform(y0, max(y0, y1 - side[1]))
        where = _pixels((cx, cy, cx + side[0], cy + side[1]), spec, free.shape)
        if near_door[where].any():
            continue
        free[where] = False
        if k % 3:  # a false obstacle; every third one an unmapped patch
            occupied[where] = True


def render_floor_plan(spec: FloorPlanSpec = FloorPlanSpec()) -> FloorPlan:
    """Draw a seeded layout and render it and its keep-out mask (same seed, same plan)."""
    rng = np.random.default_rng(spec.seed)
    layout = _draw_layout(spec, rng)
    shape = (math.ceil((spec.height_m + 2 * spec.margin_m) / spec.resolution),
             math.ceil((spec.width_m + 2 * spec.margin_m) / spec.resolution))
    free = np.zeros(shape, dtype=bool)
    occupied = np.zeros(shape, dtype=bool)
    free[_pixels(layout.building, spec, shape)] = True
    for box in layout.walls:
        occupied[_pixels(box, spec, shape)] = True
    for door in layout.doors:
        occupied[_pixels(door.box, spec, shape)] = False
    free &= ~occupied
    if spec.noise:
        _add_noise(free, occupied, layout, rng)
    biggest = max((r for r in layout.rooms if r.kind != 'corridor'),
                  key=lambda r: (r.box[2] - r.box[0]) * (r.box[3] - r.box[1]))
    x0, y0, x1, y1 = biggest.box
    w, h = min(4.0, (x1 - x0) / 2), min(4.0, (y1 - y0) / 2)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    keep_out_box = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
    mask = np.zeros(shape, dtype=bool)
    mask[_pixels(keep_out_box, spec, shape)] = True
    origin = (float(spec.origin[0]), float(spec.origin[1]))
    return FloorPlan(
        image=OccupancyImage(free=free, occupied=occupied, resolution=spec.resolution,
                             origin=origin),
        keep_out_mask=OccupancyImage(free=~mask, occupied=mask, resolution=spec.resolution,
                                     origin=origin),
        rooms=tuple(layout.rooms), doors=tuple(layout.doors), keep_out_box=keep_out_box,
        building=layout.building)


def write_floor_plan(plan: FloorPlan, directory, name: str = 'floor') -> tuple:
    """Write `<name>.yaml` and its mask `<name>_keepout.yaml` (nav2 files); return both paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    map_yaml, mask_yaml = directory / f'{name}.yaml', directory / f'{name}_keepout.yaml'
    save_occupancy(plan.image, map_yaml)
    save_occupancy(plan.keep_out_mask, mask_yaml)
    return map_yaml, mask_yaml
