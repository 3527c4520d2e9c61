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
What a nav2 keep-out mask costs: loading it, its blocked cells, and the per-setpoint check.

A rendered floor plan's mask (core/floor_plan.py, 30 m x 50 m at 0.03 m, its keep-out
rectangle as occupied pixels) against the same rectangle as a keep_out_zones zone: the time of
safety.keep_out_violation for the kinematic model's guard (a 2-point step, twice per 50 Hz
step), near the zone and far from it, and for a bridge's 300-point trajectory; plus the mask's
load and its blocked 2 m cells. Best of 5 repeats of 2000 calls each.
Run: ``PYTHONPATH=. python bench/keepout_mask.py``; the last line is one JSON object.
"""

import json
from pathlib import Path
import sys
import tempfile
import time
import timeit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hilbert_coverage_ros.core.floor_plan import (  # noqa: E402
    FloorPlanSpec, render_floor_plan, write_floor_plan)
from hilbert_coverage_ros.nodes.common import map_from_params, MapParams  # noqa: E402
from hilbert_coverage_ros.robots import keepout_mask, safety  # noqa: E402
import numpy as np  # noqa: E402

MARGIN_M = 0.3  # params/swarm.yaml's keep_out_margin_m


def per_call_us(zones: list, path: np.ndarray, number: int = 2000) -> float:
    """Return the best-of-5 microseconds of one keep_out_violation call."""
    best = min(timeit.repeat(lambda: safety.keep_out_violation(path, zones), number=number,
                             repeat=5))
    return round(best / number * 1e6, 1)


def main() -> None:
    """Render the plan, time the checks, print a table and the JSON line."""
    plan = render_floor_plan(FloorPlanSpec(width_m=30.0, height_m=50.0, resolution=0.03,
                                           seed=2))
    with tempfile.TemporaryDirectory(prefix='keepout_mask_') as tmp:
        map_yaml, mask_yaml = write_floor_plan(plan, Path(tmp), 'depot')
        start = time.perf_counter()
        mask = keepout_mask.load_keepout_mask(mask_yaml, MARGIN_M)
        load_s = time.perf_counter() - start
        world = map_from_params(MapParams(map_yaml=str(map_yaml)))
        start = time.perf_counter()
        blocked = int((mask.blocked_cells(world) & world.free_mask).sum())
        cells_s = time.perf_counter() - start
    x0, y0, x1, y1 = plan.keep_out_box
    rectangle = safety.KeepOutZone.rectangle(x0, y0, x1, y1, margin=MARGIN_M)
    near = np.array([[x0 - 0.8, y0 + 0.5], [x0 - 0.78, y0 + 0.5]])  # 0.8 m from the zone
    far = near - 10.0
    xs = np.linspace(x0 - 10.0, x0 - 0.5, 300)
    trajectory = np.column_stack([xs, np.full(300, y0 + 0.5)])
    rows = []
    for what, path in (('guard step near', near), ('guard step far', far),
                       ('300-point trajectory', trajectory)):
        rows.append({'check': what, 'none_us': per_call_us([], path),
                     'rectangle_us': per_call_us([rectangle], path),
                     'mask_us': per_call_us([mask], path)})
    print(f'mask {mask.keep_out.shape[1]} x {mask.keep_out.shape[0]} px at {mask.resolution} m: '
          f'load + inflate {load_s * 1e3:.0f} ms, blocked cells {cells_s * 1e3:.1f} ms '
          f'({blocked} free 2 m cells)')
    print(f'{"check":22} {"no zone us":>10} {"rectangle us":>12} {"mask us":>8}')
    for r in rows:
        print(f'{r["check"]:22} {r["none_us"]:10.1f} {r["rectangle_us"]:12.1f} '
              f'{r["mask_us"]:8.1f}')
    print(json.dumps({'bench': 'keepout_mask', 'mask_pixels': int(mask.keep_out.size),
                      'load_ms': round(load_s * 1e3, 1),
                      'blocked_cells_ms': round(cells_s * 1e3, 2),
                      'blocked_cells': blocked, 'checks': rows,
                      'mask_vs_rectangle_guard_near': round(
                          rows[0]['mask_us'] / rows[0]['rectangle_us'], 2)}))


if __name__ == '__main__':
    main()
