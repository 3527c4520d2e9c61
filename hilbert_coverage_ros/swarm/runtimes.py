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
The runtimes `swarm --runtime` offers: what a runtime module provides, and the registry.

A new runtime is one module that satisfies `Runtime` plus one line in RUNTIMES.
"""

from dataclasses import dataclass
import importlib
from typing import Optional, Protocol

from hilbert_coverage_ros.runtime.ros_swarm import ClockSettings
from hilbert_coverage_ros.runtime.stop import StopRequest
from hilbert_coverage_ros.swarm.config import SwarmConfig
from hilbert_coverage_ros.swarm.observer import SwarmObserver, SwarmResult


@dataclass(frozen=True)
class RunOptions:
    """How to run, from the command line; each runtime reads the fields it uses."""

    clock: ClockSettings  # the sim clock of a multi-process run
    verbose: bool  # show the nodes' INFO lines
    executor: str  # the rclpy executor each node process spins (launch.EXECUTORS)
    hosts: bool = False  # ros: every robot on a host of its own (swarm.hosts)
    faults: tuple = ()  # ros --hosts: swarm.hosts.Fault, links cut and hosts killed


@dataclass
class RunEnd:
    """How a run ended: what it saw, its exit code and a line for stderr (None: nothing)."""

    result: SwarmResult
    observer: SwarmObserver
    code: int
    message: Optional[str] = None


class Runtime(Protocol):
    """A runtime module: its --help text, its set-up before any node is built, its run."""

    HELP: str

    def prepare(self) -> None:
        """Set up this process before anything of the run is imported (called first)."""

    def run(self, config: SwarmConfig, options: RunOptions, stop: StopRequest) -> RunEnd:
        """Run the swarm until done or stopped; finish the bag on every way out."""


# Name -> module, in --help order; the first is the default.
RUNTIMES = {
    'sim': 'hilbert_coverage_ros.swarm.sim_run',
    'ros': 'hilbert_coverage_ros.swarm.ros_run',
}
DEFAULT_RUNTIME = next(iter(RUNTIMES))


def load_runtime(name: str) -> Runtime:
    """Return the module of a registered runtime."""
    if name not in RUNTIMES:
        raise ValueError(f'--runtime {name!r}: expected one of {sorted(RUNTIMES)}')
    return importlib.import_module(RUNTIMES[name])


def runtimes_help() -> str:
    """Return the --runtime help: each runtime's name and HELP, the default marked."""
    return '; '.join(f'{name}: {load_runtime(name).HELP}'
                     + (' (default)' if name == DEFAULT_RUNTIME else '') for name in RUNTIMES)
