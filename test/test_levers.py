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

"""The paper's levers: the binary r_h, the multi-scale index encoding, the new-cell reward."""

import json

from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.core.indexer import HilbertIndexer
from hilbert_coverage_ros.env.config import EnvConfig, HILBERT_BITS
from hilbert_coverage_ros.env.core import CoverageCore, curve_bonus
from hilbert_coverage_ros.env.observation import build_observation, hilbert_bits
from hilbert_coverage_ros.planners.actions import make_action_source
from hilbert_coverage_ros.policy import load_policy
from hilbert_coverage_ros.rl.train import main
import numpy as np
import pytest

N, S, E, W, STAY = 0, 1, 2, 3, 4
TINY = ['--agents', '2', '--grid', '8', '--envs', '2', '--map-pool', '2', '--eval-interval',
        '300', '--eval-episodes', '1', '--final-eval-episodes', '1', '--no-progress',
        '--no-tensorboard']


def corridor_core(length: int, **changes) -> CoverageCore:
    """One agent at x = 0 of a 1-row corridor (the Hilbert order runs along it)."""
    free = np.ones((1, length), dtype=bool)
    cfg = EnvConfig(width=length, height=1, num_agents=1, **changes)
    return CoverageCore(cfg, num_envs=1, maps=[GridMap(free_mask=free,
                                                       reward_mask=np.zeros_like(free))])


def test_curve_bonus_pays_r_h_only_for_the_next_cell_of_the_order():
    assert curve_bonus(np.array([3, 3, 3, 0]), np.array([4, 2, 3, 2]), 0.05).tolist() == \
        pytest.approx([0.05, 0.0, 0.0, 0.0])
    core = corridor_core(4, curve_bonus=0.05)
    plain = corridor_core(4)
    assert core.rank[core.pos[0]] == 0  # the order starts at x = 0
    for action, bonus in ((E, 0.05), (E, 0.05), (W, 0.0), (STAY, 0.0), (E, 0.05), (E, 0.05),
                          (E, 0.0)):
        # back, stay and a blocked move earn nothing; re-entering the next cell earns r_h again
        _, with_bonus, _, _, _ = core.step(np.array([[action]]))
        _, base, _, _, _ = plain.step(np.array([[action]]))
        assert with_bonus[0, 0] - base[0, 0] == pytest.approx(bonus, abs=1e-7)


def test_hilbert_bits_encode_the_index_at_12_scales():
    bits = hilbert_bits(np.array([0.0, 1.0, 0.5, 1 / 4095]))
    assert bits.shape == (4, HILBERT_BITS) and bits.dtype == np.float32
    assert bits[0].tolist() == [0.0] * 12 and bits[1].tolist() == [1.0] * 12
    assert bits[2].tolist() == [1.0] + [0.0] * 11  # rint(0.5 * 4095) = 2048
    assert bits[3].tolist() == [0.0] * 11 + [1.0]
    weights = 2 ** np.arange(11, -1, -1)
    h = np.linspace(0, 1, 97)
    assert (hilbert_bits(h) @ weights).tolist() == np.rint(h * 4095).tolist()


def test_bits_observation_of_the_core_matches_the_planner_builder():
    cfg = EnvConfig(width=8, height=8, num_agents=2, hilbert_index_obs=False,
                    hilbert_bits_obs=True)
    assert cfg.observation_width == 4 * 25 + 12
    assert cfg.observation_spec()['features'] == ['hilbert_bits']
    core = CoverageCore(cfg, num_envs=1, seed=3)
    obs = core.step(np.array([[E, N]]))[0][0]
    layout, cells = core.layouts[0], core.positions()[0]
    for agent in range(2):
        h = core.hindex[core.pos[agent]]
        assert h == layout.indexer.index(*cells[agent]) or abs(
            h - layout.indexer.index(*cells[agent])) < 1e-6
        assert obs[agent, 100:].tolist() == hilbert_bits(h)[0].tolist()
        built = build_observation(cfg, layout.grid_map.free_mask, core.visited_masks()[0],
                                  cells[agent], reward_mask=layout.grid_map.reward_mask,
                                  other_agents=cells[1 - agent:2 - agent],
                                  hilbert_index=h)
        assert built.tolist() == obs[agent].tolist()
    with pytest.raises(ValueError, match='hilbert_index is required'):
        build_observation(cfg, layout.grid_map.free_mask, core.visited_masks()[0], (0, 0))


def test_bits_policy_saves_and_loads_with_its_spec(tmp_path, capsys):
    argv = [*TINY, '--out-dir', str(tmp_path / 'pol'), '--log-dir', str(tmp_path / 'log'),
            '--algo', 'hppo', '--steps', '256', '--name', 'b', '--hilbert-feature', 'bits',
            '--curve-bonus', '0.05']
    assert main(argv) == 0
    policy = load_policy(tmp_path / 'pol' / 'b')
    meta = policy.metadata
    assert meta['algorithm'] == 'hppo+bits+rh'
    assert meta['observation']['features'] == ['hilbert_bits'] and policy.width == 112
    assert meta['training']['env_config']['curve_bonus'] == 0.05
    config = EnvConfig().with_observation_spec(policy.observation_spec)
    assert config.hilbert_bits_obs and not config.hilbert_index_obs
    assert config.observation_width == 112
    spec = dict(policy.observation_spec, width=101)
    with pytest.raises(ValueError, match='width'):
        EnvConfig().with_observation_spec(spec)
    # a planner acting with it observes the bits of its cell's index (planners.actions)
    grid_map = CoverageCore(config.replace(width=8, height=8), num_envs=1).layouts[0].grid_map
    indexer = HilbertIndexer(grid_map.free_mask)
    source = make_action_source(str(tmp_path / 'pol' / 'b'), grid_map, indexer)
    cell = np.argwhere(grid_map.free_mask)[-1][::-1]
    obs = source.observation(np.zeros_like(grid_map.free_mask), cell)
    assert obs[100:].tolist() == hilbert_bits(indexer.index(*cell))[0].tolist()
    assert 0 <= source(np.zeros_like(grid_map.free_mask), cell) < 5
    from hilbert_coverage_ros.rl import evaluate
    out = tmp_path / 'e.json'
    assert evaluate.main(['--policy', str(tmp_path / 'pol' / 'b'), '--agents', '2', '--grid',
                          '8', '--episodes', '1', '--json', str(out)]) == 0
    (row,) = json.loads(out.read_text())['results']
    assert row['method'] == 'b' and 0.0 < row['coverage_ratio'] <= 1.0
    capsys.readouterr()


def test_new_cell_reward_option_and_bad_values(tmp_path, capsys):
    base = [*TINY, '--out-dir', str(tmp_path / 'pol'), '--log-dir', str(tmp_path / 'log'),
            '--steps', '256', '--name', 'z']
    assert main([*base, '--algo', 'ppo', '--new-cell-reward', '0']) == 0
    env_config = load_policy(tmp_path / 'pol' / 'z').metadata['training']['env_config']
    assert env_config['new_cell_reward'] == 0.0 and env_config['curve_bonus'] == 0.0
    capsys.readouterr()
    for extra, flag in ((['--algo', 'ppo', '--curve-bonus', '0.05'], '--curve-bonus'),
                        (['--algo', 'hppo', '--curve-bonus', 'inf'], '--curve-bonus'),
                        (['--algo', 'ppo', '--new-cell-reward', 'nan'], '--new-cell-reward')):
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and err.startswith('rl.train: error: ' + flag)
    with pytest.raises(ValueError, match='curve_bonus'):
        EnvConfig(curve_bonus=float('nan'))
