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

"""Tests for the orchestrator: overlay parameters, the sim run, the ros process plan, shutdown."""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from hilbert_coverage_ros import orchestrator
from hilbert_coverage_ros.core.hilbert import HilbertIndexer
from hilbert_coverage_ros.orchestrator import (
    overlay_sections, overrides_for, process_plan, run_sim, SwarmConfig)
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.runtime import launch, msgs
from hilbert_coverage_ros.runtime.launch import Child, ProcessSpec, stop_children, stop_in_waves
from hilbert_coverage_ros.runtime.params import load_ros2_params_yaml
import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

SPEED_MPS = 0.5


class FakeKinematicSim:
    """Drives its robot along +x at SPEED_MPS, publishing odom and ground_truth at 50 Hz."""

    def __init__(self, node):
        self.node = node
        self.odom = node.create_publisher(msgs.Odometry, 'odom', 10)
        self.truth = node.create_publisher(msgs.Odometry, 'ground_truth', 10)
        node.create_timer(0.02, self.tick)

    def tick(self):
        now = self.node.get_clock().now().nanoseconds
        x = min(now * 1e-9, 3.0) * SPEED_MPS
        for pub, frame in ((self.odom, 'odom'), (self.truth, 'map')):
            pub.publish(msgs.odometry(x, 0.5, 0.0, SPEED_MPS, 0.0, 0.0, now, frame))


class FakeMonitor:
    """Counts odometry and declares the swarm covered after 3 s."""

    def __init__(self, node):
        self.node = node
        self.robots = node.declare_parameter('robots', 4).value
        self.width = node.declare_parameter('map_width_cells', 16).value
        self.odom_count = 0
        self.stats = node.create_publisher(msgs.DiagnosticArray, '/coverage/stats', 10)
        self.map = node.create_publisher(msgs.OccupancyGrid, '/coverage/map', 1)
        for i in range(self.robots):
            node.create_subscription(msgs.Odometry, f'/robot_{i}/odom', self.on_odom, 10)
        node.create_timer(1.0, self.publish)

    def on_odom(self, msg):
        self.odom_count += 1

    def publish(self):
        now = self.node.get_clock().now().nanoseconds
        done = now >= 3_000_000_000
        statuses = [{'name': 'coverage', 'values': {
            'coverage_ratio': 1.0 if done else 0.5, 'redundancy': 1.25,
            'coverage_time_s': 2.5, 'covered': 'true' if done else 'false'}}]
        statuses += [{'name': f'coverage/robot_{i}', 'values': {'cells_first_visited': 3 + i}}
                     for i in range(self.robots)]
        self.stats.publish(msgs.diagnostic_array(statuses, now))
        self.map.publish(msgs.occupancy_grid([[0, 50], [100, 50]], 1.0, stamp_ns=now))


class FakePlanner:
    """Declares the parameters the orchestrator sets on planners."""

    def __init__(self, node):
        self.policy = node.declare_parameter('policy', 'hppo').value
        self.density = node.declare_parameter('map_obstacle_density', 0.1).value
        node.create_publisher(msgs.Path, 'waypoints', 10)


class Idle:
    """A node that only exists."""

    def __init__(self, node):
        self.node = node


FAKES = {'kinematic_sim': FakeKinematicSim, 'coverage_monitor': FakeMonitor,
         'planner': FakePlanner, 'spot_bridge': Idle, 'trajectory': Idle}


def config(tmp_path, **kwargs):
    params = tmp_path / 'params.yaml'
    params.write_text('/**/planner:\n  ros__parameters:\n    policy: from_file\n',
                      encoding='utf-8')
    values = {'robots': 2, 'params_file': params, 'max_sim_time_s': 30.0,
              'bag': tmp_path / 'bag'}
    values.update(kwargs)
    return SwarmConfig(**values)


def test_overlay_sets_map_robots_and_policy_on_the_right_nodes(tmp_path):
    cfg = config(tmp_path, grid_width=5, grid_height=4, density=0.2, map_seed=3,
                 cell_size_m=2.0, policy='baseline:frontier')
    sections = overlay_sections(cfg)
    planner = overrides_for(sections, '/robot_1/planner')
    assert planner == {'map_yaml': '', 'map_width_cells': 5, 'map_height_cells': 4,
                       'map_obstacle_density': 0.2, 'map_seed': 3, 'map_cell_size_m': 2.0,
                       'policy': 'baseline:frontier'}
    assert overrides_for(sections, '/coverage_monitor')['robots'] == 2
    assert 'policy' not in overrides_for(sections, '/robot_1/trajectory')
    written = orchestrator.write_overlay(sections, tmp_path / 'overlay.yaml')
    assert load_ros2_params_yaml(written, '/robot_1/planner') == planner
    assert overlay_sections(config(tmp_path)) == {'/coverage_monitor': {'robots': 2}}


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


def test_no_robot_starts_in_a_keep_out_zone(tmp_path):
    plain = config(tmp_path, robots=3, grid_width=4, grid_height=4, density=0.0,
                   cell_size_m=2.0)
    assert overrides_for(orchestrator.run_sections(plain), '/robot_0/kinematic_sim')[
        'start_x_m'] == 1.0  # cell (0, 0) starts the Hilbert order
    cfg = config(tmp_path, robots=3, grid_width=4, grid_height=4, density=0.0, cell_size_m=2.0,
                 keep_out_zones='0 0 2 2; 3 5 5 7')  # cell (0, 0), and part of 4 cells
    sections = orchestrator.run_sections(cfg)
    zones = safety.parse_keep_out_zones(cfg.keep_out_zones, 0.3)
    coverable = orchestrator.swarm_map(cfg, sections).free_mask
    assert coverable.sum() == 16 - 5
    for i in range(3):
        start = overrides_for(sections, f'/robot_{i}/kinematic_sim')
        x, y = start['start_x_m'], start['start_y_m']
        assert not any(zone.contains([[x, y]])[0] for zone in zones)
        assert coverable[int(y // 2), int(x // 2)]


def test_a_malformed_keep_out_is_one_line_and_exit_2(tmp_path, capsys):
    params = config(tmp_path).params_file
    for text in ('1 2 3', '4 0 2 2', 'a b c d'):
        code = orchestrator.main(['--params', str(params), '--no-bag', '--keep-out', text])
        err = capsys.readouterr().err
        assert code == 2 and err.startswith('swarm: --keep-out: ')
        assert 'keep_out_zones[0]' in err or "zone 'keep_out_0'" in err  # names the zone
        assert err.count('\n') == 1


def test_config_refuses_impossible_values(tmp_path):
    with pytest.raises(ValueError, match='--robots'):
        config(tmp_path, robots=0)
    with pytest.raises(ValueError, match='--density'):
        config(tmp_path, density=1.0)


def test_sim_run_stops_when_covered_and_records_every_topic(tmp_path):
    cfg = config(tmp_path, density=0.3)
    result, observer = run_sim(cfg, node_class=FAKES.__getitem__)
    assert result.covered and result.sim_time_s == pytest.approx(3.0)
    assert result.coverage_ratio == 1.0 and result.redundancy == 1.25
    assert [r['cells_first_visited'] for r in result.rows] == [3, 4]
    # Samples from 0.02 s to 2.98 s: the monitor's 3 s stats (created first) end the run.
    assert result.rows[0]['path_length_m'] == pytest.approx((2.98 - 0.02) * SPEED_MPS)
    assert result.real_time_factor > 1.0
    assert set(result.summary()) == set(orchestrator.JSON_KEYS)
    with Reader(tmp_path / 'bag') as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
    assert topics == {'/robot_0/odom': 'nav_msgs/msg/Odometry',
                      '/robot_0/ground_truth': 'nav_msgs/msg/Odometry',
                      '/robot_1/odom': 'nav_msgs/msg/Odometry',
                      '/robot_1/ground_truth': 'nav_msgs/msg/Odometry',
                      '/coverage/stats': 'diagnostic_msgs/msg/DiagnosticArray',
                      '/coverage/map': 'nav_msgs/msg/OccupancyGrid'}
    orchestrator.write_plot(observer, tmp_path / 'paths.png')
    assert (tmp_path / 'paths.png').read_bytes()[:4] == b'\x89PNG'


def test_sim_run_gives_nodes_the_params_file_and_the_command_line(tmp_path):
    built = {}

    def node_class(executable):
        def make(node):
            built[node.get_fully_qualified_name()] = instance = FAKES[executable](node)
            return instance
        return make

    run_sim(config(tmp_path, bag=None, density=0.3), node_class=node_class)
    assert built['/robot_1/planner'].policy == 'from_file'
    assert built['/robot_1/planner'].density == 0.3
    assert built['/coverage_monitor'].robots == 2 and built['/coverage_monitor'].odom_count > 0
    run_sim(config(tmp_path, bag=None, policy='hdqn'), node_class=node_class)
    assert built['/robot_0/planner'].policy == 'hdqn'


def test_each_robot_simulator_gets_its_own_seed(tmp_path):
    """Robot i's kinematic_sim seed is the base seed (file, then command line) plus i."""
    from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimNode

    params = tmp_path / 'seeded.yaml'
    params.write_text('/**/kinematic_sim:\n  ros__parameters:\n    seed: 7\n', encoding='utf-8')
    cfg = config(tmp_path, robots=3, params_file=params, grid_width=4, density=0.0)
    sections = orchestrator.run_sections(cfg)
    seeds = [overrides_for(sections, f'/robot_{i}/kinematic_sim')['seed'] for i in range(3)]
    assert seeds == [7, 8, 9]
    cfg.extra = {'/**/kinematic_sim': {'seed': 20}}
    built = {}

    def node_class(executable):
        def make(node):
            cls = KinematicSimNode if executable == 'kinematic_sim' else FAKES[executable]
            built[node.get_fully_qualified_name()] = instance = cls(node)
            return instance
        return make

    orchestrator.build_sim_swarm(cfg, orchestrator.SimExecutor(), node_class)
    assert [built[f'/robot_{i}/kinematic_sim'].params.seed for i in range(3)] == [20, 21, 22]


def test_sim_run_stops_at_the_time_limit_when_not_covered(tmp_path):
    result, _ = run_sim(config(tmp_path, bag=None, max_sim_time_s=2.0),
                        node_class=FAKES.__getitem__)
    assert not result.covered and result.sim_time_s == pytest.approx(2.0)
    assert 'NOT fully covered' in orchestrator.format_summary(result)


def test_process_plan_runs_every_node_in_its_namespace_with_the_params(tmp_path, monkeypatch):
    # With ros2cli present: `ros2 run` per node and `ros2 bag record`.
    monkeypatch.setattr(launch, 'ros2_available', lambda package=launch.PACKAGE: True)
    monkeypatch.setattr(launch, 'rosbag2_available', lambda: True)
    cfg = config(tmp_path, robots=2, bag=Path('/data/run1'))
    plan = process_plan(cfg, Path('/tmp/overlay.yaml'))
    params = ('--params-file', str(cfg.params_file.resolve()), '--params-file',
              '/tmp/overlay.yaml', '--log-level', 'WARN')
    assert plan[0] == ProcessSpec('bag', ('ros2', 'bag', 'record', '-s', 'mcap', '-a',
                                          '--use-sim-time', '-o', '/data/run1'))
    assert plan[1] == ProcessSpec('coverage_monitor', ('ros2', 'run', 'hilbert_coverage_ros',
                                                       'coverage_monitor', '--ros-args',
                                                       *params))
    assert plan[2:6] == [
        ProcessSpec(f'robot_0/{exe}', ('ros2', 'run', 'hilbert_coverage_ros', exe,
                                       '--ros-args', '-r', '__ns:=/robot_0', *params))
        for exe in ('kinematic_sim', 'spot_bridge', 'trajectory', 'planner')]
    assert [p.name for p in plan[6:]] == [
        'robot_1/kinematic_sim', 'robot_1/spot_bridge', 'robot_1/trajectory', 'robot_1/planner']
    assert all('__ns:=/robot_1' in p.argv for p in plan[6:])
    assert [p.name for p in process_plan(config(tmp_path, robots=1, bag=None),
                                         Path('o.yaml'))][0] == 'coverage_monitor'


def test_without_ros2cli_each_node_runs_its_installed_executable_and_our_recorder(
        tmp_path, monkeypatch):
    prefix = tmp_path / 'install'
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages').mkdir(parents=True)
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / launch.PACKAGE).touch()
    scripts = prefix / 'lib' / launch.PACKAGE
    scripts.mkdir(parents=True)
    for exe in launch.NODE_MODULES:
        (scripts / exe).touch()
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}'
    (site / 'site-packages').mkdir(parents=True)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    monkeypatch.setenv('PATH', str(tmp_path))  # no ros2 here
    plan = process_plan(config(tmp_path, robots=1, bag=tmp_path / 'bag'), Path('/o.yaml'),
                        verbose=True)
    assert plan[0].argv[0] == str(scripts / 'bag_recorder')
    assert plan[0].argv[-2:] == ('-p', f'output:={tmp_path / "bag"}')
    assert [p.argv[0] for p in plan[1:]] == [
        str(scripts / exe) for exe in ('coverage_monitor', 'kinematic_sim', 'spot_bridge',
                                       'trajectory', 'planner')]
    assert '--log-level' not in plan[1].argv
    env = launch.child_environment({'PYTHONPATH': '/elsewhere',
                                    'HILBERT_COVERAGE_MSGS': 'rosbags'})
    assert env['PYTHONPATH'].split(':') == [str(site / 'site-packages'), '/elsewhere']
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['HILBERT_COVERAGE_MSGS'] == 'ros'
    assert launch.child_environment({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'})[
        'ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'


def test_outside_any_install_a_node_runs_as_a_python_module(monkeypatch, tmp_path):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    monkeypatch.setenv('PATH', str(tmp_path))
    monkeypatch.setattr(launch.sysconfig, 'get_path', lambda name: str(tmp_path))
    assert launch.node_command('planner') == [sys.executable, '-m',
                                              'hilbert_coverage_ros.nodes.planner']


def python_child(name, code):
    """Start a python child in its own session that prints 'ready' once its handlers are set."""
    process = subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE, text=True,
                               start_new_session=True)
    assert process.stdout.readline().strip() == 'ready'
    return Child(ProcessSpec(name, ('python',)), process)


IGNORE_SIGINT = ('import signal, time\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n'
                 'print("ready", flush=True)\ntime.sleep(60)\n')
IGNORE_BOTH = ('import signal, time\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n'
               'signal.signal(signal.SIGTERM, signal.SIG_IGN)\nprint("ready", flush=True)\n'
               'time.sleep(60)\n')
POLITE = 'import time\nprint("ready", flush=True)\ntime.sleep(60)\n'


def test_stop_escalates_sigint_sigterm_sigkill():
    children = [python_child('polite', POLITE), python_child('stubborn', IGNORE_SIGINT),
                python_child('deaf', IGNORE_BOTH)]
    start = time.monotonic()
    # Timeouts generous enough for a loaded machine to deliver a polite child's SIGINT in time.
    stop_children(children, sigint_timeout_s=1.5, sigterm_timeout_s=1.5, sigkill_timeout_s=2.0)
    assert time.monotonic() - start < 6.0
    assert [c.stopped_with for c in children] == ['SIGINT', 'SIGTERM', 'SIGKILL']
    # Python dies of an uncaught KeyboardInterrupt by re-raising SIGINT.
    assert [c.process.returncode for c in children] == [-2, -15, -9]


def test_stop_in_waves_stops_commanders_first_and_the_recorder_last():
    names = ('bag', 'coverage_monitor', 'robot_0/kinematic_sim', 'robot_0/spot_bridge',
             'robot_0/planner')
    children = [python_child(name, POLITE) for name in names]
    order = []
    real_stop = launch.stop_children

    def record(batch, **timeouts):
        order.append(sorted(c.spec.name for c in batch))
        real_stop(batch, **timeouts)
    launch.stop_children = record
    try:
        stop_in_waves(children, (('planner', 'spot_bridge'),
                                 ('kinematic_sim', 'coverage_monitor')), sigint_timeout_s=2.0)
    finally:
        launch.stop_children = real_stop
    assert order == [['robot_0/planner', 'robot_0/spot_bridge'],
                     ['coverage_monitor', 'robot_0/kinematic_sim'], ['bag']]
    assert all(c.process.returncode is not None for c in children)
    assert all(c.cpu_s is not None and c.cpu_s >= 0.0 for c in children)


def test_cli_writes_json_with_the_design_keys_and_refuses_bad_input(tmp_path, monkeypatch,
                                                                    capsys):
    monkeypatch.setattr(orchestrator, 'load_node_class', FAKES.__getitem__)
    cfg = config(tmp_path)
    out = tmp_path / 'summary.json'
    code = orchestrator.main(['--runtime', 'sim', '--params', str(cfg.params_file), '--robots',
                              '1', '--bag', str(tmp_path / 'b'), '--json', str(out),
                              '--plot', str(tmp_path / 'p.png')])
    assert code == 0
    summary = json.loads(out.read_text(encoding='utf-8'))
    assert tuple(summary) == orchestrator.JSON_KEYS
    assert summary['robots'] == 1 and summary['bag'] == str(tmp_path / 'b')
    assert 'real-time factor' in capsys.readouterr().out
    code = orchestrator.main(['--runtime', 'sim', '--params', str(tmp_path / 'missing.yaml')])
    assert code == 2 and 'missing.yaml' in capsys.readouterr().err
    code = orchestrator.main(['--runtime', 'sim', '--params', str(cfg.params_file), '--bag',
                              str(tmp_path / 'b')])
    assert code == 2 and 'exists already' in capsys.readouterr().err


GRAPH_TOPICS = {
    '/coverage/map': 'nav_msgs/msg/OccupancyGrid',
    '/coverage/stats': 'diagnostic_msgs/msg/DiagnosticArray',
    '/swarm/poses': 'nav_msgs/msg/Path',
    **{f'/robot_{i}/{topic}': kind for i in range(2) for topic, kind in (
        ('odom', 'nav_msgs/msg/Odometry'), ('ground_truth', 'nav_msgs/msg/Odometry'),
        ('waypoints', 'nav_msgs/msg/Path'), ('trajectory_path', 'nav_msgs/msg/Path'),
        ('trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory'),
        ('sdk/se2_trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory'),
        ('status', 'diagnostic_msgs/msg/DiagnosticArray'))},
}


def test_two_real_robots_cover_a_4x4_map_and_the_bag_holds_the_whole_graph(tmp_path):
    cfg = SwarmConfig(robots=2, params_file=orchestrator.default_params_file(),
                      max_sim_time_s=300.0, bag=tmp_path / 'bag', grid_width=4, grid_height=4,
                      density=0.0, cell_size_m=1.0, policy='baseline:hilbert_sweep')
    result, _ = run_sim(cfg)
    assert result.covered and result.coverage_ratio == 1.0
    assert sum(row['cells_first_visited'] for row in result.rows) == 16
    assert all(row['path_length_m'] > 0.0 for row in result.rows)
    assert result.callback_errors == 0
    with Reader(tmp_path / 'bag') as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == GRAPH_TOPICS


CENTRE_ZONE = '14 16 20 18'  # cells (7, 8) .. (9, 8), free, in the centre of the default map


def test_four_robots_cover_every_cell_outside_a_keep_out_zone_and_never_enter_it(tmp_path):
    """
    The default swarm with a 3-cell zone in the map centre covers the coverable cells.

    Before the planners and the monitor knew the zones, the bridges dropped the plans through
    the zone every re-plan period and the swarm stopped short of coverage until the time limit.
    """
    from hilbert_coverage_ros.bags.analysis import robot_positions
    from hilbert_coverage_ros.nodes.common import map_from_params, MapParams

    params = orchestrator.default_params_file()
    cfg = SwarmConfig(robots=4, params_file=params, max_sim_time_s=600.0, bag=tmp_path / 'bag',
                      keep_out_zones=CENTRE_ZONE)
    result, _ = run_sim(cfg)
    assert result.covered and result.coverage_ratio == 1.0 and result.callback_errors == 0
    coverable = map_from_params(MapParams(keep_out_zones=CENTRE_ZONE)).free_mask
    assert int(coverable.sum()) == int(map_from_params(MapParams()).free_mask.sum()) - 3
    assert sum(row['cells_first_visited'] for row in result.rows) == int(coverable.sum())
    margin = load_ros2_params_yaml(params, '/robot_0/spot_bridge')['keep_out_margin_m']
    zones = safety.parse_keep_out_zones(CENTRE_ZONE, margin)
    truth = robot_positions(str(tmp_path / 'bag'))
    assert sorted(truth) == [f'/robot_{i}' for i in range(4)]
    for xy in truth.values():  # 10 Hz samples and the segments between them
        assert len(xy) > 100 and safety.keep_out_violation(xy, zones) is None
    store = get_typestore(Stores.ROS2_JAZZY)
    drops = {}
    with Reader(tmp_path / 'bag') as reader:
        status = [c for c in reader.connections if c.topic.endswith('/status')]
        for conn, _, raw in reader.messages(status):
            for entry in msgs.statuses_from_diagnostic_array(
                    store.deserialize_cdr(raw, conn.msgtype)):
                if entry['name'] == 'spot_bridge/keep_out':
                    drops[conn.topic] = entry['values']['drops']
    assert drops == {f'/robot_{i}/status': '0' for i in range(4)}  # no plan through the zone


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


def test_start_cells_follow_the_hilbert_order_and_are_distinct():
    free = np.ones((4, 4), dtype=bool)
    free[0, 1] = False
    cells = orchestrator.start_cells(free, 3)
    order = HilbertIndexer(free).cells
    assert cells.tolist() == order[[0, 5, 10]].tolist()
    with pytest.raises(ValueError, match='only 15 free cells'):
        orchestrator.start_cells(free, 16)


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
    monkeypatch.setattr(orchestrator, 'load_node_class', {**FAKES, 'trajectory': stopper}.get)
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


def test_a_failing_node_leaves_a_finished_bag(tmp_path, monkeypatch):
    def storm(node):
        publisher = node.create_publisher(msgs.Path, 'loop', 10)
        node.create_subscription(msgs.Path, 'loop', publisher.publish, 10)
        node.create_timer(0.5, lambda: publisher.publish(msgs.path_from_points([[0.0, 0.0]])))
    monkeypatch.setattr(orchestrator, 'load_node_class', {**FAKES, 'trajectory': storm}.get)
    with pytest.raises(RuntimeError, match='message storm'):
        run_sim(config(tmp_path, robots=1))
    with Reader(tmp_path / 'bag') as reader:
        assert sum(1 for _ in reader.messages()) > 0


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


def test_the_shipped_params_files_name_only_parameters_their_nodes_declare():
    for path in sorted((Path(orchestrator.__file__).parents[1] / 'params').glob('*.yaml')):
        orchestrator.check_params_file(path, robots=16)


def test_the_ros_runtime_without_rclpy_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    real_find_spec = orchestrator.importlib.util.find_spec
    monkeypatch.setattr(orchestrator.importlib.util, 'find_spec',
                        lambda name, *a: None if name == 'rclpy' else real_find_spec(name, *a))
    assert orchestrator.main(['--runtime', 'ros', '--no-bag', '--no-plot']) == 2
    assert capsys.readouterr().err == (
        'swarm: --runtime ros needs rclpy: install requirements-ros.txt (or source a ROS 2 '
        'Jazzy installation)\n')


def test_two_robots_that_must_cross_keep_apart_and_cover(tmp_path):
    from hilbert_coverage_ros.bags.analysis import ground_truth_tracks
    from hilbert_coverage_ros.robots.keep_apart import min_pairwise_distance

    # Nearest-frontier robots on an open 4 x 4 map of 2 m cells drive through each other
    # without keeping apart (0.01 m measured); with it they keep >= 1.2 m and still cover.
    off = {'/**/planner': {'keep_apart': False}, '/**/spot_bridge': {'min_separation_m': 0.0}}
    distances = []
    for name, extra in (('off', off), ('on', {})):
        cfg = SwarmConfig(robots=2, params_file=orchestrator.default_params_file(),
                          max_sim_time_s=300.0, bag=tmp_path / name, grid_width=4,
                          grid_height=4, density=0.0, policy='baseline:frontier', extra=extra)
        result, _ = run_sim(cfg)
        assert result.covered and result.coverage_ratio == 1.0 and result.callback_errors == 0
        distances.append(min_pairwise_distance(
            list(ground_truth_tracks(str(tmp_path / name)).values()))[0])
    assert distances[0] < 1.2 <= distances[1], distances
