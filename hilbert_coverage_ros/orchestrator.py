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
Start a simulated Spot swarm: every node of docs/design.md's graph per robot, plus the monitor.

`--runtime sim` runs them all on SimNodes in one process on a simulated clock (faster than real
time) and records every topic to an MCAP bag; `--runtime ros` runs every node as its own rclpy
process over DDS on a sim clock that this process publishes, records the bag with a recorder node
(or `ros2 bag record`), watches the swarm and stops every child cleanly. Both give the same
summary, JSON and plot.
"""

import argparse
from collections.abc import Sequence
import datetime
import json
import logging
from pathlib import Path
import sys
from typing import Optional

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.runtime.launch import EXECUTORS
from hilbert_coverage_ros.runtime.params_file import load_ros2_params_yaml
from hilbert_coverage_ros.runtime.ros_swarm import ClockSettings
from hilbert_coverage_ros.runtime.stop import StopRequest
from hilbert_coverage_ros.swarm.config import (
    check_params_file, default_params_file, MAX_GRID_SIDE, MAX_ROBOTS, MAX_SIM_TIME_S,
    SwarmConfig)
from hilbert_coverage_ros.swarm.faults import parse_fault, robot_failures
from hilbert_coverage_ros.swarm.observer import format_summary, SwarmObserver, SwarmResult
from hilbert_coverage_ros.swarm.plot import swarm_backdrop, write_plot
from hilbert_coverage_ros.swarm.runtimes import (
    DEFAULT_RUNTIME, load_runtime, RunOptions, RUNTIMES, runtimes_help)


def parse_grid(text: str) -> tuple:
    """Parse '32' or '32x24' (width x height, cells)."""
    parts = text.lower().split('x')
    try:
        sides = [int(p) for p in parts]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f'--grid {text!r}: expected W or WxH') from exc
    if len(sides) not in (1, 2) or not 1 <= min(sides) <= max(sides) <= MAX_GRID_SIDE:
        raise argparse.ArgumentTypeError(
            f'--grid {text!r}: expected W or WxH, sides in [1, {MAX_GRID_SIDE}]')
    return sides[0], sides[-1]


def build_parser() -> argparse.ArgumentParser:
    """Return the command-line parser of `swarm`."""
    parser = OneLineErrorParser(
        prog='swarm', description=__doc__.strip().splitlines()[0])
    parser.add_argument('--robots', type=int, default=None,
                        help=f'robots, 1-{MAX_ROBOTS} and at most the free cells '
                        '(default: coverage_monitor.robots in --params)')
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--map', dest='map_yaml', default=None,
                        help='nav2 map_server YAML (default: the params file map)')
    source.add_argument('--grid', type=parse_grid, default=None,
                        help=f'generate a W or WxH cell map instead (sides 1-{MAX_GRID_SIDE})')
    parser.add_argument('--density', type=float, default=None,
                        help='generated map: obstacle fraction in [0, 1)')
    parser.add_argument('--map-seed', type=int, default=None, help='generated map: seed')
    parser.add_argument('--cell-size', type=float, default=None,
                        help="m, side of a coverage cell, in [0.001, 1000]: a generated map's "
                        'cells, or the cells a loaded --map finer than this is coarsened to '
                        "(default: the params file's map_cell_size_m)")
    parser.add_argument('--policy', default=None,
                        help="planner policy: shipped name, path or 'baseline:<name>'")
    parser.add_argument('--keep-out', dest='keep_out_zones', default=None,
                        metavar="'X0 Y0 X1 Y1; ...'",
                        help='keep-out rectangles, map-frame metres, for every planner, bridge, '
                        "simulator and the monitor (default: the params file's)")
    parser.add_argument('--keepout-mask', dest='keepout_mask', default=None, metavar='YAML',
                        help='nav2 keepout filter mask (map_server YAML, occupied = keep out) '
                        'for every planner, bridge, simulator and the monitor, beside --keep-out')
    parser.add_argument('--params', type=Path, default=default_params_file(),
                        help='ROS 2 parameters file for every node (default: %(default)s)')
    parser.add_argument('--bag', type=Path, default=None,
                        help='bag directory to create (default: out/swarm_<time>)')
    parser.add_argument('--no-bag', action='store_true', help='do not record a bag')
    parser.add_argument('--max-sim-time', type=float, default=1800.0,
                        help='s of sim time, stop here if not covered, in '
                        f'(0, {MAX_SIM_TIME_S:g}] (default: %(default)s)')
    parser.add_argument('--json', type=Path, default=None, help='write the summary JSON here')
    parser.add_argument('--plot', type=Path, default=None,
                        help='PNG of paths over the coverage map (default: out/swarm_<time>.png)')
    parser.add_argument('--no-plot', action='store_true', help='do not write the PNG')
    parser.add_argument('--runtime', choices=tuple(RUNTIMES), default=DEFAULT_RUNTIME,
                        help=runtimes_help())
    parser.add_argument('--rate', type=float, default=ClockSettings.rate,
                        help='ros runtime: sim seconds per wall second at most, in [0.01, 1000] '
                        '(default: %(default)s)')
    parser.add_argument('--executor', choices=EXECUTORS, default='events',
                        help="ros runtime: the nodes' rclpy executor: 'events' (rclpy's "
                        "EventsExecutor, experimental upstream, 40 %% less CPU here) or 'single' "
                        '(SingleThreadedExecutor, what a node started alone spins; '
                        'default: %(default)s)')
    parser.add_argument('--hosts', action='store_true',
                        help='ros runtime: every robot on a host of its own (a network '
                        'namespace, needs root) and a base station, DDS between them')
    parser.add_argument('--cut-link', action='append', default=[], metavar='I@T:D',
                        help="--hosts: cut robot I's link at T s of sim time for D s (repeatable)")
    parser.add_argument('--kill-host', action='append', default=[], metavar='I@T',
                        help="--hosts: kill every process of robot I's host at T s (repeatable)")
    parser.add_argument('--fail-robot', action='append', default=[], metavar='I@T',
                        help="robot I's bridge fails for good at T s of sim time: no more "
                        'setpoints, its odometry and status go silent; the monitor drops it '
                        'and the others take over its cells (repeatable; sim and ros runtimes)')
    parser.add_argument('-v', '--verbose', action='store_true', help="show nodes' INFO lines")
    return parser


def config_from_args(args: argparse.Namespace) -> SwarmConfig:
    """Turn parsed arguments into a SwarmConfig (reads --params for the default robot count)."""
    params_file = Path(args.params)
    if not params_file.is_file():
        raise FileNotFoundError(f'--params {str(params_file)!r} not found')
    robots = args.robots
    if robots is None:
        robots = load_ros2_params_yaml(params_file, '/' + graph.MONITOR).get('robots')
        if robots is None:
            robots = graph.NODES[graph.MONITOR].params_class().robots
    check_params_file(params_file, int(robots))
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    bag = None if args.no_bag else (args.bag or Path('out') / f'swarm_{stamp}')
    if bag is not None and bag.exists():
        raise FileExistsError(f'--bag {str(bag)!r} exists already')
    width, height = args.grid if args.grid else (None, None)
    return SwarmConfig(robots=int(robots), params_file=params_file,
                       max_sim_time_s=float(args.max_sim_time), bag=bag,
                       map_yaml=args.map_yaml, grid_width=width, grid_height=height,
                       density=args.density, map_seed=args.map_seed,
                       cell_size_m=args.cell_size, policy=args.policy,
                       keep_out_zones=args.keep_out_zones, keepout_mask=args.keepout_mask)


def write_outputs(args: argparse.Namespace, result: SwarmResult, observer: SwarmObserver,
                  config: SwarmConfig) -> None:
    """Print the summary table; write the plot and the JSON the arguments ask for."""
    print(format_summary(result))
    if not args.no_plot:
        stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
        plot = args.plot or Path('out') / f'swarm_{stamp}.png'
        write_plot(observer, plot, swarm_backdrop(config))
        print(f'plot {plot}')
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result.summary(), indent=2) + '\n', encoding='utf-8')


def run(args: argparse.Namespace, stop: StopRequest) -> int:
    """Run the swarm the arguments describe until done or stopped; return the exit code."""
    config = config_from_args(args)
    if args.hosts and args.runtime != 'ros':
        raise ValueError('--hosts needs --runtime ros')
    faults = tuple(parse_fault('cut', text) for text in args.cut_link) + tuple(
        parse_fault('kill', text) for text in args.kill_host) + tuple(
        parse_fault('fail', text) for text in args.fail_robot)
    robot_failures(faults, config.robots)
    options = RunOptions(clock=ClockSettings(rate=float(args.rate)), verbose=args.verbose,
                         executor=args.executor, hosts=args.hosts, faults=faults)
    end = load_runtime(args.runtime).run(config, options, stop)
    write_outputs(args, end.result, end.observer, config)
    if end.message is not None:
        print(end.message, file=sys.stderr)
    return end.code


def main(argv: Optional[Sequence[str]] = None) -> int:
    """
    Run `swarm` (console script).

    Exit 0 covered, 1 time limit, 2 bad input, 3 a node failed (ros runtime), 128 + the signal
    on SIGINT (130), SIGTERM (143) or SIGHUP (129), with the bag finished.
    """
    args = build_parser().parse_args(argv)
    load_runtime(args.runtime).prepare()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format='%(levelname)s %(message)s')
    try:
        with StopRequest() as stop:
            return run(args, stop)
    except (ValueError, OSError) as exc:
        print(f'swarm: {exc}', file=sys.stderr)
        return 2
    except RuntimeError as exc:  # the embedded executor's own failure (a message storm)
        print(f'swarm: {exc} (the bag is finished)', file=sys.stderr)
        return 3


if __name__ == '__main__':
    sys.exit(main())
