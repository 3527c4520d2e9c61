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
The embedded runtime (`--runtime sim`): every node of the graph on SimNodes in one process.

It runs on a simulated clock faster than real time and records every topic to an MCAP bag.
"""

from collections.abc import Callable, Sequence
import os
import time
from typing import Any, Optional

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.graph import robot_namespace
from hilbert_coverage_ros.runtime.names import fully_qualified_name
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_bag import SimBagRecorder
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
from hilbert_coverage_ros.runtime.stop import StopRequest
from hilbert_coverage_ros.swarm.config import overrides_for, run_sections, SwarmConfig
from hilbert_coverage_ros.swarm.faults import (
    FAILED_EXECUTABLES, failure_event, Fault, robot_failures)
from hilbert_coverage_ros.swarm.observer import swarm_result, SwarmObserver
from hilbert_coverage_ros.swarm.runtimes import RunEnd, RunOptions

HELP = 'embedded, one process'


def prepare() -> None:
    """
    Keep policy inference on one thread unless the user chose otherwise (OMP_NUM_THREADS).

    The embedded runtime runs every node on one thread; intra-op threads for single-sample
    inference only contend with it (measured: 2.6x the CPU per simulated second on 2 cores).
    Must run before torch is imported.
    """
    os.environ.setdefault('OMP_NUM_THREADS', '1')


def load_node_class(executable: str) -> Callable[[Any], Any]:
    """Import the node class of an executable (graph.NODES)."""
    return graph.NODES[executable].node_class()


def build_sim_swarm(config: SwarmConfig, executor: SimExecutor,
                    node_class: Optional[Callable[[str], Callable[[Any], Any]]] = None) -> list:
    """
    Create every node of the graph on SimNodes of one executor; return (fqn, node) pairs.

    node_class(executable) gives the class to build (default: load_node_class).
    """
    node_class = node_class or load_node_class
    sections = run_sections(config)
    params_files = [config.params_file] if config.params_file else []
    built = []

    def add(executable: str, namespace: str) -> None:
        node = SimNode(executable, namespace, executor, params_files=params_files,
                       parameter_overrides=overrides_for(
                           sections, fully_qualified_name(namespace, executable)))
        built.append((node.get_fully_qualified_name(), node_class(executable)(node)))

    for executable in graph.SWARM_EXECUTABLES:
        add(executable, '/')
    for i in range(config.robots):
        for executable in graph.ROBOT_EXECUTABLES:
            add(executable, robot_namespace(i))
    return built


def fail_robot(executor: SimExecutor, robot: int) -> None:
    """Stop robot `robot`'s bridge and simulator nodes for good, as their process dying would."""
    names = {fully_qualified_name(robot_namespace(robot), executable)
             for executable in FAILED_EXECUTABLES}
    for node in list(executor.nodes):
        if node.get_fully_qualified_name() in names:
            executor.remove_node(node)


def run_sim(config: SwarmConfig,
            node_class: Optional[Callable[[str], Callable[[Any], Any]]] = None,
            stop: Optional[StopRequest] = None, faults: Sequence[Fault] = ()) -> tuple:
    """
    Run the swarm on the embedded runtime until covered, max_sim_time_s or a stop signal.

    `faults` may hold robot failures (`--fail-robot`, swarm.faults), made when the sim clock
    reaches them; the JSON then gains `failures`. The bag is finished on every way out (a
    signal in `stop`, an exception). Returns (SwarmResult, SwarmObserver).
    """
    failures = robot_failures(faults, config.robots)
    wall_start = time.perf_counter()
    executor = SimExecutor()
    observer = SwarmObserver(SimNode('swarm_observer', '/', executor), config.robots)
    build_sim_swarm(config, executor, node_class)
    # The bag opens once every node is built, so a node that fails to start leaves no bag.
    if config.bag is not None:
        config.bag.parent.mkdir(parents=True, exist_ok=True)
    recorder = SimBagRecorder(executor, config.bag) if config.bag is not None else None
    stopped = (lambda: False) if stop is None else (lambda: stop.signal is not None)

    def done() -> bool:
        return observer.covered or stopped()

    events = []
    try:
        for fault in failures:
            if fault.at_s >= config.max_sim_time_s or executor.spin_until(
                    done, max(0.0, fault.at_s - executor.now_s)):
                break
            fail_robot(executor, fault.robot)
            events.append(failure_event(fault))
        executor.spin_until(done, max(0.0, config.max_sim_time_s - executor.now_s))
    finally:
        if recorder is not None:
            recorder.close()
    wall = time.perf_counter() - wall_start
    result = swarm_result(config, observer, executor.now_s, wall,
                          callback_errors=len(executor.callback_errors),
                          **({'extra': {'failures': events}} if failures else {}))
    return result, observer


def run(config: SwarmConfig, options: RunOptions, stop: StopRequest) -> RunEnd:
    """Run the swarm embedded; exit 0 covered, 1 time limit, 128 + the signal when stopped."""
    if any(fault.kind != 'fail' for fault in options.faults):
        raise ValueError('--cut-link and --kill-host need --runtime ros --hosts')
    result, observer = run_sim(config, stop=stop, faults=options.faults)
    if stop.signal is not None:
        return RunEnd(result, observer, stop.exit_code,
                      f'swarm: stopped by {stop.name} at {result.sim_time_s:.1f} s of sim time'
                      + (f'; bag {result.bag} finished' if result.bag else ''))
    return RunEnd(result, observer, 0 if result.covered else 1)
