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

"""Tests of the env package: the batched core's rules, observations, rendering, PettingZoo API."""

import math

from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.core import metrics
from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.env.config import CHANNELS, EnvConfig, evaluation_horizon
from hilbert_coverage_ros.env.core import CoverageCore, hilbert_shaping
from hilbert_coverage_ros.env.observation import build_observation
from hilbert_coverage_ros.env.pettingzoo import CoverageEnv
from hilbert_coverage_ros.env.render import render_rgb, save_png
from hypothesis import given, settings, strategies as st
import numpy as np
from pettingzoo.test import parallel_api_test, parallel_seed_test
import pytest

N, S, E, W, STAY = 0, 1, 2, 3, 4


def corridor(length: int, reward_at=()) -> GridMap:
    """Make a 1-row corridor map (x = 0 .. length - 1), optional reward zones."""
    free = np.ones((1, length), dtype=bool)
    reward = np.zeros_like(free)
    for x in reward_at:
        reward[0, x] = True
    return GridMap(free_mask=free, reward_mask=reward)


def corridor_core(length: int, agents: int, zones=(), **changes) -> CoverageCore:
    cfg = EnvConfig(width=length, height=1, num_agents=agents, **changes)
    return CoverageCore(cfg, num_envs=1, maps=[corridor(length, zones)])


def xs(core: CoverageCore) -> list:
    return core.positions()[0, :, 0].tolist()


def test_parallel_api():
    parallel_api_test(CoverageEnv(EnvConfig(width=6, height=5, num_agents=3)), num_cycles=60)


def test_lowest_index_wins_a_contested_cell_and_losers_pay_the_penalty():
    core = corridor_core(4, 2)  # starts at x = 0 and x = 2 (cells 0 and F/2 of the order)
    assert xs(core) == [0, 2]
    _, reward, _, _, _ = core.step(np.array([[E, W]]))
    assert xs(core) == [1, 2]
    cfg = core.config
    assert reward[0, 0] == pytest.approx(-cfg.step_cost + cfg.new_cell_reward)
    assert reward[0, 1] == pytest.approx(-cfg.step_cost - cfg.blocked_penalty)


def test_swaps_are_cancelled_and_following_is_allowed():
    core = corridor_core(4, 2)
    core.step(np.array([[E, STAY]]))
    core.step(np.array([[E, W]]))  # agents at 1 and 2 would trade places
    assert xs(core) == [1, 2]
    core.step(np.array([[E, E]]))  # agent 0 follows agent 1
    assert xs(core) == [2, 3]


def test_a_move_into_a_staying_agent_is_cancelled_down_the_chain():
    core = corridor_core(9, 3)
    core.reset(starts=np.array([[[4, 0], [5, 0], [6, 0]]]))
    core.step(np.array([[E, E, E]]))  # a train moves together
    assert xs(core) == [5, 6, 7]
    core.step(np.array([[E, E, W]]))  # 6 <-> 7 is a swap: cancelled, and 5 -> 6 with it
    assert xs(core) == [5, 6, 7]
    core.step(np.array([[E, E, E]]))
    core.step(np.array([[E, E, E]]))  # the head is blocked by the wall, so nobody moves
    assert xs(core) == [6, 7, 8]
    _, reward, _, _, _ = core.step(np.array([[E, E, E]]))
    assert xs(core) == [6, 7, 8]
    assert np.allclose(reward, -core.config.step_cost - core.config.blocked_penalty)
    with pytest.raises(ValueError, match='starts'):
        core.reset(starts=np.array([[[0, 0], [0, 0], [1, 0]]]))


def test_blocked_moves_and_reward_zones():
    core = corridor_core(3, 1, zones=(1,))
    cfg = core.config
    _, reward, _, _, _ = core.step(np.array([[S]]))  # outside the map
    assert xs(core) == [0]
    assert reward[0, 0] == pytest.approx(-cfg.step_cost - cfg.blocked_penalty)
    _, reward, _, _, _ = core.step(np.array([[E]]))
    assert reward[0, 0] == pytest.approx(-cfg.step_cost + cfg.new_cell_reward
                                         + cfg.reward_zone_reward)
    core.step(np.array([[W]]))
    _, reward, _, _, _ = core.step(np.array([[E]]))  # second visit: no zone, no new cell
    assert reward[0, 0] == pytest.approx(-cfg.step_cost)


def test_potential_based_hilbert_shaping():
    core = corridor_core(4, 1, hilbert_shaping=True, shaping_alpha=3.0, shaping_gamma=0.9)
    plain = corridor_core(4, 1)
    h = core.layouts[0].indexer.index(np.arange(4), np.zeros(4, dtype=np.int64))
    _, shaped, _, _, _ = core.step(np.array([[E]]))
    _, base, _, _, _ = plain.step(np.array([[E]]))
    assert shaped[0, 0] - base[0, 0] == pytest.approx(0.9 * 3.0 * h[1] - 3.0 * h[0], abs=1e-6)


@settings(max_examples=50, deadline=None)
@given(st.floats(-2, 2), st.floats(0, 1), st.floats(0, 1), st.floats(0.5, 1.0),
       st.floats(0.0, 2.0))
def test_shaping_adds_exactly_gamma_phi_next_minus_phi(r, h, h_next, gamma, alpha):
    # float32 indices and rewards, as the core computes the term
    shaped = np.array([r], np.float32) + hilbert_shaping(
        np.array([h], np.float32), np.array([h_next], np.float32), gamma, alpha)
    expected = gamma * alpha * h_next - alpha * h
    assert shaped[0] - np.float32(r) == pytest.approx(expected, abs=1e-5)


def test_termination_when_covered_and_truncation_at_the_horizon():
    core = corridor_core(3, 1)
    assert core.horizon[0] == evaluation_horizon(3, 1) == 6
    core.step(np.array([[E]]))
    _, _, terminated, truncated, _ = core.step(np.array([[E]]))
    assert terminated[0] and not truncated[0] and core.done[0]
    stuck = corridor_core(3, 1)
    flags = [stuck.step(np.array([[W]]))[2:4] for _ in range(6)]
    assert [bool(tr[0]) for _, tr in flags] == [False] * 5 + [True]
    before = stuck.pos.copy()
    _, reward, _, _, _ = stuck.step(np.array([[E]]))  # frozen after the end
    assert (stuck.pos == before).all() and (reward == 0).all() and stuck.t[0] == 6


def test_auto_reset_reports_the_finished_episode():
    core = corridor_core(3, 1, auto_reset=True)
    core.step(np.array([[E]]))
    obs, _, terminated, _, info = core.step(np.array([[E]]))
    final = info['final']
    assert terminated[0] and final['env_ids'].tolist() == [0]
    assert final['coverage_ratio'][0] == 1.0 and final['episode_length'][0] == 2
    assert final['observation'].shape == obs[:1].shape
    assert core.t[0] == 0 and xs(core) == [0] and not core.done[0]
    assert (obs[0] == core.observations()[0]).all()


def test_observation_layout():
    cfg = EnvConfig(width=4, height=1, num_agents=2, hilbert_index_obs=True,
                    curve_action_obs=True)
    core = CoverageCore(cfg, num_envs=1, maps=[corridor(4, (3,))])
    obs = core.observations()[0]
    assert obs.shape == (2, cfg.observation_width) == (2, 4 * 25 + 1 + 5)
    window = obs[0, :100].reshape(len(CHANNELS), 5, 5)  # agent 0 at (0, 0)
    obstacle, visited, agents, reward = window
    assert obstacle[2].tolist() == [1, 1, 0, 0, 0]  # row y = 0: x = -2 .. 2
    assert (obstacle[[0, 1, 3, 4]] == 1).all()  # rows y = -2, -1, 1, 2 are outside
    assert visited[2].tolist() == [0, 0, 1, 0, 1]  # itself and agent 1 at x = 2
    assert agents[2].tolist() == [0, 0, 0, 0, 1]  # only the other agent
    assert reward.sum() == 0  # the zone at x = 3 is out of agent 0's window
    assert obs[1, 75 + 2 * 5 + 3] == 1  # agent 1 sees the zone one cell east
    assert obs[0, 100] == 0.0 and obs[1, 100] == pytest.approx(2 / 3)
    assert obs[0, 101:].tolist() == [0, 0, 1, 0, 0]  # curve-guided action: east
    spec = cfg.observation_spec()
    assert spec['width'] == cfg.observation_width
    assert spec['features'] == ['hilbert_index', 'curve_action']
    assert EnvConfig().with_observation_spec(spec) == EnvConfig(curve_action_obs=True)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), size=st.integers(3, 8), agents=st.integers(1, 5),
       density=st.floats(0.0, 0.3), random_start=st.booleans(),
       actions=st.lists(st.integers(0, 4), min_size=4, max_size=200))
def test_invariants_under_random_actions(seed, size, agents, density, random_start, actions):
    maps = [grid.generate_map(size, size, density, reward_zones=1, seed=seed + k)
            for k in range(2)]
    if min(m.free_mask.sum() for m in maps) < agents:
        return
    cfg = EnvConfig(width=size, height=size, num_agents=agents, obstacle_density=density,
                    start='random' if random_start else 'hilbert')
    core = CoverageCore(cfg, num_envs=2, seed=seed, maps=maps)
    twin = CoverageCore(cfg, num_envs=2, seed=seed, maps=maps)
    entries = core.visit_counts().copy()
    covered = core.covered.copy()
    rng = np.random.default_rng(seed)
    for k in range(0, len(actions), 2):
        act = np.resize(np.array(actions[k:k + 2 * agents]), (2, agents))
        act = np.where(rng.random(act.shape) < 0.3, rng.integers(0, 5, act.shape), act)
        before = core.positions().copy()
        obs, reward, *_ = core.step(act)
        obs_twin, reward_twin, *_ = twin.step(act)
        after = core.positions()
        free = core.free_masks()
        for b in range(2):
            cells = after[b]
            assert free[b][cells[:, 1], cells[:, 0]].all()  # never on an obstacle
            assert len({tuple(c) for c in cells}) == agents  # never two in one cell
            moved = (cells != before[b]).any(axis=1)
            np.add.at(entries[b], (cells[moved, 1], cells[moved, 0]), 1)
            assert (np.abs(cells - before[b]).sum(axis=1) <= 1).all()
        assert (core.visit_counts() == entries).all()  # visits = entries made
        assert (core.covered >= covered).all()  # coverage is monotone
        covered = core.covered.copy()
        assert (core.covered == (entries > 0).sum(axis=(1, 2))).all()
        stats = core.episode_stats()
        assert np.allclose(stats['coverage_ratio'], metrics.coverage_ratio(entries, free))
        assert np.allclose(stats['redundancy'], metrics.redundancy(entries))
        assert np.allclose(stats['coverage_time'],
                           metrics.coverage_time(core.first_visit_times()))
        assert (obs == obs_twin).all() and (reward == reward_twin).all()  # same seed, same run


def test_same_seed_same_episode_through_the_wrapper():
    cfg = EnvConfig(width=6, height=6, num_agents=3, start='random')
    runs = []
    for _ in range(2):
        env = CoverageEnv(cfg)
        obs, _ = env.reset(seed=7)
        trace = [obs['agent_0'].copy()]
        rng = np.random.default_rng(1)
        for _ in range(10):
            obs, rew, *_ = env.step({a: int(rng.integers(0, 5)) for a in env.agents})
            trace.append(np.concatenate([obs['agent_1'], [rew['agent_2']]]))
        runs.append(np.concatenate(trace))
    assert (runs[0] == runs[1]).all()


def episode(env, seed=None):
    """Return what identifies an episode: the map's free cells and the start cells."""
    env.reset(seed=seed)
    return env.core.free_masks()[0].tobytes(), env.core.positions()[0].tobytes()


def test_reset_seeds_the_episode_as_gymnasium_does():
    # A pool of maps with Hilbert starts: before, every seed replayed pool map 0.
    pooled = CoverageEnv(EnvConfig(width=6, height=6, num_agents=2, map_pool=6))
    runs = {seed: episode(pooled, seed) for seed in range(6)}
    assert len({maps for maps, _ in runs.values()}) > 1
    assert all(episode(pooled, seed) == runs[seed] for seed in range(6))
    assert episode(CoverageEnv(pooled.config), 3) == runs[3]  # a fresh env alike
    # Random starts on one map: the seed draws the starts.
    scattered = CoverageEnv(EnvConfig(width=6, height=6, num_agents=2, start='random'))
    starts = {episode(scattered, seed)[1] for seed in range(6)}
    assert len(starts) > 1
    # Without a seed the RNG carries on: the same continuation after the same seed.
    for env in (pooled, scattered):
        after = [episode(env, 5), episode(env), episode(env)]
        assert after[1] != after[0] and [episode(env, 5), episode(env), episode(env)] == after
    parallel_seed_test(lambda: CoverageEnv(pooled.config.replace(start='random')), 30)


def test_build_observation_matches_the_core():
    cfg = EnvConfig(width=7, height=6, num_agents=3, curve_action_obs=True, map_seed=3)
    core = CoverageCore(cfg, num_envs=1, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(8):
        core.step(rng.integers(0, 5, (1, 3)))
    obs = core.observations()[0]
    layout = core.layouts[0]
    cells = core.positions()[0]
    unvisited_zones = layout.grid_map.reward_mask & ~core.visited_masks()[0]
    for i, cell in enumerate(cells):
        single = build_observation(
            cfg, core.free_masks()[0], core.visited_masks()[0], cell,
            reward_mask=unvisited_zones, other_agents=np.delete(cells, i, axis=0),
            hilbert_index=layout.indexer.index(int(cell[0]), int(cell[1])),
            curve_action=int(core.curve_guided_actions()[0, i]))
        assert np.allclose(single, obs[i])


@pytest.mark.parametrize('changes, field', [
    ({'num_agents': 0}, 'num_agents'),
    ({'obstacle_density': 1.0}, 'obstacle_density'),
    ({'view_size': 4}, 'view_size'),
    ({'start': 'corner'}, 'start'),
    ({'horizon': -1}, 'horizon'),
])
def test_bad_config_raises(changes, field):
    with pytest.raises(ValueError, match=field):
        EnvConfig(**changes)


def test_bad_construction_raises():
    with pytest.raises(ValueError, match='num_agents'):
        CoverageCore(EnvConfig(width=3, height=1, num_agents=4), maps=[corridor(3)])
    with pytest.raises(ValueError, match='shape'):
        CoverageCore(EnvConfig(width=4, height=1, num_agents=1), maps=[corridor(3)])
    empty = GridMap(free_mask=np.zeros((2, 2), bool), reward_mask=np.zeros((2, 2), bool))
    with pytest.raises(ValueError, match='no free cell'):
        CoverageCore(EnvConfig(width=2, height=2, num_agents=1), maps=[empty])
    core = corridor_core(3, 1)
    for bad in (np.array([[5]]), np.array([[-1]]), np.array([[0, 0]]), np.array([[0.5]])):
        with pytest.raises(ValueError, match='actions'):
            core.step(bad)


def test_nav2_map_file(tmp_path):
    free = np.ones((3, 4), dtype=bool)
    free[1, 1] = False
    reward = np.zeros_like(free)
    reward[2, 3] = True
    map_files.save_map(GridMap(free_mask=free, reward_mask=reward), tmp_path / 'm.yaml')
    env = CoverageEnv(EnvConfig(num_agents=2, map_yaml=str(tmp_path / 'm.yaml')))
    assert (env.core.free_masks()[0] == free).all() and env.config.width == 4
    with pytest.raises(ValueError, match='missing.yaml'):  # bad configuration: ValueError
        CoverageEnv(EnvConfig(map_yaml=str(tmp_path / 'missing.yaml')))
    (tmp_path / 'm.pgm').write_bytes(b'not an image')
    with pytest.raises(ValueError, match='PGM'):
        CoverageEnv(EnvConfig(map_yaml=str(tmp_path / 'm.yaml')))
    nothing = np.zeros_like(free)
    map_files.save_map(GridMap(free_mask=nothing, reward_mask=nothing), tmp_path / 'm.yaml')
    with pytest.raises(ValueError, match='no free cell'):
        CoverageEnv(EnvConfig(map_yaml=str(tmp_path / 'm.yaml')))


def test_render_and_png(tmp_path):
    core = CoverageCore(EnvConfig(width=5, height=4, num_agents=2, reward_zones=2), num_envs=1)
    img = render_rgb(core, 0, scale=3)
    assert img.shape == (12, 15, 3) and img.dtype == np.uint8
    path = save_png(core, tmp_path / 'env.png')
    assert path.read_bytes()[:4] == b'\x89PNG'
    env = CoverageEnv(EnvConfig(width=5, height=4, num_agents=2, reward_zones=2),
                      render_mode='rgb_array')
    env.reset()
    assert env.render().shape == (32, 40, 3)


def test_evaluation_horizon_definition():
    assert evaluation_horizon(3686, 16) == math.ceil(2 * 3686 / 16)
