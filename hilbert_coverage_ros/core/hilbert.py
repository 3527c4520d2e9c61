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
Hilbert indexing of grid cells: power-of-two squares, any rectangle, obstacle-aware orders.

Coordinates follow the package convention: ``x`` is the column and ``y`` the row of a
``[row, col]`` grid; cells are ``(N, 2)`` integer arrays of ``(x, y)``.
"""

import functools
from typing import Optional, Union

import numpy as np

MIN_ORDER = 1
MAX_ORDER = 16

IntOrArray = Union[int, np.ndarray]

# Orientation states of a sub-square, as a code in 0..3: bit 0 transposes (swaps x and y), bit 1
# complements both coordinates. The four transforms form the Klein four-group, so composing two
# states is the XOR of their codes. Following the classic xy2d/d2xy, quadrant (0, 0) of a square
# is transposed, quadrant (1, 0) is anti-transposed (code 3) and the upper quadrants keep the
# orientation of the parent.
_TRANSPOSE = 1
_QUADRANT_DIGIT = ((0, 1), (3, 2))  # [local x bit][local y bit] -> base-4 curve digit


@functools.cache
def _chunk_tables(bits: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return lookup tables that advance the curve by ``bits`` levels in one step.

    Keys are ``state << 2b | chunk`` with ``b = bits``: for the encoder the chunk is
    ``x_bits << b | y_bits``, for the decoder it is the ``2b`` bits of curve index. Entries hold
    the next state in bits ``2b..2b+1`` (so they can be OR-ed into the next key unchanged) and
    below that the output chunk: the index bits (encoder), or ``x_bits << (32 + b) | y_bits << b``
    (decoder, first step) and ``x_bits << 32 | y_bits`` (decoder, second step), so that both
    coordinates accumulate in one int64.
    """
    n = 1 << (2 * bits)
    mask = (1 << bits) - 1
    start = np.repeat(np.arange(4, dtype=np.int64), n)
    chunk = np.tile(np.arange(n, dtype=np.int64), 4)
    xs = chunk >> bits
    ys = chunk & mask
    state = start.copy()
    digits = np.zeros_like(state)
    digit_of = np.array(_QUADRANT_DIGIT, dtype=np.int64)
    for level in range(bits - 1, -1, -1):
        rx = (xs >> level) & 1
        ry = (ys >> level) & 1
        swapped = (state & _TRANSPOSE).astype(bool)
        flip = state >> 1
        lx = np.where(swapped, ry, rx) ^ flip
        ly = np.where(swapped, rx, ry) ^ flip
        digits = (digits << 2) | digit_of[lx, ly]
        # Lower quadrants re-orient the sub-square: (0, 0) transposes, (1, 0) anti-transposes.
        state ^= np.where(ly == 1, 0, np.where(lx == 1, 3, _TRANSPOSE))
    next_state = state << (2 * bits)
    encode = np.empty(4 * n, dtype=np.int64)
    encode[(start << (2 * bits)) | chunk] = next_state | digits
    decode_first = np.empty(4 * n, dtype=np.int64)
    decode_last = np.empty(4 * n, dtype=np.int64)
    decode_keys = (start << (2 * bits)) | digits
    decode_first[decode_keys] = next_state | (xs << (32 + bits)) | (ys << bits)
    decode_last[decode_keys] = (xs << 32) | ys
    for table in (encode, decode_first, decode_last):
        table.setflags(write=False)
    return encode, decode_first, decode_last


def _check_order(order) -> int:
    if isinstance(order, (bool, np.bool_)) or not isinstance(order, (int, np.integer)):
        raise ValueError(f'order must be an integer in {MIN_ORDER}..{MAX_ORDER}, got {order!r}')
    if not MIN_ORDER <= order <= MAX_ORDER:
        raise ValueError(f'order must be in {MIN_ORDER}..{MAX_ORDER}, got {order}')
    return int(order)


def _check_integers(name: str, value, upper: int) -> np.ndarray:
    """Return ``value`` as an int64 array after checking it is integral and in ``0..upper``."""
    array = np.asarray(value)
    if array.dtype.kind not in 'iu':
        raise ValueError(f'{name} must be integers, got dtype {array.dtype}')
    if array.size:
        # One reduction checks both bounds: negative values wrap to huge unsigned ones.
        unsigned = array.view(np.dtype(f'u{array.itemsize}'))
        if int(unsigned.max()) > upper:
            low, high = int(array.min()), int(array.max())
            bad = low if low < 0 else high
            raise ValueError(f'{name} must be in 0..{upper}, got {bad}')
    return array.astype(np.int64, copy=False)


def _is_scalar(value) -> bool:
    return np.ndim(value) == 0


def xy_to_index(x: IntOrArray, y: IntOrArray, order: int) -> IntOrArray:
    """
    Return the Hilbert index of cells ``(x, y)`` in a square of side ``2**order``.

    The orientation is that of the classic ``xy2d`` (and of the ``hilbertcurve`` package with
    ``p=order, n=2`` and points ``[x, y]``): index 0 is ``(0, 0)`` and the last index is
    ``(2**order - 1, 0)``. ``x`` and ``y`` are integer arrays of broadcastable shapes (an int64
    array of the broadcast shape is returned) or plain integers (an int is returned).

    Raises
    ------
    ValueError
        ``order`` is not in 1..16, or ``x``/``y`` are not integers or lie outside
        ``0..2**order - 1``.

    """
    order = _check_order(order)
    side_max = (1 << order) - 1
    scalar = _is_scalar(x) and _is_scalar(y)
    xs = _check_integers('x', x, side_max)
    ys = _check_integers('y', y, side_max)
    if xs.shape != ys.shape:
        xs, ys = np.broadcast_arrays(xs, ys)
    if scalar:
        xs, ys = xs.reshape(1), ys.reshape(1)
    index = _encode(xs, ys, order)
    return int(index[0]) if scalar else index


def _encode(xs: np.ndarray, ys: np.ndarray, order: int) -> np.ndarray:
    # The bits are processed in two chunks of b = ceil(order / 2) bits from the top. For odd
    # orders the square is padded to side 2**(2b); the padding level is quadrant (0, 0), which
    # transposes, so the walk starts transposed to cancel it.
    bits = (order + 1) // 2
    table = _chunk_tables(bits)[0]
    low = (1 << bits) - 1
    index_mask = (1 << (2 * bits)) - 1
    key = xs & ~low
    key |= ys >> bits
    if order & 1:
        key |= _TRANSPOSE << (2 * bits)
    first = table[key]
    np.bitwise_and(xs, low, out=key)
    key <<= bits
    key |= ys & low
    key |= first & ~index_mask
    index = table[key]
    index &= index_mask
    first &= index_mask
    first <<= 2 * bits
    index |= first
    return index


def index_to_xy(d: IntOrArray, order: int) -> tuple[IntOrArray, IntOrArray]:
    """
    Return the cells ``(x, y)`` at Hilbert indices ``d`` in a square of side ``2**order``.

    The inverse of :func:`xy_to_index` (classic ``d2xy`` orientation). ``d`` is an integer array
    (two int64 arrays of its shape are returned) or a plain integer (two ints are returned).

    Raises
    ------
    ValueError
        ``order`` is not in 1..16, or ``d`` is not integer or lies outside
        ``0..4**order - 1``.

    """
    order = _check_order(order)
    scalar = _is_scalar(d)
    ds = _check_integers('d', d, (1 << (2 * order)) - 1)
    if scalar:
        ds = ds.reshape(1)
    xs, ys = _decode(ds, order)
    if scalar:
        return int(xs[0]), int(ys[0])
    return xs, ys


def _decode(ds: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    bits = (order + 1) // 2
    _, first_table, last_table = _chunk_tables(bits)
    index_mask = (1 << (2 * bits)) - 1
    state_mask = 3 << (2 * bits)
    key = ds >> (2 * bits)
    if order & 1:
        key |= _TRANSPOSE << (2 * bits)
    packed = first_table[key]
    np.bitwise_and(ds, index_mask, out=key)
    state = packed & state_mask
    key |= state
    packed ^= state
    packed |= last_table[key]
    xs = packed >> 32
    packed &= 0xFFFFFFFF
    return xs, packed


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
    exactly the order of :func:`index_to_xy`. Consecutive cells are 4-adjacent, except for a
    single diagonal step when the longer side is odd and the shorter side even and at least 4:
    the curve then runs from corner to corner of the longer side, and a parity argument shows
    that no 4-adjacent path of an even number of cells joins two cells of the same colour of
    the chessboard. With a shorter side of 2 the curve ends one cell early and has no diagonal;
    squares and all other parities have none.

    Raises
    ------
    ValueError
        ``width`` or ``height`` is not an integer >= 1.

    """
    return _curve(_check_side('width', width), _check_side('height', height))


def count_jumps(cells: np.ndarray) -> int:
    """
    Return how many consecutive pairs of ``cells`` ((N, 2) integers) are not 4-adjacent.

    Raises
    ------
    ValueError
        ``cells`` is not an (N, 2) integer array.

    """
    cells = np.asarray(cells)
    if cells.ndim != 2 or cells.shape[1] != 2 or cells.dtype.kind not in 'iu':
        raise ValueError(
            f'cells must be an (N, 2) integer array, got shape {cells.shape} dtype {cells.dtype}')
    steps = np.abs(np.diff(cells.astype(np.int64), axis=0)).sum(axis=1)
    return int(np.count_nonzero(steps != 1))


def _reduce_jumps(order: np.ndarray, width: int) -> np.ndarray:
    """
    Re-order cells (flat ids ``y * width + x``) by local moves while a move removes jumps.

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
    # The free 4-neighbours of each cell never change; only their positions do.
    neighbours = {}
    for cell in seq:
        candidates = [cell - width, cell + width]
        if col[cell] > 0:
            candidates.append(cell - 1)
        if col[cell] + 1 < width:
            candidates.append(cell + 1)
        neighbours[cell] = [c for c in candidates if 0 <= c < size and position[c] >= 0]

    def apart(i: int, j: int) -> int:
        # Cost of the step between positions i and j: 0 when 4-adjacent (or when one end is
        # outside the order), else jump_weight plus its Manhattan length.
        if i < 0 or j >= n:
            return 0
        ci, cj = seq[i], seq[j]
        length = abs(col[ci] - col[cj]) + abs(row[ci] - row[cj])
        return 0 if length == 1 else jump_weight + length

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
        for a in np.flatnonzero(steps != 1).tolist():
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


class HilbertIndexer:
    """
    The free cells of a map in an obstacle-aware generalised Hilbert order.

    The order starts from :func:`curve` over the whole map with obstacle cells dropped; every
    obstacle that cuts the curve leaves a *jump* (consecutive free cells that are not
    4-adjacent). Local moves then re-order the cells around the obstacles (the
    paper's "reindex around occlusions"): segment reversals and segment transfers, each accepted
    only when it removes a jump or, with as many jumps, shortens them, until none is. Jumps that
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

    def __init__(self, free_mask: np.ndarray) -> None:
        """
        Order the free cells of ``free_mask`` (bool ``[row, col]``, True where free).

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
        self.jumps_before = count_jumps(plain)
        ordered = _reduce_jumps(plain[:, 1] * width + plain[:, 0], width)
        self.cells = np.stack([ordered % width, ordered // width], axis=1)
        self.cells.setflags(write=False)
        self.jumps_after = count_jumps(self.cells)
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
        xs = _check_integers('x', x, self.width - 1)
        ys = _check_integers('y', y, self.height - 1)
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
        if not (_is_scalar(x) and _is_scalar(y)):
            raise ValueError(f'next_cell takes one cell, got x={x!r}, y={y!r}')
        rank = int(self._ranks(x, y))
        if rank + 1 == len(self.cells):
            return None
        nx, ny = self.cells[rank + 1]
        return int(nx), int(ny)
