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

"""The rl.train CLI on tiny maps: policy files, logs, checkpoint/resume, errors."""

import csv
import json

from hilbert_coverage_ros.env.config import GAMMA
from hilbert_coverage_ros.policy import load_policy
from hilbert_coverage_ros.rl.train import main
import numpy as np
import pytest

TINY = ['--agents', '2', '--grid', '8', '--envs', '2', '--map-pool', '2', '--eval-interval',
        '300', '--eval-episodes', '1', '--final-eval-episodes', '1', '--no-progress',
        '--no-tensorboard']


def run(tmp_path, *extra):
    argv = [*TINY, '--out-dir', str(tmp_path / 'pol'), '--log-dir', str(tmp_path / 'log'),
            *extra]
    return main(argv)


def test_hppo_direction_writes_a_loadable_policy_and_logs(tmp_path, capsys):
    assert run(tmp_path, '--algo', 'hppo', '--steps', '512', '--name', 'p',
               '--hilbert-feature', 'direction', '--small-envs', '1') == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(summary['evaluation']) >= {'8x8_2_agents', '5x5_1_agent'}
    policy = load_policy(tmp_path / 'pol' / 'p')
    meta = policy.metadata
    assert meta['algorithm'] == 'hppo+dir'
    assert meta['observation']['features'] == ['hilbert_index', 'curve_action']
    assert meta['training']['variant']['shaping'] and 'agent-transitions' in meta[
        'steps_definition']
    assert '--algo hppo' in meta['training']['command']
    obs = np.zeros((3, policy.width), np.float32)
    assert policy.act(obs).shape == (3,)
    rows = list(csv.DictReader((tmp_path / 'log' / 'eval.csv').open()))
    assert rows and all(0.0 <= float(r['coverage_ratio']) <= 1.0 for r in rows)


def test_dqn_resume_continues_from_the_checkpoint(tmp_path):
    common = ['--algo', 'dqn', '--name', 'd']
    assert run(tmp_path, *common, '--steps', '600') == 0
    first = json.loads((tmp_path / 'log' / 'checkpoint.json').read_text())
    assert first['agent']['steps'] >= 600
    assert run(tmp_path, *common, '--steps', '1200', '--resume') == 0
    meta = load_policy(tmp_path / 'pol' / 'd').metadata
    assert meta['training']['steps'] >= 1200 and meta['observation']['features'] == []
    steps = [int(r['steps']) for r in csv.DictReader((tmp_path / 'log' / 'train.csv').open())]
    assert steps == sorted(steps) and len(set(steps)) == len(steps)


def test_ablation_flags_change_the_variant(tmp_path):
    assert run(tmp_path, '--algo', 'hdqn', '--steps', '300', '--name', 'a', '--no-state-aug',
               '--no-shaping') == 0
    meta = load_policy(tmp_path / 'pol' / 'a').metadata
    assert meta['algorithm'] == 'hdqn-no-aug-no-shaping'
    assert meta['training']['variant']['guided_exploration']
    assert meta['observation']['features'] == []


@pytest.mark.parametrize('algo, extra, gamma', [
    ('hdqn', [], GAMMA), ('hppo', [], GAMMA), ('hppo', ['--gamma', '0.95'], 0.95)])
def test_shaping_discounts_with_the_learners_gamma(tmp_path, algo, extra, gamma):
    steps = '300' if algo == 'hdqn' else '256'
    assert run(tmp_path, '--algo', algo, '--steps', steps, '--name', 'g', *extra) == 0
    training = load_policy(tmp_path / 'pol' / 'g').metadata['training']
    assert training['algorithm_config']['gamma'] == gamma
    assert training['env_config']['shaping_gamma'] == gamma


def test_bad_settings_exit_2(tmp_path, capsys):
    assert run(tmp_path, '--algo', 'ppo', '--steps', '300', '--name', 'x', '--resume') == 2
    assert 'checkpoint' in capsys.readouterr().err
    assert run(tmp_path, '--algo', 'dqn', '--steps', '300', '--name', 'x', '--gamma', '1') == 2
    assert '--gamma' in capsys.readouterr().err
    assert run(tmp_path, '--algo', 'hppo', '--name', 'x', '--guided-eps', '-0.1') == 2
    assert '--guided-eps' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(['--algo', 'sac', '--name', 'x'])


@pytest.mark.parametrize('extra, flag', [
    (['--steps', '0'], '--steps'), (['--steps', '-5'], '--steps'),
    (['--threads', '0'], '--threads'), (['--threads', '100000'], '--threads'),
    (['--eval-interval', '0'], '--eval-interval'), (['--eval-episodes', '0'], '--eval-episodes'),
    (['--final-eval-episodes', '0'], '--final-eval-episodes'), (['--agents', '0'], '--agents'),
    (['--grid', '0'], '--grid'), (['--envs', '0'], '--envs'),
    (['--small-envs', '-1'], '--small-envs'), (['--map-pool', '-1'], '--map-pool'),
    (['--seed', '-1'], '--seed'), (['--seed', str(2 ** 70)], '--seed'),
    (['--shaping-alpha', 'nan'], '--shaping-alpha'),
    (['--name', '../escape'], '--name'), (['--name', 'a/b'], '--name'),
    (['--name', '..'], '--name'), (['--name', ''], '--name'), (['--name', 'x\0y'], '--name'),
    (['--name', 'hppo.v2'], '--name'),  # would write (and overwrite) hppo.*
])
def test_bad_arguments_are_one_line_and_exit_2_before_anything_is_written(
        tmp_path, capsys, extra, flag):
    argv = ['--algo', 'ppo', '--steps', '256', '--name', 'x', *extra]
    assert run(tmp_path, *argv) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('rl.train: error: ' + flag)
    assert list(tmp_path.iterdir()) == []


def test_trained_policy_evaluates_greedy_and_eps_greedy(tmp_path, capsys):
    from hilbert_coverage_ros.rl import evaluate
    assert run(tmp_path, '--algo', 'ppo', '--steps', '256', '--name', 'e') == 0
    out = tmp_path / 'e.json'
    argv = ['--policy', str(tmp_path / 'pol' / 'e'), '--agents', '2', '--grid', '8',
            '--episodes', '1', '--json', str(out)]
    assert evaluate.main(argv + ['--policy-epsilon', '0.5']) == 0
    (row,) = json.loads(out.read_text())['results']
    assert row['method'] == 'e@eps0.5' and 0.0 < row['coverage_ratio'] <= 1.0
    assert evaluate.main(argv + ['--policy-epsilon', '2']) == 2
    assert 'policy-epsilon' in capsys.readouterr().err
