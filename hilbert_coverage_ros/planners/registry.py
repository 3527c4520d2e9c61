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

"""The baselines by name: ``rl.evaluate --baseline NAME`` and a planner's ``baseline:NAME``."""

from hilbert_coverage_ros.planners.base import Baseline
from hilbert_coverage_ros.planners.boustrophedon import Boustrophedon
from hilbert_coverage_ros.planners.hilbert_sweep import HilbertSweep
from hilbert_coverage_ros.planners.nearest_frontier import NearestFrontier
from hilbert_coverage_ros.planners.random_walk import RandomWalk

# One line a baseline; the order is that of ``--baseline all`` and of the CLI's help.
BASELINES = {cls.name: cls for cls in (
    RandomWalk,
    HilbertSweep,
    NearestFrontier,
    Boustrophedon,
)}


def make_baseline(name: str, seed: int = 0) -> Baseline:
    """Return a fresh baseline by its name in BASELINES, seeded with `seed`."""
    if name not in BASELINES:
        raise ValueError(f'baseline must be one of {sorted(BASELINES)}, got {name!r}')
    return BASELINES[name](seed)
