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
import sys
from typing import Optional

from hilbert_coverage_ros.bags.analysis import analyse
from hilbert_coverage_ros.bags.reader import one_line
from hilbert_coverage_ros.bags.report import format_table, write_plots
from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core import map_files, visits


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
    parser.add_argument('--entry-margin', type=float, default=visits.DEFAULT_ENTRY_MARGIN_M,
                        metavar='M', help='m, a visit to a new cell counts once the robot is '
                        "this far inside it, as the coverage monitor's entry_margin_m; 0: "
                        'every change of cell (default: %(default)s)')
    return parser


def main(argv: Optional[list] = None) -> int:
    """Run the CLI; exit code 0 on a (possibly partial) result, 2 when nothing can be analysed."""
    args = build_parser().parse_args(argv)
    try:
        world = map_files.load_map(args.map) if args.map else None
        result = analyse(args.bag, world=world, keep_traces=bool(args.plot),
                         map_source=args.map, entry_margin_m=args.entry_margin)
        if args.plot:
            write_plots(result, args.plot)
    except (ValueError, OSError) as err:
        print(f'fidelity: error: {one_line(err)}', file=sys.stderr)
        return 2
    if result.partial:
        print(f'fidelity: warning: partial result: {"; ".join(result.problems)}', file=sys.stderr)
    if args.json:
        print(json.dumps(result.as_dict(), allow_nan=False))
    else:
        print(format_table(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
