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
How policies move along the curve, on the evaluation episodes (docs/results.md, the levers).

Per policy, over the rl.evaluate episodes (greedy, held-out maps seed + 1000 + k): the share of
agent-steps that enter the next cell of the order (those the binary r_h pays), the share of those
that enter a cell already visited, and the share of steps back along the order (rank - 1, after
which the next step forward earns r_h again).

    python bench/levers_rh.py --policy runs/levers/pol/hppo_s2 runs/levers/pol/hppo_rh_s2 \
        --agents 8 --grid 64 --episodes 5 --seed 0 --json docs/data/levers/rh_behaviour.json
"""

import argparse
import json
from pathlib import Path

from hilbert_coverage_ros.env.config import EnvConfig
from hilbert_coverage_ros.env.core import CoverageCore
from hilbert_coverage_ros.env.episodes import evaluation_config, evaluation_maps
from hilbert_coverage_ros.policy import load_policy
import numpy as np


def curve_moves(policy, grid: int, agents: int, episodes: int, seed: int) -> dict:
    """Step shares of one policy on the evaluation episodes (see the module docstring)."""
    config = evaluation_config(grid, agents, EnvConfig().with_observation_spec(
        policy.observation_spec))
    core = CoverageCore(config, num_envs=episodes, seed=0,
                        maps=evaluation_maps(grid, episodes, seed, config))
    obs = core.reset()
    steps = forward = forward_seen = back = 0
    while not core.done.all():
        live = ~core.done[core.slot_env]
        rank = core.rank[core.pos].copy()
        actions = np.asarray(policy.act(obs.reshape(episodes * agents, -1)), dtype=np.int64)
        obs, _, _, _, _ = core.step(actions.reshape(episodes, agents))
        seen_before = core.visits[core.pos] > 1  # entered before this step (or by another)
        rank_next = core.rank[core.pos]
        ahead = live & (rank_next == rank + 1)
        steps += int(live.sum())
        forward += int(ahead.sum())
        forward_seen += int((ahead & seen_before).sum())
        back += int((live & (rank_next == rank - 1)).sum())
    return {'agent_steps': steps, 'forward_share': forward / steps,
            'forward_into_visited_share': forward_seen / max(forward, 1),
            'back_share': back / steps}


def main() -> int:
    """Command line: one JSON row per policy."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[1])
    p.add_argument('--policy', nargs='+', required=True)
    p.add_argument('--agents', type=int, default=8)
    p.add_argument('--grid', type=int, default=64)
    p.add_argument('--episodes', type=int, default=5)
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--json', default=None)
    args = p.parse_args()
    rows = []
    for path in args.policy:
        row = {'method': Path(path).name, 'agents': args.agents, 'grid': args.grid,
               **curve_moves(load_policy(path, threads=1), args.grid, args.agents,
                             args.episodes, args.seed)}
        print(json.dumps(row))
        rows.append(row)
    if args.json:
        Path(args.json).write_text(json.dumps({'results': rows}, indent=1) + '\n')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
