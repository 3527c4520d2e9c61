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
A cell order shared among a team: near-equal contiguous segments, assigned by BFS distance.

The order sweeps cut the whole order at the start; when robots are lost the same rule cuts
what is left of it (its unvisited cells) among the survivors (`resplit_pointers`). Layouts are
duck-typed (`graph`, `node_of`: env.layout.MapLayout), so the env's curve guide can use it.
"""

from typing import Optional

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import shortest_path


def segment_starts(free_count: int, num_agents: int) -> np.ndarray:
    """Return the first order position of each of N contiguous, near-equal segments."""
    return (np.arange(num_agents) * int(free_count)) // int(num_agents)


def assign_segments(layout, agent_lin: np.ndarray, start_lin: np.ndarray) -> np.ndarray:
    """
    Return, per agent, the segment it sweeps: a minimum-total-BFS-distance assignment.

    `agent_lin` and `start_lin` are padded flat cells of the agents and of the segment starts.
    Agents that already stand on the segment starts keep them.
    """
    nodes = layout.node_of[agent_lin]
    dist = shortest_path(layout.graph, method='D', unweighted=True, indices=nodes)
    cost = dist[:, layout.node_of[start_lin]]
    cost = np.where(np.isfinite(cost), cost, 1e9)
    rows, cols = linear_sum_assignment(cost)
    segment = np.empty(len(agent_lin), dtype=np.int64)
    segment[rows] = cols
    return segment


def resplit_pointers(layout, order: np.ndarray, unvisited: np.ndarray,
                     agent_lin: np.ndarray) -> Optional[np.ndarray]:
    """
    Cut the unvisited rest of `order` among the agents at `agent_lin`; return their pointers.

    `order` holds padded flat cells, `unvisited` (len(order),) bool says which are left. The
    left cells, in order, are cut into one near-equal contiguous segment per agent (segments
    may span cells already visited in between) and assigned as at the start
    (`assign_segments`); each agent's pointer is its segment's first position in `order`.
    None when nothing is left.
    """
    rest = np.flatnonzero(np.asarray(unvisited, dtype=bool))
    if rest.size == 0:
        return None
    starts = rest[segment_starts(len(rest), len(agent_lin))]
    return starts[assign_segments(layout, np.asarray(agent_lin, dtype=np.int64),
                                  np.asarray(order)[starts])]
