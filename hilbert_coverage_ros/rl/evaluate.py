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
Evaluate shipped policies and baselines on held-out maps (docs/design.md's ``rl.evaluate`` CLI).

Example: ``python -m hilbert_coverage_ros.rl.evaluate --baseline all --agents 4,8,12,16
--grid 32,64 --episodes 5 --seed 0 --json out/baselines.json --markdown out/baselines.md``.
Policies are loaded only when ``--policy`` is given, so baselines never import torch.
``--runs hppo='runs/hppo_s*' ...`` adds the T_conv table of those training logs (mean over
seeds, 95 % t-interval) to the JSON (``t_conv``) and the Markdown; ``--plots DIR`` writes the
paper-style figures of the results (and learning curves of ``--runs``).

Maps: ``--maps iid`` (default) generates held-out maps of i.i.d. obstacles, ``--maps rooms``
held-out floor plans of rooms, corridors, doors and halls (`core.structured_maps`), both seeded
seed+1000+k. ``--map YAML`` (repeatable, instead of ``--grid``) evaluates on a fixed nav2 map,
coarsened to ``--cell-size`` cells (`rl.map_sources`); there episode k's starts are drawn with seed
seed+1000+k (`env.episodes.evaluate_on_map`).
"""

import argparse
import json
from pathlib import Path
import sys
import time
from typing import Optional

from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core.structured_maps import MAP_KINDS
from hilbert_coverage_ros.env.config import EnvConfig
from hilbert_coverage_ros.env.episodes import evaluate, evaluate_on_map, markdown_table
from hilbert_coverage_ros.planners.registry import BASELINES, make_baseline
from hilbert_coverage_ros.rl.map_sources import CELL_SIZE_M, load_floor_plan


def int_list(text: str) -> list:
    """Parse '4,8,12' into [4, 8, 12] (each >= 1)."""
    try:
        values = [int(part) for part in text.split(',') if part.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f'expected comma-separated integers, got {text!r}') \
            from exc
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f'expected integers >= 1, got {text!r}')
    return values


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser."""
    parser = OneLineErrorParser(
        prog='python -m hilbert_coverage_ros.rl.evaluate',
        description='Evaluate policies and baselines on held-out maps: K episodes per '
                    '(method, grid, agents) on maps seeded seed+1000+k, horizon ceil(2F/N).')
    parser.add_argument('--policy', nargs='+', default=[], metavar='NAME|PATH',
                        help='policy names in policies/ or paths to <name>.json/.safetensors')
    parser.add_argument('--baseline', nargs='+', default=[], metavar='NAME',
                        help=f'baselines: {", ".join(BASELINES)} or all')
    parser.add_argument('--agents', type=int_list, default=[4], help='team sizes, e.g. 4,8')
    parser.add_argument('--grid', type=int_list, default=None,
                        help='grid sides of the generated maps, e.g. 32,64 (default 32)')
    parser.add_argument('--maps', choices=MAP_KINDS, default='iid',
                        help='generated held-out maps: iid obstacles or rooms (floor plans); '
                             'default %(default)s')
    parser.add_argument('--map', action='append', default=[], metavar='YAML',
                        help='a fixed nav2 map instead of generated ones (the seeds vary the '
                             'starts); repeatable')
    parser.add_argument('--cell-size', type=float, default=CELL_SIZE_M, metavar='M',
                        help='coverage cell a fine --map is coarsened to, m (default '
                             '%(default)s)')
    parser.add_argument('--episodes', type=int, default=5, help='episodes (held-out maps)')
    parser.add_argument('--seed', type=int, default=0, help='evaluation seed')
    parser.add_argument('--obstacle-density', type=float, default=EnvConfig.obstacle_density,
                        help='obstacle fraction of the generated iid maps')
    parser.add_argument('--reward-zones', type=int, default=EnvConfig.reward_zones,
                        help='reward-zone cells per generated map')
    parser.add_argument('--policy-epsilon', type=float, default=0.0,
                        help='policies act eps-greedily with this eps (seeded by --seed; '
                             'method reported as NAME@eps<E>); 0 = greedy')
    parser.add_argument('--failures', type=int, default=0, metavar='K',
                        help='K robots of each episode stop for good at a random step, drawn '
                             'from the map seed; the survivors take over (env.episodes); '
                             'default %(default)s')
    parser.add_argument('--runs', action='append', default=[], metavar='LABEL=GLOB',
                        help='training log dirs (eval.csv) for the T_conv table, e.g. '
                             "hppo='runs/hppo_s*'; repeatable")
    parser.add_argument('--plots', type=Path, metavar='DIR',
                        help='write PNG figures here: reward, coverage ratio and redundancy vs '
                             'agents per grid; learning curves of --runs')
    parser.add_argument('--json', type=Path, help='write {"results": [...]} here')
    parser.add_argument('--markdown', type=Path, help='write a Markdown table here')
    return parser


def _baseline_names(names: list) -> list:
    if 'all' in names:
        return list(BASELINES)
    for name in names:
        if name not in BASELINES:
            raise ValueError(f'--baseline must be one of {", ".join(BASELINES)} or all, '
                             f'got {name!r}')
    return list(names)


def _map_sources(args: argparse.Namespace) -> list:
    """Return the grid sides to generate maps of, or the fixed maps as (path, GridMap)."""
    if not args.map:
        return args.grid or [32]
    if args.grid is not None:
        raise ValueError('give --grid (generated maps) or --map (fixed maps), not both')
    if args.maps != 'iid':
        raise ValueError(f'--maps {args.maps} generates maps; it cannot go with --map')
    return [(path, load_floor_plan(path, args.cell_size)) for path in args.map]


def _load_policy(name: str):
    try:
        from hilbert_coverage_ros.policy import load_policy
    except ImportError as exc:
        raise ValueError(f'--policy needs hilbert_coverage_ros.policy ({exc})') from exc
    return load_policy(name)


def _actor(policy, args: argparse.Namespace):
    """Return the policy's greedy act, or an eps-greedy one (uniform actions with prob eps)."""
    if args.policy_epsilon <= 0.0:
        return policy.act
    import numpy as np
    rng = np.random.default_rng(args.seed)

    def act(obs):
        actions = policy.act(obs)
        explore = rng.random(len(actions)) < args.policy_epsilon
        return np.where(explore, rng.integers(0, 5, len(actions)), actions)
    return act


def run(args: argparse.Namespace) -> dict:
    """Evaluate everything the arguments ask for; return the JSON document."""
    if args.episodes < 1:
        raise ValueError(f'--episodes must be >= 1, got {args.episodes}')
    if not args.policy and not args.baseline and not args.runs:
        raise ValueError('give --policy, --baseline and/or --runs')
    if args.failures < 0 or args.failures >= min(args.agents):
        raise ValueError(f'--failures must be in [0, {min(args.agents) - 1}] (fewer than the '
                         f'smallest team of --agents), got {args.failures}')
    base = EnvConfig(obstacle_density=args.obstacle_density, reward_zones=args.reward_zones,
                     map_kinds=args.maps)
    grids = _map_sources(args)
    methods = []
    for name in _baseline_names(args.baseline):
        methods.append((name, base, lambda name=name: make_baseline(name, args.seed)))
    if not 0.0 <= args.policy_epsilon <= 1.0:
        raise ValueError(f'--policy-epsilon must be in [0, 1], got {args.policy_epsilon}')
    for name in args.policy:
        policy = _load_policy(name)
        config = base.with_observation_spec(policy.observation_spec)
        label = policy.name
        if args.policy_epsilon > 0.0:
            label += f'@eps{args.policy_epsilon:g}'
        methods.append((label, config, lambda policy=policy: _actor(policy, args)))
    results = []
    for method, config, make_actor in methods:
        for grid in grids:
            for agents in args.agents:
                start = time.perf_counter()
                if isinstance(grid, int):
                    result = evaluate(make_actor(), method, grid, agents, args.episodes,
                                      args.seed, base=config, failures=args.failures)
                    result['maps'] = args.maps
                else:
                    result = evaluate_on_map(make_actor(), method, grid[1], agents,
                                             args.episodes, args.seed, base=config,
                                             failures=args.failures)
                    result['map'] = grid[0]
                result['wall_time_s'] = time.perf_counter() - start
                results.append(result)
                where = result.get('map') or f'{grid}x{grid} {args.maps}'
                print(f'{method:>14} {where} N={agents:<3} coverage '
                      f'{result["coverage_ratio"]:.3f}±{result["coverage_ratio_std"]:.3f} '
                      f'redundancy {result["redundancy"]:.3f}±{result["redundancy_std"]:.3f} '
                      f'time {result["coverage_time"]:.1f} ({result["wall_time_s"]:.1f} s)',
                      flush=True)
    return {'results': results}


def add_reports(document: dict, args: argparse.Namespace) -> str:
    """Add T_conv of ``--runs`` to the document, write ``--plots``; return the Markdown."""
    from hilbert_coverage_ros.rl import figures, report
    results = document['results']
    text = markdown_table(results) if results else ''
    runs = report.parse_runs(args.runs) if args.runs else {}
    if runs:
        document['t_conv'] = report.tconv_table(runs)
        text += '\nT_conv (evaluation reward, docs/design.md):\n\n' + report.tconv_markdown(
            document['t_conv'])
    if args.plots:
        methods = list(dict.fromkeys(r['method'] for r in results))
        for grid in sorted({r['grid'] for r in results}):
            figures.plot_vs_agents(results, methods, grid,
                                   args.plots / f'methods_vs_agents_{grid}.png')
        if runs:
            figures.plot_learning_curves(runs, args.plots / 'learning_curves.png')
    return text


def main(argv: Optional[list] = None) -> int:
    """Run the CLI; errors print one line on stderr and exit 2."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    try:
        document = run(args)
        document['command'] = ' '.join(['python -m hilbert_coverage_ros.rl.evaluate'] + argv)
        text = add_reports(document, args)
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(document, indent=2) + '\n', encoding='utf-8')
        if args.markdown:
            args.markdown.parent.mkdir(parents=True, exist_ok=True)
            args.markdown.write_text(text, encoding='utf-8')
    except (ValueError, OSError) as exc:
        print(f'rl.evaluate: error: {exc}', file=sys.stderr)
        return 2
    print(text, end='')
    return 0


if __name__ == '__main__':
    sys.exit(main())
