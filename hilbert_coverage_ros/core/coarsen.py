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
A fine occupancy map (a SLAM map at 3-5 cm) as the grid of robot-sized cells robots cover.

The rules (docs/design.md, "Floor plans"):

- Coarse cells of side `cell_size_m` are aligned to the map origin: cell (col j, row i) spans
  [origin + j * cell, origin + (j + 1) * cell) on each axis, and a pixel belongs to the cell
  holding its centre. The grid has ceil(extent / cell) columns and rows: a partial last
  column or row is kept, the part of it beyond the image counting as unknown (so it is
  coverable only when enough of it is mapped free and its centre lies on the map).
- Unknown pixels (neither free nor occupied) are never free.
- A coarse cell is coverable when more than `min_free_fraction` of its pixels are free AND its
  centre is clear: no obstacle pixel within `robot_radius_m` of the centre pixel, measured as
  nav2's inflation does, with a Euclidean distance transform of the fine map. Obstacles are
  the non-free pixels (occupied or unknown; outside the image counts as unknown) except specks:
  8-connected non-free blobs of at most `speck_area_m2` (sensor noise in a SLAM map).
- The border between two 4-neighbour coverable cells is open when a robot can drive from one
  centre to the other in the trajectory's axis-aligned legs, every pixel of them clear at
  `robot_radius_m`: straight from centre to centre, or sideways in the first cell to a line
  through a door, across the border on it and back to the second centre. It never comes
  within its radius of a wall, so a door narrower than twice the radius is a wall. The line
  is the centre line when clear, else the middle of the run of clear lines nearest it, at
  least CROSSING_INSET_M inside the cells and CROSSING_CLEARANCE_M from the centres of the
  cells beside them: GridMap.crossing_east / crossing_north, whose detours grid.waypoints
  inserts.
- Only the largest component of coverable cells connected through open borders stays
  coverable: pockets the robots cannot reach are no coverage targets.
- Reward zones of the fine map (pixels) go to the coarse cell holding them, when coverable.
"""

from dataclasses import dataclass
import hashlib
import math
from pathlib import Path

from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.core.grid import Borders, check_resolution, free_components, GridMap
from hilbert_coverage_ros.core.map_files import OccupancyImage
import numpy as np
from scipy import ndimage
import yaml

MAX_ROBOT_RADIUS_M = 100.0  # m, beyond any robot
# m, a crossing line off the centre line keeps this far (at most a quarter cell) inside its
# cells: away from their edges, where odometry noise and the visits' entry margin (0.1 m)
# would flicker the robot between cells.
CROSSING_INSET_M = 0.25
# m, a crossing line keeps farther than this from the centres of the cells beside the two it
# joins, where another robot may stand: more than the bridges' default separation (1.5 m,
# robots.keep_apart.MIN_SEPARATION_M), so that a detour never holds a robot behind a parked one.
CROSSING_CLEARANCE_M = 1.6
_EPS = 1e-9  # relative slack so that 2.0 / 0.05 counts as exactly 40 pixels


@dataclass(frozen=True)
class CoarsenSettings:
    """How a fine map becomes coverage cells: the cell side, the free fraction, the robot."""

    cell_size_m: float = 2.0  # m, side of a coverage cell (the paper's Spot grid)
    min_free_fraction: float = 0.5  # a coverable cell has more free pixels than this fraction
    # m, Spot is about 0.5 m wide: half of that plus 0.1 m for localisation error and the
    # ragged edges of SLAM walls, nav2's inscribed radius for a Spot-sized footprint.
    robot_radius_m: float = 0.35
    # m^2, a non-free blob this small with free pixels all round (8-connected) is a speck of
    # sensor noise (a missed return, dust, a passer-by): it does not block a centre or a border,
    # though it still counts as not free; 0 keeps every speck an obstacle (nav2's rule).
    speck_area_m2: float = 0.01

    def __post_init__(self) -> None:
        """Refuse settings that describe no robot-sized cell (ValueError naming the field)."""
        check_resolution(self.cell_size_m, 'cell_size_m')
        if not 0.0 <= float(self.min_free_fraction) < 1.0:  # NaN fails too
            raise ValueError(f'min_free_fraction must lie in [0, 1), got '
                             f'{self.min_free_fraction!r}')
        if not 0.0 <= float(self.robot_radius_m) <= MAX_ROBOT_RADIUS_M:
            raise ValueError(f'robot_radius_m must lie in [0, {MAX_ROBOT_RADIUS_M:g}] m, got '
                             f'{self.robot_radius_m!r}')
        if not 0.0 <= float(self.speck_area_m2) <= 1.0:
            raise ValueError(f'speck_area_m2 must lie in [0, 1], got {self.speck_area_m2!r}')


def _cell_bounds(pixels: int, ratio: float) -> np.ndarray:
    """Return the first pixel of every coarse cell along one axis, then the padded length."""
    cells = max(1, math.ceil(pixels / ratio - _EPS))
    # Pixel p (centre at (p + 0.5) px) lies in cell floor((p + 0.5) / ratio).
    bounds = np.ceil(np.arange(cells + 1) * ratio - 0.5 - _EPS).astype(np.int64)
    bounds[0] = 0
    return bounds


def _centre_pixels(bounds: np.ndarray, ratio: float, margin: int) -> np.ndarray:
    """Return the padded-array pixel index that holds each coarse cell's centre."""
    centres = (np.arange(bounds.size - 1) + 0.5) * ratio
    return np.floor(centres + _EPS).astype(np.int64) + margin


def _without_obstacles(free: np.ndarray, speck_pixels: float) -> np.ndarray:
    """Return the free pixels and those of non-free specks of at most `speck_pixels` pixels."""
    if speck_pixels < 1.0:
        return free
    labels, _ = ndimage.label(~free, structure=np.ones((3, 3), dtype=bool))
    sizes = np.bincount(labels.ravel())
    speck = sizes <= speck_pixels
    speck[0] = True  # label 0: the free pixels
    return speck[labels]


def _blocked_counts(clear: np.ndarray) -> tuple:
    """Return the running counts of blocked pixels along rows and along columns (cumsums)."""
    along_rows = np.zeros((clear.shape[0], clear.shape[1] + 1), dtype=np.int32)
    np.cumsum(~clear, axis=1, out=along_rows[:, 1:])
    along_cols = np.zeros((clear.shape[0] + 1, clear.shape[1]), dtype=np.int32)
    np.cumsum(~clear, axis=0, out=along_cols[1:, :])
    return along_rows, along_cols


def _open_borders(counts: tuple, coverable: np.ndarray, rows: np.ndarray,
                  centre_rows: np.ndarray, centre_cols: np.ndarray, resolution: float,
                  cell: float, margin: int) -> tuple:
    """
    Return (open bool, crossing offset m) of every east border between coverable cells.

    Border (i, j) is open when for some pixel row p of cell row i the robot's axis-aligned
    legs are clear: along column centre_cols[j] from the centre to row p, along row p to column
    centre_cols[j + 1], along that column to the centre (the trajectory's Manhattan legs).
    The centre row itself is taken when clear (offset 0); else the middle of the run of clear
    rows nearest it, its offset the metres from the centre line.
    """
    along_rows, along_cols = counts
    pairs = np.argwhere(coverable[:, :-1] & coverable[:, 1:])
    opened = np.zeros((coverable.shape[0], coverable.shape[1] - 1), dtype=bool)
    offsets = np.zeros(opened.shape)
    if not len(pairs):
        return opened, offsets
    i, j = pairs[:, 0], pairs[:, 1]
    span = int(np.diff(rows).max())
    rows_p = rows[i, None] + margin + np.arange(span)[None, :]  # [pair, candidate row]
    reach = min(0.5 * cell - min(CROSSING_INSET_M, 0.25 * cell), cell - CROSSING_CLEARANCE_M)
    line = (rows_p - margin + 0.5) * resolution - (i[:, None] + 0.5) * cell  # m off centre
    centre = centre_rows[i, None]
    inside = (rows_p < rows[i + 1, None] + margin) & ((np.abs(line) <= reach) | (rows_p == centre))
    rows_p = np.where(inside, rows_p, rows[i, None] + margin)
    col_a, col_b = centre_cols[j, None], centre_cols[j + 1, None]
    low, high = np.minimum(rows_p, centre), np.maximum(rows_p, centre) + 1
    valid = (inside
             & (along_rows[rows_p, col_b + 1] - along_rows[rows_p, col_a] == 0)
             & (along_cols[high, col_a] - along_cols[low, col_a] == 0)
             & (along_cols[high, col_b] - along_cols[low, col_b] == 0))
    for k in np.flatnonzero(valid.any(axis=1)).tolist():
        opened[i[k], j[k]] = True
        here = int(centre[k, 0] - rows_p[k, 0])
        if valid[k, here]:
            continue  # straight from centre to centre
        # Runs of consecutive clear rows; the middle of the one nearest the centre line.
        edges = np.flatnonzero(np.diff(np.concatenate(([0], valid[k].astype(np.int8), [0]))))
        starts, ends = edges[::2], edges[1::2] - 1
        best = int(np.argmin(np.maximum(starts - here, here - ends)))
        offsets[i[k], j[k]] = line[k, (starts[best] + ends[best]) // 2]
    return opened, offsets


def coarsen(image: OccupancyImage, settings: CoarsenSettings = CoarsenSettings()) -> GridMap:
    """
    Return the coverage grid of `cell_size_m` cells of a fine occupancy image (module rules).

    The grid carries the open borders (GridMap.open_east / open_north); ValueError when no
    cell is coverable.
    """
    resolution = float(image.resolution)
    ratio = float(settings.cell_size_m) / resolution  # pixels per cell side
    if ratio <= 1.0 + _EPS:
        raise ValueError(f'coarsen needs a map finer than cell_size_m={settings.cell_size_m!r},'
                         f' got resolution {resolution!r}')
    height, width = image.free.shape
    rows, cols = _cell_bounds(height, ratio), _cell_bounds(width, ratio)
    margin = int(math.ceil(float(settings.robot_radius_m) / resolution)) + 2
    # Free pixels, padded with unknown to whole cells and by the robot radius all round.
    free = np.zeros((rows[-1] + 2 * margin, cols[-1] + 2 * margin), dtype=bool)
    free[margin:margin + height, margin:margin + width] = image.free
    inner = free[margin:margin + rows[-1], margin:margin + cols[-1]]
    free_count = np.add.reduceat(np.add.reduceat(inner, rows[:-1], axis=0, dtype=np.int64),
                                 cols[:-1], axis=1)
    pixel_count = np.outer(np.diff(rows), np.diff(cols))
    # Distance in pixels from each pixel to the nearest obstacle (nav2's inflation; in pixels,
    # not metres, as scipy's unit sampling is twice as fast).
    passable = _without_obstacles(free, float(settings.speck_area_m2) / resolution ** 2 + _EPS)
    clear = ndimage.distance_transform_edt(passable) > float(settings.robot_radius_m) / resolution
    centre_rows = _centre_pixels(rows, ratio, margin)
    centre_cols = _centre_pixels(cols, ratio, margin)
    coverable = ((free_count > settings.min_free_fraction * pixel_count)
                 & clear[np.ix_(centre_rows, centre_cols)])
    along_rows, along_cols = _blocked_counts(clear)
    cell = float(settings.cell_size_m)
    open_east, cross_east = _open_borders((along_rows, along_cols), coverable, rows,
                                          centre_rows, centre_cols, resolution, cell, margin)
    open_north, cross_north = _open_borders((along_cols.T, along_rows.T), coverable.T, cols,
                                            centre_cols, centre_rows, resolution, cell, margin)
    open_north, cross_north = open_north.T, cross_north.T
    if not coverable.any():
        raise ValueError(f'no {settings.cell_size_m:g} m cell of the map is coverable (none has '
                         f'more than {settings.min_free_fraction:g} of its pixels free with its '
                         f'centre {settings.robot_radius_m:g} m clear of obstacles)')
    labels, count = free_components(coverable, Borders(east=open_east, north=open_north))
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    sizes[0] = 0
    coverable = labels == int(np.argmax(sizes))
    reward = np.zeros_like(coverable)
    for x, y in image.reward_zones:
        if 0 <= x < width and 0 <= y < height:
            i = int(np.searchsorted(rows, y, side='right')) - 1
            j = int(np.searchsorted(cols, x, side='right')) - 1
            reward[i, j] = coverable[i, j]
    open_east &= coverable[:, :-1] & coverable[:, 1:]
    open_north &= coverable[:-1, :] & coverable[1:, :]
    return GridMap(free_mask=coverable, reward_mask=reward,
                   resolution=float(settings.cell_size_m), origin=tuple(image.origin),
                   open_east=open_east, open_north=open_north,
                   crossing_east=np.where(open_east, cross_east, 0.0),
                   crossing_north=np.where(open_north, cross_north, 0.0))


def load_coverage_map(yaml_path, settings: CoarsenSettings = CoarsenSettings()) -> GridMap:
    """
    Load a nav2 map file as the grid robots cover.

    Coarsened (coarsen) when its resolution is finer than settings.cell_size_m; as it is
    otherwise (one cell per pixel, reward zones kept, map_files.grid_of). Every node of an
    embedded run loads the same file: the grid is kept, read-only, for the same YAML and
    image bytes and settings.
    """
    key = (_file_key(Path(yaml_path)), settings)
    if key[0] is not None and key in _LOADED:
        return _LOADED[key]
    image = map_files.load_occupancy(yaml_path)
    if image.resolution < float(settings.cell_size_m) * (1.0 - _EPS):
        try:
            grid_map = coarsen(image, settings)
        except ValueError as exc:
            raise ValueError(f'{Path(yaml_path)}: {exc}') from None
    else:
        grid_map = map_files.grid_of(image, str(yaml_path))
    for array in (grid_map.free_mask, grid_map.reward_mask, grid_map.open_east,
                  grid_map.open_north, grid_map.crossing_east, grid_map.crossing_north):
        if array is not None:
            array.flags.writeable = False
    if key[0] is not None:
        if len(_LOADED) >= _LOADED_MAX:
            _LOADED.pop(next(iter(_LOADED)))
        _LOADED[key] = grid_map
    return grid_map


_LOADED: dict = {}  # (_file_key, settings) -> GridMap, the latest few loaded
_LOADED_MAX = 4


def _file_key(yaml_path: Path):
    """Return a digest of a map file's YAML and image bytes, or None where they are unreadable."""
    try:
        text = yaml_path.read_bytes()
        image = Path(str(yaml.safe_load(text)['image']))
        image = image if image.is_absolute() else yaml_path.parent / image
        return hashlib.blake2b(text + b'\0' + image.read_bytes(), digest_size=16).digest()
    except (OSError, ValueError, TypeError, KeyError, yaml.YAMLError):
        return None  # load_occupancy says what is wrong
