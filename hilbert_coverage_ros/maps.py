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
Write generated coverage maps as nav2 map_server files (the ``maps`` CLI).

``python -m hilbert_coverage_ros.maps --kind rooms --seed 1000 --size 64 --count 5 --out DIR``
writes ``DIR/rooms_64x64_s1000.yaml`` (+ ``.pgm``) ... ``_s1004``, one pixel per cell of
``--resolution`` m: the held-out floor plans of ``rl.evaluate --maps rooms --seed 0`` (their
reward zones aside: ``--reward-zones``, default none), ready for
``swarm --map`` or ``rl.evaluate --map``. Prints the YAML paths; bad input exits 2 with one line.
"""

import argparse
from pathlib import Path
import sys
from typing import Optional

from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core.grid import check_resolution, GridMap
from hilbert_coverage_ros.core.map_files import save_map
from hilbert_coverage_ros.core.structured_maps import generate_kind, MAP_KINDS

MAX_SIDE = 4096  # cells: the largest map side written
MAX_COUNT = 1000  # maps per call


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser."""
    parser = OneLineErrorParser(prog='python -m hilbert_coverage_ros.maps',
                                description='Write generated coverage maps as nav2 map files.')
    parser.add_argument('--kind', choices=MAP_KINDS, default='rooms',
                        help='iid obstacles or rooms (floor plans); default %(default)s')
    parser.add_argument('--seed', type=int, default=0, help='seed of the first map')
    parser.add_argument('--size', type=int, default=64, help='map width, cells')
    parser.add_argument('--height', type=int, default=None, help='map height (default --size)')
    parser.add_argument('--count', type=int, default=1, help='maps, seeds seed .. seed+count-1')
    parser.add_argument('--resolution', type=float, default=2.0, help='cell side, m')
    parser.add_argument('--obstacle-density', type=float, default=0.1,
                        help='obstacle fraction of iid maps')
    parser.add_argument('--reward-zones', type=int, default=0,
                        help='reward-zone cells per map (the reward_zones key)')
    parser.add_argument('--out', type=Path, required=True, help='directory to write to')
    return parser


def write_maps(args: argparse.Namespace) -> list:
    """Generate and write the maps the arguments ask for; return the YAML paths."""
    height = args.size if args.height is None else args.height
    for flag, value, top in (('--size', args.size, MAX_SIDE), ('--height', height, MAX_SIDE),
                             ('--count', args.count, MAX_COUNT)):
        if not 1 <= value <= top:
            raise ValueError(f'{flag} must be in [1, {top}], got {value}')
    resolution = check_resolution(args.resolution, '--resolution')
    if args.seed < 0:
        raise ValueError(f'--seed must be >= 0, got {args.seed}')
    args.out.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in range(args.seed, args.seed + args.count):
        cells = generate_kind(args.kind, args.size, height, args.obstacle_density,
                              args.reward_zones, seed=seed)
        grid_map = GridMap(free_mask=cells.free_mask, reward_mask=cells.reward_mask,
                           resolution=resolution)
        path = args.out / f'{args.kind}_{args.size}x{height}_s{seed}.yaml'
        save_map(grid_map, path)
        paths.append(path)
    return paths


def main(argv: Optional[list] = None) -> int:
    """Run the CLI; errors print one line on stderr and exit 2."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    try:
        paths = write_maps(args)
    except (ValueError, OSError) as exc:
        print(f'maps: error: {exc}', file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
