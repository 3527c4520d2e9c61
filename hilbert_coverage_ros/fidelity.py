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


"""The ``fidelity`` command: analyse a rosbag2 bag of a coverage run, print a table or JSON."""

import argparse
import json
import math
import sys
from typing import Optional

from hilbert_coverage_ros.bags.analysis import analyse, natural_key, robot_positions
from hilbert_coverage_ros.bags.reader import one_line
from hilbert_coverage_ros.bags.report import Backdrop, format_table, write_plots
from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core import map_files, visits
from hilbert_coverage_ros.robots.keepout_mask import KeepOutMask, load_keepout_mask


def build_parser() -> argparse.ArgumentParser:
    """Build the ``fidelity`` command line."""
    parser = OneLineErrorParser(
        prog='fidelity',
        description='Replay a rosbag2 bag (MCAP or sqlite3) of a coverage run: path fidelity '
                    '(lateral deviation of odom from the plan in force), coverage time, coverage '
                    'ratio and redundancy per robot and for the swarm.')
    parser.add_argument('bag', help='bag directory, .mcap or .db3 file')
    parser.add_argument('--json', action='store_true', help='print the result as one JSON object')
    parser.add_argument('--map', metavar='FILE',
                        help='nav2 map_server YAML map (default: /coverage/map in the bag)')
    parser.add_argument('--plot', metavar='DIR', help='write PNG figures to DIR')
    parser.add_argument('--floor-plan', metavar='FILE',
                        help='the fine nav2 map the run was coarsened from: the plots draw the '
                        'paths over it')
    parser.add_argument('--keepout-mask', metavar='FILE',
                        help='nav2 keepout filter mask (occupied = keep out): count the ground-'
                        'truth poses inside it, per robot (JSON key keepout_mask)')
    parser.add_argument('--entry-margin', type=float, default=visits.DEFAULT_ENTRY_MARGIN_M,
                        metavar='M', help='m, a visit to a new cell counts once the robot is '
                        "this far inside it, as the coverage monitor's entry_margin_m; 0: "
                        'every change of cell (default: %(default)s)')
    return parser


def mask_check(bag: str, mask: KeepOutMask, source: str) -> dict:
    """
    Return the ground-truth poses of each robot inside the mask's occupied pixels.

    {file, poses, poses_inside, min_clearance_m, robots: {ns: {poses, poses_inside,
    min_clearance_m}}}; the clearance is a lower bound (KeepOutMask.clearance_m), None
    without poses.
    """
    robots, total, inside, clear = {}, 0, 0, []
    for namespace, xy in sorted(robot_positions(bag, 'ground_truth').items(),
                                key=lambda kv: natural_key(kv[0])):
        hits = int(mask.inside(xy).sum()) if len(xy) else 0
        clearance = float(mask.clearance_m(xy).min()) if len(xy) else math.inf
        clearance = clearance if math.isfinite(clearance) else None  # no poses, empty mask
        robots[namespace.lstrip('/')] = {'poses': int(len(xy)), 'poses_inside': hits,
                                         'min_clearance_m': clearance}
        total, inside = total + len(xy), inside + hits
        clear += [] if clearance is None else [clearance]
    return {'file': source, 'poses': int(total), 'poses_inside': inside,
            'min_clearance_m': min(clear) if clear else None, 'robots': robots}


def format_mask_check(check: dict) -> str:
    """Return the table's keep-out lines: the poses inside the mask and the clearance."""
    def metres(value) -> str:
        return 'n/a' if value is None else f'{value:.2f} m'

    lines = [f'keep-out mask {check["file"]}: {check["poses_inside"]} of {check["poses"]} '
             f'ground-truth poses inside, clearance >= {metres(check["min_clearance_m"])}']
    for name, r in check['robots'].items():
        lines.append(f'  {name:<10} {r["poses_inside"]} of {r["poses"]} inside, clearance >= '
                     f'{metres(r["min_clearance_m"])}')
    return '\n'.join(lines)


def main(argv: Optional[list] = None) -> int:
    """Run the CLI; exit code 0 on a (possibly partial) result, 2 when nothing can be analysed."""
    args = build_parser().parse_args(argv)
    try:
        world = map_files.load_map(args.map) if args.map else None
        floor = map_files.load_occupancy(args.floor_plan) if args.floor_plan else None
        mask = load_keepout_mask(args.keepout_mask, 0.0) if args.keepout_mask else None
        result = analyse(args.bag, world=world, keep_traces=bool(args.plot),
                         map_source=args.map, entry_margin_m=args.entry_margin)
        check = None if mask is None else mask_check(args.bag, mask, args.keepout_mask)
        if args.plot:
            write_plots(result, args.plot, Backdrop(
                floor, None if mask is None else map_files.load_occupancy(args.keepout_mask)))
    except (ValueError, OSError) as err:
        print(f'fidelity: error: {one_line(err)}', file=sys.stderr)
        return 2
    if result.partial:
        print(f'fidelity: warning: partial result: {"; ".join(result.problems)}', file=sys.stderr)
    doc = result.as_dict()
    if check is not None:
        doc['keepout_mask'] = check
    if args.json:
        print(json.dumps(doc, allow_nan=False))
    else:
        print(format_table(result) + ('' if check is None else '\n' + format_mask_check(check)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
