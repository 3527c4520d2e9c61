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

"""The free cells of a map in an obstacle-aware generalised Hilbert order (``HilbertIndexer``)."""

from typing import Optional, Union

from hilbert_coverage_ros.core.curve import count_jumps, curve, reduce_jumps
from hilbert_coverage_ros.core.grid import Borders
from hilbert_coverage_ros.core.hilbert import check_integers, IntOrArray
import numpy as np


class HilbertIndexer:
    """
    The free cells of a map in an obstacle-aware generalised Hilbert order.

    The order starts from :func:`curve` over the whole map with obstacle cells dropped; every
    obstacle that cuts the curve leaves a *jump* (consecutive free cells that are not
    4-adjacent, or adjacent across a closed border). Local moves then re-order the cells around
    the obstacles (the paper's "reindex around occlusions"): segment reversals and segment
    transfers, each accepted only when it removes a jump or, with as many jumps, shortens them,
    until none is. Jumps that
    remain are ones these local moves cannot remove (dead-end cells, separate free regions,
    detours that need a longer rearrangement).

    Attributes
    ----------
    free_mask
        read-only bool ``[row, col]`` grid, True where free.
    cells
        read-only ``(F, 2)`` int64 ``(x, y)`` free cells in order.
    rank
        read-only int64 grid shaped like ``free_mask``: each free cell's position in
        ``cells``, -1 on obstacles.
    jumps_before
        jumps of the curve over the whole map with obstacle cells dropped.
    jumps_after
        jumps of ``cells``, never more than ``jumps_before``.

    """

    def __init__(self, free_mask: np.ndarray, borders: Optional[Borders] = None) -> None:
        """
        Order the free cells of ``free_mask`` (bool ``[row, col]``, True where free).

        With ``borders`` (``GridMap.borders``) the order steps only through open borders: a
        wall between two free cells of a coarsened floor plan is a jump to reorder around,
        like an obstacle cell. Without, every border between two free cells is open.

        Raises
        ------
        ValueError
            the mask is not a non-empty 2-D boolean array, or it has no free cell.

        """
        mask = np.asarray(free_mask)
        if mask.dtype != np.bool_:
            raise ValueError(f'free_mask must be a boolean array, got dtype {mask.dtype}')
        if mask.ndim != 2 or mask.size == 0:
            raise ValueError(f'free_mask must be a non-empty 2-D [row, col] array, '
                             f'got shape {mask.shape}')
        if not mask.any():
            raise ValueError('free_mask has no free cell')
        height, width = mask.shape
        self.free_mask = mask.copy()
        self.free_mask.setflags(write=False)
        full = curve(width, height)
        plain = full[mask[full[:, 1], full[:, 0]]]
        self.jumps_before = count_jumps(plain, borders)
        ordered = reduce_jumps(plain[:, 1] * width + plain[:, 0], width, borders)
        self.cells = np.stack([ordered % width, ordered // width], axis=1)
        self.cells.setflags(write=False)
        self.jumps_after = count_jumps(self.cells, borders)
        rank = np.full(mask.shape, -1, dtype=np.int64)
        rank[self.cells[:, 1], self.cells[:, 0]] = np.arange(len(self.cells))
        rank.setflags(write=False)
        self.rank = rank

    @property
    def width(self) -> int:
        """Return the number of columns of the map."""
        return int(self.free_mask.shape[1])

    @property
    def height(self) -> int:
        """Return the number of rows of the map."""
        return int(self.free_mask.shape[0])

    def __len__(self) -> int:
        """Return the number of free cells."""
        return len(self.cells)

    def _ranks(self, x, y) -> np.ndarray:
        xs = check_integers('x', x, self.width - 1)
        ys = check_integers('y', y, self.height - 1)
        ranks = self.rank[ys, xs]
        if np.any(ranks < 0):
            xs, ys, ranks = (a.ravel() for a in np.broadcast_arrays(xs, ys, ranks))
            bad = np.flatnonzero(ranks < 0)[0]
            raise ValueError(f'cell (x={xs[bad]}, y={ys[bad]}) is an obstacle, not a free cell')
        return ranks

    def index(self, x: IntOrArray, y: IntOrArray) -> Union[float, np.ndarray]:
        """
        Return the normalised position of free cells ``(x, y)`` in the order, in [0, 1].

        The position ``rank / (F - 1)`` for ``F`` free cells (0.0 when ``F == 1``). ``x`` and
        ``y`` are integers (a float is returned) or integer arrays of broadcastable shapes (a
        float64 array is returned).

        Raises
        ------
        ValueError
            ``x``/``y`` are not integers, lie outside the map, or name an obstacle.

        """
        ranks = self._ranks(x, y)
        values = ranks / max(len(self.cells) - 1, 1)
        return float(values) if np.ndim(values) == 0 else values

    def next_cell(self, x: int, y: int) -> Optional[tuple[int, int]]:
        """
        Return the free cell ``(x, y)`` that follows cell ``(x, y)`` in the order.

        Returns None at the last cell of the order (the order does not wrap around).

        Raises
        ------
        ValueError
            ``x``/``y`` are not integers, lie outside the map, or name an obstacle.

        """
        if np.ndim(x) or np.ndim(y):
            raise ValueError(f'next_cell takes one cell, got x={x!r}, y={y!r}')
        rank = int(self._ranks(x, y))
        if rank + 1 == len(self.cells):
            return None
        nx, ny = self.cells[rank + 1]
        return int(nx), int(ny)
