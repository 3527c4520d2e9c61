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
Evaluation episodes on held-out maps for any team controller (a baseline or a policy's `act`).

Protocol (docs/design.md): K episodes per (method, grid, agents), one per held-out map, all K run
as one batch; map k is ``config.generated_map(G x G config, k, seed=seed + 1000 + k)`` (the i.i.d.
generator ``grid.generate_map`` by default, ``map_kinds='rooms'`` the floor plans of
`structured_maps`), the same maps for every method and team size (training must keep its
map seeds out of seed + 1000 ... seed + 1000 + K - 1, e.g. below 1000, to keep these held
out). On a fixed map (`evaluate_on_map`, e.g. a team's floor plan) the seeds vary the starts
instead: episode k's N agents start on distinct free cells drawn with seed + 1000 + k.
Agents start along the Hilbert order, the horizon is ceil(2 F / N), episodes end early when
covered, and the reward is unshaped (every method is scored on the same task reward).
Metrics come from the final visit grids through `metrics`.

Robots that fail (``failures=K``, `draw_failures`): K agents of each episode stop for good, each
at a step drawn from the episode's map seed. A failed Spot stays where it fell: its agent keeps
its cell (the others cannot enter it) and never moves again. The team is not told by a flag but
as the coverage monitor would tell it: the step after a robot's failure its report is missing
and the monitor reports it lost (`Baseline.robots_lost`, `CoverageCore.robots_lost` for the
policies' curve input), and the planners cut what is left among the survivors. The horizon
stays ceil(2 F / N) of the team at the start (an ideal team that loses K < N robots needs at
most F / (N - K) steps, within it for K <= N / 2); completed means the survivors covered every
free cell within it.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Optional, Union

from hilbert_coverage_ros.core import metrics
from hilbert_coverage_ros.core.grid import GridMap, STAY
from hilbert_coverage_ros.env import CoverageCore, EnvConfig
from hilbert_coverage_ros.env.config import generated_map
from hilbert_coverage_ros.planners.base import Baseline
import numpy as np

HELD_OUT_SEED_OFFSET = 1000  # map k of an evaluation with seed S uses seed S + 1000 + k
FAILURE_STREAM = 0xFA11  # the failure draw of map seed M is seeded (M, FAILURE_STREAM)
LOST_AFTER_STEPS = 1  # a failed robot's missing report: the monitor reports it one step later
RESULT_KEYS = ('method', 'agents', 'grid', 'episodes', 'coverage_ratio', 'coverage_ratio_std',
               'redundancy', 'redundancy_std', 'coverage_time', 'reward')

# What acts for every agent: a Baseline, or a policy's act from observations (M, width) float32
# to actions (M,) ints.
TeamController = Union[Baseline, Callable[[np.ndarray], np.ndarray]]


def evaluation_config(grid: int, agents: int, base: Optional[EnvConfig] = None) -> EnvConfig:
    """Return the evaluation EnvConfig: `base` (default EnvConfig()) with the protocol's fields."""
    base = base or EnvConfig()
    return base.replace(width=int(grid), height=int(grid), num_agents=int(agents),
                        start='hilbert', horizon=0, auto_reset=False, hilbert_shaping=False)


def evaluation_maps(grid: int, episodes: int, seed: int, config: Optional[EnvConfig] = None
                    ) -> list:
    """Return the K held-out maps of a G x G evaluation with `seed` (see the module docstring)."""
    if isinstance(episodes, bool) or int(episodes) != episodes or episodes < 1:
        raise ValueError(f'episodes must be an integer >= 1, got {episodes!r}')
    cfg = (config or EnvConfig()).replace(width=int(grid), height=int(grid))
    return [generated_map(cfg, k, int(seed) + HELD_OUT_SEED_OFFSET + k)
            for k in range(int(episodes))]


def map_starts(grid_map: GridMap, agents: int, episodes: int, seed: int) -> np.ndarray:
    """Return (K, N, 2) (x, y) starts on a fixed map: episode k's drawn with seed + 1000 + k."""
    free = np.flatnonzero(np.asarray(grid_map.free_mask, dtype=bool))
    if agents > len(free):
        raise ValueError(f'agents={agents} exceeds the {len(free)} free cells of the map')
    width = grid_map.free_mask.shape[1]
    cells = [np.random.default_rng(int(seed) + HELD_OUT_SEED_OFFSET + k).choice(
        free, size=int(agents), replace=False) for k in range(int(episodes))]
    flat = np.asarray(cells, dtype=np.int64).reshape(int(episodes), int(agents))
    return np.stack([flat % width, flat // width], axis=-1)


@dataclass(frozen=True)
class FailurePlan:
    """Which agents of each episode fail and at which step: robots, steps (B, K) int64."""

    robots: np.ndarray
    steps: np.ndarray  # the agent acts at steps 0 .. step - 1, then never moves again

    def down(self, t: np.ndarray, num_agents: int, delay: int = 0) -> np.ndarray:
        """Return (B, N) bool: agents failed `delay` steps or more before step `t` (B,)."""
        mask = np.zeros((len(self.robots), int(num_agents)), dtype=bool)
        rows = np.repeat(np.arange(len(self.robots)), self.robots.shape[1])
        hit = (np.asarray(t)[:, None] >= self.steps + delay).reshape(-1)
        mask[rows[hit], self.robots.reshape(-1)[hit]] = True
        return mask


def draw_failures(free_counts: Sequence[int], num_agents: int, failures: int,
                  map_seeds: Sequence[int]) -> FailurePlan:
    """
    Draw `failures` distinct agents per episode and the step each fails at, from its map seed.

    The steps are uniform in 1 .. max(1, F // N) (F free cells): within the time an ideal team
    needs for the whole map, so a failure strikes while there are cells left to cover.
    """
    if isinstance(failures, bool) or int(failures) != failures or not 0 <= failures < num_agents:
        raise ValueError(f'failures must be an integer in [0, agents - 1] = [0, '
                         f'{int(num_agents) - 1}], got {failures!r}')
    robots, steps = [], []
    for free, seed in zip(free_counts, map_seeds, strict=True):
        rng = np.random.default_rng((int(seed), FAILURE_STREAM))
        robots.append(rng.choice(int(num_agents), size=int(failures), replace=False))
        steps.append(rng.integers(1, max(1, int(free) // int(num_agents)) + 1,
                                  size=int(failures)))
    shape = (len(robots), int(failures))
    return FailurePlan(np.asarray(robots, dtype=np.int64).reshape(shape),
                       np.asarray(steps, dtype=np.int64).reshape(shape))


def run_episodes(controller: TeamController, config: EnvConfig, maps: Sequence[GridMap], *,
                 starts: Optional[np.ndarray] = None,
                 failures: Optional[FailurePlan] = None) -> dict:
    """
    Run one evaluation episode per map, batched; return per-episode arrays.

    `starts`, (K, N, 2) (x, y), overrides the start rule (`CoverageCore.reset`).

    Keys: coverage_ratio, redundancy, revisits_per_unique_cell, coverage_time (steps),
    reward (team return), steps (episode length), horizon, completed (bool). With `failures`
    the failed agents stay put from their step on and are reported lost LOST_AFTER_STEPS
    later (see the module docstring).
    """
    core = CoverageCore(config, num_envs=len(maps), seed=0, maps=maps)
    obs = core.reset(starts=starts)
    baseline = controller if isinstance(controller, Baseline) else None
    if baseline is not None:
        baseline.reset(core)
    b, n = core.num_envs, core.num_agents
    reported = np.zeros((b, n), dtype=bool)
    while not core.done.all():
        if failures is not None:
            lost = failures.down(core.t, n, LOST_AFTER_STEPS) & ~core.done[:, None]
            news = np.flatnonzero((lost & ~reported).any(axis=1))
            if news.size:
                reported |= lost
                core.robots_lost(reported, news)
                obs = core.observations()
                if baseline is not None:
                    baseline.robots_lost(core, reported, news)
        if baseline is not None:
            actions = baseline.act(core)
        else:
            actions = np.asarray(controller(obs.reshape(b * n, -1))).reshape(b, n)
        actions = actions.astype(np.int64)
        if failures is not None:
            actions[failures.down(core.t, n)] = STAY
        obs, _, _, _, _ = core.step(actions)
    visits = core.visit_counts()
    free = core.free_masks()
    ratio = np.asarray(metrics.coverage_ratio(visits, free), dtype=np.float64).reshape(b)
    return {
        'coverage_ratio': ratio,
        'redundancy': np.asarray(metrics.redundancy(visits)).reshape(b),
        'revisits_per_unique_cell': np.asarray(metrics.revisits_per_unique_cell(visits)
                                               ).reshape(b),
        'coverage_time': np.asarray(metrics.coverage_time(core.first_visit_times())).reshape(b),
        'reward': core.episode_return.copy(),
        'steps': core.t.astype(np.float64),
        'horizon': core.horizon.astype(np.float64),
        'completed': ratio >= 1.0,
    }


def _std(values: np.ndarray) -> float:
    """Sample standard deviation (ddof 1); 0 for a single episode."""
    return float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def summarise(method: str, grid: int, agents: int, episodes: dict, seed: int) -> dict:
    """Return the docs/design.md result dict (means over episodes, sample std) plus extras."""
    result = {'method': method, 'agents': int(agents), 'grid': int(grid),
              'episodes': int(len(episodes['coverage_ratio']))}
    for key in ('coverage_ratio', 'redundancy', 'coverage_time', 'reward',
                'revisits_per_unique_cell', 'steps'):
        result[key] = float(np.mean(episodes[key]))
        result[key + '_std'] = _std(episodes[key])
    result['horizon'] = float(np.mean(episodes['horizon']))
    result['completed'] = float(np.mean(episodes['completed']))
    result['seed'] = int(seed)
    result['map_seeds'] = [int(seed) + HELD_OUT_SEED_OFFSET + k
                           for k in range(result['episodes'])]
    return result


def evaluate(controller: TeamController, method: str, grid: int, agents: int, episodes: int,
             seed: int, base: Optional[EnvConfig] = None, failures: int = 0) -> dict:
    """
    Evaluate `controller` on the held-out maps of (grid, agents); return the result dict.

    With `failures` K > 0, K robots of each episode fail (`draw_failures`); the result then
    also holds ``failures`` (K).
    """
    config = evaluation_config(grid, agents, base)
    maps = evaluation_maps(grid, episodes, seed, config)
    plan = None
    if failures:
        seeds = [int(seed) + HELD_OUT_SEED_OFFSET + k for k in range(len(maps))]
        plan = draw_failures([int(np.count_nonzero(m.free_mask)) for m in maps], agents,
                             failures, seeds)
    result = summarise(method, grid, agents,
                       run_episodes(controller, config, maps, failures=plan), seed)
    if failures:
        result['failures'] = int(failures)
    return result


def evaluate_on_map(controller: TeamController, method: str, grid_map: GridMap, agents: int,
                    episodes: int, seed: int, base: Optional[EnvConfig] = None,
                    failures: int = 0) -> dict:
    """
    Evaluate `controller` K times on one fixed map, the seeds varying the starts (`map_starts`).

    The result dict has the keys of `evaluate`, ``grid`` the map's larger side, plus
    ``map_shape`` [rows, cols] and ``start_seeds`` in place of ``map_seeds``; failures are
    drawn from the start seeds as `evaluate` draws them from the map seeds.
    """
    height, width = np.shape(grid_map.free_mask)
    config = evaluation_config(width, agents, base).replace(height=height)
    starts = map_starts(grid_map, agents, episodes, seed)
    maps = [grid_map] * len(starts)
    plan = None
    if failures:
        seeds = [int(seed) + HELD_OUT_SEED_OFFSET + k for k in range(len(maps))]
        plan = draw_failures([int(np.count_nonzero(grid_map.free_mask))] * len(maps), agents,
                             failures, seeds)
    result = summarise(method, max(height, width), agents,
                       run_episodes(controller, config, maps, starts=starts, failures=plan), seed)
    result['start_seeds'] = result.pop('map_seeds')
    result['map_shape'] = [int(height), int(width)]
    if failures:
        result['failures'] = int(failures)
    return result


def markdown_table(results: Sequence[dict]) -> str:
    """Return a Markdown table of results: mean +- std per method, grid and team size."""
    lines = ['| method | grid | agents | coverage ratio | redundancy | coverage time (steps) '
             '| completed | episodes |',
             '|---|---|---|---|---|---|---|---|']
    for r in results:
        where = r.get('map') or f'{r["grid"]}x{r["grid"]}'  # a fixed map by its file
        lines.append(
            f'| {r["method"]} | {where} | {r["agents"]} '
            f'| {r["coverage_ratio"]:.3f} ± {r["coverage_ratio_std"]:.3f} '
            f'| {r["redundancy"]:.3f} ± {r["redundancy_std"]:.3f} '
            f'| {r["coverage_time"]:.1f} ± {r.get("coverage_time_std", 0.0):.1f} '
            f'| {r.get("completed", float("nan")):.2f} | {r["episodes"]} |')
    return '\n'.join(lines) + '\n'
