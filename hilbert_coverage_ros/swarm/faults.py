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
Faults of a run on the sim clock: links cut, hosts killed (across hosts), bridges failed.

`--fail-robot I@T`: at T s of sim time robot I's bridge stops for good, as a bridge process
dying would: no more setpoints, and its status and odometry go silent. In simulation the
odometry comes from the robot's kinematic_sim (for a real Spot the bridge relays it from the
SDK), so that node stops too; the simulated robot stays where it stopped. The monitor marks it
unreachable, then lost (coverage_monitor), and the others' planners take its cells over.
"""

from collections.abc import Sequence
import contextlib
from dataclasses import dataclass
import os
import signal

from hilbert_coverage_ros.runtime import launch, netns
from hilbert_coverage_ros.swarm.robot_host import STEP

FLAGS = {'cut': '--cut-link', 'kill': '--kill-host', 'fail': '--fail-robot'}
FAILED_EXECUTABLES = ('spot_bridge', 'kinematic_sim')  # what stops with a failed robot's bridge


@dataclass(frozen=True)
class Fault:
    """A link cut (`--cut-link I@T:D`), host killed (`--kill-host I@T`) or robot failed."""

    kind: str  # 'cut', 'kill' or 'fail' (`--fail-robot I@T`)
    robot: int
    at_s: float
    duration_s: float = 0.0


def parse_fault(kind: str, text: str) -> Fault:
    """Parse 'I@T:D' (kind 'cut') or 'I@T' (kinds 'kill', 'fail'); ValueError naming the flag."""
    flag, form = FLAGS[kind], 'I@T:D' if kind == 'cut' else 'I@T'
    try:
        robot, when = text.split('@')
        at, duration = when.split(':') if kind == 'cut' else (when, '0')
        fault = Fault(kind, int(robot), float(at), float(duration))
    except ValueError:
        raise ValueError(f'{flag} {text!r}: expected {form} (robot index, sim seconds)') from None
    if fault.robot < 0 or not 0.0 <= fault.at_s < 1e6 or not 0.0 <= fault.duration_s < 1e6 \
            or (kind == 'cut' and fault.duration_s <= 0.0):
        raise ValueError(f'{flag} {text!r}: index >= 0, times in [0, 1e6) s, duration > 0')
    return fault


def robot_failures(faults: Sequence[Fault], robots: int) -> list:
    """Return the `--fail-robot` faults in time order; ValueError for a robot index >= robots."""
    failures = sorted((f for f in faults if f.kind == 'fail'), key=lambda f: f.at_s)
    for fault in failures:
        if fault.robot >= robots:
            raise ValueError(f'--fail-robot {fault.robot}@{fault.at_s:g}: robot index must be '
                             f'below --robots {robots}')
    return failures


def failure_event(fault: Fault) -> dict:
    """Return the JSON record of a robot failure made (`failures` in the run's JSON)."""
    return {'t_s': fault.at_s, 'robot': f'robot_{fault.robot}', 'event': 'bridge failed'}


class BridgeFailures:
    """
    `--fail-robot` in the ros runtime: SIGKILL robot I's bridge and simulator at T s.

    The killed processes leave `watched` (their death is the fault, not a node failure) and the
    robot leaves `alive` (the clock stops waiting for its odometry).
    """

    def __init__(self, failures: Sequence[Fault], robots: int,
                 children: Sequence[launch.Child], watched: list) -> None:
        """Plan `failures` (robot_failures) over the run's `children`."""
        self.pending = list(failures)
        self.children = children
        self.watched = watched
        self.alive = list(range(robots))
        self.events: list = []

    def on_step(self, now_ns: int) -> None:
        """Make the failures now due."""
        while self.pending and self.pending[0].at_s * 1e9 <= now_ns:
            fault = self.pending.pop(0)
            names = {f'robot_{fault.robot}/{executable}' for executable in FAILED_EXECUTABLES}
            for child in self.children:
                if child.spec.name in names:
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(child.process.pid, signal.SIGKILL)
                    if child in self.watched:
                        self.watched.remove(child)
            if fault.robot in self.alive:
                self.alive.remove(fault.robot)
            self.events.append(failure_event(fault))


class Faults:
    """
    Makes the run's faults when the sim clock reaches them and feeds every robot's clock.

    A cut takes the robot's link down and up again; a kill ends every process of the robot's
    host with SIGKILL (no clean stop: a dead onboard computer) and stops watching it.
    """

    def __init__(self, faults: Sequence[Fault], network: netns.Network,
                 children: Sequence[launch.Child], watched: list) -> None:
        """Plan the faults; `watched` is the list of children whose death ends the run."""
        self.network = network
        self.children = children
        self.watched = watched
        self.alive = list(range(len(network.robots)))
        self.events: list = []
        self.pending = sorted(
            [(f.at_s, 'down' if f.kind == 'cut' else 'kill', f.robot) for f in faults]
            + [(f.at_s + f.duration_s, 'up', f.robot) for f in faults if f.kind == 'cut'])
        self.clocks = {}
        for child in children:
            if child.spec.stdin_pipe:
                fd = child.process.stdin.fileno()
                os.set_blocking(fd, False)
                self.clocks[int(child.spec.name.split('/')[0].rsplit('_', 1)[1])] = fd

    def on_step(self, now_ns: int) -> None:
        """Pass the step to every live robot's clock; make the faults now due."""
        data = STEP.pack(now_ns)
        for robot in self.alive:
            with contextlib.suppress(BlockingIOError, BrokenPipeError):
                os.write(self.clocks[robot], data)
        while self.pending and self.pending[0][0] * 1e9 <= now_ns:
            at, what, robot = self.pending.pop(0)
            if what == 'kill':
                self.kill(robot)
            elif robot in self.alive:
                self.network.set_link(robot, what == 'up')
            self.events.append({'t_s': round(now_ns * 1e-9, 3), 'robot': f'robot_{robot}',
                                'event': {'down': 'link down', 'up': 'link up'}.get(
                                    what, 'host killed')})

    def kill(self, robot: int) -> None:
        """End every process on robot `robot`'s host at once."""
        name = self.network.robots[robot].name
        for child in self.children:
            if child.spec.name.startswith(name + '/'):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(child.process.pid, signal.SIGKILL)
                if child in self.watched:
                    self.watched.remove(child)
        if robot in self.alive:
            self.alive.remove(robot)
