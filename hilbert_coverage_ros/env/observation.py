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
One agent's observation on plain [row, col] masks, built as the batched core builds it.

**Observation** of one agent, float32, flat, ``width = 4 * V * V + extras`` (V = ``view_size``,
default 5): first the egocentric window, channel-major ``[channel, row, col]``
(index ``c * V * V + r * V + k``), a crop of the map centred on the agent in the map's own
orientation (window row ``r`` is map row ``y + r - V // 2``, column ``k`` is ``x + k - V // 2``;
not rotated). Channels, each 0.0 / 1.0:

0. ``obstacle``: obstacle or outside the map;
1. ``visited``: visited by any agent (the shared coverage grid);
2. ``agents``: another agent stands there (the centre is always 0);
3. ``reward``: a reward-zone cell nobody has visited yet.

Then the optional extras, in this order: ``hilbert_index`` (1 value, the normalised position of
the agent's cell in the obstacle-aware Hilbert order, in [0, 1];
``EnvConfig.hilbert_index_obs``), ``hilbert_bits`` (``HILBERT_BITS`` = 12 values, 0.0 / 1.0: the
binary digits, most significant first, of ``q = round(h * (2**12 - 1))`` for that index h, so the
position along the curve at 12 scales, halves down to single cells on 64 x 64;
``EnvConfig.hilbert_bits_obs``, :func:`hilbert_bits`) and ``curve_action`` (5 values, one-hot of
the curve-guided action; ``EnvConfig.curve_action_obs``).
``EnvConfig.observation_spec()`` describes the layout for policy files. A closed border between
two free cells (`GridMap.open_east` / `open_north`) has no channel: an agent meets a wall as a
blocked move (env.core), and the curve-guided action goes round it.
"""

from typing import Optional

from hilbert_coverage_ros.env.config import CHANNELS, EnvConfig, HILBERT_BITS, NUM_ACTIONS
from hilbert_coverage_ros.env.layout import (AGENT_BIT, gather_window, OBSTACLE_BIT, REWARD_BIT,
                                             VISITED_BIT, window_offsets)
import numpy as np


def hilbert_bits(h: np.ndarray) -> np.ndarray:
    """Multi-scale binary encoding of normalised indices `h` in [0, 1]: (len(h), 12) float32."""
    q = np.rint(np.asarray(h, dtype=np.float64).reshape(-1) * (2 ** HILBERT_BITS - 1))
    shifts = np.arange(HILBERT_BITS - 1, -1, -1, dtype=np.int64)
    return ((q.astype(np.int64)[:, None] >> shifts) & 1).astype(np.float32)


def build_observation(config: EnvConfig, free_mask: np.ndarray, visited: np.ndarray,
                      cell, reward_mask: Optional[np.ndarray] = None,
                      other_agents: Optional[np.ndarray] = None,
                      hilbert_index: Optional[float] = None,
                      curve_action: Optional[int] = None) -> np.ndarray:
    """
    One agent's observation (width,) float32 on plain [row, col] masks (planner use).

    Same layout and code path as the core. `reward_mask` marks unvisited reward zones to show,
    `other_agents` is (K, 2) (x, y) cells of other agents; `hilbert_index` and `curve_action`
    are required when the config includes those features.
    """
    free = np.asarray(free_mask, dtype=bool)
    pad = config.view_size // 2
    h, w = free.shape
    row = w + 2 * pad
    state = np.full((h + 2 * pad, row), OBSTACLE_BIT, dtype=np.uint8)
    inner = state[pad:pad + h, pad:pad + w]
    inner[free] = 0
    inner[np.asarray(visited, dtype=bool) & free] |= VISITED_BIT
    if reward_mask is not None:
        zones = np.asarray(reward_mask, dtype=bool) & free & ~np.asarray(visited, bool)
        inner[zones] |= REWARD_BIT
    if other_agents is not None and len(other_agents):
        others = np.asarray(other_agents, dtype=np.int64).reshape(-1, 2)
        inner[others[:, 1], others[:, 0]] |= AGENT_BIT
    x, y = (int(v) for v in np.asarray(cell).reshape(2))
    if not (0 <= x < w and 0 <= y < h and free[y, x]):
        raise ValueError(f'cell={(x, y)} is not a free cell of the map')
    obs = np.zeros((1, config.observation_width), dtype=np.float32)
    centre = np.array([(y + pad) * row + x + pad], dtype=np.int64)
    gather_window(state.ravel(), centre, window_offsets(config.view_size, row), obs)
    col = len(CHANNELS) * config.view_size ** 2
    if config.needs_hilbert_index and hilbert_index is None:
        raise ValueError('hilbert_index is required: the config observes the Hilbert index')
    if config.hilbert_index_obs:
        obs[0, col] = float(hilbert_index)
        col += 1
    if config.hilbert_bits_obs:
        obs[0, col:col + HILBERT_BITS] = hilbert_bits(np.float32(hilbert_index))[0]
        col += HILBERT_BITS
    if config.curve_action_obs:
        if curve_action is None or not 0 <= int(curve_action) < NUM_ACTIONS:
            raise ValueError(f'curve_action must be in 0..{NUM_ACTIONS - 1}, got {curve_action!r}')
        obs[0, col + int(curve_action)] = 1.0
    return obs[0]
