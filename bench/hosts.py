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
Benchmark the swarm across hosts beside the single-host ros run (needs root and rclpy).

Runs `swarm --runtime ros` and then `swarm --runtime ros --hosts` (the CLI, as a user does) on
the same params, map and policy; prints coverage, coverage time, discovery time, real-time
factor and each robot link's bytes (veth counters) per second of sim time (a real Spot runs
at 1x: that is its Wi-Fi load) and of wall time. Extra arguments after `--` go to the hosts
run only (`-- --cut-link 1@60:30`). The last line is one JSON object.
"""

import argparse
import json
import os
from pathlib import Path
import platform
import tempfile

from runtimes import bench_environment, run_swarm

KEYS = ('coverage_ratio', 'redundancy', 'coverage_time_s', 'sim_time_s', 'wall_time_s',
        'real_time_factor', 'startup_s', 'bag_mb', 'exit')


def main() -> None:
    """Run both, print the tables and the JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--robots', type=int, default=4)
    parser.add_argument('--grid', default=None, help='generated W or WxH map (default: params)')
    parser.add_argument('--no-single', action='store_true', help='the hosts run only')
    parser.add_argument('hosts_args', nargs='*', help='after --: for the hosts run only')
    args = parser.parse_args()
    extra = ['--robots', str(args.robots)] + (['--grid', args.grid] if args.grid else [])
    env = bench_environment()
    with tempfile.TemporaryDirectory(prefix='bench_hosts_') as tmpdir:
        tmp = Path(tmpdir)
        runs = {} if args.no_single else {'ros': run_swarm('ros', tmp, extra, env)}
        runs['ros --hosts'] = run_swarm('ros', tmp, extra + ['--hosts'] + args.hosts_args, env,
                                        label='hosts')
    print(f'{"figure":<18}' + ''.join(f'{name:>14}' for name in runs))
    for key in KEYS:
        print(f'{key:<18}' + ''.join(f'{run[key]:>14.3f}' for run in runs.values()))
    hosts = runs['ros --hosts']['hosts']
    print(f'{"link":<10} {"up B":>10} {"down B":>10} {"B per sim s":>12} {"B per wall s":>13}'
          f' {"discovery B":>12}')
    for robot, link in hosts['links'].items():
        print(f'{robot:<10} {link["bytes_up"]:>10} {link["bytes_down"]:>10} '
              f'{link["bytes_per_sim_s"]:>12} {link["bytes_per_wall_s"]:>13} '
              f'{hosts["discovery_bytes"][robot]:>12}')
    for event in hosts['faults'] + hosts['reachability']:
        print(f'  t {event["t_s"]:>8.2f} s  {event["robot"]}: '
              f'{event.get("event") or event["state"]}')
    print(json.dumps({
        'machine': f'{platform.machine()} {os.cpu_count()} cpu, Python '
                   f'{platform.python_version()}',
        'robots': args.robots, **{name: {k: run[k] for k in KEYS} for name, run in runs.items()},
        'hosts': hosts}))


if __name__ == '__main__':
    main()
