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
Keep-out zones before and after the planners and the monitor knew them (docs/reliability.md).

The swarm of params/swarm.yaml (4 robots, 16 x 16 cells of 2 m) with one zone, twice on the
embedded runtime: *before*, the zone only on the bridges and the simulators (the planners plan
through it and the bridges drop those plans, as before `swarm --keep-out`); *after*,
`swarm --keep-out ZONE`, the zone on every node. Each run records a bag, read back for the
bridges' keep-out drops and for the ground truth: whether it enters the zone (inflated by the
bridge's margin) and how near it comes to the zone itself.

Run: ``python bench/keep_out.py [--zone '14 16 20 18'] [--max-sim-time 600]``.
"""

import argparse
import json
from pathlib import Path
import tempfile

from hilbert_coverage_ros.bags.analysis import robot_positions
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.runtime import conversions
from hilbert_coverage_ros.runtime.params_file import load_ros2_params_yaml
from hilbert_coverage_ros.swarm import sim_run
from hilbert_coverage_ros.swarm.config import default_params_file, SwarmConfig
import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

CENTRE_ZONE = '14 16 20 18'  # cells (7, 8) .. (9, 8) of the default map: 3 free cells


def keep_out_drops(bag: Path) -> int:
    """Return the bridges' keep-out drops in a bag (their last status, summed over robots)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    last = {}
    with Reader(bag) as reader:
        status = [c for c in reader.connections if c.topic.endswith('/status')]
        for conn, _, raw in reader.messages(status):
            for entry in conversions.statuses_from_diagnostic_array(
                    store.deserialize_cdr(raw, conn.msgtype)):
                if entry['name'] == 'spot_bridge/keep_out':
                    last[conn.topic] = int(entry['values']['drops'])
    return sum(last.values())


def rectangle_distance(xy: np.ndarray, zone: str) -> float:
    """Return the least distance (m) of points (N, 2) from the rectangles of `zone`."""
    nearest = np.inf
    for z in safety.parse_keep_out_zones(zone, 0.0):
        lo, hi = z.vertices.min(axis=0), z.vertices.max(axis=0)
        gap = np.maximum(np.maximum(lo - xy, xy - hi), 0.0)
        nearest = min(nearest, float(np.hypot(gap[:, 0], gap[:, 1]).min()))
    return nearest


def run(name: str, zone: str, max_sim_time_s: float, out: Path) -> dict:
    """Run the swarm one way; return its figures."""
    params = default_params_file()
    bag = out / name
    if name == 'before':
        guards = {'keep_out_zones': zone}
        cfg = SwarmConfig(
            robots=4, params_file=params, max_sim_time_s=max_sim_time_s, bag=bag,
            extra={'/**/spot_bridge': guards, '/**/kinematic_sim': guards})
    else:
        cfg = SwarmConfig(robots=4, params_file=params, max_sim_time_s=max_sim_time_s,
                          bag=bag, keep_out_zones=zone)
    result, observer = sim_run.run_sim(cfg)
    margin = load_ros2_params_yaml(params, '/robot_0/spot_bridge')['keep_out_margin_m']
    zones = safety.parse_keep_out_zones(zone, margin)
    truth = robot_positions(str(bag))
    coverage = conversions.grid_from_occupancy(observer.coverage_map)
    cells = int((np.asarray(coverage.data) != 100).sum())
    return {
        'run': name, 'covered': result.covered, 'coverage_ratio': result.coverage_ratio,
        'monitor_cells': cells, 'coverage_time_s': result.coverage_time_s,
        'sim_time_s': result.sim_time_s, 'wall_time_s': result.wall_time_s,
        'keep_out_drops': keep_out_drops(bag),
        'truth_enters_zone': any(safety.keep_out_violation(xy, zones) is not None
                                 for xy in truth.values()),
        'truth_clearance_m': round(min(rectangle_distance(xy, zone) for xy in truth.values()),
                                   3)}


def main() -> None:
    """Run before and after; print a table and the JSON summary."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--zone', default=CENTRE_ZONE)
    parser.add_argument('--max-sim-time', type=float, default=600.0)
    args = parser.parse_args()
    sim_run.prepare()
    with tempfile.TemporaryDirectory(prefix='keep_out_') as tmp:
        rows = [run(name, args.zone, args.max_sim_time, Path(tmp)) for name in ('before', 'after')]
    print(f'{"run":7} {"covered":>7} {"ratio":>6} {"cells":>5} {"cov. time s":>11} '
          f'{"sim s":>6} {"wall s":>6} {"drops":>5} {"enters":>6} {"clearance m":>11}')
    for r in rows:
        print(f'{r["run"]:7} {str(r["covered"]):>7} {r["coverage_ratio"]:6.3f} '
              f'{r["monitor_cells"]:5d} {r["coverage_time_s"]:11.1f} {r["sim_time_s"]:6.1f} '
              f'{r["wall_time_s"]:6.1f} {r["keep_out_drops"]:5d} '
              f'{str(r["truth_enters_zone"]):>6} {r["truth_clearance_m"]:11.3f}')
    before, after = rows
    print(json.dumps({'bench': 'keep_out', 'zone': args.zone, 'runs': rows,
                      'coverage_after_vs_before': after['coverage_ratio'] / max(
                          before['coverage_ratio'], 1e-9)}))


if __name__ == '__main__':
    main()
