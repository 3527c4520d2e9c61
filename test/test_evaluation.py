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

"""Tests of env.episodes and the rl.evaluate CLI (baselines only: no torch)."""

import json

from hilbert_coverage_ros.env import CoverageCore
from hilbert_coverage_ros.env import episodes as evaluation
from hilbert_coverage_ros.planners.registry import make_baseline
from hilbert_coverage_ros.rl import evaluate as cli
import numpy as np
import pytest


def test_result_has_the_design_keys_and_held_out_maps():
    result = evaluation.evaluate(make_baseline('hilbert_sweep'), 'hilbert_sweep', grid=10,
                                 agents=2, episodes=3, seed=4,
                                 base=evaluation.EnvConfig(reward_zones=2))
    assert set(evaluation.RESULT_KEYS) <= set(result)
    assert result['episodes'] == 3 and result['agents'] == 2 and result['grid'] == 10
    assert result['map_seeds'] == [1004, 1005, 1006]
    assert result['coverage_ratio'] >= 0.99 and result['completed'] == 1.0


def test_callable_controller_and_metrics_agree_with_the_core():
    config = evaluation.evaluation_config(8, 3, evaluation.EnvConfig(reward_zones=1))
    maps = evaluation.evaluation_maps(8, 2, seed=0, config=config)
    stay = evaluation.run_episodes(lambda obs: np.full(len(obs), 4), config, maps)
    free = [int(m.free_mask.sum()) for m in maps]
    assert np.allclose(stay['coverage_ratio'], [3 / f for f in free])
    assert np.allclose(stay['redundancy'], 1.0) and not stay['completed'].any()
    assert (stay['steps'] == stay['horizon']).all()
    episodes = evaluation.run_episodes(make_baseline('frontier'), config, maps)
    core = CoverageCore(config, num_envs=2, maps=maps)
    baseline = make_baseline('frontier')
    baseline.reset(core)
    while not core.done.all():
        core.step(baseline.act(core))
    stats = core.episode_stats()
    for key in ('coverage_ratio', 'redundancy', 'coverage_time'):
        assert np.allclose(episodes[key], stats[key])


def test_summary_std_and_markdown():
    episodes = {k: np.array([1.0, 3.0]) for k in
                ('coverage_ratio', 'redundancy', 'coverage_time', 'reward',
                 'revisits_per_unique_cell', 'steps', 'horizon')}
    episodes['completed'] = np.array([True, False])
    result = evaluation.summarise('m', 32, 4, episodes, seed=0)
    assert result['coverage_ratio'] == 2.0
    assert result['coverage_ratio_std'] == pytest.approx(np.std([1.0, 3.0], ddof=1))
    table = evaluation.markdown_table([result])
    assert table.count('\n') == 3 and '| m | 32x32 | 4 |' in table


def test_cli_writes_json_and_markdown(tmp_path, capsys):
    out = tmp_path / 'r.json'
    rc = cli.main(['--baseline', 'random', 'hilbert_sweep', '--agents', '2,3', '--grid', '8',
                   '--episodes', '2', '--seed', '1', '--reward-zones', '1', '--json', str(out),
                   '--markdown', str(tmp_path / 'r.md')])
    assert rc == 0
    results = json.loads(out.read_text())['results']
    assert [(r['method'], r['agents']) for r in results] == [
        ('random', 2), ('random', 3), ('hilbert_sweep', 2), ('hilbert_sweep', 3)]
    assert all(set(evaluation.RESULT_KEYS) <= set(r) for r in results)
    assert (tmp_path / 'r.md').read_text().startswith('| method |')


def test_cli_adds_tconv_of_training_logs_and_plots(tmp_path, capsys):
    for seed, rewards in ((1, [1.0] * 20), (2, list(range(20)))):
        run = tmp_path / f'hppo_s{seed}'
        run.mkdir()
        lines = ['steps,reward,coverage_ratio,redundancy'] + [
            f'{(k + 1) * 10_000},{r},0.5,2.0' for k, r in enumerate(rewards)]
        (run / 'eval.csv').write_text('\n'.join(lines) + '\n')
    out, img = tmp_path / 'r.json', tmp_path / 'img'
    assert cli.main(['--baseline', 'random', '--agents', '2,3', '--grid', '8', '--episodes', '1',
                     '--reward-zones', '1', '--runs', f'hppo={tmp_path}/hppo_s*', '--plots',
                     str(img), '--json', str(out)]) == 0
    (row,) = json.loads(out.read_text())['t_conv']
    assert row['method'] == 'hppo' and row['n'] == 2 and row['t_conv_steps'][0] == 50_000
    assert 'T_conv' in capsys.readouterr().out
    written = sorted(p.name for p in img.iterdir())
    assert written == ['learning_curves.png', 'methods_vs_agents_8.png']
    assert cli.main(['--runs', f'x={tmp_path}/none*']) == 2
    assert 'no eval.csv' in capsys.readouterr().err


@pytest.mark.parametrize('argv', [
    ['--baseline', 'spiral'],
    ['--grid', '8'],
    ['--baseline', 'random', '--grid', '2', '--agents', '9', '--reward-zones', '0'],
    ['--policy', 'no_such_policy_here', '--grid', '8'],
])
def test_cli_errors_are_one_line_and_exit_2(argv, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('rl.evaluate: error:')
