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

"""
`swarm --runtime ros --hosts`: the plan of each host, faults, and whole runs across namespaces.

The runs are real processes in real namespaces (root, rclpy); each is bounded in wall time and
fails if a namespace or a process of its domain is left behind.
"""

import importlib.util
import json
import os
from pathlib import Path
import signal
import subprocess
import time

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.runtime import conversions, msgs, netns
from hilbert_coverage_ros.swarm import hosts
from hilbert_coverage_ros.swarm.faults import Fault, parse_fault
import pytest
from ros_processes import domain_environment, kill_leftovers, python_module, random_domain_id
from rosbags.rosbag2 import Reader
from swarm_fakes import config

RUN_TIMEOUT_S = 150
runs = pytest.mark.skipif(os.geteuid() != 0 or importlib.util.find_spec('rclpy') is None,
                          reason='needs root (network namespaces) and rclpy')


def test_faults_parse_and_bad_ones_are_named():
    assert parse_fault('cut', '1@20:15.5') == Fault('cut', 1, 20.0, 15.5)
    assert parse_fault('kill', '0@30') == Fault('kill', 0, 30.0)
    for kind, text in (('cut', '1@20'), ('cut', '1@20:0'), ('cut', 'x@1:2'), ('kill', '-1@3'),
                       ('kill', '1@inf'), ('kill', '1')):
        flag = '--cut-link' if kind == 'cut' else '--kill-host'
        with pytest.raises(ValueError, match=flag):
            parse_fault(kind, text)


def test_each_host_runs_its_own_nodes_on_its_own_clock(tmp_path):
    cfg = config(tmp_path, robots=2, bag=Path('/data/run'))
    network = netns.Network(2, pid=4242)
    plan = {spec.name: spec for spec in hosts.hosts_plan(cfg, network, ['--ros-args'],
                                                         tmp_path)}
    assert list(plan) == ['bag', 'coverage_monitor'] + [
        f'robot_{i}/{exe}' for i in range(2)
        for exe in ('robot_host',) + graph.ROBOT_EXECUTABLES + ('bag_recorder',)]
    for name, spec in plan.items():
        host = network.robots[int(name[6])] if name.startswith('robot_') else network.base
        assert spec.argv[:6] == ('ip', 'netns', 'exec', host.netns, 'env',
                                 f'ROS_STATIC_PEERS={network.peers(host)}'), name
        if name.startswith('robot_'):
            assert f'/clock:=/robot_{name[6]}/clock' in spec.argv, name
        assert spec.stdin_pipe == name.endswith('robot_host'), name
    assert 'HILBERT_COVERAGE_EXECUTOR=single' in plan['coverage_monitor'].argv
    assert '/robot_1/odom:=/robot_1/link/odom' in plan['coverage_monitor'].argv  # the relay
    base_topics = next(a for a in plan['bag'].argv if a.startswith('topics:='))
    assert base_topics.split()[:3] == ['topics:=/coverage/map', '/coverage/stats',
                                       '/swarm/poses']
    assert '/robot_1/waypoints' in base_topics and '/robot_1/odom' not in base_topics
    onboard = next(a for a in plan['robot_0/bag_recorder'].argv if a.startswith('topics:='))
    assert '/robot_0/odom' in onboard and '/robot_0/ground_truth' in onboard
    assert '/robot_1/' not in onboard and '/coverage/map' in onboard
    assert 'output:=/data/run_robot_0' in plan['robot_0/bag_recorder'].argv
    assert hosts.node_clock('/robot_1/planner') == '/robot_1/clock'
    assert hosts.node_clock('/coverage_monitor') == '/clock'


def test_hosts_needs_the_ros_runtime_and_faults_need_hosts(capsys):
    from hilbert_coverage_ros import orchestrator
    assert orchestrator.main(['--hosts', '--no-bag', '--no-plot']) == 2
    assert capsys.readouterr().err.strip() == 'swarm: --hosts needs --runtime ros'
    assert orchestrator.main(['--hosts', '--runtime', 'ros', '--cut-link', '0@1', '--no-bag',
                              '--no-plot']) == 2
    assert 'swarm: --cut-link' in capsys.readouterr().err


@pytest.fixture
def domain():
    """Give the test a DDS domain; fail it if a process of the domain or a namespace is left."""
    netns.remove_stale()  # a run killed outright by an earlier failure
    before = set(netns.NETNS_DIR.iterdir()) if netns.NETNS_DIR.is_dir() else set()
    domain_id = random_domain_id()
    yield domain_id
    left = kill_leftovers(domain_id)
    after = set(netns.NETNS_DIR.iterdir()) if netns.NETNS_DIR.is_dir() else set()
    assert not left, f'processes left running in domain {domain_id}: {left}'
    # Another suite's run on this machine (alive, in another domain) is not this test's leftover.
    mine = sorted(path for path in after - before if not _other_live_run(path, domain_id))
    assert mine == [], f'namespaces left: {mine}'


def _other_live_run(path, domain_id: int) -> bool:
    """Whether namespace `path` belongs to a live orchestrator of another test or domain."""
    pid = path.name.split('-')[1]
    if not pid.isdigit() or int(pid) == os.getpid():
        return False
    try:
        environ = Path(f'/proc/{pid}/environ').read_bytes().split(b'\0')
    except OSError:  # gone: it left its namespaces behind
        return False
    return f'ROS_DOMAIN_ID={domain_id}'.encode() not in environ


def swarm(tmp_path: Path, *extra: str) -> list:
    """Return a `swarm --runtime ros --hosts` command line for 2 robots on a 4 x 4 map."""
    params = tmp_path / 'params.yaml'
    text = (Path(__file__).resolve().parent.parent / 'params' / 'swarm.yaml').read_text()
    params.write_text(text.replace('lost_after_s: 30.0', 'lost_after_s: 20.0'), encoding='utf-8')
    return python_module('hilbert_coverage_ros.orchestrator') + [
        '--runtime', 'ros', '--hosts', '--robots', '2', '--grid', '4', '--density', '0',
        '--params', str(params), '--bag', str(tmp_path / 'bag'), '--json',
        str(tmp_path / 'summary.json'), '--no-plot', '--max-sim-time', '300', *extra]


def messages(bag: Path) -> dict:
    """Return {topic: [(log time s, raw)]} of a bag."""
    out: dict = {}
    with Reader(bag) as reader:
        for connection, stamp, raw in reader.messages():
            out.setdefault(connection.topic, []).append((stamp * 1e-9, raw))
    return out


@runs
def test_two_robots_and_a_base_station_cover_a_small_map_over_their_links(domain, tmp_path):
    proc = subprocess.run(swarm(tmp_path), env=domain_environment(domain), capture_output=True,
                          text=True, timeout=RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    assert summary['coverage_ratio'] == 1.0
    links = summary['hosts']['links']
    for robot in ('robot_0', 'robot_1'):
        # Odometry for the monitor goes up; the map and the poses come down; all of it far
        # below a Spot's Wi-Fi (tens of Mbit/s): under 200 kB per second of robot time.
        assert links[robot]['bytes_up'] > links[robot]['bytes_down'] > 0
        assert links[robot]['bytes_per_sim_s'] < 200_000
    assert summary['hosts']['discovery_s'] > 0 and summary['hosts']['reachability'] == []
    assert all(p['exit'] == 0 for p in summary['processes'].values()), summary['processes']
    rows = [line.split() for line in proc.stdout.splitlines() if line.startswith('robot_')]
    assert len(rows) == 2 and all(float(row[2]) > 0 for row in rows)  # tracks from the hosts
    base = messages(tmp_path / 'bag')
    assert '/robot_0/waypoints' in base and '/robot_1/status' in base
    assert '/robot_0/odom' not in base  # it stays on the robot, in its own bag
    onboard = messages(tmp_path / 'bag_robot_0')
    assert len(onboard['/robot_0/odom']) > 40 * summary['coverage_time_s']


@runs
def test_a_cut_link_and_a_dead_host_leave_coverage_complete_and_the_bags_say_when(
        domain, tmp_path):
    proc = subprocess.run(swarm(tmp_path, '--cut-link', '0@6:8', '--kill-host', '1@24'),
                          env=domain_environment(domain), capture_output=True, text=True,
                          timeout=RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    assert summary['coverage_ratio'] == 1.0
    assert [(e['t_s'], e['robot'], e['event']) for e in summary['hosts']['faults']] == [
        (6.0, 'robot_0', 'link down'), (14.0, 'robot_0', 'link up'),
        (24.0, 'robot_1', 'host killed')]
    changes = [(c['robot'], c['state']) for c in summary['hosts']['reachability']]
    assert changes[:2] == [('robot_0', 'unreachable'), ('robot_0', 'reachable')]
    assert changes[2:] == [('robot_1', 'unreachable'), ('robot_1', 'lost')][
        :1 + (summary['sim_time_s'] > 24.0 + 20.0 + 1.0)]
    down, back = [c['t_s'] for c in summary['hosts']['reachability'][:2]]
    # Within the monitor's periods, and the relay's resend (slower on a loaded machine).
    assert 6.0 < down <= 6.0 + 2.0 + 1.0 and 14.0 < back <= 14.0 + 15.0
    assert summary['processes']['robot_1/planner']['exit'] == -signal.SIGKILL
    # Robot 0 kept covering while cut off: its own bag has its odometry and plans then.
    onboard = messages(tmp_path / 'bag_robot_0')
    stamps = [t for t, _ in onboard['/robot_0/odom']]
    # 50 Hz of sim time; a loaded machine leaves gaps (0.84 s seen in a clean-clone CI run).
    assert max(b - a for a, b in zip(stamps, stamps[1:], strict=False)) < 2.0
    assert any(6.0 < t < 14.0 for t, _ in onboard['/robot_0/waypoints'])
    # The base station's bag says when: robot_0 WARN (unreachable) in the cut, OK outside it.
    levels: dict = {}
    for t, raw in messages(tmp_path / 'bag')['/coverage/stats']:
        msg = msgs.TYPESTORE.deserialize_cdr(raw, 'diagnostic_msgs/msg/DiagnosticArray')
        for status in conversions.statuses_from_diagnostic_array(msg):
            if status['name'].startswith('coverage/robot_'):
                levels.setdefault(status['name'][9:], []).append((t, status['level']))
    assert any(6.0 < t < 15.0 and level == 1 for t, level in levels['robot_0'])
    assert all(level == 0 for t, level in levels['robot_0'] if t < 6.0 or t > back + 1.0)
    assert all(level == 0 for t, level in levels['robot_1'] if t < 24.0)


@runs
@pytest.mark.parametrize('ending', ['sigint', 'child_death'])
def test_ctrl_c_or_a_dead_child_ends_the_run_and_removes_every_namespace(domain, tmp_path,
                                                                         ending):
    proc = subprocess.Popen(swarm(tmp_path), env=domain_environment(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while len(netns.run_namespaces(proc.pid)) < 3 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert len(netns.run_namespaces(proc.pid)) == 3  # the base station and two robots
        time.sleep(15.0)  # discovery done or under way: either way it must clean up
        if ending == 'sigint':
            proc.send_signal(signal.SIGINT)
        else:
            monitor = next(pid for pid in netns.ip('netns', 'pids',
                                                   f'{netns.PREFIX}-{proc.pid}-base').split()
                           if b'coverage_monitor' in Path(f'/proc/{pid}/cmdline').read_bytes())
            os.kill(int(monitor), signal.SIGKILL)
        _, err = proc.communicate(timeout=90)
    finally:
        proc.kill()
    assert netns.run_namespaces(proc.pid) == []
    assert 'Traceback' not in err
    if ending == 'sigint':
        assert proc.returncode == 130 and 'stopped by SIGINT' in err, err[-2000:]
    else:
        assert proc.returncode == 3 and 'coverage_monitor killed by SIGKILL' in err, err[-2000:]
