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

"""Tests for the report CLI: T_conv over seeds, paper tables and plots from tiny inputs."""

import csv
import json
import math

from hilbert_coverage_ros.rl.report import main, paper_tables, tconv_table
import numpy as np


def write_run(path, rewards):
    path.mkdir(parents=True)
    with (path / 'eval.csv').open('w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['steps', 'reward', 'coverage_ratio', 'redundancy'])
        for k, r in enumerate(rewards):
            w.writerow([(k + 1) * 10_000, r, 0.5, 2.0])


def test_tconv_over_seeds(tmp_path):
    rising = list(np.minimum(np.arange(30), 10.0))
    write_run(tmp_path / 'a_s1', rising)
    write_run(tmp_path / 'a_s2', rising[1:] + [10.0])
    write_run(tmp_path / 'b_s1', list(np.arange(30.0)))  # never settles near its maximum
    rows = tconv_table({'a': [tmp_path / 'a_s1' / 'eval.csv', tmp_path / 'a_s2' / 'eval.csv'],
                        'b': [tmp_path / 'b_s1' / 'eval.csv']})
    a, b = rows
    assert a['n'] == 2 and a['never'] == 0 and a['t_conv_steps'][1] < a['t_conv_steps'][0]
    assert a['ci_low'] <= a['mean'] <= a['ci_high']
    assert math.isinf(b['mean']) and b['never'] == 1
    (flat,) = tconv_table({'a': [tmp_path / 'a_s1' / 'eval.csv']}, metric='coverage_ratio')
    assert flat['t_conv_steps'] == [50_000.0]  # constant coverage: the first full window


def test_tables_and_plots(tmp_path, capsys):
    results = [{'method': m, 'agents': n, 'grid': 64, 'coverage_ratio': 0.5 + 0.01 * n,
                'coverage_ratio_std': 0.01, 'redundancy': 2.0, 'redundancy_std': 0.1,
                'reward': 1.0} for m in ('ppo', 'hppo') for n in (4, 8, 12, 16)]
    text = paper_tables(results, ['ppo', 'hppo'])
    assert '| hppo | 0.540 ± 0.010 / 0.871 |' in text and 'Table II' in text
    path = tmp_path / 'eval.json'
    path.write_text(json.dumps({'results': results}))
    write_run(tmp_path / 'hppo_s1', [1.0] * 20)
    assert main(['plots', '--json', str(path), '--methods', 'ppo', 'hppo', '--ablation',
                 'hppo', '--run', f'hppo={tmp_path}/hppo_s*', '--out-dir',
                 str(tmp_path / 'img')]) == 0
    for name in ('methods_vs_agents_64.png', 'ablation_8_agents_64.png', 'learning_curves.png'):
        assert (tmp_path / 'img' / name).stat().st_size > 1000
    assert main(['tables', '--json', str(tmp_path / 'missing.json')]) == 2
    assert 'rl.report: error' in capsys.readouterr().err
    paper = tmp_path / 'paper.json'
    paper.write_text(json.dumps({'results': [dict(r, protocol='paper') for r in results]}))
    assert main(['tables', '--json', str(paper)]) == 0
    capsys.readouterr()
    assert main(['tables', '--json', str(path), str(paper)]) == 2  # ours (no key) and paper
    assert 'mix evaluation protocols' in capsys.readouterr().err


def test_seeds_summary_and_comparison(tmp_path, capsys):
    def result(method, agents, coverage, redundancy):
        return {'method': method, 'agents': agents, 'grid': 64, 'coverage_ratio': coverage,
                'redundancy': redundancy}

    results = [result('ppo', 4, 0.50, 3.0), result('ppo_s2', 4, 0.60, 2.8),
               result('hppo', 4, 0.80, 2.0), result('hppo_s2', 4, 0.90, 1.8),
               result('hppo_s2', 8, 0.40, 4.0), result('ppo', 8, 0.70, 2.0),
               result('ppo_s2', 32, 0.1, 9.0)]
    path = tmp_path / 'eval.json'
    path.write_text(json.dumps({'results': results}))
    out = tmp_path / 'seeds.json'
    assert main(['seeds', '--json', str(path), '--group', 'ppo=ppo,ppo_s*', '--group',
                 'hppo=hppo*', '--compare', 'hppo:ppo', '--out-json', str(out), '--plot',
                 str(tmp_path / 'seeds.png')]) == 0
    assert (tmp_path / 'seeds.png').stat().st_size > 0
    text = capsys.readouterr().out
    document = json.loads(out.read_text())
    four = {r['group']: r for r in document['seeds'] if r['agents'] == 4}
    assert four['ppo']['n'] == 2 and four['ppo']['coverage_ratio']['mean'] == 0.55
    low, high = four['hppo']['coverage_ratio']['ci_low'], four['hppo']['coverage_ratio'][
        'ci_high']
    assert low < 0.85 < high
    by_agents = {c['agents']: c for c in document['comparisons']}
    assert by_agents[4]['better'] and not by_agents[8]['better']
    assert math.isclose(by_agents[4]['coverage_ratio']['difference'], 0.3)
    assert by_agents[8]['coverage_ratio']['p'] is None  # one seed each: no test
    assert '| hppo:ppo | 4 | +0.300' in text and '| hppo:ppo | 8 | -0.300 (n/a)' in text
    assert main(['seeds', '--json', str(path), '--group', 'dqn=dqn*']) == 2
    assert 'dqn' in capsys.readouterr().err
    assert main(['seeds', '--json', str(path), '--group', 'ppo=ppo', '--compare',
                 'hppo:ppo']) == 2


def evaluation(method, maps, failures, coverage, time, agents=(4, 8)):
    return [{'method': method, 'agents': n, 'grid': 64, 'maps': maps, 'failures': failures,
             'coverage_ratio': coverage, 'redundancy': 1.5, 'coverage_time': time * 8 / n,
             'completed': float(coverage == 1.0)} for n in agents]


def test_the_goal_needs_the_coverage_and_the_sweeps_time_in_the_same_cell(tmp_path, capsys):
    sweep = tmp_path / 'sweep.json'
    sweep.write_text(json.dumps({'results': evaluation('hilbert_sweep', 'rooms', 1, 0.985, 800)
                                 + evaluation('hilbert_sweep', 'iid', 0, 1.0, 500)}))
    seeds = []
    for seed, (coverage, time) in enumerate(((0.995, 790), (1.0, 810))):
        path = tmp_path / f's{seed}.json'  # two trainings of one policy name
        path.write_text(json.dumps({'results': evaluation('p', 'rooms', 1, coverage, time)
                                    + evaluation('p', 'iid', 0, 1.0, 499)}))
        seeds.append(f's{seed}={path}')
    out = tmp_path / 'goal.json'
    # The sweep twice (it is deterministic): one reference.
    assert main(['goal', '--json', str(sweep), str(sweep), *seeds, '--out-json', str(out)]) == 0
    report = json.loads(out.read_text())
    s0, s1 = report['summary']
    # s0: faster than the sweep where it covers >= 0.99 (rooms, the sweep 0.985): all 4 cells.
    assert (s0['method'], s0['goal_cells'], s0['cells']) == ('s0', 4, 4)
    # s1 covers everything but is slower than the sweep on rooms: the goal only on iid.
    assert s1['goal_cells'] == 2 and s1['min_coverage'] == 1.0
    assert np.isclose(s1['mean_time_ratio'], (810 / 800 * 2 + 499 / 500 * 2) / 4)
    assert '| s1 | rooms | 1 | 4 | 1.000 |' in capsys.readouterr().out
    # Without the reference in a cell, or with one policy twice unlabelled: one line, exit 2.
    assert main(['goal', '--json', str(tmp_path / 's0.json')]) == 2
    assert 'no hilbert_sweep result in the cell' in capsys.readouterr().err
    assert main(['goal', '--json', str(sweep), str(tmp_path / 's0.json'),
                 str(tmp_path / 's1.json')]) == 2
    assert 'label the files apart' in capsys.readouterr().err
    # Other maps (validation seeds) are other cells: no reference for them.
    other = tmp_path / 'other.json'
    other.write_text(json.dumps({'results': [dict(r, map_seeds=[1100, 1101]) for r in
                                             evaluation('p', 'iid', 0, 1.0, 499)]}))
    assert main(['goal', '--json', str(sweep), str(other)]) == 2
    assert 'map seeds [1100, 1101]' in capsys.readouterr().err
    broken = tmp_path / 'broken.json'
    broken.write_text(json.dumps({'results': [{'method': 'p', 'agents': 4, 'grid': 64}]}))
    assert main(['goal', '--json', str(sweep), str(broken)]) == 2
    assert 'lacks coverage_ratio, redundancy, coverage_time, completed' in capsys.readouterr().err
