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
`swarm --runtime ros --hosts`: every robot on a host of its own, a base station, links that fail.

Each robot's nodes, its clock (swarm.robot_host) and its own bag recorder run in its namespace
(runtime.netns); the base station's holds the coverage monitor, the base recorder and this
process's own node (the watcher and /clock: the thread enters the namespace before rclpy
starts). DDS goes unicast to static peers over UDP only, so every byte between hosts crosses a
veth, where it is counted. Faults (links cut, hosts killed) happen on the sim clock.
"""

import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any, Optional

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.graph import (
    BASE_RECORDED_ROBOT_TOPICS, CLOCK_TOPIC, MAP_TOPIC, MONITOR, ODOM_TOPIC, RECORDER,
    robot_namespace,
    STATS_TOPIC, SWARM_POSES_TOPIC)
from hilbert_coverage_ros.runtime import conversions, launch, msgs, netns, qos
from hilbert_coverage_ros.runtime.launch import ProcessSpec
from hilbert_coverage_ros.runtime.ros_swarm import (
    drive_clock, REPEAT_PERIOD_S, SimClockPublisher, wait_for_graph)
from hilbert_coverage_ros.runtime.stop import StopRequest
from hilbert_coverage_ros.swarm.config import SwarmConfig, write_overlay
from hilbert_coverage_ros.swarm.faults import Faults, FLAGS
from hilbert_coverage_ros.swarm.observer import swarm_result, SwarmObserver
from hilbert_coverage_ros.swarm.robot_host import (
    LINK_HISTORY, LINK_ODOM_TOPIC, read_track, RELAY_EVERY, StampSlots)
from hilbert_coverage_ros.swarm.ros_run import (
    missing_from_graph, node_args, ros_extra, ros_sections)
from hilbert_coverage_ros.swarm.runtimes import RunOptions

# Every process of a hosts run: unicast discovery to the static peers, UDP only (Fast DDS would
# use shared memory between processes it takes for one host; /dev/shm is shared here).
DDS_ENV = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
ROBOT_HOST = 'robot_host'
# s of sim time the monitor's clock may lag the orchestrator's: beyond it, the monitor would
# reject the robots' odometry as stamped in its future (its max_odom_age_s, 0.5 s by default).
MONITOR_LAG_S = 0.4
# s, the oldest odometry the monitor takes: the relay resends up to LINK_HISTORY of them after a
# cut, each as old as the cut is long.
LINK_MAX_AGE_S = 2.0 * LINK_HISTORY * RELAY_EVERY * 0.02


def clock_topic(robot: int) -> str:
    """Return robot `robot`'s own clock topic: its nodes remap /clock to it."""
    return f'{robot_namespace(robot)}/clock'


def node_clock(fqn: str) -> str:
    """Return the clock topic a node of the graph reads: its robot's, or /clock at the base."""
    parts = fqn.split('/')
    return clock_topic(int(parts[1].rsplit('_', 1)[1])) if len(parts) == 3 else CLOCK_TOPIC


def robot_bag(bag: Path, robot: int) -> Path:
    """Return the bag a robot records on its own host, beside the base station's."""
    return Path(f'{bag}_{robot_namespace(robot)[1:]}')


def base_topics(robots: int) -> tuple:
    """Return what the base station records: the swarm's topics, every robot's plans and status."""
    return (MAP_TOPIC, STATS_TOPIC, SWARM_POSES_TOPIC) + tuple(
        f'{robot_namespace(i)}/{t}' for i in range(robots) for t in BASE_RECORDED_ROBOT_TOPICS)


def onboard_topics(robot: int) -> tuple:
    """Return what a robot records on its own host: all it publishes, the swarm's map and poses."""
    return tuple(f'{robot_namespace(robot)}/{t}' for t in graph.TOPICS if not t.startswith('/')) \
        + (MAP_TOPIC, SWARM_POSES_TOPIC)


def hosts_plan(config: SwarmConfig, network: netns.Network, ros_args: list, tmp: Path) -> list:
    """
    Return the child processes of a hosts run, in start order, each in its host's namespace.

    The base station: its recorder (base_topics) and the monitor. Per robot: its clock, its
    simulator, bridge, trajectory and planner (on the host's clock), its own recorder.
    """
    def on(host: netns.Host) -> list:
        return ['ip', 'netns', 'exec', host.netns, 'env',
                f'ROS_STATIC_PEERS={network.peers(host)}']

    def recorder(bag: Path, topics: tuple) -> list:
        return ['-p', f'output:={Path(bag).resolve()}', '-p', f"topics:={' '.join(topics)}"]

    plan = []
    if config.bag is not None:
        plan.append(ProcessSpec('bag', tuple(on(network.base) + launch.node_command(RECORDER)
                                             + ros_args + recorder(config.bag,
                                                                   base_topics(config.robots)))))
    # The monitor's timers must follow a sim clock that pauses (MonitorClock): rclpy's
    # EventsExecutor times them on the steady clock (rclcpp#2457), its SingleThreadedExecutor not.
    relayed = [arg for i in range(config.robots) for arg in (
        '-r', f'{robot_namespace(i)}/{ODOM_TOPIC}:={robot_namespace(i)}/{LINK_ODOM_TOPIC}')]
    plan.append(ProcessSpec(MONITOR, tuple(on(network.base) + [f'{launch.EXECUTOR_ENV}=single']
                                           + launch.node_command(MONITOR) + ros_args + relayed)))
    for i, host in enumerate(network.robots):
        local = ['-r', f'__ns:={robot_namespace(i)}', '-r', f'{CLOCK_TOPIC}:={clock_topic(i)}']
        plan.append(ProcessSpec(f'{host.name}/{ROBOT_HOST}', tuple(on(host) + [
            sys.executable, '-m', 'hilbert_coverage_ros.swarm.robot_host',
            '--slots', str(tmp / 'stamps'), '--robots', str(config.robots), '--index', str(i),
            '--track', str(tmp / f'track_{i}.json'), '--ros-args'] + local), stdin_pipe=True))
        executables = graph.ROBOT_EXECUTABLES + ((RECORDER,) if config.bag is not None else ())
        for exe in executables:
            extra = recorder(robot_bag(config.bag, i), onboard_topics(i)) \
                if exe == RECORDER else []
            plan.append(ProcessSpec(f'{host.name}/{exe}', tuple(
                on(host) + launch.node_command(exe) + ros_args[:1] + local + ros_args[1:]
                + extra)))
    return plan


# Fast DDS profiles of every process of a hosts run (FASTRTPS_DEFAULT_PROFILES_FILE). Each
# participant announces itself every 15 s, not every 3 s: with static peers it announces to every
# participant port a peer might have, and at 3 s that chatter was most of a link's bytes
# (BENCHMARKS.md). The relay's writer (a profile named after its topic: rmw_fastrtps looks one up
# by topic name) announces unacknowledged data every 100 ms, not 3 s: after a cut the monitor
# asks for what it missed at once (a reliable reader delivers nothing newer until the gap is
# filled).
DDS_PROFILES = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="hosts_participant" is_default_profile="true">
      <rtps><builtin><discovery_config>
        <leaseDuration><sec>60</sec></leaseDuration>
        <leaseAnnouncement><sec>15</sec></leaseAnnouncement>
      </discovery_config></builtin></rtps>
    </participant>
{writers}  </profiles>
</dds>
"""
RELAY_WRITER = """    <data_writer profile_name="{topic}">
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
"""


def dds_profiles(robots: int) -> str:
    """Return the Fast DDS XML profiles of a hosts run (see DDS_PROFILES)."""
    return DDS_PROFILES.format(writers=''.join(
        RELAY_WRITER.format(topic=f'{robot_namespace(i)}/{LINK_ODOM_TOPIC}')
        for i in range(robots)))


def hosts_edges(robots: int) -> list:
    """
    Return graph.edges as a hosts run makes them: the monitor reads the relayed odometry.

    Each robot host's process publishes the relay (the monitor reads it) and the host's clock.
    """
    monitor = '/' + MONITOR
    edges = [(topic, publisher, tuple(r for r in readers if r != monitor))
             if topic.endswith('/' + ODOM_TOPIC) else (topic, publisher, readers)
             for topic, publisher, readers in graph.edges(robots)]
    for i in range(robots):
        host = f'{robot_namespace(i)}/{ROBOT_HOST}'
        edges += [(f'{robot_namespace(i)}/{LINK_ODOM_TOPIC}', host, (monitor,)),
                  (clock_topic(i), host, ())]
    return edges


def link_sections(sections: dict) -> dict:
    """Return a run's overlay with the monitor on the relayed odometry (qos.link, old stamps)."""
    sections.setdefault('/' + MONITOR, {}).update(
        odom_history=LINK_HISTORY, max_odom_age_s=LINK_MAX_AGE_S)
    return sections


class MonitorClock:
    """
    The monitor's clock as its /swarm/poses stamps show it (the base station's back-pressure).

    The robots take the clock from pipes, the monitor from DDS: without this, a monitor slow
    to match or to run would fall behind and reject every odometry as stamped in its future.
    """

    def __init__(self, node: Any) -> None:
        """Subscribe to /swarm/poses on the orchestrator's node (base station, no link)."""
        self.stamp_ns = 0
        node.create_subscription(msgs.Path, SWARM_POSES_TOPIC, self.on_poses, qos.SENSOR)

    def on_poses(self, msg: Any) -> None:
        """Keep the stamp: the monitor's clock when it published."""
        self.stamp_ns = max(self.stamp_ns, conversions.time_to_ns(msg.header.stamp))

    def lagging(self, t_ns: int) -> Optional[str]:
        """Return MONITOR while its clock lags t_ns by more than MONITOR_LAG_S, else None."""
        return MONITOR if self.stamp_ns < t_ns - MONITOR_LAG_S * 1e9 else None


class ReachabilityLog:
    """Every change of a robot's reachability in /coverage/stats, stamped with sim time."""

    def __init__(self, node: Any) -> None:
        """Subscribe to the stats on the orchestrator's node (base station, no link)."""
        self.state: dict = {}
        self.changes: list = []
        node.create_subscription(msgs.DiagnosticArray, STATS_TOPIC, self.on_stats, qos.STREAM)

    def on_stats(self, msg: Any) -> None:
        """Record the robots whose state differs from the last seen."""
        t = round(conversions.time_to_ns(msg.header.stamp) * 1e-9, 3)
        for status in conversions.statuses_from_diagnostic_array(msg):
            state = status['values'].get('reachability')
            robot = status['name'].split('/', 1)[-1]
            if state is not None and self.state.get(robot, 'reachable') != state:
                self.changes.append({'t_s': t, 'robot': robot, 'state': state})
            if state is not None:
                self.state[robot] = state


def link_figures(before: dict, after: dict, sim_s: float, wall_s: float) -> dict:
    """Return each robot's bytes up (to the base) and down, and per sim and wall second."""
    out = {}
    for robot, (up0, down0) in before.items():
        up, down = after[robot][0] - up0, after[robot][1] - down0
        out[robot] = {'bytes_up': up, 'bytes_down': down,
                      'bytes_per_sim_s': round((up + down) / sim_s) if sim_s > 0 else 0,
                      'bytes_per_wall_s': round((up + down) / wall_s) if wall_s > 0 else 0}
    return out


def run_hosts(config: SwarmConfig, options: RunOptions, stop: StopRequest) -> tuple:
    """
    Run the swarm across hosts; return (SwarmResult, SwarmObserver, RunOutcome) as run_ros.

    The JSON gains run_ros's keys and `hosts`: the hosts' addresses, `discovery_bytes` and
    `links` (each robot's bytes during the clocked run, from the veth counters), `faults`
    (what was done, when), `reachability` (the monitor's changes) and `robot_bags`.
    """
    netns.check_can_create()
    from hilbert_coverage_ros.runtime.ros import RosSession  # imports rclpy

    settings = options.clock
    for fault in options.faults:
        if fault.robot >= config.robots:
            raise ValueError(f'{FLAGS[fault.kind]}: robot {fault.robot} is not one of '
                             f'0..{config.robots - 1}')
    sections = link_sections(ros_sections(config))
    if config.bag is not None:
        config.bag.parent.mkdir(parents=True, exist_ok=True)
    cpu_start = time.process_time()
    children: list = []
    faults: Optional[Faults] = None
    with tempfile.TemporaryDirectory(prefix='swarm_hosts_') as tmp_name, \
            netns.Network(config.robots) as network:
        tmp = Path(tmp_name)
        plan = hosts_plan(config, network, node_args(
            config, write_overlay(sections, tmp / 'overlay.yaml'), options.verbose), tmp)
        slots = StampSlots(tmp / 'stamps', config.robots, create=True)
        (tmp / 'dds.xml').write_text(dds_profiles(config.robots), encoding='utf-8')
        dds = {**DDS_ENV, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(tmp / 'dds.xml')}
        env = {**launch.child_environment(), **dds, launch.EXECUTOR_ENV: options.executor}
        os.environ.update(dds, ROS_STATIC_PEERS=network.peers(network.base))
        recorders = {'/' + RECORDER: base_topics(config.robots)} if config.bag else {}
        if config.bag is not None:
            recorders.update({f'{robot_namespace(i)}/{RECORDER}': onboard_topics(i)
                              for i in range(config.robots)})
        with netns.inside(network.base.netns):
            session = RosSession('swarm_orchestrator')
            try:
                observer = SwarmObserver(session.node, config.robots, track_robots=False)
                reachability = ReachabilityLog(session.node)
                monitor = MonitorClock(session.node)
                clock = SimClockPublisher(session.node, settings.step_s)
                at_start = network.link_bytes()
                started = time.monotonic()
                children = launch.start_children(plan, env=env)
                watched = list(children)
                outcome = wait_for_graph(session, watched, missing_from_graph(
                    session, config, recorders, node_clock, hosts_edges(config.robots)),
                    settings, stop)
                startup = time.monotonic() - started
                at_clock = at_end = network.link_bytes()
                if outcome is None:
                    faults = Faults(options.faults, network, children, watched)
                    clocked = time.monotonic()
                    outcome = drive_clock(
                        session, watched, clock,
                        lambda t: slots.lagging(t, faults.alive) or monitor.lagging(t),
                        lambda: observer.covered, config.max_sim_time_s, settings, stop,
                        on_step=faults.on_step, repeat_s=REPEAT_PERIOD_S)
                    outcome.wall_s = time.monotonic() - clocked
                    at_end = network.link_bytes()
                outcome.startup_s = startup
            finally:
                launch.stop_in_waves(children, graph.STOP_WAVES)
                session.close()
        for i in range(config.robots):
            track = read_track(tmp / f'track_{i}.json')
            if track is not None:
                observer.tracks[i] = track
    sim_s = clock.now_ns * 1e-9
    extra = ros_extra(outcome, settings, options.executor, cpu_start, children)
    extra['hosts'] = {
        'addresses': {h.name: h.address for h in network.hosts},
        'discovery_s': round(outcome.startup_s, 2),
        'discovery_bytes': {r: sum(at_clock[r]) - sum(at_start[r]) for r in at_start},
        'links': link_figures(at_clock, at_end, sim_s, outcome.wall_s),
        'faults': faults.events if faults is not None else [],
        'reachability': reachability.changes,
        'robot_bags': [str(robot_bag(config.bag, i)) for i in range(config.robots)]
        if config.bag is not None else []}
    return swarm_result(config, observer, sim_s, outcome.wall_s, extra=extra), observer, outcome
