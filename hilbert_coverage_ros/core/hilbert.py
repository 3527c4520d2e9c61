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
Hilbert indexing of the cells of a power-of-two square: cell <-> curve index, both ways.

Coordinates follow the package convention: ``x`` is the column and ``y`` the row of a
``[row, col]`` grid.
"""

import functools
from typing import Union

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


def check_integers(name: str, value, upper: int) -> np.ndarray:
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
    xs = check_integers('x', x, side_max)
    ys = check_integers('y', y, side_max)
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
    ds = check_integers('d', d, (1 << (2 * order)) - 1)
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
