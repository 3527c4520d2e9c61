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

"""Tests for the `swarm` command line: arguments, outputs, exit codes and stop signals."""

import importlib.util
import json
import os
import signal

from hilbert_coverage_ros import orchestrator
from hilbert_coverage_ros.swarm import sim_run
from hilbert_coverage_ros.swarm.config import overlay_sections, overrides_for
from hilbert_coverage_ros.swarm.observer import JSON_KEYS
import pytest
from rosbags.rosbag2 import Reader
from swarm_fakes import config, FAKES


def test_keep_out_reaches_every_planner_bridge_simulator_and_the_monitor(tmp_path):
    from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorParams
    from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimParams
    from hilbert_coverage_ros.nodes.planner import PlannerParams
    from hilbert_coverage_ros.nodes.spot_bridge import SpotBridgeParams

    params = config(tmp_path).params_file
    args = orchestrator.build_parser().parse_args(
        ['--params', str(params), '--no-bag', '--keep-out', '2 2 4 4; 6 0 7 1'])
    sections = overlay_sections(orchestrator.config_from_args(args))
    for fqn, params_class in (('/robot_3/planner', PlannerParams),
                              ('/robot_3/spot_bridge', SpotBridgeParams),
                              ('/robot_3/kinematic_sim', KinematicSimParams),
                              ('/coverage_monitor', CoverageMonitorParams)):
        assert overrides_for(sections, fqn)['keep_out_zones'] == '2 2 4 4; 6 0 7 1'
        assert 'keep_out_zones' in params_class.__dataclass_fields__
    assert 'keep_out_zones' not in overlay_sections(config(tmp_path)).get('/**', {})


def test_a_malformed_keep_out_is_one_line_and_exit_2(tmp_path, capsys):
    params = config(tmp_path).params_file
    for text in ('1 2 3', '4 0 2 2', 'a b c d'):
        code = orchestrator.main(['--params', str(params), '--no-bag', '--keep-out', text])
        err = capsys.readouterr().err
        assert code == 2 and err.startswith('swarm: --keep-out: ')
        assert 'keep_out_zones[0]' in err or "zone 'keep_out_0'" in err  # names the zone
        assert err.count('\n') == 1


def test_cli_writes_json_with_the_design_keys_and_refuses_bad_input(tmp_path, monkeypatch,
                                                                    capsys):
    monkeypatch.setattr(sim_run, 'load_node_class', FAKES.__getitem__)
    cfg = config(tmp_path)
    out = tmp_path / 'summary.json'
    code = orchestrator.main(['--runtime', 'sim', '--params', str(cfg.params_file), '--robots',
                              '1', '--bag', str(tmp_path / 'b'), '--json', str(out),
                              '--plot', str(tmp_path / 'p.png')])
    assert code == 0
    summary = json.loads(out.read_text(encoding='utf-8'))
    assert tuple(summary) == JSON_KEYS
    assert summary['robots'] == 1 and summary['bag'] == str(tmp_path / 'b')
    assert 'real-time factor' in capsys.readouterr().out
    code = orchestrator.main(['--runtime', 'sim', '--params', str(tmp_path / 'missing.yaml')])
    assert code == 2 and 'missing.yaml' in capsys.readouterr().err
    code = orchestrator.main(['--runtime', 'sim', '--params', str(cfg.params_file), '--bag',
                              str(tmp_path / 'b')])
    assert code == 2 and 'exists already' in capsys.readouterr().err


def test_robot_count_defaults_to_the_params_file_then_the_monitor_dataclass(tmp_path):
    from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorParams

    parser = orchestrator.build_parser()
    params = tmp_path / 'p.yaml'
    params.write_text('/coverage_monitor:\n  ros__parameters:\n    robots: 7\n',
                      encoding='utf-8')
    cfg = orchestrator.config_from_args(parser.parse_args(['--params', str(params), '--no-bag']))
    assert cfg.robots == 7 and cfg.bag is None
    params.write_text('{}\n', encoding='utf-8')
    cfg = orchestrator.config_from_args(parser.parse_args(['--params', str(params), '--robots',
                                                           '3', '--grid', '6x5']))
    assert (cfg.robots, cfg.grid_width, cfg.grid_height) == (3, 6, 5)
    assert str(cfg.bag).startswith('out/swarm_')
    cfg = orchestrator.config_from_args(parser.parse_args(['--params', str(params), '--no-bag']))
    assert cfg.robots == CoverageMonitorParams.robots


class SignalAt:
    """A stand-in node that sends this process the given signals at 1.0 s of sim time."""

    signals: tuple = ()

    def __init__(self, node):
        self.timer = node.create_timer(1.0, self.fire)

    def fire(self):
        self.timer.cancel()
        for sig in self.signals:
            os.kill(os.getpid(), sig)


@pytest.mark.parametrize('signals, code', [
    ((signal.SIGINT,), 130), ((signal.SIGINT, signal.SIGINT), 130),
    ((signal.SIGTERM,), 143), ((signal.SIGHUP,), 129)])
def test_a_stop_signal_ends_the_sim_run_in_one_line_with_the_bag_finished(
        tmp_path, monkeypatch, capsys, signals, code):
    stopper = type('Stopper', (SignalAt,), {'signals': signals})
    monkeypatch.setattr(sim_run, 'load_node_class', {**FAKES, 'trajectory': stopper}.get)
    cfg = config(tmp_path)
    out = tmp_path / 'summary.json'
    assert orchestrator.main(['--runtime', 'sim', '--params', str(cfg.params_file), '--robots',
                              '1', '--bag', str(tmp_path / 'b'), '--json', str(out),
                              '--no-plot']) == code
    err = capsys.readouterr().err.strip().splitlines()
    name = signal.Signals(signals[0]).name
    assert err == [f'swarm: stopped by {name} at 1.0 s of sim time; bag {tmp_path / "b"} finished']
    assert json.loads(out.read_text(encoding='utf-8'))['sim_time_s'] == pytest.approx(1.0)
    with Reader(tmp_path / 'b') as reader:  # metadata.yaml and the MCAP summary are written
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts['/robot_0/odom'] == 50
        assert sum(1 for _ in reader.messages()) == sum(counts.values())
    # the handlers are restored once the run is over
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize('argv, message', [
    (['--max-sim-time', 'inf'], '--max-sim-time must lie in (0, 1e+06] s, got inf'),
    (['--max-sim-time', 'nan'], '--max-sim-time must lie in (0, 1e+06] s, got nan'),
    (['--grid', '100000'], 'sides in [1, 1024]'),
    (['--robots', '100000'], '--robots must lie in [1, 1000], got 100000'),
    (['--cell-size', '1e-300'], 'map_cell_size_m must lie in [0.001, 1000.0]'),
    (['--rate', '0'], '--rate must lie in [0.01, 1000], got 0.0'),
])
def test_absurd_arguments_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    try:
        code = orchestrator.main(['--runtime', 'sim', '--no-bag', '--no-plot', *argv])
    except SystemExit as exit_info:  # argparse's own refusals
        code = exit_info.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err


@pytest.mark.parametrize('content, message', [
    ('/**/spot_bridge:\n  ros__parameters:\n    keep_out_zone: x\n',
     'keep_out_zone (section /**/spot_bridge) is not a parameter of spot_bridge (did you mean '
     "'keep_out_zones'?)"),
    ('/**/trajectroy:\n  ros__parameters:\n    v_max_mps: 0.5\n',
     "section /**/trajectroy names no node of the swarm (did you mean 'trajectory'?)"),
    ('/**:\n  ros__parameters:\n    map_seeed: 3\n',
     'map_seeed (section /**) is not a parameter of any node it reaches (did you mean '
     "'map_seed'?)"),
])
def test_a_misspelled_parameter_is_named_with_its_node_and_nothing_starts(
        tmp_path, capsys, content, message):
    params = tmp_path / 'params.yaml'
    params.write_text(content, encoding='utf-8')
    assert orchestrator.main(['--params', str(params), '--robots', '1', '--bag',
                              str(tmp_path / 'bag')]) == 2
    assert capsys.readouterr().err == f'swarm: {params}: {message}\n'
    assert not (tmp_path / 'bag').exists()


def test_the_ros_runtime_without_rclpy_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, 'find_spec',
                        lambda name, *a: None if name == 'rclpy' else real_find_spec(name, *a))
    assert orchestrator.main(['--runtime', 'ros', '--no-bag', '--no-plot']) == 2
    assert capsys.readouterr().err == (
        'swarm: --runtime ros needs rclpy: install requirements-ros.txt (or source a ROS 2 '
        'Jazzy installation)\n')
