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
nav2 keep-out filter masks: a raster keep-out zone beside the rectangles.

A mask is a map file of its own (map_files.load_occupancy: its own resolution, origin and
extent); its occupied pixels are the keep-out area, free and unknown pixels are not (nav2's
KeepoutFilter skips unknown). `KeepOutMask` answers what a safety.KeepOutZone answers --
``contains`` and ``hits_segments``, inflated by ``margin`` -- so the bridge, the kinematic model
and the bosdyn adapter guard it through the same safety.keep_out_violation, and its
``blocked_cells`` follow keep_out.py's rule for the planners and the monitor, each occupied
pixel a square zone.

The raster test is conservative: a point counts when its pixel lies within ``margin`` of an
occupied pixel (the pixel, not the point: up to one pixel diagonal more), and a segment when
one of its samples, at most a pixel apart, lies in that area grown by one more pixel ring. So
``blocked_cells`` inflates by the margin plus that slack (`slack_m`), and a plan of coverable
cells passes the bridge's test at any mask resolution.
"""

from collections.abc import Sequence
from dataclasses import dataclass, field
import functools
import math
import os
from pathlib import Path

from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.robots.keep_out import TOUCH_FRACTION
import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class KeepOutMask:
    """
    The occupied pixels of a keep-out mask, inflated by ``margin`` (footprint plus margin).

    ``keep_out`` is bool [row, col] with row 0 at ``origin`` (the map-frame corner of pixel
    (0, 0)), pixels of side ``resolution`` metres.
    """

    keep_out: np.ndarray
    resolution: float
    origin: tuple
    margin: float = 0.0  # m
    name: str = 'keep_out_mask'
    _rasters: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Check the fields; build the inflated point and segment rasters."""
        mask = np.array(self.keep_out, dtype=bool)
        if mask.ndim != 2 or mask.size == 0:
            raise ValueError(f'{self.name}: keep_out must be a non-empty 2-D array, got shape '
                             f'{mask.shape}')
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f'{self.name}: resolution must be > 0, got {self.resolution}')
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f'{self.name}: margin must be >= 0, got {self.margin}')
        mask.setflags(write=False)
        object.__setattr__(self, 'keep_out', mask)
        object.__setattr__(self, 'origin', (float(self.origin[0]), float(self.origin[1])))
        object.__setattr__(self, '_rasters', self._inflate())

    @property
    def slack_m(self) -> float:
        """Return how much farther than ``margin`` the raster test may reach (m)."""
        return 2.0 * math.sqrt(2.0) * self.resolution

    def _inflate(self) -> tuple:
        """Return (points raster, segments raster, corner (x, y)) over the inflated area."""
        rows, cols = np.nonzero(self.keep_out)
        if rows.size == 0:
            return None
        reach = int(math.ceil(self.margin / self.resolution)) + 1  # pixels
        pad = reach + 1
        r0, c0 = rows.min() - pad, cols.min() - pad
        raster = np.zeros((rows.max() - r0 + pad + 1, cols.max() - c0 + pad + 1), dtype=bool)
        raster[rows - r0, cols - c0] = True
        # Pixels whose square lies within the margin of an occupied pixel's square.
        d = np.arange(-reach, reach + 1)
        gap = np.maximum(np.abs(d) - 1, 0)
        disc = np.hypot(gap[:, None], gap[None, :]) * self.resolution <= self.margin + 1e-12
        points = ndimage.binary_dilation(raster, structure=disc)
        segments = ndimage.binary_dilation(points, structure=np.ones((3, 3), dtype=bool))
        corner = np.array([self.origin[0] + c0 * self.resolution,
                           self.origin[1] + r0 * self.resolution])
        return points, segments, corner

    def _lookup(self, raster: np.ndarray, corner: np.ndarray, pts: np.ndarray) -> np.ndarray:
        idx = np.floor((pts - corner) / self.resolution)
        h, w = raster.shape
        ok = (idx[:, 0] >= 0) & (idx[:, 0] < w) & (idx[:, 1] >= 0) & (idx[:, 1] < h)
        out = np.zeros(pts.shape[0], dtype=bool)
        sel = idx[ok].astype(np.int64)
        out[ok] = raster[sel[:, 1], sel[:, 0]]
        return out

    def inside(self, points) -> np.ndarray:
        """Return, per point (N, 2), whether it lies in an occupied pixel (no margin)."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return self._lookup(self.keep_out, np.asarray(self.origin), pts)

    def clearance_m(self, points) -> np.ndarray:
        """
        Return, per point (N, 2), a lower bound of its distance to the occupied pixels (m).

        0 inside one; else the distance to the nearest edge pixel's centre less half a pixel
        diagonal (never more than the true distance). inf for a mask without occupied pixels.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        edge = self.keep_out & ~ndimage.binary_erosion(self.keep_out, border_value=0)
        rows, cols = np.nonzero(edge)
        if rows.size == 0:
            return np.full(pts.shape[0], np.inf)
        centres = (np.column_stack([cols, rows]) + 0.5) * self.resolution + np.asarray(
            self.origin)
        distance, _ = cKDTree(centres).query(pts)
        out = np.maximum(distance - self.resolution * math.sqrt(0.5), 0.0)
        out[self.inside(pts)] = 0.0
        return out

    def contains(self, points) -> np.ndarray:
        """Return, per point (N, 2), whether it lies in the mask or within its margin."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        if self._rasters is None:
            return np.zeros(pts.shape[0], dtype=bool)
        points_raster, _, corner = self._rasters
        return self._lookup(points_raster, corner, pts)

    def hits_segments(self, starts, ends) -> np.ndarray:
        """Return, per segment starts[i] -> ends[i] ((N, 2) each), whether it touches the mask."""
        a = np.atleast_2d(np.asarray(starts, dtype=np.float64))
        b = np.atleast_2d(np.asarray(ends, dtype=np.float64))
        out = np.zeros(a.shape[0], dtype=bool)
        if self._rasters is None:
            return out
        _, raster, corner = self._rasters
        far = corner + np.array(raster.shape[::-1]) * self.resolution
        box = np.nonzero(((np.minimum(a, b) <= far) & (np.maximum(a, b) >= corner)).all(axis=1))[0]
        if box.size == 0:
            return out
        # Clip each segment to the raster's box (slabs); only that part needs samples.
        a, b = a[box], b[box]
        d = b - a
        t0, t1 = np.zeros(a.shape[0]), np.ones(a.shape[0])
        with np.errstate(divide='ignore', invalid='ignore'):
            for axis in (0, 1):
                ta = (corner[axis] - a[:, axis]) / d[:, axis]
                tb = (far[axis] - a[:, axis]) / d[:, axis]
                flat = d[:, axis] == 0
                inside = (a[:, axis] >= corner[axis]) & (a[:, axis] <= far[axis])
                lo = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
                hi = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
                t0, t1 = np.maximum(t0, lo), np.minimum(t1, hi)
        near = np.nonzero(t0 <= t1)[0]
        if near.size == 0:
            return out
        t0, span = t0[near], t1[near] - t0[near]
        counts = np.ceil(np.hypot(d[near, 0], d[near, 1]) * span / self.resolution)
        counts = counts.astype(np.int64) + 1  # samples at most one pixel apart
        seg = np.repeat(np.arange(near.size), counts)
        k = np.arange(seg.size) - np.repeat(np.cumsum(counts) - counts, counts)
        t = t0[seg] + span[seg] * k / np.maximum(counts - 1, 1)[seg]
        pts = a[near][seg] + t[:, None] * d[near][seg]
        hit = self._lookup(raster, corner, pts)
        out[box[near]] = np.bincount(seg[hit], minlength=near.size) > 0
        return out

    def blocked_cells(self, grid_map: GridMap) -> np.ndarray:
        """
        Return bool [row, col]: the cells of `grid_map` the mask blocks (keep_out.py's rule).

        Each occupied pixel is a square zone inflated by ``margin + slack_m``: a cell is blocked
        when a pixel meets the inside of its square, or comes within ``margin + slack_m - half
        a cell`` of it.
        """
        res, origin = float(grid_map.resolution), np.asarray(grid_map.origin, np.float64)
        blocked = np.zeros(grid_map.free_mask.shape, dtype=bool)
        rows, cols = np.nonzero(self.keep_out)
        if rows.size == 0:
            return blocked
        reach = self.margin + self.slack_m - res / 2
        inset = TOUCH_FRACTION * res
        grow = max(reach, 0.0) + inset
        low = np.column_stack([cols, rows]) * self.resolution + np.asarray(self.origin)
        high = low + self.resolution
        first = np.floor((low - grow - origin) / res).astype(np.int64)
        last = np.floor((high + grow - origin) / res).astype(np.int64)
        size = np.array([grid_map.width, grid_map.height])
        keep = ((last >= 0) & (first < size)).all(axis=1)
        low, high, first, last = low[keep], high[keep], first[keep], last[keep]
        spans = (last - first).max(axis=0, initial=0) + 1
        for dx in range(int(spans[0])):
            for dy in range(int(spans[1])):
                cell = first + (dx, dy)
                ok = ((cell <= last) & (cell >= 0) & (cell < size)).all(axis=1)
                c_low = cell * res + origin
                c_high = c_low + res
                meets = ((low < c_high - inset) & (high > c_low + inset)).all(axis=1)
                if reach >= -inset:
                    gap = np.maximum(np.maximum(c_low - high, low - c_high), 0.0)
                    meets |= np.hypot(gap[:, 0], gap[:, 1]) <= max(reach, 0.0) + 1e-12
                hit = cell[ok & meets]
                blocked[hit[:, 1], hit[:, 0]] = True
        return blocked


@functools.lru_cache(maxsize=8)
def _load(path: str, stamp: tuple, margin: float) -> KeepOutMask:
    """Load the mask at `path` (`stamp`: its size and mtime, so an edited file loads anew)."""
    del stamp
    image = map_files.load_occupancy(path)
    return KeepOutMask(image.occupied, image.resolution, image.origin, margin,
                       name=f'keep_out_mask {Path(path).name}')


def load_keepout_mask(yaml_path, margin: float) -> KeepOutMask:
    """
    Load a nav2 keepout filter mask (a map_server YAML + image); ValueError if unreadable.

    Occupied pixels are the keep-out area (load_occupancy's trinary rule); ``margin`` (m)
    inflates it as keep_out_margin_m inflates the rectangles.
    """
    path = os.path.abspath(os.fspath(yaml_path))
    try:
        info = os.stat(path)
        stamp = (info.st_size, info.st_mtime_ns)
    except OSError:
        stamp = ()
    return _load(path, stamp, float(margin))


def keep_out_zones(rectangles: str, mask_yaml: str, margin: float) -> list:
    """
    Return every keep-out zone a node guards: the rectangles, then the mask (if a path is given).

    `rectangles` is the keep_out_zones parameter (safety.parse_keep_out_zones), `mask_yaml`
    the keep_out_mask parameter (empty: none); one margin for both. ValueError if either is bad.
    """
    zones: Sequence = safety.parse_keep_out_zones(rectangles, margin)
    if mask_yaml:
        try:
            zones = [*zones, load_keepout_mask(mask_yaml, margin)]
        except ValueError as exc:
            raise ValueError(f'keep_out_mask: {exc}') from None
    return list(zones)
