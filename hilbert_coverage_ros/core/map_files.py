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

"""nav2 map_server map files (YAML + PGM/PNG) read and written as GridMaps."""

from dataclasses import dataclass
from pathlib import Path

from hilbert_coverage_ros.core.grid import check_coordinate, check_resolution, GridMap
from matplotlib import image as mpl_image
import numpy as np
import yaml

# Map-file conventions (nav2 map_server, trinary mode).
PGM_FREE = 254  # pixel value map_saver writes for free cells
PGM_OCCUPIED = 0  # pixel value for occupied cells
PGM_UNKNOWN = 205  # pixel value for unknown cells
# The free threshold our files carry: 205 reads as occupancy 50/255 = 0.19608, which nav2's
# default free_thresh 0.25 would load as free; ROS 1 map_saver's 0.196 keeps it unknown.
SAVED_FREE_THRESH = 0.196
DEFAULT_OCCUPIED_THRESH = 0.65  # nav2 default: occupancy probability above this is occupied
DEFAULT_FREE_THRESH = 0.25  # nav2 default: occupancy probability below this is free
REWARD_ZONES_KEY = 'reward_zones'  # our extra YAML key: list of [x, y] reward-zone cells


def _read_pgm(path: Path) -> np.ndarray:
    """Read a binary (P5) or ASCII (P2) PGM as a [image row, col] float array in [0, 1]."""
    data = path.read_bytes()
    tokens = []
    pos = 0
    # Header: magic, width, height, maxval, separated by whitespace, '#' comments allowed.
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b'#':
            while pos < len(data) and data[pos:pos + 1] not in (b'\n', b'\r'):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        if start == pos:
            raise ValueError(f'{path}: truncated PGM header')
        tokens.append(data[start:pos])
    magic = tokens[0]
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError as exc:
        raise ValueError(f'{path}: bad PGM header {tokens!r}') from exc
    if magic not in (b'P5', b'P2') or width < 1 or height < 1 or not 0 < maxval < 65536:
        raise ValueError(f'{path}: not a PGM image (magic {magic!r}, size {width}x{height}, '
                         f'maxval {maxval})')
    if magic == b'P2':
        values = np.array(data[pos:].split(), dtype=np.int64)
    else:
        dtype = np.dtype('u1') if maxval < 256 else np.dtype('>u2')
        raster = data[pos + 1:pos + 1 + width * height * dtype.itemsize]
        values = np.frombuffer(raster, dtype=dtype, count=len(raster) // dtype.itemsize)
    if values.size != width * height:
        raise ValueError(f'{path}: PGM has {values.size} pixels, expected {width * height}')
    return values.reshape(height, width).astype(np.float64) / maxval


class MapFileNotFoundError(FileNotFoundError, ValueError):
    """A map file that does not exist: an OSError for file handling, a ValueError for config."""


@dataclass(frozen=True)
class OccupancyImage:
    """A nav2 map at its own resolution: free, occupied, and unknown where neither."""

    free: np.ndarray  # bool [row, col]; row 0 at the map origin (our convention)
    occupied: np.ndarray  # bool [row, col]
    resolution: float  # m, side of one pixel
    origin: tuple  # m, map-frame (x, y) of the outer corner of pixel (0, 0)
    reward_zones: tuple = ()  # ((x, y), ...) cells of our `reward_zones` YAML key

    @property
    def unknown(self) -> np.ndarray:
        """Return bool [row, col]: pixels neither free nor occupied."""
        return ~(self.free | self.occupied)


def load_occupancy(yaml_path) -> OccupancyImage:
    """
    Load a nav2 map_server map (YAML + image) at its own resolution, unknown pixels kept.

    Follows map_server's trinary rule: with shade = pixel / maxval, occupancy
    p = shade if negate else 1 - shade; p > occupied_thresh is occupied, p < free_thresh free,
    anything else unknown ('raw' mode: 0 free, 100 occupied, the rest unknown). The image's
    first row is the top of the map (largest y), so it becomes our last row. Images other than
    PGM are read with matplotlib (PNG). A non-zero origin yaw is rejected.
    """
    yaml_path = Path(yaml_path)
    if not yaml_path.is_file():
        raise MapFileNotFoundError(f'map YAML {str(yaml_path)!r} does not exist')
    try:
        meta = yaml.safe_load(yaml_path.read_text(encoding='utf-8'))
    except yaml.YAMLError as exc:
        raise ValueError(f'{yaml_path}: not valid YAML ({exc})') from exc
    if not isinstance(meta, dict):
        raise ValueError(f'{yaml_path}: expected a mapping, got {type(meta).__name__}')
    for key in ('image', 'resolution', 'origin'):
        if key not in meta:
            raise ValueError(f'{yaml_path}: missing key {key!r}')
    try:
        resolution = check_resolution(meta['resolution'], f'{yaml_path}: resolution')
        origin = list(meta['origin'])
        if len(origin) not in (2, 3):
            raise ValueError(f'{yaml_path}: origin must be [x, y, yaw], got {meta["origin"]!r}')
        for axis, value in zip('xy', origin, strict=False):
            check_coordinate(value, f'{yaml_path}: origin {axis}')
    except TypeError as exc:  # a list where a number belongs, a number where a list does
        raise ValueError(f'{yaml_path}: resolution and origin must be numbers, {exc}') from None
    if len(origin) == 3 and abs(float(origin[2])) > 1e-9:
        raise ValueError(f'{yaml_path}: origin yaw must be 0 (a rotated map is not supported), '
                         f'got {origin[2]!r}')
    mode = str(meta.get('mode', 'trinary'))
    if mode not in ('trinary', 'scale', 'raw'):
        raise ValueError(f'{yaml_path}: mode must be trinary, scale or raw, got {mode!r}')
    negate = bool(int(meta.get('negate', 0)))
    occupied_thresh = float(meta.get('occupied_thresh', DEFAULT_OCCUPIED_THRESH))
    free_thresh = float(meta.get('free_thresh', DEFAULT_FREE_THRESH))
    if not 0.0 <= free_thresh <= occupied_thresh <= 1.0:
        raise ValueError(f'{yaml_path}: need 0 <= free_thresh <= occupied_thresh <= 1, got '
                         f'{free_thresh!r}, {occupied_thresh!r}')
    shade = _read_image(yaml_path, Path(str(meta['image'])))
    if mode == 'raw':
        value = (shade * 255.0).round()
        free_rows, occupied_rows = value == 0, value == 100
    else:
        occupancy = shade if negate else 1.0 - shade
        free_rows, occupied_rows = occupancy < free_thresh, occupancy > occupied_thresh
    zones = []
    for cell in meta.get(REWARD_ZONES_KEY) or []:
        try:
            x, y = (int(v) for v in cell)
        except (TypeError, ValueError):
            raise ValueError(f'{yaml_path}: reward zone {cell!r} is not an [x, y] cell') from None
        zones.append((x, y))
    return OccupancyImage(free=np.ascontiguousarray(free_rows[::-1]),
                          occupied=np.ascontiguousarray(occupied_rows[::-1]),
                          resolution=resolution, origin=(float(origin[0]), float(origin[1])),
                          reward_zones=tuple(zones))


def _read_image(yaml_path: Path, image_path: Path) -> np.ndarray:
    """Return the map image's shades [image row, col] in [0, 1] (PGM, else via matplotlib)."""
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    if not image_path.is_file():
        raise MapFileNotFoundError(f'{yaml_path}: map image {str(image_path)!r} does not exist')
    if image_path.suffix.lower() == '.pgm':
        return _read_pgm(image_path)
    try:
        pixels = np.asarray(mpl_image.imread(str(image_path)), dtype=np.float64)
    except (OSError, ValueError, SyntaxError) as exc:
        raise ValueError(f'{image_path}: unreadable image ({exc})') from exc
    if pixels.max(initial=0.0) > 1.0:
        pixels = pixels / 255.0
    return pixels[..., :3].mean(axis=-1) if pixels.ndim == 3 else pixels


def grid_of(image: OccupancyImage, where: str = 'map') -> GridMap:
    """Return an occupancy image as a GridMap at its own resolution (unknown is not free)."""
    free = image.free
    if not free.any():
        raise ValueError(f'{where}: the map has no free cell')
    reward = np.zeros_like(free)
    for x, y in image.reward_zones:
        if not (0 <= x < free.shape[1] and 0 <= y < free.shape[0]) or not free[y, x]:
            raise ValueError(f'{where}: reward zone {[x, y]} is not a free cell')
        reward[y, x] = True
    return GridMap(free_mask=free, reward_mask=reward, resolution=image.resolution,
                   origin=image.origin)


def load_map(yaml_path) -> GridMap:
    """
    Load a nav2 map_server map (YAML + image) as a GridMap, one cell per pixel.

    load_occupancy's rule, unknown counting as not free. Reward zones come from the optional
    `reward_zones` key, a list of [x, y] cells (nav2 ignores the key).
    """
    return grid_of(load_occupancy(yaml_path), str(yaml_path))


def save_occupancy(image: OccupancyImage, yaml_path) -> None:
    """
    Write an occupancy image as a nav2 map_server map: `<name>.yaml` and `<name>.pgm` beside it.

    Trinary P5 PGM (free 254, occupied 0, unknown 205 as map_saver writes them), image row 0 =
    the top of the map; the YAML names the image relatively.
    """
    yaml_path = Path(yaml_path)
    image_path = yaml_path.with_suffix('.pgm')
    pixels = np.full(image.free.shape, PGM_UNKNOWN, dtype=np.uint8)
    pixels[image.free] = PGM_FREE
    pixels[image.occupied] = PGM_OCCUPIED
    pixels = pixels[::-1]
    header = f'P5\n{pixels.shape[1]} {pixels.shape[0]}\n255\n'.encode('ascii')
    image_path.write_bytes(header + np.ascontiguousarray(pixels).tobytes())
    meta = {
        'image': image_path.name,
        'mode': 'trinary',
        'resolution': float(image.resolution),
        'origin': [float(image.origin[0]), float(image.origin[1]), 0.0],
        'negate': 0,
        'occupied_thresh': DEFAULT_OCCUPIED_THRESH,
        'free_thresh': SAVED_FREE_THRESH,
        REWARD_ZONES_KEY: [[int(x), int(y)] for x, y in image.reward_zones],
    }
    yaml_path.write_text(yaml.safe_dump(meta, default_flow_style=None, sort_keys=False),
                         encoding='utf-8')


def save_map(grid_map: GridMap, yaml_path) -> None:
    """
    Write a GridMap as a nav2 map_server map: `<name>.yaml` and `<name>.pgm` beside it.

    One pixel per cell (free 254, occupied 0); the reward zones go under `reward_zones` as
    [x, y] cells.
    """
    free = np.asarray(grid_map.free_mask, dtype=bool)
    ys, xs = np.nonzero(grid_map.reward_mask)
    save_occupancy(OccupancyImage(free=free, occupied=~free, resolution=grid_map.resolution,
                                  origin=grid_map.origin,
                                  reward_zones=tuple(zip(xs.tolist(), ys.tolist(), strict=True))),
                   yaml_path)
