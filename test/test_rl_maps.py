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

"""Where rl.evaluate and rl.train get their maps: --maps rooms, --map YAML, --map-fraction."""

import json
import math

from hilbert_coverage_ros.core.coarsen import CoarsenSettings, load_coverage_map
from hilbert_coverage_ros.core.floor_plan import FloorPlanSpec, render_floor_plan, \
    write_floor_plan
from hilbert_coverage_ros.core.grid import GridMap
from hilbert_coverage_ros.core.map_files import save_map
from hilbert_coverage_ros.core.structured_maps import generate_rooms
from hilbert_coverage_ros.env import episodes
from hilbert_coverage_ros.env.config import EnvConfig
from hilbert_coverage_ros.rl import evaluate, train
from hilbert_coverage_ros.rl.map_sources import pad_maps
import numpy as np
import pytest

TRAIN = ['--agents', '2', '--grid', '8', '--envs', '2', '--map-pool', '2', '--eval-interval',
         '300', '--eval-episodes', '1', '--final-eval-episodes', '1', '--no-progress',
         '--no-tensorboard', '--steps', '512']


@pytest.fixture
def floor_plan(tmp_path):
    path = tmp_path / 'plan.yaml'
    save_map(generate_rooms(14, 10, reward_zones=2, seed=5, resolution=2.0), path)
    return path


@pytest.fixture(scope='module')
def fine_plan(tmp_path_factory):
    spec = FloorPlanSpec(width_m=16.0, height_m=12.0, resolution=0.05, seed=2)
    return write_floor_plan(render_floor_plan(spec), tmp_path_factory.mktemp('fine'))[0]


def test_evaluate_map_coarsens_a_fine_floor_plan(fine_plan, tmp_path):
    out = tmp_path / 'f.json'
    assert evaluate.main(['--baseline', 'frontier', '--map', str(fine_plan), '--agents', '2',
                          '--episodes', '2', '--cell-size', '1.0', '--json', str(out)]) == 0
    (result,) = json.loads(out.read_text())['results']
    coarse = load_coverage_map(fine_plan, CoarsenSettings(cell_size_m=1.0))
    assert result['map_shape'] == list(coarse.free_mask.shape)  # 1 m cells, not 5 cm pixels
    assert result['horizon'] == math.ceil(2 * coarse.free_mask.sum() / 2)
    assert result['coverage_ratio'] == 1.0


def test_evaluate_maps_rooms_runs_on_the_held_out_floor_plans(tmp_path):
    out = tmp_path / 'r.json'
    assert evaluate.main(['--baseline', 'frontier', '--policy', 'hppo_dir', '--maps', 'rooms',
                          '--grid', '12', '--agents', '2', '--episodes', '2', '--seed', '3',
                          '--json', str(out)]) == 0
    results = json.loads(out.read_text())['results']
    assert [r['method'] for r in results] == ['frontier', 'hppo_dir']
    rooms = [generate_rooms(12, 12, 20, seed=1003 + k) for k in range(2)]
    horizon = np.mean([math.ceil(2 * m.free_mask.sum() / 2) for m in rooms])
    for r in results:
        assert set(episodes.RESULT_KEYS) <= set(r) and r['maps'] == 'rooms'
        assert r['map_seeds'] == [1003, 1004] and r['horizon'] == horizon
    assert results[0]['coverage_ratio'] == 1.0  # the frontier planner covers every room


def test_evaluate_map_yaml_varies_the_starts_by_seed(floor_plan, tmp_path, capsys):
    out = tmp_path / 'm.json'
    assert evaluate.main(['--baseline', 'hilbert_sweep', '--policy', 'hppo_dir', '--map',
                          str(floor_plan), '--agents', '2,3', '--episodes', '3', '--json',
                          str(out), '--markdown', str(tmp_path / 'm.md')]) == 0
    results = json.loads(out.read_text())['results']
    assert len(results) == 4
    for r in results:
        assert set(episodes.RESULT_KEYS) <= set(r)
        assert r['map'] == str(floor_plan) and r['map_shape'] == [10, 14] and r['grid'] == 14
        assert r['start_seeds'] == [1000, 1001, 1002] and 'map_seeds' not in r
    assert results[0]['coverage_ratio'] == 1.0
    assert f'| hilbert_sweep | {floor_plan} | 2 |' in (tmp_path / 'm.md').read_text()
    grid_map = generate_rooms(14, 10, reward_zones=2, seed=5)
    starts = episodes.map_starts(grid_map, 3, 3, seed=0)
    assert starts.shape == (3, 3, 2)
    assert all(grid_map.free_mask[y, x] for x, y in starts.reshape(-1, 2))
    assert all(len({tuple(c) for c in s}) == 3 for s in starts)  # distinct within an episode
    assert len({starts[k].tobytes() for k in range(3)}) == 3  # and other starts per episode
    assert (starts == episodes.map_starts(grid_map, 3, 3, seed=0)).all()


@pytest.mark.parametrize('extra', [
    ['--grid', '8'], ['--maps', 'rooms'], ['--cell-size', '0'],
])
def test_evaluate_map_bad_inputs_exit_2_with_one_line(floor_plan, extra, capsys):
    assert evaluate.main(['--baseline', 'random', '--map', str(floor_plan), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('rl.evaluate: error:')


def test_evaluate_missing_map_and_unknown_kind_exit_2(tmp_path, capsys):
    assert evaluate.main(['--baseline', 'random', '--map', str(tmp_path / 'no.yaml')]) == 2
    assert 'no map file' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        evaluate.main(['--baseline', 'random', '--maps', 'halls'])
    assert exc.value.code == 2 and capsys.readouterr().err.count('\n') == 1


def test_train_on_a_mix_of_kinds_and_a_floor_plan(floor_plan, tmp_path, capsys):
    argv = [*TRAIN, '--algo', 'hppo', '--name', 'mix', '--out-dir', str(tmp_path / 'pol'),
            '--log-dir', str(tmp_path / 'log'), '--maps', 'iid,rooms', '--map', str(floor_plan),
            '--map-fraction', '0.5']
    assert train.main(argv) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(summary['evaluation']) >= {'8x8_2_agents', 'plan_2_agents'}
    training = json.loads((tmp_path / 'pol' / 'mix.json').read_text())['training']
    assert training['maps'] == [str(floor_plan)] and training['map_env_copies'] == 1
    assert training['env_config']['map_kinds'] == 'iid,rooms'


def test_train_on_floor_plans_only(floor_plan, fine_plan, tmp_path, capsys):
    assert train.main([*TRAIN, '--algo', 'dqn', '--name', 'own', '--out-dir',
                       str(tmp_path / 'pol'), '--log-dir', str(tmp_path / 'log'), '--map',
                       str(floor_plan), '--map', str(fine_plan)]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(summary['evaluation']) >= {'plan_2_agents', f'{fine_plan.stem}_2_agents'}


@pytest.mark.parametrize('extra, message', [
    (['--map-fraction', '0.5'], '--map-fraction needs --map'),
    (['--map', 'MAP', '--map-fraction', '0'], '--map-fraction must be in (0, 1]'),
    (['--map', 'MAP', '--map-fraction', '1.5'], '--map-fraction must be in (0, 1]'),
    (['--maps', 'iid,halls'], '--maps must be'),
    (['--map', 'nowhere.yaml'], 'no map file'),
])
def test_train_bad_map_inputs_exit_2_with_one_line(floor_plan, tmp_path, extra, message,
                                                   capsys):
    extra = [str(floor_plan) if part == 'MAP' else part for part in extra]
    assert train.main([*TRAIN, '--algo', 'dqn', '--name', 'x', '--out-dir',
                       str(tmp_path / 'pol'), '--log-dir', str(tmp_path / 'log'), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and message in err
    assert not (tmp_path / 'pol').exists()


def test_pad_maps_adds_obstacles_and_keeps_the_borders():
    free = np.ones((2, 3), dtype=bool)
    east = np.array([[True, False], [True, True]])
    small = GridMap(free_mask=free, reward_mask=~free, open_east=east)
    big = GridMap(free_mask=np.ones((4, 4), dtype=bool), reward_mask=np.zeros((4, 4), bool))
    padded_small, padded_big = pad_maps([small, big])
    assert padded_big is big
    assert padded_small.free_mask.shape == (4, 4) and padded_small.free_mask.sum() == 6
    assert (padded_small.borders.east[:2, :2] == east).all()
    assert not padded_small.borders.east[2:].any() and padded_small.open_north is None
    config = EnvConfig(width=4, height=4, num_agents=2)
    result = episodes.run_episodes(lambda obs: np.full(len(obs), 4),
                                   episodes.evaluation_config(4, 2, config), [padded_small])
    assert result['coverage_ratio'][0] == pytest.approx(2 / 6)  # padding is not coverable
