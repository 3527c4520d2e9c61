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
Benchmark CDR serialization: runtime.cdr's hand-written encoder against rosbags' serializer.

Messages of the sizes the graph publishes, built as the nodes build them (typestore classes): one
nav_msgs/Odometry, a nav_msgs/Path of 200 poses and a trajectory_msgs/MultiDOFJointTrajectory of
500 points. Each is serialized by `cdr.serialize_cdr` (the fast encoder) and by
`TYPESTORE.serialize_cdr` (rosbags), which must give the same bytes; the figures are the best
CPU microseconds per message over several rounds (CPU time: the steadier figure on a shared
machine). Usage: python bench/cdr.py [--rounds N]; the last line is one JSON object.
"""

import argparse
from collections.abc import Callable
import json
import os
import platform
import time
from typing import Any

from hilbert_coverage_ros.runtime import cdr, conversions, msgs
import numpy as np


def samples() -> dict[str, Any]:
    """Return {case: message} for the three types the fast encoder serves."""
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 50.0, 500)
    points = np.cumsum(rng.uniform(-1.0, 1.0, (200, 2)), axis=0)
    return {
        'odometry': conversions.odometry(1.0, 2.0, 0.3, 0.5, 0.1, 0.2, 123_456_789,
                                         position_variance=0.01),
        'path_200_poses': conversions.path_from_points(points, stamp_ns=1_000_000_000),
        'trajectory_500_points': conversions.multi_dof_joint_trajectory(
            t, np.sin(t), np.cos(t), 0.1 * t, np.cos(t), -np.sin(t), np.full(500, 0.1),
            reference_ns=1_000_000_000),
    }


def best_us(serialize: Callable[[], Any], rounds: int) -> float:
    """Return the best CPU microseconds per call over `rounds` rounds of about 50 ms each."""
    start = time.process_time()
    serialize()
    calls = max(1, int(0.05 / max(time.process_time() - start, 1e-6)))
    best = float('inf')
    for _ in range(rounds):
        start = time.process_time()
        for _ in range(calls):
            serialize()
        best = min(best, (time.process_time() - start) / calls)
    return best * 1e6


def main() -> None:
    """Print the table, then one JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--rounds', type=int, default=7, help='timed rounds (best kept)')
    args = parser.parse_args()
    rows = []
    for case, msg in samples().items():
        name = msgs.type_name(msg)
        fast = cdr.serialize_cdr(msg)
        if fast != bytes(msgs.TYPESTORE.serialize_cdr(msg, name)):
            raise SystemExit(f'{case}: the fast encoder and rosbags disagree')
        fast_us = best_us(lambda m=msg: cdr.serialize_cdr(m), args.rounds)
        rosbags_us = best_us(lambda m=msg, n=name: msgs.TYPESTORE.serialize_cdr(m, n),
                             args.rounds)
        rows.append({'case': case, 'bytes': len(fast), 'fast_us': round(fast_us, 2),
                     'rosbags_us': round(rosbags_us, 2),
                     'rosbags_over_fast': round(rosbags_us / fast_us, 2)})
    header = ('case', 'bytes', 'fast_us', 'rosbags_us', 'rosbags_over_fast')
    print(' '.join(f'{h:>18}' if i else f'{h:<22}' for i, h in enumerate(header)))
    for row in rows:
        print(' '.join(f'{row[h]!s:>18}' if i else f'{row[h]:<22}'
                       for i, h in enumerate(header)))
    figures = {'machine': f'{platform.machine()} {os.cpu_count()} cpu, Python '
                          f'{platform.python_version()}',
               'rosbags_over_fast': {row['case']: row['rosbags_over_fast'] for row in rows},
               'cases': rows}
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
