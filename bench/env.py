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
Throughput of the batched coverage core against its PettingZoo wrapper, and of the curve guide.

Core: B envs x N agents on G x G maps (default 64 x 16, 64 x 64, 10 % obstacles), uniformly
random actions, auto-reset on, observations built every step (default layout: 4 x 5 x 5 window
+ Hilbert index). Wrapper: `CoverageEnv` (one env of the same size) with dict actions. The
curve-guided action is timed for all B x N agents per step, under random actions and when the
agents follow it. One thread (OMP/OPENBLAS/MKL set to 1 before numpy loads); each figure is
the best of `--repeats` runs, since other processes share the CPU; the core is also given per
second of its own CPU time, which sharing disturbs less.

Run: ``python bench/env.py [--envs 64] [--agents 16] [--grid 64] [--steps 300] [--repeats 5]``.
"""

import argparse
import json
import os
import platform
import time

for _name in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ[_name] = '1'

from hilbert_coverage_ros.env.config import EnvConfig  # noqa: E402
from hilbert_coverage_ros.env.core import CoverageCore  # noqa: E402
from hilbert_coverage_ros.env.pettingzoo import CoverageEnv  # noqa: E402
import numpy as np  # noqa: E402


def best_rate(run, repeats: int) -> float:
    """Best items-per-second of `run()` (which returns (items, seconds)) over repeats."""
    rates = []
    for _ in range(repeats):
        items, seconds = run()
        rates.append(items / seconds)
    return max(rates)


def main() -> None:
    """Measure and print the table, then the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--envs', type=int, default=64)
    parser.add_argument('--agents', type=int, default=16)
    parser.add_argument('--grid', type=int, default=64)
    parser.add_argument('--steps', type=int, default=300)
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args()
    b, n, steps = args.envs, args.agents, args.steps
    config = EnvConfig(width=args.grid, height=args.grid, num_agents=n, auto_reset=True)
    rng = np.random.default_rng(args.seed)
    actions = rng.integers(0, 5, size=(steps, b, n))

    start = time.perf_counter()
    core = CoverageCore(config, num_envs=b, seed=args.seed)
    build_s = time.perf_counter() - start

    core_cpu_s = []

    def run_core():
        begin, cpu = time.perf_counter(), time.process_time()
        for k in range(steps):
            core.step(actions[k])
        core_cpu_s.append(time.process_time() - cpu)
        return steps * b * n, time.perf_counter() - begin

    core_rate = best_rate(run_core, args.repeats)
    core_cpu_rate = steps * b * n / min(core_cpu_s)

    guide_figures = {}
    for mode in ('random', 'follow'):
        def run_guide(mode=mode):
            builds = core.guide.table_builds
            spent = 0.0
            for k in range(steps):
                begin = time.perf_counter()
                guided = core.curve_guided_actions()
                spent += time.perf_counter() - begin
                core.step(guided if mode == 'follow' else actions[k])
            guide_figures[mode + '_builds_per_step'] = (core.guide.table_builds - builds) / steps
            return steps * b * n, spent

        guide_figures[mode] = best_rate(run_guide, args.repeats)

    wrapper = CoverageEnv(config)
    names = wrapper.possible_agents

    def run_wrapper():
        wrapper.reset(seed=args.seed)
        spent = 0.0
        for k in range(steps):
            if not wrapper.agents:
                wrapper.reset()
            step_actions = {a: int(actions[k, 0, i]) for i, a in enumerate(names)}
            begin = time.perf_counter()
            wrapper.step(step_actions)
            spent += time.perf_counter() - begin
        return steps * n, spent

    wrapper_rate = best_rate(run_wrapper, args.repeats)

    figures = {
        'envs': b, 'agents': n, 'grid': args.grid, 'steps': steps, 'repeats': args.repeats,
        'observation_width': config.observation_width,
        'core_build_s': build_s,
        'core_agent_steps_per_s': core_rate,
        'core_agent_steps_per_cpu_s': core_cpu_rate,
        'wrapper_agent_steps_per_s': wrapper_rate,
        'core_over_wrapper': core_rate / wrapper_rate,
        'guide_agent_actions_per_s_random': guide_figures['random'],
        'guide_agent_actions_per_s_follow': guide_figures['follow'],
        'guide_table_builds_per_step_random': guide_figures['random_builds_per_step'],
        'guide_table_builds_per_step_follow': guide_figures['follow_builds_per_step'],
        'guide_over_core_step_random': core_rate / guide_figures['random'],
        'numpy': np.__version__, 'python': platform.python_version(),
        'machine': platform.machine(),
    }
    print(f'{b} envs x {n} agents, {args.grid}x{args.grid}, {steps} steps, best of '
          f'{args.repeats}; core built in {build_s:.2f} s')
    print(f'{"what":<46}{"agent-steps/s":>16}{"ratio":>10}')
    print(f'{"batched core (random actions, obs built)":<46}{core_rate:>16,.0f}'
          f'{core_rate / wrapper_rate:>9.1f}x')
    print(f'{"  the same per CPU second (process time)":<46}{core_cpu_rate:>16,.0f}')
    print(f'{"ParallelEnv wrapper (1 env, dict actions)":<46}{wrapper_rate:>16,.0f}'
          f'{1.0:>9.1f}x')
    for mode, label in (('random', 'curve guide, agents act randomly'),
                        ('follow', 'curve guide, agents follow it')):
        print(f'{label:<46}{guide_figures[mode]:>16,.0f}'
              f'{guide_figures[mode] / wrapper_rate:>9.1f}x  '
              f'({guide_figures[mode + "_builds_per_step"]:.1f} BFS tables / step)')
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
