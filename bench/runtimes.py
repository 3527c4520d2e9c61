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
Benchmark the two runtimes side by side: the same swarm on the embedded runtime and over DDS.

Runs `swarm` (the CLI, as a user does) once with `--runtime sim` and once with `--runtime ros`
on the same params file, map and policy, each writing its JSON summary and bag; prints coverage,
redundancy, coverage time, sim and wall time, real-time factor, and for the ros runtime the CPU
seconds of every node process. The ros run gets its own random ROS_DOMAIN_ID and localhost-only
discovery. Usage: python bench/runtimes.py [--robots N] [--grid W] [--rate R]; the last line is
one JSON object.
"""

import argparse
import json
import os
from pathlib import Path
import platform
import random
import subprocess
import sys
import tempfile

ROOT = Path(__file__).resolve().parents[1]


def run_swarm(runtime: str, tmp: Path, extra: list, env: dict, label: str = '') -> dict:
    """Run one swarm through the CLI and return its JSON summary (with its exit code)."""
    label = label or runtime
    out = tmp / f'{label}.json'
    argv = [sys.executable, '-m', 'hilbert_coverage_ros.orchestrator', '--runtime', runtime,
            '--bag', str(tmp / f'{label}_bag'), '--json', str(out), '--no-plot', *extra]
    proc = subprocess.run(argv, env=env, cwd=ROOT, capture_output=True, text=True,
                          timeout=3600)
    if not out.is_file():
        raise SystemExit(f'{label}: no summary (exit {proc.returncode}): {proc.stderr[-2000:]}')
    summary = json.loads(out.read_text(encoding='utf-8'))
    summary['exit'] = proc.returncode
    summary['bag_mb'] = round(sum(f.stat().st_size for f in tmp.glob(f'{label}_bag*/*'))
                              / 1e6, 2)
    return summary


def bench_environment() -> dict:
    """Return the runs' environment: a DDS domain of their own, localhost discovery, Agg."""
    return dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', MPLBACKEND='Agg',
                ROS_DOMAIN_ID=str(random.SystemRandom().randint(1, 200)),
                PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get('PYTHONPATH', '')]))


def main() -> None:
    """Run both runtimes, print the table and the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--robots', type=int, default=4)
    parser.add_argument('--grid', default=None, help='generated W or WxH map (default: params)')
    parser.add_argument('--rate', type=float, default=None, help='ros runtime clock rate')
    parser.add_argument('--executor', default=None, help='ros runtime: single or events')
    args = parser.parse_args()
    extra = ['--robots', str(args.robots)] + (['--grid', args.grid] if args.grid else [])
    env = bench_environment()
    with tempfile.TemporaryDirectory(prefix='bench_runtimes_') as tmpdir:
        tmp = Path(tmpdir)
        sim = run_swarm('sim', tmp, extra, env)
        ros_extra = (['--rate', str(args.rate)] if args.rate else []) + (
            ['--executor', args.executor] if args.executor else [])
        ros = run_swarm('ros', tmp, extra + ros_extra, env)
    keys = ('coverage_ratio', 'redundancy', 'coverage_time_s', 'sim_time_s', 'wall_time_s',
            'real_time_factor', 'bag_mb', 'exit')
    print(f'{"figure":<18} {"sim":>10} {"ros":>10}')
    for key in keys:
        print(f'{key:<18} {sim[key]:>10.3f} {ros[key]:>10.3f}')
    print(f'ros start-up (discovery) {ros["startup_s"]:.2f} s, clock rate {ros["clock_rate"]}, '
          f'executor {ros["executor"]}, orchestrator CPU {ros["orchestrator_cpu_s"]:.2f} s')
    print(f'{"process":<24} {"cpu s":>8} {"cpu per sim s":>14}')
    for name, child in ros['processes'].items():
        print(f'{name:<24} {child["cpu_s"]:>8.2f} {child["cpu_s"] / ros["sim_time_s"]:>14.4f}')
    total_cpu = sum(c['cpu_s'] for c in ros['processes'].values())
    figures = {
        'machine': f'{platform.machine()} {os.cpu_count()} cpu, Python '
                   f'{platform.python_version()}',
        'robots': args.robots, 'sim': {k: sim[k] for k in keys},
        'ros': {**{k: ros[k] for k in keys}, 'startup_s': ros['startup_s'],
                'clock_rate': ros['clock_rate'], 'executor': ros['executor'],
                'node_cpu_s': round(total_cpu, 2), 'orchestrator_cpu_s': ros['orchestrator_cpu_s'],
                'processes': {n: c['cpu_s'] for n, c in ros['processes'].items()}},
        'coverage_time_ratio_ros_over_sim': round(ros['coverage_time_s']
                                                  / sim['coverage_time_s'], 4),
        'wall_time_ratio_ros_over_sim': round(ros['wall_time_s'] / sim['wall_time_s'], 3),
    }
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
