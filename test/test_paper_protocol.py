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

"""Tests of the evaluation protocols (`env.episodes.PROTOCOLS`, ``rl.evaluate --protocol``)."""

import json
import math

from hilbert_coverage_ros.core.grid import ACTION_NAMES, GridMap, STAY
from hilbert_coverage_ros.env import episodes as evaluation
from hilbert_coverage_ros.planners.registry import make_baseline
from hilbert_coverage_ros.rl import evaluate as cli
import numpy as np
import pytest

EAST, WEST = ACTION_NAMES.index('E'), ACTION_NAMES.index('W')


def _stay(obs: np.ndarray) -> np.ndarray:
    return np.full(len(obs), STAY)


def test_paper_horizon_counts_the_whole_grid_ours_the_free_cells():
    assert evaluation.paper_horizon(8, 8, 3) == math.ceil(2 * 64 / 3) == 43
    assert evaluation.paper_horizon(8, 5, 3) == 27
    assert evaluation.evaluation_config(8, 3, protocol='paper').horizon == 43
    assert evaluation.evaluation_config(8, 3, protocol='paper', height=5).horizon == 27
    assert evaluation.evaluation_config(8, 3).horizon == 0  # the core's per-map ceil(2F/N)
    with pytest.raises(ValueError, match='protocol'):
        evaluation.evaluation_config(8, 3, protocol='training')


@pytest.mark.parametrize('protocol', ['ours', 'paper'])
def test_a_team_that_never_covers_runs_to_the_protocols_horizon(protocol):
    result = evaluation.evaluate(_stay, 'stay', grid=8, agents=3, episodes=2, seed=0,
                                 protocol=protocol)
    maps = evaluation.evaluation_maps(8, 2, seed=0)
    free = [int(m.free_mask.sum()) for m in maps]
    assert max(free) < 64  # obstacles: the two rules differ
    expected = [43, 43] if protocol == 'paper' else [math.ceil(2 * f / 3) for f in free]
    assert result['horizon'] == pytest.approx(np.mean(expected))
    assert result['steps'] == pytest.approx(np.mean(expected))
    assert result['protocol'] == protocol
    assert result['redundancy'] == 1.0  # staying adds no visit under either protocol


def _corridors() -> GridMap:
    """Return a 6 x 4 map: free rows 0 and 2 (x 0..5), obstacles in rows 1 and 3."""
    free = np.zeros((4, 6), dtype=bool)
    free[[0, 2], :] = True
    return GridMap(free_mask=free, reward_mask=np.zeros_like(free))


def test_paper_redundancy_counts_every_entry_of_its_longer_horizon():
    """Two agents stepping E, W, E, ... enter a cell every step: N (1 + T) visits in all."""
    grid_map = _corridors()
    turn = {'t': 0}

    def shuttle(obs: np.ndarray) -> np.ndarray:
        turn['t'] += 1
        return np.full(len(obs), EAST if turn['t'] % 2 else WEST)

    starts = np.array([[[0, 0], [0, 2]]])  # (x, y)
    for protocol, horizon in (('ours', math.ceil(2 * 12 / 2)), ('paper', 24)):
        turn['t'] = 0
        config = evaluation.evaluation_config(6, 2, protocol=protocol, height=4)
        episode = evaluation.run_episodes(shuttle, config, [grid_map], starts=starts)
        assert episode['steps'][0] == horizon
        visits = episode['coverage_ratio'][0] * episode['redundancy'][0] * 12
        assert visits == pytest.approx(2 * (1 + horizon))
    # coverage x redundancy = N (1 + T) / F: 2.17 under ours, 4.17 under paper (W H = 2 F).


def test_the_summary_is_the_mean_of_the_episodes_ratios():
    config = evaluation.evaluation_config(8, 2, protocol='paper')
    maps = evaluation.evaluation_maps(8, 3, seed=1, config=config)
    episodes = evaluation.run_episodes(make_baseline('random', 5), config, maps)
    result = evaluation.evaluate(make_baseline('random', 5), 'random', grid=8, agents=2,
                                 episodes=3, seed=1, protocol='paper')
    for key in ('coverage_ratio', 'redundancy', 'coverage_time'):
        assert result[key] == pytest.approx(float(np.mean(episodes[key])))
    pooled = (episodes['coverage_ratio'] * episodes['redundancy']).sum() \
        / episodes['coverage_ratio'].sum()
    assert result['redundancy'] != pytest.approx(pooled)  # not visits / cells over all maps


def test_evaluate_on_a_fixed_map_uses_its_own_width_and_height():
    result = evaluation.evaluate_on_map(_stay, 'stay', _corridors(), agents=2, episodes=1,
                                        seed=0, protocol='paper')
    assert result['horizon'] == 24 and result['steps'] == 24 and result['protocol'] == 'paper'


def test_cli_protocol_flag_keeps_the_keys_and_describes_itself(tmp_path):
    docs = {}
    for protocol in ('ours', 'paper'):
        path = tmp_path / f'{protocol}.json'
        argv = ['--baseline', 'random', '--agents', '3', '--grid', '8', '--episodes', '2',
                '--json', str(path)]
        assert cli.main(argv + (['--protocol', protocol] if protocol == 'paper' else [])) == 0
        docs[protocol] = json.loads(path.read_text())
    ours, paper = docs['ours']['results'][0], docs['paper']['results'][0]
    assert set(ours) == set(paper)
    assert (ours['protocol'], paper['protocol']) == ('ours', 'paper')  # ours is the default
    assert docs['paper']['protocol'] == {'name': 'paper',
                                         'description': evaluation.PROTOCOLS['paper']}
    assert paper['horizon'] == 43 and ours['horizon'] < 43
    with pytest.raises(SystemExit) as exc:
        cli.main(['--baseline', 'random', '--protocol', 'training'])
    assert exc.value.code == 2
