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
The multi-process runtime (`--runtime ros`): every node its own rclpy process over DDS.

The nodes run on a sim clock this process publishes; a recorder node (or `ros2 bag record`)
records the bag. It plans the child processes, waits until the graph is discovered, drives the
clock (runtime.ros_swarm) and stops every child in graph.STOP_WAVES order on every way out.
"""

from collections.abc import Callable, Sequence
import os
from pathlib import Path
import tempfile
import time
from typing import Any, Optional

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.graph import CLOCK_TOPIC, RECORDER, robot_namespace, ROSBAG2_RECORDER
from hilbert_coverage_ros.runtime import launch, msgs
from hilbert_coverage_ros.runtime.ros_swarm import (
    ClockSettings, drive_clock, SimClockPublisher, wait_for_graph)
from hilbert_coverage_ros.runtime.stop import StopRequest
from hilbert_coverage_ros.swarm.config import run_sections, SwarmConfig, write_overlay
from hilbert_coverage_ros.swarm.faults import BridgeFailures, Fault, robot_failures
from hilbert_coverage_ros.swarm.observer import swarm_result, SwarmObserver
from hilbert_coverage_ros.swarm.runtimes import RunEnd, RunOptions

HELP = 'every node its own rclpy process over DDS, on a sim clock'


def prepare() -> None:
    """Nothing to set up here: each node process gets its environment from launch."""


def node_args(config: SwarmConfig, overlay_file: Path, verbose: bool = False) -> list:
    """Return every node's --ros-args: the params file, the overlay, WARN unless verbose."""
    ros_args = ['--ros-args', '--params-file', str(Path(config.params_file).resolve()),
                '--params-file', str(Path(overlay_file).resolve())]
    if not verbose:
        ros_args += ['--log-level', 'WARN']
    return ros_args


def ros_sections(config: SwarmConfig) -> dict:
    """Return the overlay of a run over DDS: the run's sections, every node on sim time."""
    sections = run_sections(config)
    sections.setdefault('/**', {})['use_sim_time'] = True
    return sections


def process_plan(config: SwarmConfig, overlay_file: Path, verbose: bool = False) -> list:
    """
    Return the child processes of the ros runtime, in start order.

    The bag recorder first (ours, or `ros2 bag record` where rosbag2 is installed), then the
    monitor, then per robot the simulator, bridge, trajectory and planner, each its installed
    executable (launch.node_command) in its namespace with the params file and the overlay.
    """
    ros_args = node_args(config, overlay_file, verbose)
    plan = []
    if config.bag is not None:
        bag = str(Path(config.bag).resolve())
        if launch.rosbag2_available():
            argv = ['ros2', 'bag', 'record', '-s', 'mcap', '-a', '--use-sim-time', '-o', bag]
        else:
            argv = launch.node_command(RECORDER) + ros_args + ['-p', f'output:={bag}']
        plan.append(launch.ProcessSpec('bag', tuple(argv)))
    for executable in graph.SWARM_EXECUTABLES:
        plan.append(launch.ProcessSpec(executable,
                                       tuple(launch.node_command(executable) + ros_args)))
    for i in range(config.robots):
        ns = robot_namespace(i)
        for executable in graph.ROBOT_EXECUTABLES:
            plan.append(launch.ProcessSpec(f'{ns[1:]}/{executable}', tuple(
                launch.node_command(executable) + ros_args[:1] + ['-r', f'__ns:={ns}']
                + ros_args[1:])))
    return plan


def missing_from_graph(session: Any, config: SwarmConfig, recorders: dict,
                       clock_of: Callable[[str], str] = lambda _node: CLOCK_TOPIC,
                       edges: Optional[Sequence[tuple]] = None) -> Any:
    """
    Return a function naming the first node or endpoint not yet discovered (None: ready).

    Ready: every node of the graph subscribed to its clock (clock_of(fqn)), every publisher
    and subscription of the edges (graph.edges unless given) in place (a node makes them after
    its start-up work: a planner loads its policy), and each recorder ({fqn: topics, None for
    every topic}) subscribed to its topics.
    """
    nodes = graph.node_names(config.robots)
    edges = graph.edges(config.robots) if edges is None else edges

    def missing() -> Optional[str]:
        found = session.node_names()
        wanted = nodes + list(recorders) + [publisher for _, publisher, _ in edges]
        absent = [n for n in wanted if n not in found]
        if absent:
            more = f' and {len(absent) - 1} more' if len(absent) > 1 else ''
            return f'node {absent[0]}{more}'
        clock_subscribers: dict = {}
        for node in nodes:
            topic = clock_of(node)
            if topic not in clock_subscribers:
                clock_subscribers[topic] = session.subscriber_nodes(topic)
            if node not in clock_subscribers[topic]:
                return f'{node} on {topic}'
        for topic, publisher, subscribers in edges:
            if publisher not in session.publisher_nodes(topic):
                return f'{publisher} publishing {topic}'
            readers = session.subscriber_nodes(topic)
            recording = tuple(r for r, topics in recorders.items()
                              if topics is None or topic in topics)
            for node in subscribers + recording:
                if node not in readers:
                    return f'{node} on {topic}'
        return None
    return missing


def run_ros(config: SwarmConfig, settings: ClockSettings, stop: StopRequest,
            verbose: bool = False, executor: str = 'single',
            faults: Sequence[Fault] = ()) -> tuple:
    """
    Run the swarm as one rclpy process per node over DDS on a sim clock; return as run_sim.

    stop ends it on a signal; executor is the rclpy executor every node spins
    (launch.EXECUTORS); robot failures in `faults` (`--fail-robot`) kill the robot's bridge and
    simulator on time (faults.BridgeFailures). Returns (SwarmResult, SwarmObserver,
    RunOutcome). The JSON gains `runtime`, `exit_code`, `outcome`, `startup_s`, `clock_rate`,
    `executor`, `orchestrator_cpu_s` and `processes` ({name: {pid, exit, cpu_s}}), and
    `failures` with robot failures.
    """
    failures = robot_failures(faults, config.robots)
    from hilbert_coverage_ros.runtime.ros import RosSession  # imports rclpy

    launch.limit_discovery(os.environ)
    sections = ros_sections(config)
    if config.bag is not None:
        config.bag.parent.mkdir(parents=True, exist_ok=True)
    recorder = None
    cpu_start = time.process_time()
    with tempfile.TemporaryDirectory(prefix='swarm_') as tmp:
        plan = process_plan(config, write_overlay(sections, Path(tmp) / 'overlay.yaml'), verbose)
        if config.bag is not None:
            recorder = '/' + (ROSBAG2_RECORDER if plan[0].argv[0] == 'ros2' else RECORDER)
        session = RosSession('swarm_orchestrator')
        children: list = []
        try:
            observer = SwarmObserver(session.node, config.robots)
            clock = SimClockPublisher(session.node, settings.step_s)
            started = time.monotonic()
            env = launch.child_environment()
            env[launch.EXECUTOR_ENV] = executor
            children = launch.start_children(plan, env=env)
            watched = list(children)
            failed = BridgeFailures(failures, config.robots, children, watched)
            outcome = wait_for_graph(
                session, children,
                missing_from_graph(session, config, {recorder: None} if recorder else {}),
                settings, stop)
            startup = time.monotonic() - started
            if outcome is None:
                clocked = time.monotonic()
                outcome = drive_clock(session, watched, clock,
                                      lambda t: observer.lagging_robot(t, failed.alive),
                                      lambda: observer.covered, config.max_sim_time_s,
                                      settings, stop, on_step=failed.on_step)
                outcome.wall_s = time.monotonic() - clocked
            outcome.startup_s = startup
        finally:
            launch.stop_in_waves(children, graph.STOP_WAVES)
            session.close()
    extra = ros_extra(outcome, settings, executor, cpu_start, children)
    if failures:
        extra['failures'] = failed.events
    result = swarm_result(config, observer, clock.now_ns * 1e-9, outcome.wall_s, extra=extra)
    return result, observer, outcome


def ros_extra(outcome: Any, settings: ClockSettings, executor: str, cpu_start: float,
              children: Sequence[launch.Child]) -> dict:
    """Return the JSON keys of a run over DDS (run_ros's docstring lists them)."""
    processes = {c.spec.name: {'pid': c.process.pid, 'exit': c.process.returncode,
                               'cpu_s': None if c.cpu_s is None else round(c.cpu_s, 2)}
                 for c in children}
    return {'runtime': 'ros', 'exit_code': outcome.code, 'outcome': outcome.message,
            'startup_s': round(outcome.startup_s, 2), 'clock_rate': settings.rate,
            'executor': executor,
            'orchestrator_cpu_s': round(time.process_time() - cpu_start, 2),
            'processes': processes}


def run(config: SwarmConfig, options: RunOptions, stop: StopRequest) -> RunEnd:
    """Run the swarm over DDS; exit as RunOutcome.code, its message on stderr if not 0."""
    if not msgs.rclpy_available():
        raise ValueError('--runtime ros needs rclpy: install requirements-ros.txt '
                         '(or source a ROS 2 Jazzy installation)')
    host_faults = any(fault.kind != 'fail' for fault in options.faults)
    if host_faults and not options.hosts:
        raise ValueError('--cut-link and --kill-host need --hosts')
    if options.hosts and len(robot_failures(options.faults, config.robots)):
        raise ValueError('--fail-robot runs without --hosts (across hosts: --kill-host)')
    if options.hosts:
        from hilbert_coverage_ros.swarm import hosts
        result, observer, outcome = hosts.run_hosts(config, options, stop)
    else:
        result, observer, outcome = run_ros(config, options.clock, stop, options.verbose,
                                            options.executor, options.faults)
    return RunEnd(result, observer, outcome.code,
                  f'swarm (ros): {outcome.message}' if outcome.code else None)
