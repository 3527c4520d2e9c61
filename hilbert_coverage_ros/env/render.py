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

"""Pictures of a `CoverageCore` env: an RGB array (PettingZoo's render) and a titled PNG."""

from pathlib import Path

from hilbert_coverage_ros.env.core import CoverageCore
import numpy as np


def render_rgb(core: CoverageCore, env: int = 0, scale: int = 8) -> np.ndarray:
    """Image of env `env` of `core` as (H * scale, W * scale, 3) uint8, row 0 at the bottom."""
    free = core.free_masks()[env]
    visits = core.visit_counts()[env]
    img = np.empty(free.shape + (3,), dtype=np.float64)
    img[...] = (1.0, 1.0, 1.0)
    shade = np.clip(visits / 4.0, 0.0, 1.0)[..., None]
    seen = visits > 0
    img[seen] = ((0.62, 0.82, 1.0) * (1 - shade) + (0.1, 0.3, 0.75) * shade)[seen]
    zones = core.layouts[env].grid_map.reward_mask & ~seen
    img[zones] = (1.0, 0.8, 0.1)
    img[~free] = (0.15, 0.15, 0.15)
    cells = core.positions()[env]
    colours = _agent_colours(core.num_agents)
    img[cells[:, 1], cells[:, 0]] = colours
    img = np.repeat(np.repeat(img[::-1], scale, axis=0), scale, axis=1)
    return (img * 255).round().astype(np.uint8)


def save_png(core: CoverageCore, path, env: int = 0, scale: int = 8) -> Path:
    """Write env `env` of `core` as a PNG titled with its coverage figures; return the path."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    stats = core.episode_stats(np.array([env]))
    fig = Figure(figsize=(6, 6.4), dpi=100)
    ax = fig.add_subplot()
    ax.imshow(render_rgb(core, env, scale), interpolation='nearest',
              extent=(0, core.width, 0, core.height))
    ax.set_title(f'step {int(core.t[env])}  coverage {stats["coverage_ratio"][0]:.3f}  '
                 f'redundancy {stats["redundancy"][0]:.3f}')
    ax.set_xlabel('x (cells)')
    ax.set_ylabel('y (cells)')
    path = Path(path)
    fig.savefig(path)
    return path


def _agent_colours(n: int) -> np.ndarray:
    """Return a distinct RGB colour in [0, 1] per agent."""
    from matplotlib import colormaps
    return np.asarray(colormaps['tab20'](np.arange(n) % 20))[:, :3] * 0.8
