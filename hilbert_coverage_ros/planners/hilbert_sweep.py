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

"""The Hilbert-partition sweep baseline: an order sweep of the obstacle-aware Hilbert order."""

from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env import MapLayout
from hilbert_coverage_ros.planners.base import ActionSource
from hilbert_coverage_ros.planners.order_sweep import OrderActions, OrderSweep
import numpy as np


class HilbertSweep(OrderSweep):
    """The Hilbert-partition sweep: segments of the obstacle-aware Hilbert order."""

    name = 'hilbert_sweep'

    def order_of(self, layout: MapLayout) -> np.ndarray:
        """Return the obstacle-aware Hilbert order."""
        return layout.order

    @classmethod
    def robot_actions(cls, grid_map: GridMap, indexer: HilbertIndexer,
                      seed: int = 0) -> ActionSource:
        """Follow the obstacle-aware Hilbert order `indexer` gives `grid_map`."""
        return OrderActions(grid_map.free_mask, indexer.cells, grid_map.borders)
