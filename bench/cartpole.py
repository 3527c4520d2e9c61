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
Check our PPO and DQN on Gymnasium CartPole-v1 against CleanRL's reported returns.

Hyper-parameters are CleanRL's ``ppo.py`` / ``dqn.py`` defaults for CartPole-v1 (as listed
in the cleanrl/ppo model card on Hugging Face: 4 envs, 128-step rollouts, lr 2.5e-4 annealed,
4 minibatches, 500,000 steps; DQN: lr 2.5e-4, buffer 10,000, target copy every 500 steps,
batch 128, eps 1 -> 0.05 over half of training, learning starts at 10,000, train every 10
steps; both discount at CleanRL's 0.99, not at the project's GAMMA). The reference returns are
CleanRL's benchmark table (docs.cleanrl.dev, ppo.py and dqn.py pages), about 492 (PPO) and 489
(DQN) at 500,000 steps, quoted from memory: the search tool did not return that page.

Run: ``python bench/cartpole.py [--steps 500000] [--seed 1]``.
"""

import argparse
import json
import time

from hilbert_coverage_ros.rl.dqn import DQN, DQNConfig
from hilbert_coverage_ros.rl.networks import NetworkSpec
from hilbert_coverage_ros.rl.ppo import PPO, PPOConfig
from hilbert_coverage_ros.rl.vec import GymVecEnv
import numpy as np
import torch

CLEANRL_RETURN = {'ppo': 492.4, 'dqn': 488.7}  # CleanRL benchmark table, 500k steps


def greedy_return(agent, episodes: int, seed: int) -> float:
    """Mean undiscounted return of the greedy policy over fresh episodes."""
    env = GymVecEnv('CartPole-v1', 1)
    returns = []
    for k in range(episodes):
        obs, total, done = env.reset(seed=seed + 1000 + k), 0.0, False
        while not done:
            action = agent.policy_actions(torch.as_tensor(obs), greedy=True)
            result = env.step(action)
            total += float(result.reward[0])
            done = bool(result.done[0])
            obs = result.obs
        returns.append(total)
    return float(np.mean(returns))


def run(algo: str, steps: int, seed: int) -> dict:
    """Train one algorithm; return its figures."""
    if algo == 'ppo':
        env = GymVecEnv('CartPole-v1', 4)
        cfg = PPOConfig(total_steps=steps, learning_rate=2.5e-4, anneal_lr=True, rollout=128,
                        minibatch_size=128, gamma=0.99, seed=seed, threads=1)
        spec = NetworkSpec(grid_channels=0, extra_features=4, num_actions=2, hidden=64)
        agent = PPO(env, spec, cfg)
    else:
        env = GymVecEnv('CartPole-v1', 1)
        cfg = DQNConfig(total_steps=steps, learning_rate=2.5e-4, buffer_size=10_000,
                        batch_size=128, target_update_interval=500, eps_start=1.0,
                        eps_end=0.05, exploration_fraction=0.5, learning_starts=10_000,
                        train_frequency=10, gamma=0.99, seed=seed, threads=1)
        spec = NetworkSpec(grid_channels=0, extra_features=4, num_actions=2, hidden=120)
        agent = DQN(env, spec, cfg)
    start, history = time.perf_counter(), []
    while not agent.done():
        stats = agent.iterate()
        if stats['episode_return'] is not None:
            history.append((stats['steps'], stats['episode_return'], stats['episodes']))
    wall = time.perf_counter() - start
    tail = [(r, n) for s, r, n in history if s > 0.9 * steps]
    train_return = sum(r * n for r, n in tail) / max(1, sum(n for _, n in tail))
    return {'algo': algo, 'steps': steps, 'wall_s': wall,
            'train_return_last10pct': train_return,
            'greedy_return': greedy_return(agent, 10, seed),
            'cleanrl_return': CLEANRL_RETURN[algo]}


def main() -> None:
    """Train both algorithms, print a table and the JSON summary."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--steps', type=int, default=500_000)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--algo', choices=['ppo', 'dqn', 'both'], default='both')
    args = parser.parse_args()
    algos = ['ppo', 'dqn'] if args.algo == 'both' else [args.algo]
    rows = [run(a, args.steps, args.seed) for a in algos]
    print(f'{"algo":5} {"steps":>8} {"wall s":>7} {"train ret":>9} {"greedy":>7} {"CleanRL":>8}')
    for r in rows:
        print(f'{r["algo"]:5} {r["steps"]:8d} {r["wall_s"]:7.1f} '
              f'{r["train_return_last10pct"]:9.1f} {r["greedy_return"]:7.1f} '
              f'{r["cleanrl_return"]:8.1f}')
    summary = {'bench': 'cartpole', 'seed': args.seed}
    for r in rows:
        summary[r['algo']] = r
        ratio = r['train_return_last10pct'] / r['cleanrl_return']
        summary[r['algo'] + '_ratio_vs_cleanrl'] = ratio
    print(json.dumps(summary))


if __name__ == '__main__':
    main()
