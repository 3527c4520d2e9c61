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

"""The fixed maps of ``rl.train --map`` and ``rl.evaluate --map``: floor plans as grids."""

from pathlib import Path
from typing import Optional

from hilbert_coverage_ros.core.coarsen import CoarsenSettings, load_coverage_map
from hilbert_coverage_ros.core.grid import check_resolution, GridMap
from hilbert_coverage_ros.env.config import EnvConfig
from hilbert_coverage_ros.rl.vec import CoverageVecEnv
import numpy as np

CELL_SIZE_M = CoarsenSettings.cell_size_m  # the coverage cell a fine floor plan is coarsened to


def load_floor_plan(yaml_path, cell_size_m: float = CELL_SIZE_M) -> GridMap:
    """
    Return a nav2 map file as a coverage grid of `cell_size_m` cells (`coarsen.load_coverage_map`).

    A fine map (a SLAM map) is coarsened, the other thresholds at `CoarsenSettings`' Spot
    defaults, its closed borders included; a map at the cell size or coarser is taken as it is.
    """
    path = Path(yaml_path)
    if not path.is_file():
        raise ValueError(f'--map: no map file {str(path)!r}')
    settings = CoarsenSettings(cell_size_m=check_resolution(cell_size_m, '--cell-size'))
    return load_coverage_map(path, settings)


def map_copies(envs: int, fraction: Optional[float]) -> int:
    """Return how many of `envs` copies train on the fixed maps: round(P * envs), >= 1 (P = 1)."""
    fraction = 1.0 if fraction is None else float(fraction)
    return min(int(envs), max(1, round(fraction * int(envs))))


def floor_plan_env(config: EnvConfig, maps: list, copies: int, seed: int) -> CoverageVecEnv:
    """Return `copies` training envs cycling through `maps` (padded to one shape, `pad_maps`)."""
    padded = pad_maps(maps)
    height, width = padded[0].free_mask.shape
    return CoverageVecEnv(config.replace(width=width, height=height), copies, seed=seed,
                          maps=padded)


def pad_maps(maps: list) -> list:
    """
    Return `maps` padded with obstacle cells to their common (largest) shape, at the top right.

    Padding adds no free cell, so coverage, the Hilbert order's cells and the borders between
    free cells are those of the map (its open_east / open_north are carried over).
    """
    height = max(m.free_mask.shape[0] for m in maps)
    width = max(m.free_mask.shape[1] for m in maps)
    return [_pad(m, height, width) for m in maps]


def _pad(grid_map: GridMap, height: int, width: int) -> GridMap:
    rows, cols = grid_map.free_mask.shape
    if (rows, cols) == (height, width):
        return grid_map

    def grow(array, shape):
        if array is None:
            return None
        out = np.zeros(shape, dtype=bool)
        out[:array.shape[0], :array.shape[1]] = array
        return out

    return GridMap(free_mask=grow(grid_map.free_mask, (height, width)),
                   reward_mask=grow(grid_map.reward_mask, (height, width)),
                   resolution=grid_map.resolution, origin=grid_map.origin,
                   open_east=grow(grid_map.open_east, (height, width - 1)),
                   open_north=grow(grid_map.open_north, (height - 1, width)))
