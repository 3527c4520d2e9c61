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
A policy's greedy action with walls masked and head-on robots giving way, from its window alone.

A greedy policy sees the same observation as long as nothing moves, so it repeats the same
action: one that runs into a wall, or two robots that meet head-on in a one-cell door (the move
rule cancels swaps), stand still for good. ``give_way`` reads the 5 x 5 window's ``obstacle``
and ``agents`` channels (env.observation) around the robot: a move into an obstacle cell is never
the greedy choice, and a robot whose chosen move runs into another robot's cell gives way when it
heads north or east (it takes its best move into a free, empty neighbour, if it has one) and keeps
its move otherwise. The two robots of a head-on meeting see each other in opposite directions,
so exactly one gives way; the other moves on as soon as the cell ahead is left (the move rule
lets a robot into a cell vacated in the same step). No state, no randomness; the sweeps' Unjam
breaks the same deadlocks with a random side-step.
"""

import numpy as np

GIVE_WAY = 'give_way'  # the ``act_rule`` of a policy file that acts by this rule
NUM_MOVES = 4  # grid.ACTION_DELTAS: 0 north (+y), 1 south, 2 east (+x), 3 west; 4 stays
GIVING_WAY = (0, 2)  # a robot heading north or east gives way; south or west keeps its move


def neighbour_columns(spec: dict, channel: str) -> np.ndarray:
    """Return the observation columns of `channel` at the 4 neighbours (moves 0-3) of a robot."""
    size = int(spec['grid_size'])
    if channel not in spec['channels'] or size < 3:
        raise ValueError(f'act_rule {GIVE_WAY!r} needs a window of at least 3 x 3 with the '
                         f'{channel!r} channel, got {spec["grid_size"]} x {spec["grid_size"]} '
                         f'{spec["channels"]}')
    base = spec['channels'].index(channel) * size * size
    centre = size // 2
    rows = np.array([centre + 1, centre - 1, centre, centre])  # window row r is map row y + r - c
    cols = np.array([centre, centre, centre + 1, centre - 1])
    return base + rows * size + cols


def give_way(logits: np.ndarray, observations: np.ndarray, spec: dict) -> np.ndarray:
    """Return the actions (B,) int64 of the rule for scores `logits` (B, 5) (module docstring)."""
    scores = np.array(logits, dtype=np.float64)
    obs = np.asarray(observations)
    wall = obs[:, neighbour_columns(spec, 'obstacle')] > 0.5
    robot = obs[:, neighbour_columns(spec, 'agents')] > 0.5
    scores[:, :NUM_MOVES][wall] = -np.inf
    action = scores.argmax(axis=1)
    rows = np.arange(len(action))
    blocked = (action < NUM_MOVES) & robot[rows, np.minimum(action, NUM_MOVES - 1)]
    aside = scores[:, :NUM_MOVES].copy()
    aside[robot] = -np.inf
    best = aside.argmax(axis=1)
    can_step = np.isfinite(aside[rows, best])
    yields = blocked & np.isin(action, GIVING_WAY) & can_step
    return np.where(yields, best, action).astype(np.int64)
