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
The generalised Hilbert curve of any rectangle, and the jumps of a cell order.

Cells are ``(N, 2)`` integer arrays of ``(x, y)``, ``x`` the column and ``y`` the row.
"""

import functools
from typing import Optional

from hilbert_coverage_ros.core.grid import Borders
import numpy as np


@functools.lru_cache(maxsize=256)
def _gilbert_block(major: int, minor: int) -> np.ndarray:
    """
    Return the generalised Hilbert curve of a block in the block's own frame.

    The block spans ``u`` in ``0..major-1`` along its major axis and ``v`` in ``0..minor-1``
    along its minor axis; the curve starts at ``(0, 0)`` and ends at ``(major - 1, 0)``, except
    for an odd major side with a minor side of 2, where it ends at ``(major - 2, 0)``. Blocks are
    split in halves, moving a split by one cell where a half would be odd, and each sub-block
    curve depends only on its size, so it is computed once and placed by translation,
    reflection and transposition.
    """
    if minor == 1 or major == 1:
        steps = np.arange(major * minor, dtype=np.int64)
        block = np.zeros((major * minor, 2), dtype=np.int64)
        block[:, 0 if minor == 1 else 1] = steps
    elif 2 * major > 3 * minor:
        # A long block: two halves side by side along the major axis.
        half = major // 2
        if half % 2 and major > 2:
            half += 1
        rest = _gilbert_block(major - half, minor) + (half, 0)
        block = np.concatenate([_gilbert_block(half, minor), rest])
    else:
        # Up the minor axis in the first major half, along the whole upper part, then back down
        # in the second major half.
        half_major = major // 2
        half_minor = minor // 2
        if half_minor % 2 and minor > 2:
            half_minor += 1
        first = _gilbert_block(half_minor, half_major)[:, ::-1]
        second = _gilbert_block(major, minor - half_minor) + (0, half_minor)
        third = _gilbert_block(half_minor, major - half_major)[:, ::-1]
        third = (major - 1, half_minor - 1) - third
        block = np.concatenate([first, second, third])
    block.setflags(write=False)
    return block


def _check_side(name: str, value) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f'{name} must be a positive integer, got {value!r}')
    if value < 1:
        raise ValueError(f'{name} must be >= 1, got {value}')
    return int(value)


@functools.lru_cache(maxsize=64)
def _curve(width: int, height: int) -> np.ndarray:
    if width >= height:
        cells = _gilbert_block(width, height)
    else:
        cells = np.ascontiguousarray(_gilbert_block(height, width)[:, ::-1])
        cells.setflags(write=False)
    return cells


def curve(width: int, height: int) -> np.ndarray:
    """
    Return every cell of a ``width`` x ``height`` rectangle in generalised Hilbert order.

    The result is a read-only ``(width * height, 2)`` int64 array of ``(x, y)`` that starts at
    ``(0, 0)`` and runs along the longer side ("gilbert" construction: recursive halving that moves
    a split by one cell instead of leaving an odd half). For a square of side ``2**k`` it is
    exactly the order of ``core.hilbert.index_to_xy``. Consecutive cells are 4-adjacent,
    except for a single diagonal step when the longer side is odd and the shorter side even and
    at least 4: the curve then runs from corner to corner of the longer side, and a parity
    argument shows that no 4-adjacent path of an even number of cells joins two cells of the
    same colour of the chessboard. With a shorter side of 2 the curve ends one cell early and
    has no diagonal; squares and all other parities have none.

    Raises
    ------
    ValueError
        ``width`` or ``height`` is not an integer >= 1.

    """
    return _curve(_check_side('width', width), _check_side('height', height))


def count_jumps(cells: np.ndarray, borders: Optional[Borders] = None) -> int:
    """
    Return how many consecutive pairs of ``cells`` ((N, 2) integers) are not 4-adjacent.

    With ``borders`` (``core.grid.Borders``), 4-adjacent cells across a closed border (a wall
    between two free cells of a coarsened map) count as a jump too.

    Raises
    ------
    ValueError
        ``cells`` is not an (N, 2) integer array.

    """
    cells = np.asarray(cells)
    if cells.ndim != 2 or cells.shape[1] != 2 or cells.dtype.kind not in 'iu':
        raise ValueError(
            f'cells must be an (N, 2) integer array, got shape {cells.shape} dtype {cells.dtype}')
    cells = cells.astype(np.int64)
    steps = np.abs(np.diff(cells, axis=0)).sum(axis=1)
    jumps = steps != 1
    if borders is not None and len(cells) > 1:
        a, b = cells[:-1], cells[1:]
        low = np.minimum(a, b)
        east = (steps == 1) & (a[:, 1] == b[:, 1])
        north = (steps == 1) & (a[:, 0] == b[:, 0])
        jumps[east] |= ~borders.east[low[east, 1], low[east, 0]]
        jumps[north] |= ~borders.north[low[north, 1], low[north, 0]]
    return int(np.count_nonzero(jumps))


def reduce_jumps(order: np.ndarray, width: int,
                 borders: Optional[Borders] = None) -> np.ndarray:
    """
    Re-order cells (flat ids ``y * width + x``) by local moves while a move removes jumps.

    With ``borders`` (``core.grid.Borders``) only the open borders join 4-neighbours: a step
    through a wall is a jump like any other, and the moves below step only through doors.

    Two kinds of move are tried at each jump ``A -> B`` (positions ``a``, ``a + 1``):

    - a *reversal* of ``seq[e1 + 1 : e2 + 1]``, which replaces the steps ``(e1, e1 + 1)`` and
      ``(e2, e2 + 1)`` by ``(e1, e2)`` and ``(e1 + 1, e2 + 1)`` (one of them is missing at the
      ends of the order), with ``A`` or ``B`` stepping onto a free 4-neighbour;
    - a *transfer* of a segment ``seq[i : j + 1]``, forwards or reversed, into the jump, with
      the cells on either side of the segment joined where it was. Candidates are segments that
      run from a neighbour of ``A`` to a neighbour of ``B``, and segments with one end next to
      ``A`` or ``B`` whose flanking cells are 4-adjacent (so taking them out closes a step).

    A move is accepted when it removes a jump or, keeping the number of jumps, shortens their
    total Manhattan length (shorter jumps are shorter detours, and leave moves that remove jumps
    later). The best move (then the one touching the fewest positions, then the first) is applied
    and passes repeat until no move is accepted. Each accepted move lowers (jumps, total length)
    lexicographically, so this terminates with no more jumps than at the start; everything is
    deterministic.
    """
    seq = order.tolist()
    n = len(seq)
    size = int(order.max()) + 1 + width
    # A move changes at most three steps, each shorter than width + height, so a jump always
    # outweighs any change of length.
    jump_weight = 4 * (width + size // width + 1)
    position = [-1] * size
    for p, cell in enumerate(seq):
        position[cell] = p
    col = [cell % width for cell in range(size)]
    row = [cell // width for cell in range(size)]

    def joined(ci: int, cj: int) -> bool:
        # Whether 4-neighbours ci and cj share an open border (every one without `borders`).
        if borders is None:
            return True
        lo = min(ci, cj)
        if row[ci] == row[cj]:
            return bool(borders.east[row[lo], col[lo]])
        return bool(borders.north[row[lo], col[lo]])

    # The free 4-neighbours of each cell never change; only their positions do.
    neighbours = {}
    for cell in seq:
        candidates = [cell - width, cell + width]
        if col[cell] > 0:
            candidates.append(cell - 1)
        if col[cell] + 1 < width:
            candidates.append(cell + 1)
        neighbours[cell] = [c for c in candidates
                            if 0 <= c < size and position[c] >= 0 and joined(cell, c)]

    def apart(i: int, j: int) -> int:
        # Cost of the step between positions i and j: 0 when 4-adjacent (or when one end is
        # outside the order), else jump_weight plus its Manhattan length.
        if i < 0 or j >= n:
            return 0
        ci, cj = seq[i], seq[j]
        length = abs(col[ci] - col[cj]) + abs(row[ci] - row[cj])
        return 0 if length == 1 and joined(ci, cj) else jump_weight + length

    def neighbour_positions(cell: int) -> list:
        return [position[c] for c in neighbours[cell]]

    def neighbour_positions_at(i: int) -> list:
        return [position[c] for c in neighbours[seq[i]]] if 0 <= i < n else []

    def best_move(a: int):
        near_a = neighbour_positions(seq[a])
        near_b = neighbour_positions(seq[a + 1])
        best = None
        reversals = [(a, p) if p > a else (p, a) for p in near_a]
        reversals += [(a, p - 1) if p > a else (p - 1, a) for p in near_b]
        for e1, e2 in reversals:
            if e2 - e1 < 2:
                continue
            gain = (apart(e1, e1 + 1) + apart(e2, e2 + 1)
                    - apart(e1, e2) - apart(e1 + 1, e2 + 1))
            rank = (-gain, e2 - e1)
            if gain > 0 and (best is None or rank < best[0]):
                best = (rank, 'reverse', e1, e2)
        # Transfers (i, j, flipped) of seq[i : j + 1]: both ends next to A and B, or one end
        # next to A or B and the cells around the segment next to each other.
        transfers = [(i, j, False) for i in near_a for j in near_b]
        transfers += [(i, j, True) for i in near_b for j in near_a]
        for i in near_a:
            transfers += [(i, p - 1, False) for p in neighbour_positions_at(i - 1)]
            transfers += [(p + 1, i, True) for p in neighbour_positions_at(i + 1)]
        for j in near_b:
            transfers += [(p + 1, j, False) for p in neighbour_positions_at(j + 1)]
            transfers += [(j, p - 1, True) for p in neighbour_positions_at(j - 1)]
        jump_cost = apart(a, a + 1)
        for i, j, flipped in transfers:
            if j < i or not (j < a or i > a + 1):
                continue
            gain = jump_cost + apart(i - 1, i) + apart(j, j + 1) - apart(i - 1, j + 1)
            if flipped:
                gain -= apart(a, j) + apart(i, a + 1)
            else:
                gain -= apart(a, i) + apart(j, a + 1)
            rank = (-gain, max(j, a) - min(i, a))
            if gain > 0 and (best is None or rank < best[0]):
                best = (rank, 'transfer', i, j, flipped)
        return best

    moves = 0
    failed_after = {}  # jump position -> number of moves made when no move fixed it
    improved = True
    while improved:
        improved = False
        ids = np.asarray(seq)
        steps = np.abs(np.diff(ids % width)) + np.abs(np.diff(ids // width))
        walls = [] if borders is None else [a for a in np.flatnonzero(steps == 1).tolist()
                                            if not joined(seq[a], seq[a + 1])]
        for a in sorted(np.flatnonzero(steps != 1).tolist() + walls):
            if failed_after.get(a) == moves or not apart(a, a + 1):
                continue
            move = best_move(a)
            if move is None:
                failed_after[a] = moves
                continue
            moves += 1
            if move[1] == 'reverse':
                _, _, e1, e2 = move
                lo, hi = e1 + 1, e2 + 1
                seq[lo:hi] = seq[lo:hi][::-1]
            else:
                _, _, i, j, flipped = move
                segment = seq[i:j + 1][::-1] if flipped else seq[i:j + 1]
                if j < a:
                    lo, hi = i, a + 1
                    seq[lo:hi] = seq[j + 1:a + 1] + segment
                else:
                    lo, hi = a + 1, j + 1
                    seq[lo:hi] = segment + seq[a + 1:i]
            for t in range(lo, hi):
                position[seq[t]] = t
            improved = True
    return np.asarray(seq, dtype=np.int64)
