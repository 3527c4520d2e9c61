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

"""The boustrophedon baseline: an order sweep of the column-wise lawn-mower order."""

from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env import MapLayout
from hilbert_coverage_ros.planners.base import ActionSource
from hilbert_coverage_ros.planners.order_sweep import OrderActions, OrderSweep
import numpy as np


def boustrophedon_order(layout: MapLayout) -> np.ndarray:
    """Return the free cells column by column, y up in even columns and down in odd ones."""
    free = layout.free_pad.reshape(-1, layout.row)[layout.pad:layout.pad + layout.height,
                                                   layout.pad:layout.pad + layout.width]
    ys, xs = np.nonzero(free)
    key_y = np.where(xs % 2 == 0, ys, -ys)
    order = np.lexsort((key_y, xs))
    return (ys[order] + layout.pad) * layout.row + xs[order] + layout.pad


class Boustrophedon(OrderSweep):
    """Boustrophedon partition: segments of the column-wise lawn-mower order (strips)."""

    name = 'boustrophedon'

    def order_of(self, layout: MapLayout) -> np.ndarray:
        """Return the lawn-mower order."""
        return boustrophedon_order(layout)

    @classmethod
    def robot_actions(cls, grid_map: GridMap, indexer: HilbertIndexer,
                      seed: int = 0) -> ActionSource:
        """Follow the lawn-mower order of `grid_map`."""
        layout = MapLayout(grid_map, pad=0)
        flat = boustrophedon_order(layout)
        return OrderActions(grid_map.free_mask,
                            np.stack([flat % layout.row, flat // layout.row], axis=1),
                            grid_map.borders)
