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
Train DQN, H-DQN, PPO or H-PPO on the coverage environment and write ``policies/<name>``.

``python -m hilbert_coverage_ros.rl.train --algo hppo --agents 8 --grid 64 --steps 300000
--seed 1 --name hppo``. Steps are agent-transitions (``rl.vec.STEPS_DEFINITION``). Every
``--eval-interval`` steps the greedy policy is evaluated on held-out maps with the evaluation
episode of docs/design.md (horizon ceil(2 F / N)); results go to ``<log-dir>/eval.csv``, training
statistics to ``<log-dir>/train.csv``, both also to TensorBoard, and a checkpoint (safetensors +
JSON, no pickle) to ``<log-dir>/checkpoint.*`` for ``--resume``.

The Hilbert variants (``hdqn``, ``hppo``) switch on state augmentation (normalised Hilbert index
in the observation), curve-guided exploration and potential-based Hilbert shaping; each can be
ablated. ``--hilbert-feature direction`` also appends the one-hot curve-guided action (reported
as ``<algo>+dir``).

Maps: ``--maps iid,rooms`` trains on generated maps of both kinds (the pool alternates between
them; default ``iid``, ``rooms`` the floor plans of `core.structured_maps`). ``--map YAML``
(repeatable) adds a team's own floor plans, coarsened to ``--cell-size`` cells: ``--map-fraction
P`` (default 1) of the ``--envs`` copies, round(P * envs) and at least one, so about that share of
the training samples, run on them (padded to one shape, cycled through episode by episode), the
rest on generated maps. The periodic evaluation stays on held-out generated maps; the final one
adds every ``--map`` (its starts drawn per episode, `env.episodes.evaluate_on_map`).
"""

import argparse
import csv
from dataclasses import asdict
import json
import math
import os
from pathlib import Path
import re
import shlex
import sys
import time
from typing import Optional

from hilbert_coverage_ros import __version__
from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core.structured_maps import parse_map_kinds
from hilbert_coverage_ros.env.config import EnvConfig, GAMMA
from hilbert_coverage_ros.env.episodes import evaluate, evaluate_on_map
from hilbert_coverage_ros.rl.checkpoint import load_checkpoint, save_checkpoint, save_policy
from hilbert_coverage_ros.rl.dqn import DQN, DQNConfig
from hilbert_coverage_ros.rl.map_sources import CELL_SIZE_M, floor_plan_env, load_floor_plan, \
    map_copies
from hilbert_coverage_ros.rl.networks import NetworkSpec
from hilbert_coverage_ros.rl.ppo import PPO, PPOConfig
from hilbert_coverage_ros.rl.vec import ConcatVecEnv, CoverageVecEnv, STEPS_DEFINITION
import numpy as np
import torch

ALGOS = ('dqn', 'ppo', 'hdqn', 'hppo')
EVAL_SEED = 100  # evaluation.evaluate seed during training: maps 1100 + k (held out)
SMALL_GRID = 5  # the Spot grid (10 m x 10 m in 2 m cells)
GUIDED_EPS = 0.3  # paper Sec. VI: exploration eps starts at 0.3
SEED_MAX = 2 ** 32 - 1  # seeds are 32-bit (torch.manual_seed overflows past 2**64)
# A policy name is one plain file name inside --out-dir: no separator, no '..', and no '.'
# either, since the files are <name>.json / <name>.safetensors by suffix (a name 'hppo.v2'
# would write, and overwrite, hppo.*).
POLICY_NAME = re.compile(r'[A-Za-z0-9_][A-Za-z0-9_+-]*')
# Integer arguments: (flag, lowest value); the upper bounds are SEED_MAX and the CPU count.
COUNT_ARGS = (('--agents', 1), ('--grid', 1), ('--steps', 1), ('--seed', 0), ('--envs', 1),
              ('--small-envs', 0), ('--map-pool', 0), ('--eval-interval', 1),
              ('--eval-episodes', 1), ('--final-eval-episodes', 1), ('--threads', 1))

# Where these trainings differ from, or fill gaps in, the paper's Sec. VI (stored in each JSON).
PAPER_DEVIATIONS = (
    'one shared policy is trained per run with --agents robots on --grid maps (plus '
    '--small-envs one-robot 5x5 maps) and evaluated at every team size; the paper trains per '
    'agent configuration',
    'steps are agent-transitions; PPO rounds the budget up to whole iterations '
    '(rollout 128 x slots)',
    'reward of the environment: +1 first visit of a reward zone, +0.05 new cell, -0.01 per '
    'step, -0.05 blocked move; the paper names only the +1 zones and the shaping',
    'PPO: 4 epochs, entropy 0.01, value 0.5, grad-norm clip 0.5, separate policy and value '
    'networks of the paper shape (only the policy ships); H-PPO eps 0.3 -> 0.05 with kappa '
    'reaching 0.05 at half the iterations; guided actions enter the ratio through the '
    'behaviour mixture probability',
    'DQN: replay 100,000, learning starts at 5,000, one TD step per 8 samples, MSE loss, '
    'grad-norm clip 10, target copy every 1,000 samples, eps 0.3 -> 0.05 over half the steps',
    f'discount (the paper gives none): gamma {GAMMA} unless --gamma says otherwise (at 0.99 DQN '
    'overestimates and its greedy policy stays put; PPO covers less)',
    'shaping: Phi(h) = alpha * h with alpha 1 on the normalised obstacle-aware Hilbert index, '
    "with the learner's gamma",
    'evaluation summaries are greedy (argmax) policies',
)


def build_parser() -> argparse.ArgumentParser:
    """Command-line interface."""
    p = OneLineErrorParser(prog='python -m hilbert_coverage_ros.rl.train',
                                description=__doc__.split('\n\n')[1])
    p.add_argument('--algo', choices=ALGOS, required=True)
    p.add_argument('--agents', type=int, default=8)
    p.add_argument('--grid', type=int, default=64, help='side of the square map, cells')
    p.add_argument('--steps', type=int, default=300_000, help='agent-transitions')
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--name', required=True, help='policy name: writes <out-dir>/<name>.*')
    p.add_argument('--out-dir', default='policies')
    p.add_argument('--log-dir', default=None, help='default runs/<name>')
    p.add_argument('--resume', action='store_true', help='continue from <log-dir>/checkpoint')
    p.add_argument('--no-state-aug', action='store_true', help='no Hilbert index in the input')
    p.add_argument('--no-guided-exploration', action='store_true',
                   help='explore uniformly (DQN) / by the policy alone (PPO)')
    p.add_argument('--no-shaping', action='store_true', help='no potential-based shaping')
    p.add_argument('--hilbert-feature', choices=['index', 'direction', 'bits'], default='index',
                   help='direction: also append the one-hot curve-guided action; bits: the '
                        "index's 12 binary digits instead of the scalar (multi-scale)")
    p.add_argument('--curve-bonus', type=float, default=0.0, metavar='R',
                   help="the paper's binary r_h: +R for entering the next cell of the curve "
                        '(Hilbert variants; default 0 = off)')
    p.add_argument('--new-cell-reward', type=float, default=EnvConfig.new_cell_reward,
                   metavar='R', help='reward for entering a cell nobody visited (default '
                                     "%(default)s; 0 = the paper's sparse +1 zones only)")
    p.add_argument('--envs', type=int, default=8, help='environment copies on the main grid')
    p.add_argument('--small-envs', type=int, default=0,
                   help='extra copies on 5x5 maps (1 agent, random start) for the Spot grid')
    p.add_argument('--map-pool', type=int, default=32, help='training maps cycled through')
    p.add_argument('--maps', default='iid', metavar='KINDS',
                   help="generated map kinds: iid, rooms or 'iid,rooms' (alternating)")
    p.add_argument('--map', action='append', default=[], metavar='YAML',
                   help='also train on this nav2 map (coarsened); repeatable')
    p.add_argument('--map-fraction', type=float, default=None, metavar='P',
                   help='share of the --envs copies on the --map maps, (0, 1] (default 1)')
    p.add_argument('--cell-size', type=float, default=CELL_SIZE_M, metavar='M',
                   help='coverage cell a fine --map is coarsened to, m (default %(default)s)')
    p.add_argument('--eval-interval', type=int, default=10_000)
    p.add_argument('--eval-episodes', type=int, default=2)
    p.add_argument('--final-eval-episodes', type=int, default=5)
    p.add_argument('--shaping-alpha', type=float, default=1.0)
    p.add_argument('--gamma', type=float, default=GAMMA, help='discount (default %(default)s)')
    p.add_argument('--guided-eps', type=float, default=GUIDED_EPS,
                   help="H-PPO's initial curve-guided action probability (H-DQN's is its "
                   'eps-greedy schedule)')
    p.add_argument('--guided-log-prob', choices=['mixture', 'policy'], default='mixture')
    p.add_argument('--threads', type=int, default=1, help='torch threads')
    p.add_argument('--no-progress', action='store_true', help='no tqdm bar')
    p.add_argument('--no-tensorboard', action='store_true', help='CSV logs only')
    return p


def check_args(args) -> None:
    """Refuse arguments a training cannot run with, before anything is written (ValueError)."""
    for flag, lowest in COUNT_ARGS:
        value = getattr(args, flag[2:].replace('-', '_'))
        if value < lowest:
            raise ValueError(f'{flag} must be >= {lowest}, got {value}')
    if args.seed > SEED_MAX:
        raise ValueError(f'--seed must be <= {SEED_MAX}, got {args.seed}')
    cpus = os.cpu_count() or 1
    if args.threads > cpus:
        raise ValueError(f'--threads must be <= {cpus} (the CPUs here), got {args.threads}')
    for flag in ('--shaping-alpha', '--curve-bonus', '--new-cell-reward'):
        value = getattr(args, flag[2:].replace('-', '_'))
        if not math.isfinite(value):
            raise ValueError(f'{flag} must be finite, got {value}')
    if args.curve_bonus and not args.algo.startswith('h'):
        raise ValueError(f'--curve-bonus needs a Hilbert variant (hdqn, hppo), got {args.algo}')
    parse_map_kinds(args.maps, '--maps')
    if args.map_fraction is not None and not args.map:
        raise ValueError('--map-fraction needs --map')
    if args.map_fraction is not None and not 0.0 < args.map_fraction <= 1.0:
        raise ValueError(f'--map-fraction must be in (0, 1], got {args.map_fraction}')
    if not POLICY_NAME.fullmatch(args.name):
        raise ValueError("--name must be a plain file name of letters, digits, '_', '+' and '-' "
                         f"(no '/', '.', '..'; not empty), got {args.name!r}")


def variant(args) -> dict:
    """Which Hilbert priors are on, and the algorithm label used in reports."""
    hilbert = args.algo.startswith('h')
    direction = hilbert and args.hilbert_feature == 'direction'
    bits = hilbert and args.hilbert_feature == 'bits' and not args.no_state_aug
    label = args.algo + ('+dir' if direction else '') + ('+bits' if bits else '') + \
        ('+rh' if hilbert and args.curve_bonus else '')
    for flag, tag in (('no_state_aug', 'no-aug'), ('no_guided_exploration', 'no-guide'),
                      ('no_shaping', 'no-shaping')):
        if hilbert and getattr(args, flag):
            label += '-' + tag
    return {'label': label, 'family': args.algo[-3:],
            'state_aug': hilbert and not args.no_state_aug,
            'guided_exploration': hilbert and not args.no_guided_exploration,
            'shaping': hilbert and not args.no_shaping,
            'direction_feature': direction, 'bits_feature': bits,
            'curve_bonus': float(args.curve_bonus) if hilbert else 0.0}


def env_config(args, v: dict, gamma: float) -> EnvConfig:
    """Environment settings of the main training grid."""
    return EnvConfig(width=args.grid, height=args.grid, num_agents=args.agents,
                     map_seed=args.seed * 100, map_pool=args.map_pool, map_kinds=args.maps,
                     hilbert_index_obs=v['state_aug'] and not v['bits_feature'],
                     hilbert_bits_obs=v['bits_feature'], curve_action_obs=v['direction_feature'],
                     hilbert_shaping=v['shaping'], shaping_alpha=args.shaping_alpha,
                     shaping_gamma=gamma, curve_bonus=v['curve_bonus'],
                     new_cell_reward=args.new_cell_reward)


def small_config(cfg: EnvConfig, seed: int) -> EnvConfig:
    """Return the 5x5 Spot-grid variant of a config: one robot, random starts."""
    return cfg.replace(width=SMALL_GRID, height=SMALL_GRID, num_agents=1, reward_zones=2,
                       start='random', map_seed=seed * 100 + 50, map_pool=16)


def algorithm_config(args, v: dict):
    """Return the learner's settings: the paper's where it gives them (see PAPER_DEVIATIONS)."""
    if not 0.0 < args.gamma < 1.0:
        raise ValueError(f'--gamma must lie in (0, 1), got {args.gamma}')
    if not 0.0 <= args.guided_eps <= 1.0:
        raise ValueError(f'--guided-eps must lie in [0, 1], got {args.guided_eps}')
    guided_eps = args.guided_eps if v['guided_exploration'] else 0.0
    if v['family'] == 'ppo':
        return PPOConfig(total_steps=args.steps, seed=args.seed, threads=args.threads,
                         gamma=args.gamma, guided_eps=guided_eps,
                         guided_eps_min=min(PPOConfig.guided_eps_min, guided_eps),
                         guided_log_prob=args.guided_log_prob)
    return DQNConfig(total_steps=args.steps, seed=args.seed, threads=args.threads,
                     gamma=args.gamma, guided=v['guided_exploration'])


def make_agent(algo_cfg, env, spec: NetworkSpec):
    """Instantiate the learner for ``algo_cfg`` (a PPOConfig or a DQNConfig)."""
    if isinstance(algo_cfg, PPOConfig):
        return PPO(env, spec, algo_cfg)
    return DQN(env, spec, algo_cfg)


def evaluate_greedy(model: torch.nn.Module, config: EnvConfig, episodes: int,
                    seed: int, grid_map=None) -> dict:
    """Greedy (argmax) episodes on held-out maps (or on the fixed `grid_map`); mean figures."""
    def act(obs: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return model.greedy_logits(torch.from_numpy(obs)).argmax(1).numpy()

    if grid_map is not None:
        result = evaluate_on_map(act, 'training', grid_map, config.num_agents, episodes, seed,
                                 base=config)
    else:
        result = evaluate(act, 'training', config.width, config.num_agents, episodes, seed,
                          base=config)
    return {k: result[k] for k in ('reward', 'coverage_ratio', 'redundancy', 'coverage_time',
                                   'episodes')}


class Logger:
    """CSV files plus TensorBoard scalars."""

    def __init__(self, log_dir: Path, resume_step: Optional[int], tensorboard: bool = True):
        self.dir = log_dir
        log_dir.mkdir(parents=True, exist_ok=True)
        self.writer = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter
            self.writer = SummaryWriter(str(log_dir / 'tb'))
        for name in ('train.csv', 'eval.csv'):
            path = log_dir / name
            if path.exists() and resume_step is None:
                path.unlink()
            elif path.exists():
                with path.open(encoding='utf-8') as f:
                    rows = [r for r in csv.DictReader(f) if int(r['steps']) <= resume_step]
                self._rewrite(path, rows)

    @staticmethod
    def _rewrite(path: Path, rows: list) -> None:
        if not rows:
            path.unlink()
            return
        with path.open('w', newline='', encoding='utf-8') as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)

    def log(self, name: str, row: dict) -> None:
        """Append one row to ``<name>.csv`` and its numbers to TensorBoard."""
        path = self.dir / f'{name}.csv'
        new = not path.exists()
        with path.open('a', newline='', encoding='utf-8') as f:
            w = csv.DictWriter(f, fieldnames=list(row))
            if new:
                w.writeheader()
            w.writerow(row)
        if self.writer is None:
            return
        for key, value in row.items():
            if key != 'steps' and isinstance(value, (int, float)):
                self.writer.add_scalar(f'{name}/{key}', value, row['steps'])

    def close(self) -> None:
        """Flush TensorBoard."""
        if self.writer is not None:
            self.writer.close()


def train(args) -> dict:
    """Run one training; return the policy metadata written."""
    check_args(args)
    v = variant(args)
    algo_cfg = algorithm_config(args, v)
    cfg = env_config(args, v, algo_cfg.gamma)
    floor_plans = [load_floor_plan(path, args.cell_size) for path in args.map]
    on_maps = map_copies(args.envs, args.map_fraction) if args.map else 0
    parts = [CoverageVecEnv(cfg, args.envs - on_maps, seed=args.seed)] if on_maps < args.envs \
        else []
    if args.small_envs:
        parts.append(CoverageVecEnv(small_config(cfg, args.seed), args.small_envs,
                                    seed=args.seed + 1))
    if on_maps:
        parts.append(floor_plan_env(cfg, floor_plans, on_maps, seed=args.seed + 2))
    env = parts[0] if len(parts) == 1 else ConcatVecEnv(parts)
    spec = NetworkSpec(extra_features=cfg.observation_width - 4 * cfg.view_size ** 2,
                       grid_size=cfg.view_size)
    agent = make_agent(algo_cfg, env, spec)
    log_dir = Path(args.log_dir or Path('runs') / args.name)
    ckpt = log_dir / 'checkpoint'
    resume_step = None
    if args.resume:
        if not ckpt.with_suffix('.json').exists():
            raise FileNotFoundError(f'--resume: no checkpoint {ckpt}.json')
        tensors, scalars = load_checkpoint(ckpt)
        if scalars['label'] != v['label'] or scalars['agents'] != args.agents:
            raise ValueError(f'--resume: checkpoint is {scalars["label"]} with '
                             f'{scalars["agents"]} agents, not {v["label"]}/{args.agents}')
        agent.load_state(tensors, scalars['agent'])
        resume_step = agent.steps
    logger = Logger(log_dir, resume_step, not args.no_tensorboard)
    model = agent.model if v['family'] == 'ppo' else agent.q
    next_eval = (agent.steps // args.eval_interval + 1) * args.eval_interval
    bar = None
    if not args.no_progress:
        from tqdm import tqdm
        bar = tqdm(total=args.steps, initial=agent.steps, unit='step', dynamic_ncols=True,
                   desc=v['label'])
    start, wall_before = time.perf_counter(), 0.0
    if args.resume:
        wall_before = scalars.get('wall_s', 0.0)
    covers = []
    while not agent.done():
        before = agent.steps
        stats = agent.iterate()
        wall = wall_before + time.perf_counter() - start
        row = {'steps': agent.steps, 'wall_s': round(wall, 2)}
        row.update({k: v_ for k, v_ in stats.items() if k != 'steps'})
        logger.log('train', row)
        if bar is not None:
            bar.update(agent.steps - before)
            postfix = {'reward': f'{stats["mean_reward"]:.3f}'}
            if stats['episode_coverage'] is not None:
                postfix['coverage'] = f'{stats["episode_coverage"]:.3f}'
            if covers:
                postfix['eval_coverage'] = f'{covers[-1]:.3f}'
            bar.set_postfix(postfix)
        if agent.steps >= next_eval or agent.done():
            model.eval()
            result = evaluate_greedy(model, cfg, args.eval_episodes, EVAL_SEED)
            model.train()
            covers.append(result['coverage_ratio'])
            logger.log('eval', {'steps': agent.steps, 'wall_s': round(wall, 2), **result})
            next_eval = (agent.steps // args.eval_interval + 1) * args.eval_interval
            tensors, agent_scalars = agent.state()
            save_checkpoint(ckpt, tensors, {'label': v['label'], 'agents': args.agents,
                                            'agent': agent_scalars, 'wall_s': wall})
    if bar is not None:
        bar.close()
    wall = wall_before + time.perf_counter() - start
    model.eval()
    evaluation = {f'{args.grid}x{args.grid}_{args.agents}_agents': evaluate_greedy(
        model, cfg, args.final_eval_episodes, 0)}
    if args.small_envs:
        evaluation[f'{SMALL_GRID}x{SMALL_GRID}_1_agent'] = evaluate_greedy(
            model, small_config(cfg, args.seed), args.final_eval_episodes, 0)
    for path, grid_map in zip(args.map, floor_plans, strict=True):
        evaluation[f'{Path(path).stem}_{args.agents}_agents'] = evaluate_greedy(
            model, cfg, args.final_eval_episodes, 0, grid_map)
    logger.close()
    metadata = {
        'name': args.name,
        'algorithm': v['label'],
        'observation': cfg.observation_spec(),
        'training': {
            'command': 'python -m hilbert_coverage_ros.rl.train ' + shlex.join(args.argv),
            'seed': args.seed, 'steps': agent.steps, 'wall_s': round(wall, 1),
            'threads': args.threads, 'variant': v, 'algorithm_config': algo_cfg.to_dict(),
            'env_config': asdict(cfg), 'env_copies': args.envs,
            'small_env_config': asdict(small_config(cfg, args.seed)) if args.small_envs
            else None,
            'small_env_copies': args.small_envs,
            'maps': list(args.map), 'map_env_copies': on_maps, 'cell_size_m': args.cell_size,
            'guided_log_prob': args.guided_log_prob if v['family'] == 'ppo' else None,
        },
        'evaluation': {'protocol': 'greedy (argmax); hilbert_coverage_ros.env.episodes.evaluate, '
                                   'seed 0 (held-out maps 1000 + k)', **evaluation},
        'steps_definition': STEPS_DEFINITION,
        'deviations_from_paper': list(PAPER_DEVIATIONS),
        'version': __version__,
    }
    shipped = model.policy if v['family'] == 'ppo' else model
    save_policy(Path(args.out_dir) / args.name, shipped,
                'policy' if v['family'] == 'ppo' else 'q', spec.to_dict(), metadata)
    return metadata


def main(argv: Optional[list] = None) -> int:
    """CLI entry point."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    try:
        metadata = train(args)
    except (ValueError, OSError) as err:
        print(f'rl.train: error: {err}', file=sys.stderr)
        return 2
    except MemoryError:
        print('rl.train: error: out of memory (--grid, --envs, --small-envs or --map-pool too '
              'large?)', file=sys.stderr)
        return 2
    print(json.dumps({'policy': str(Path(args.out_dir) / args.name),
                      'evaluation': metadata['evaluation']}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
