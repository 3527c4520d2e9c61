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

from pathlib import Path

from hilbert_coverage_ros.core.grid import check_coordinate, check_resolution, GridMap
from matplotlib import image as mpl_image
import numpy as np
import yaml

# Map-file conventions (nav2 map_server, trinary mode).
PGM_FREE = 254  # pixel value map_saver writes for free cells
PGM_OCCUPIED = 0  # pixel value for occupied cells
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


def load_map(yaml_path) -> GridMap:
    """
    Load a nav2 map_server map (YAML + image) as a GridMap.

    Follows map_server's trinary rule: with shade = pixel / maxval, occupancy
    p = shade if negate else 1 - shade; p > occupied_thresh is occupied, p < free_thresh free,
    anything else unknown, and unknown counts as not free. The image's first row is the top
    of the map (largest y), so it becomes our last row. Images other than PGM are read with
    matplotlib (PNG). Reward zones come from the optional `reward_zones` key, a list of
    [x, y] cells (nav2 ignores the key). A non-zero origin yaw is rejected.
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
        raise ValueError(f'{yaml_path}: origin yaw must be 0, got {origin[2]!r}')
    mode = str(meta.get('mode', 'trinary'))
    if mode not in ('trinary', 'scale', 'raw'):
        raise ValueError(f'{yaml_path}: mode must be trinary, scale or raw, got {mode!r}')
    negate = bool(int(meta.get('negate', 0)))
    occupied_thresh = float(meta.get('occupied_thresh', DEFAULT_OCCUPIED_THRESH))
    free_thresh = float(meta.get('free_thresh', DEFAULT_FREE_THRESH))
    if not 0.0 <= free_thresh <= occupied_thresh <= 1.0:
        raise ValueError(f'{yaml_path}: need 0 <= free_thresh <= occupied_thresh <= 1, got '
                         f'{free_thresh!r}, {occupied_thresh!r}')
    image_path = Path(str(meta['image']))
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    if not image_path.is_file():
        raise MapFileNotFoundError(f'{yaml_path}: map image {str(image_path)!r} does not exist')
    if image_path.suffix.lower() == '.pgm':
        shade = _read_pgm(image_path)
    else:
        try:
            pixels = np.asarray(mpl_image.imread(str(image_path)), dtype=np.float64)
        except (OSError, ValueError, SyntaxError) as exc:
            raise ValueError(f'{image_path}: unreadable image ({exc})') from exc
        if pixels.max(initial=0.0) > 1.0:
            pixels = pixels / 255.0
        shade = pixels[..., :3].mean(axis=-1) if pixels.ndim == 3 else pixels
    if mode == 'raw':
        free_rows = (shade * 255.0).round() == 0
    else:
        occupancy = shade if negate else 1.0 - shade
        free_rows = occupancy < free_thresh
    free = np.ascontiguousarray(free_rows[::-1])
    if not free.any():
        raise ValueError(f'{yaml_path}: the map has no free cell')
    reward = np.zeros_like(free)
    for cell in meta.get(REWARD_ZONES_KEY) or []:
        x, y = (int(v) for v in cell)
        if not (0 <= x < free.shape[1] and 0 <= y < free.shape[0]) or not free[y, x]:
            raise ValueError(f'{yaml_path}: reward zone {[x, y]} is not a free cell')
        reward[y, x] = True
    return GridMap(free_mask=free, reward_mask=reward, resolution=resolution,
                   origin=(float(origin[0]), float(origin[1])))


def save_map(grid_map: GridMap, yaml_path) -> None:
    """
    Write a GridMap as a nav2 map_server map: `<name>.yaml` and `<name>.pgm` beside it.

    Trinary P5 PGM (free 254, occupied 0), image row 0 = top of the map; the YAML names the
    image relatively and lists the reward zones under `reward_zones` as [x, y] cells.
    """
    yaml_path = Path(yaml_path)
    image_path = yaml_path.with_suffix('.pgm')
    free = np.asarray(grid_map.free_mask, dtype=bool)
    pixels = np.where(free[::-1], PGM_FREE, PGM_OCCUPIED).astype(np.uint8)
    header = f'P5\n{free.shape[1]} {free.shape[0]}\n255\n'.encode('ascii')
    image_path.write_bytes(header + pixels.tobytes())
    ys, xs = np.nonzero(grid_map.reward_mask)
    meta = {
        'image': image_path.name,
        'mode': 'trinary',
        'resolution': float(grid_map.resolution),
        'origin': [float(grid_map.origin[0]), float(grid_map.origin[1]), 0.0],
        'negate': 0,
        'occupied_thresh': DEFAULT_OCCUPIED_THRESH,
        'free_thresh': DEFAULT_FREE_THRESH,
        REWARD_ZONES_KEY: [[int(x), int(y)] for x, y in zip(xs, ys, strict=True)],
    }
    yaml_path.write_text(yaml.safe_dump(meta, default_flow_style=None, sort_keys=False),
                         encoding='utf-8')
