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
Benchmark the rosbag replay analysis: odometry messages analysed per second.

Writes a bag of 4 robots x 50,000 odometry messages (50 Hz, re-planned every 10 s), times
``bags.analysis.analyse`` and a naive peer (typestore deserialisation of every message and a
Python distance loop) on the same bag, and checks that both agree; for MCAP also the salvage
path (the same bag without its metadata.yaml, read by the mcap package), which must agree too.
"""

import argparse
import json
import math
from pathlib import Path
import sys
import tempfile
import time
import tracemalloc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))

from bag_messages import NS, occupancy, odom, plan, TS  # noqa: E402  the tests' message builders
from hilbert_coverage_ros.bags.analysis import analyse  # noqa: E402
import numpy as np  # noqa: E402
from rosbags.rosbag2 import Reader, StoragePlugin, Writer  # noqa: E402

RATE_HZ = 50
SPEED_MPS = 0.8
REPLAN_S = 10.0
HORIZON = 16  # waypoints per plan
QUADRANT_CELLS = 20  # each robot sweeps a 20 x 20 m quadrant of a 40 x 40 m map, 1 m cells


def lawnmower(corner: tuple) -> np.ndarray:
    """Cell centres of a boustrophedon sweep of one quadrant, there and back."""
    rows = []
    for row in range(QUADRANT_CELLS):
        cols = np.arange(QUADRANT_CELLS)[::1 if row % 2 == 0 else -1]
        rows.append(np.column_stack([cols, np.full(QUADRANT_CELLS, row)]))
    sweep = np.concatenate(rows)
    return np.concatenate([sweep, sweep[::-1]]) + 0.5 + np.array(corner, float)


def write_bench_bag(path: Path, storage, robots: int, samples: int) -> int:
    """Write the benchmark bag; return the number of odometry messages."""
    dt_ns = NS // RATE_HZ
    with Writer(path, version=9, storage_plugin=storage) as writer:
        grid_conn = writer.add_connection('/coverage/map', 'nav_msgs/msg/OccupancyGrid',
                                          typestore=TS)
        grid_msg = occupancy(0, np.ones((40, 40), bool), 1.0)
        writer.write(grid_conn, 0, TS.serialize_cdr(grid_msg, 'nav_msgs/msg/OccupancyGrid'))
        streams = []
        for i in range(robots):
            route = lawnmower((20 * (i % 2), 20 * (i // 2 % 2)))
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])
            s = np.minimum(np.arange(samples) / RATE_HZ * SPEED_MPS, arc[-1])
            wiggle = 0.05 * np.sin(np.arange(samples) * 0.01)  # lateral error, metres
            xy = np.column_stack([np.interp(s, arc, route[:, 0]),
                                  np.interp(s, arc, route[:, 1]) + wiggle])
            streams.append((writer.add_connection(f'/robot_{i}/odom', 'nav_msgs/msg/Odometry',
                                                  typestore=TS),
                            writer.add_connection(f'/robot_{i}/waypoints', 'nav_msgs/msg/Path',
                                                  typestore=TS),
                            route, arc, s, xy))
        replan_every = int(REPLAN_S * RATE_HZ)
        for k in range(samples):
            t_ns = 1 + k * dt_ns
            for odom_conn, plan_conn, route, arc, s, xy in streams:
                if k % replan_every == 0:
                    at = int(np.searchsorted(arc, s[k], side='right')) - 1
                    writer.write(plan_conn, t_ns - 1, TS.serialize_cdr(
                        plan(t_ns - 1, route[at:at + HORIZON]), 'nav_msgs/msg/Path'))
                writer.write(odom_conn, t_ns, TS.serialize_cdr(
                    odom(t_ns, float(xy[k, 0]), float(xy[k, 1])), 'nav_msgs/msg/Odometry'))
    return robots * samples


def naive_peer(bag: Path) -> dict:
    """Deserialise every message with the typestore; per-sample Python loop over segments."""
    plans: dict = {}
    sums: dict = {}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            msg = TS.deserialize_cdr(raw, conn.msgtype)
            namespace, _, role = conn.topic.rpartition('/')
            if role == 'waypoints':
                plans[namespace] = [(p.pose.position.x, p.pose.position.y) for p in msg.poses]
            elif role == 'odom' and namespace in plans:
                px, py = msg.pose.pose.position.x, msg.pose.pose.position.y
                plan = plans[namespace]
                best = math.inf
                for (ax, ay), (bx, by) in zip(plan[:-1], plan[1:], strict=False):
                    dx, dy = bx - ax, by - ay
                    span = dx * dx + dy * dy
                    along = (px - ax) * dx + (py - ay) * dy
                    u = 0.0 if span == 0 else max(0.0, min(1.0, along / span))
                    best = min(best, math.hypot(px - ax - u * dx, py - ay - u * dy))
                total, count = sums.get(namespace, (0.0, 0))
                sums[namespace] = (total + best, count + 1)
    return {ns.lstrip('/'): total / count for ns, (total, count) in sums.items()}


def traced_peak_mib(bag: Path) -> float:
    """Peak Python heap (MiB) while analysing the bag."""
    tracemalloc.start()
    analyse(str(bag))
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return peak


def timed_salvage(bag: Path) -> tuple:
    """Analyse the bag with its metadata.yaml hidden (the salvage path); (seconds, result)."""
    metadata = bag / 'metadata.yaml'
    hidden = metadata.rename(bag / 'metadata.yaml.hidden')
    try:
        t0 = time.perf_counter()
        result = analyse(str(bag))
        return time.perf_counter() - t0, result
    finally:
        hidden.rename(metadata)


def main() -> int:
    """Run the benchmark; print a table and, last, one JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--robots', type=int, default=4)
    parser.add_argument('--samples', type=int, default=50_000, help='odometry messages per robot')
    parser.add_argument('--storage', choices=['mcap', 'sqlite3'], default='mcap')
    args = parser.parse_args()
    storage = StoragePlugin.MCAP if args.storage == 'mcap' else StoragePlugin.SQLITE3
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bench'
        t0 = time.perf_counter()
        odom_messages = write_bench_bag(bag, storage, args.robots, args.samples)
        write_s = time.perf_counter() - t0
        bag_mib = sum(p.stat().st_size for p in bag.iterdir()) / 2**20

        t0 = time.perf_counter()
        result = analyse(str(bag))
        fast_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        naive = naive_peer(bag)
        naive_s = time.perf_counter() - t0
        salvage_s, salvaged = timed_salvage(bag) if args.storage == 'mcap' else (None, None)
        peak_mib = traced_peak_mib(bag)
        small = Path(tmp) / 'quarter'
        write_bench_bag(small, storage, args.robots, args.samples // 4)
        small_peak_mib = traced_peak_mib(small)

    agree = max(abs(result.robots[name]['mean_lateral_deviation_m'] - value)
                for name, value in naive.items())
    fast_rate, naive_rate = odom_messages / fast_s, odom_messages / naive_s
    salvage_rate = None if salvage_s is None else odom_messages / salvage_s
    salvage_agrees = salvaged is None or (salvaged.partial and salvaged.robots == result.robots
                                          and salvaged.swarm == result.swarm)
    print(f'bag: {args.storage}, {odom_messages} odometry messages from {args.robots} robots, '
          f'{bag_mib:.1f} MiB, written in {write_s:.1f} s')
    print(f'{"analysis":<34} {"seconds":>8} {"odom msgs/s":>12}')
    print(f'{"bags.analysis.analyse (streaming)":<34} {fast_s:>8.2f} {fast_rate:>12,.0f}')
    print(f'{"naive: typestore + Python loop":<34} {naive_s:>8.2f} {naive_rate:>12,.0f}')
    if salvage_s is not None:
        print(f'{"salvage: no metadata.yaml (mcap)":<34} {salvage_s:>8.2f} {salvage_rate:>12,.0f}')
    print(f'speed-up {fast_rate / naive_rate:.1f}x; mean deviations agree to {agree:.1e} m'
          + ('' if salvaged is None else
             f'; salvage gives {"the same" if salvage_agrees else "OTHER"} figures'))
    print(f'peak traced memory of the analysis: {peak_mib:.1f} MiB for this bag, '
          f'{small_peak_mib:.1f} MiB for a bag a quarter as long')
    print(json.dumps({
        'storage': args.storage, 'odom_messages': odom_messages, 'bag_mib': round(bag_mib, 1),
        'fidelity_s': round(fast_s, 3), 'fidelity_msgs_per_s': round(fast_rate),
        'naive_s': round(naive_s, 3), 'naive_msgs_per_s': round(naive_rate),
        'salvage_s': None if salvage_s is None else round(salvage_s, 3),
        'salvage_msgs_per_s': None if salvage_rate is None else round(salvage_rate),
        'salvage_agrees': salvage_agrees,
        'speedup': round(fast_rate / naive_rate, 2), 'max_mean_deviation_diff_m': agree,
        'peak_traced_mib': round(peak_mib, 1),
        'peak_traced_mib_quarter_bag': round(small_peak_mib, 1), 'target_msgs_per_s': 50_000,
        'meets_target': fast_rate >= 50_000}))
    return 0 if agree < 1e-9 and salvage_agrees else 1


if __name__ == '__main__':
    sys.exit(main())
