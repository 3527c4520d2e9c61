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

"""Tests of the simulated Spot experiment: aggregation, the table, and one short real run."""

import json

from hilbert_coverage_ros import spot_experiment
from hilbert_coverage_ros.swarm import config as swarm_config
import pytest


def _row(covered: bool, time_s: float, redundancy: float, deviation: float) -> dict:
    return {'covered': covered, 'coverage_time_s': time_s, 'redundancy': redundancy,
            'revisits_per_cell': redundancy - 1.0, 'mean_lateral_deviation_m': deviation,
            'ground_truth_mean_lateral_deviation_m': None}


def test_summary_is_mean_and_sample_std_with_coverage_time_over_covered_runs():
    """Coverage time averages covered runs only; std is the sample std; missing stays None."""
    rows = [_row(True, 100.0, 1.0, 0.02), _row(True, 120.0, 1.2, 0.04),
            _row(False, 80.0, 1.4, 0.06)]
    s = spot_experiment.summarise(rows)
    assert (s['runs'], s['covered_runs']) == (3, 2)
    assert s['coverage_time_s'] == pytest.approx(110.0)
    assert s['coverage_time_s_std'] == pytest.approx(14.142135623730951)
    assert s['redundancy'] == pytest.approx(1.2) and s['redundancy_std'] == pytest.approx(0.2)
    assert s['mean_lateral_deviation_m'] == pytest.approx(0.04)
    assert s['ground_truth_mean_lateral_deviation_m'] is None


def test_markdown_table_rows():
    """One row per method, errors named, mean ± std cells."""
    trial = spot_experiment.SpotTrial(runs=2)
    summaries = {'PPO': {'policy': 'ppo', 'error': 'no ppo.json'},
                 'H-PPO': spot_experiment.summarise([_row(True, 100.0, 1.0, 0.02),
                                                     _row(True, 110.0, 1.0, 0.04)])}
    table = spot_experiment.markdown_table(summaries, trial).splitlines()
    assert table[2] == '| PPO | not run: no ppo.json | | | | | |'
    assert table[3].startswith('| H-PPO | 2/2 | 105.0 ± 7.1 | 1.000 ± 0.000 | 0.000 ± 0.000 | '
                               '0.0300 ± 0.0141 | n/a |')


def test_the_trial_runs_the_params_file_scenario_and_only_sets_policy_and_seed(tmp_path):
    """Settings come from --params; run k seeds the simulator with the file's seed + k."""
    spot = swarm_config.default_params_file('spot_5x5.yaml').read_text(encoding='utf-8')
    assert 'heading_step_deg: 30.0' in spot and 'seed: 0\n' in spot
    params = tmp_path / 'spot.yaml'
    params.write_text(spot.replace('heading_step_deg: 30.0', 'heading_step_deg: 15.0')
                      .replace('seed: 0\n', 'seed: 40\n'), encoding='utf-8')
    trial = spot_experiment.SpotTrial(params_file=params, runs=3)
    cfg = trial.config('ppo', 1, None)
    assert (cfg.params_file, cfg.robots, cfg.policy) == (params, 1, 'ppo')
    assert cfg.extra == {'/**/kinematic_sim': {'seed': 41}}
    sections = swarm_config.run_sections(cfg)
    assert 'v_max_mps' not in swarm_config.overrides_for(sections, '/robot_0/trajectory')
    text = trial.description()
    assert '15-degree rest-to-rest steps' in text and 'seeds 40..42' in text
    assert '5 x 5 grid of 2 m cells' in text and 'from (1, 1) m' in text


def test_a_short_simulated_run_is_scored_from_its_bag(tmp_path, capsys):
    """End to end: the orchestrator's sim swarm records a bag and fidelity scores it."""
    code = spot_experiment.main(['--out', str(tmp_path / 'runs'), '--runs', '1',
                                 '--max-sim-time', '8', '--methods', 'Hilbert sweep'])
    out = capsys.readouterr().out.splitlines()
    assert code == 0
    summary = json.loads(out[-1])['Hilbert sweep']
    assert summary['runs'] == 1 and summary['covered_runs'] == 0
    assert summary['mean_lateral_deviation_m'] is not None
    assert summary['redundancy'] >= 1.0
    assert (tmp_path / 'runs' / 'baseline_hilbert_sweep' / 'run_0' / 'metadata.yaml').is_file()


def test_bad_arguments_exit_2(tmp_path, capsys):
    """Unknown methods or runs < 1: one line, exit 2."""
    assert spot_experiment.main(['--out', str(tmp_path), '--methods', 'SAC']) == 2
    assert spot_experiment.main(['--out', str(tmp_path), '--runs', '0']) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith('spot_experiment: error:') for line in err)


def test_the_step_grid_sets_the_trajectory_steps_of_every_pair():
    """--linear-steps x --turn-steps: one trial per pair, each run's trajectory gets them."""
    trial = spot_experiment.SpotTrial(runs=2)
    grid = spot_experiment.step_grid(trial, [0.25, 0.35], [15.0, 30.0])
    assert list(grid) == ['step 0.25 m, turn 15 deg', 'step 0.25 m, turn 30 deg',
                          'step 0.35 m, turn 15 deg', 'step 0.35 m, turn 30 deg']
    setting = grid['step 0.35 m, turn 15 deg']
    cfg = setting.config('ppo', 1, None)
    assert cfg.extra['/**/trajectory'] == {'linear_step_m': 0.35, 'heading_step_deg': 15.0}
    sections = swarm_config.run_sections(cfg)
    values = swarm_config.overrides_for(sections, '/robot_0/trajectory')
    assert (values['linear_step_m'], values['heading_step_deg']) == (0.35, 15.0)
    only_turns = spot_experiment.step_grid(trial, None, [15.0])  # the file's 0 m: continuous
    assert list(only_turns) == ['step 0 m, turn 15 deg']
    assert spot_experiment.setting_dir('step 0.35 m, turn 15 deg') == 'step0.35m_turn15deg'
    assert trial.entry_margin_m() == 0.1  # the file's monitor: the bags are scored so
    assert 'a visit counts once the robot is 0.1 m inside' in trial.description()
    assert 'as in the table' in trial.description(steps=False)
    summaries = {label: {'Hilbert sweep': spot_experiment.summarise(
        [_row(True, 100.0 + k, 1.0, 0.02)])} for k, label in enumerate(grid)}
    table = spot_experiment.sweep_table(summaries, grid).splitlines()
    assert len(table) == 6 and table[0].startswith('| Δs (m) | Δθ (deg) | method |')
    assert table[4].startswith('| 0.35 | 15 | Hilbert sweep | 1/1 | 102.0 | 0.000 | 1.000 |')


@pytest.mark.parametrize('flag, value', [('--linear-steps', 'a,b'), ('--linear-steps', '-0.25'),
                                         ('--turn-steps', ','), ('--turn-steps', '200')])
def test_bad_step_lists_exit_2_with_one_line(tmp_path, capsys, flag, value):
    assert spot_experiment.main(['--out', str(tmp_path), flag, value]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith('spot_experiment: error:')
    assert not any(tmp_path.iterdir())  # refused before any run
