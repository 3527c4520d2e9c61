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
Measure the candidate evaluation protocols for the paper's Tables I/II (docs/results.md).

``PYTHONPATH=. python scripts/paper_protocol_candidates.py --policy dqn ppo --json OUT``
runs each policy greedily on the held-out maps of `rl.evaluate` (64 x 64, seed 0, 5 episodes)
for one long horizon and reads every candidate off the same episodes, each at its own step:
horizons ceil(c F / N), ceil(2 W H / N) and fixed step counts; redundancy as entries per unique
cell (ours), as every agent-step per unique cell (stays counted) and per agent (each agent's
entries over its own unique cells, averaged over agents). A snapshot at a horizon is the state
after that many steps (or at the end of an episode that covered everything earlier), so its
``c2`` entries-redundancy is `rl.evaluate`'s own. It prints the Markdown table of
coverage x redundancy per candidate beside the paper's; ``--render OUT`` prints that of an
earlier OUT.
"""

import argparse
import json
import math
from pathlib import Path

from hilbert_coverage_ros.env import CoverageCore
from hilbert_coverage_ros.env.episodes import evaluation_config, evaluation_maps
from hilbert_coverage_ros.policy import load_policy
import numpy as np

FACTORS = (2.0, 2.25, 2.5, 3.0, 4.0)  # horizons ceil(c F / N)
FIXED_STEPS = (500, 1000, 2000)
PAPER = {  # Tables I and II of the paper: coverage, redundancy at 4, 8, 12, 16 agents
    'dqn': ((0.676, 0.729, 0.721, 0.589), (3.477, 2.964, 3.142, 4.173)),
    'hdqn': ((0.831, 0.882, 0.890, 0.895), (2.395, 2.184, 2.071, 1.948)),
    'ppo': ((0.712, 0.760, 0.772, 0.683), (2.962, 2.816, 2.742, 3.354)),
    'hppo': ((0.871, 0.904, 0.917, 0.927), (1.985, 1.891, 1.841, 1.768)),
}
TEAMS = (4, 8, 12, 16)


def horizons(free: np.ndarray, width: int, height: int, agents: int) -> dict:
    """Return {candidate: (B,) steps} for maps of `free` free cells."""
    out = {f'c{c:g}': np.ceil(c * free / agents).astype(np.int64) for c in FACTORS}
    out['grid2'] = np.full(len(free), math.ceil(2 * width * height / agents))
    out.update({f'T{t}': np.full(len(free), t) for t in FIXED_STEPS})
    return out


def run(name: str, grid: int, agents: int, episodes: int, seed: int) -> dict:
    """Return {candidate: [per-episode snapshot dict]} of one policy and team size."""
    policy = load_policy(name)
    config = evaluation_config(grid, agents).with_observation_spec(policy.observation_spec)
    maps = evaluation_maps(grid, episodes, seed, config)
    free = np.array([int(np.count_nonzero(m.free_mask)) for m in maps])
    at = horizons(free, grid, grid, agents)
    core = CoverageCore(config.replace(horizon=int(max(v.max() for v in at.values()))),
                        num_envs=len(maps), seed=0, maps=maps)
    obs = core.reset()
    b, n = core.num_envs, core.num_agents
    envs, slots = np.meshgrid(np.arange(b), np.arange(n), indexing='ij')
    pos = core.positions()
    own = np.zeros((b, n, grid, grid), dtype=bool)  # cells each agent has entered
    own[envs, slots, pos[..., 1], pos[..., 0]] = True
    own_entries = np.ones((b, n))
    snaps = {k: [None] * b for k in at}
    while True:
        t = core.t.copy()
        covered = np.maximum(core.covered, 1)
        for key, steps in at.items():
            for e in np.flatnonzero((t >= steps) | core.done):
                if snaps[key][e] is None:
                    snaps[key][e] = {
                        'steps': int(t[e]), 'completed': bool(core.covered[e] == free[e]),
                        'coverage_ratio': float(core.covered[e] / free[e]),
                        'redundancy': float(core.total_visits[e] / covered[e]),
                        'redundancy_with_stays': float(n * (t[e] + 1) / covered[e]),
                        'redundancy_per_agent': float(np.mean(
                            own_entries[e] / own[e].sum(axis=(1, 2))))}
        if all(s is not None for v in snaps.values() for s in v):
            return snaps
        actions = np.asarray(policy.act(obs.reshape(b * n, -1)), dtype=np.int64).reshape(b, n)
        obs, *_ = core.step(actions)
        new = core.positions()
        own_entries += (new != pos).any(axis=-1)
        own[envs, slots, new[..., 1], new[..., 0]] = True
        pos = new


def summary(name: str, agents: int, snaps: dict) -> dict:
    """Return {candidate: means over episodes and the products, with the paper's}."""
    out = {}
    for key, episodes in snaps.items():
        row = {m: float(np.mean([e[m] for e in episodes])) for m in episodes[0]}
        for m in ('redundancy', 'redundancy_with_stays', 'redundancy_per_agent'):
            row['product_' + m] = row['coverage_ratio'] * row[m]
        out[key] = row
    if name in PAPER:
        i = TEAMS.index(agents)
        cov, red = PAPER[name][0][i], PAPER[name][1][i]
        out['paper'] = {'coverage_ratio': cov, 'redundancy': red, 'product': cov * red}
    return out


COUNTS = (('redundancy', 'entries'), ('redundancy_with_stays', 'agent-steps'),
          ('redundancy_per_agent', 'per agent'))


def markdown(results: dict) -> str:
    """Return coverage x redundancy per candidate and cell beside the paper's, and the error."""
    names = [n for n in PAPER if f'{n}/4' in results]
    cells = [(n, a) for n in names for a in TEAMS]
    head = ' | '.join(f'{n} {a}' for n, a in cells)
    lines = [f'| horizon | visits | {head} | mean abs. error DQN+PPO (max) | H-variants |',
             '|---|---|' + '---|' * (len(cells) + 2)]
    paper = [results[f'{n}/{a}']['paper']['product'] for n, a in cells]
    lines.append('| paper | | ' + ' | '.join(f'{p:.2f}' for p in paper) + ' | | |')
    for key in results[f'{names[0]}/4']:
        for count, label in COUNTS:
            if key == 'paper' or (count != 'redundancy' and key not in ('c2', 'grid2')):
                continue
            ours = [results[f'{n}/{a}'][key]['product_' + count] for n, a in cells]
            err = {kind: [abs(o - p) for (n, _), o, p in zip(cells, ours, paper, strict=True)
                          if (n in ('dqn', 'ppo')) == (kind == 'base')]
                   for kind in ('base', 'h')}
            lines.append(f'| {key} | {label} | ' + ' | '.join(f'{o:.2f}' for o in ours)
                         + f' | {np.mean(err["base"]):.2f} ({max(err["base"]):.2f}) '
                         f'| {np.mean(err["h"]):.2f} |')
    return '\n'.join(lines) + '\n'


def main() -> None:
    """Run the CLI."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[1])
    parser.add_argument('--render', type=Path, help='print the table of this JSON and exit')
    parser.add_argument('--policy', nargs='+')
    parser.add_argument('--grid', type=int, default=64)
    parser.add_argument('--episodes', type=int, default=5)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--json', type=Path)
    args = parser.parse_args()
    if args.render:
        print(markdown(json.loads(args.render.read_text())['results']), end='')
        return
    if not args.policy or not args.json:
        parser.error('give --policy and --json (or --render)')
    results = {}
    for name in args.policy:
        for agents in TEAMS:
            results[f'{name}/{agents}'] = summary(name, agents, run(
                name, args.grid, agents, args.episodes, args.seed))
            print(name, agents, flush=True)
    args.json.write_text(json.dumps({'grid': args.grid, 'episodes': args.episodes,
                                     'seed': args.seed, 'results': results}, indent=1) + '\n')
    print(markdown(results), end='')


if __name__ == '__main__':
    main()
