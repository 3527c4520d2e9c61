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
Child processes of the ros runtime: how each node is started, its environment, and its end.

Each node runs its installed executable as `ros2 run` would (or `ros2 run` itself where ros2cli
is installed); every child gets its own process group so a signal reaches all it started.
Nothing here imports rclpy.
"""

from collections.abc import Sequence
import contextlib
from dataclasses import dataclass
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import sysconfig
import time
from typing import Any, Optional

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.package_files import PACKAGE

EXECUTOR_ENV = 'HILBERT_COVERAGE_EXECUTOR'  # which rclpy executor a node spins (runtime.ros)
EXECUTORS = ('single', 'events')


@dataclass(frozen=True)
class ProcessSpec:
    """One child process: a name for messages, its command line, whether it reads a pipe."""

    name: str
    argv: tuple
    stdin_pipe: bool = False  # its stdin is a pipe from this process (else inherited)


@dataclass
class Child:
    """A started child process and how it ended."""

    spec: ProcessSpec
    process: subprocess.Popen
    stopped_with: str = ''  # the last signal the supervisor sent ('' if none)
    cpu_s: Optional[float] = None  # CPU seconds used, read just before it was stopped


def package_prefix(package: str = PACKAGE) -> Optional[Path]:
    """Return the install prefix of a package in the ament index, or None if it is not there."""
    try:
        from ament_index_python.packages import get_package_prefix
        return Path(get_package_prefix(package))
    except (ImportError, LookupError, OSError, ValueError):
        return None


def ros2_available(package: str = PACKAGE) -> bool:
    """Return whether `ros2 run <package>` can work here (ros2cli on PATH, package indexed)."""
    return shutil.which('ros2') is not None and package_prefix(package) is not None


def rosbag2_available() -> bool:
    """Return whether `ros2 bag record` can work here (ros2cli and the ros2bag package)."""
    return shutil.which('ros2') is not None and package_prefix('ros2bag') is not None


def node_command(executable: str) -> list:
    """
    Return the command that starts a node executable of this package.

    In order: `ros2 run` (ros2cli present); the installed executable under the package's
    ament prefix (`lib/<package>/<executable>`, what ros2 run starts); the console script
    beside this Python (a plain pip install); `python -m` on the node's module (a checkout).
    """
    if ros2_available():
        return ['ros2', 'run', PACKAGE, executable]
    prefix = package_prefix()
    if prefix is not None and (prefix / 'lib' / PACKAGE / executable).is_file():
        return [str(prefix / 'lib' / PACKAGE / executable)]
    script = Path(sysconfig.get_path('scripts')) / executable
    if script.is_file():
        return [str(script)]
    return [sys.executable, '-m', graph.NODES[executable].module]


def limit_discovery(env: Any) -> None:
    """Keep DDS discovery on this host unless the environment already chose a range."""
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def child_environment(base: Optional[dict] = None) -> dict:
    """
    Return the environment of a child node.

    Discovery stays on this host unless the user chose a range; rosidl message classes (a
    node process runs rclpy); one inference thread per planner process (several share the
    cores); the package's install site-packages on PYTHONPATH, as sourcing its setup does.
    """
    env = dict(os.environ if base is None else base)
    limit_discovery(env)
    env['HILBERT_COVERAGE_MSGS'] = 'ros'
    env.setdefault('OMP_NUM_THREADS', '1')
    env.setdefault('PYTHONUNBUFFERED', '1')
    prefix = package_prefix()
    if prefix is not None:
        version = f'python{sys.version_info.major}.{sys.version_info.minor}'
        site = prefix / 'lib' / version / 'site-packages'
        paths = [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p]
        if site.is_dir() and str(site) not in paths:
            env['PYTHONPATH'] = os.pathsep.join([str(site)] + paths)
    return env


def start_children(plan: Sequence[ProcessSpec], env: Optional[dict] = None) -> list:
    """Start every child in its own process group; stop those started if one cannot start."""
    children = []
    try:
        for spec in plan:
            children.append(Child(spec, subprocess.Popen(
                list(spec.argv), env=env, start_new_session=True,
                stdin=subprocess.PIPE if spec.stdin_pipe else None)))
    except OSError:
        stop_children(children)
        raise
    return children


def cpu_seconds(pid: int) -> Optional[float]:
    """Return the CPU time (user + system, with reaped children) of a live process, or None."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return None
    # After the command: state is field 3; utime, stime, cutime, cstime are fields 14-17.
    ticks = sum(int(v) for v in fields[11:15])
    return ticks / os.sysconf('SC_CLK_TCK')


def _signal_group(child: Child, sig: int) -> None:
    try:
        os.killpg(child.process.pid, sig)
    except ProcessLookupError:
        return
    child.stopped_with = signal.Signals(sig).name


def _wait_all(children: Sequence[Child], timeout_s: float) -> list:
    deadline = time.monotonic() + timeout_s
    alive = [c for c in children if c.process.poll() is None]
    while alive and time.monotonic() < deadline:
        time.sleep(0.02)
        alive = [c for c in alive if c.process.poll() is None]
    return alive


def stop_children(children: Sequence[Child], sigint_timeout_s: float = 10.0,
                  sigterm_timeout_s: float = 5.0, sigkill_timeout_s: float = 5.0) -> None:
    """Stop children: SIGINT, then SIGTERM to those still running, then SIGKILL."""
    alive = [c for c in children if c.process.poll() is None]
    for child in alive:
        child.cpu_s = cpu_seconds(child.process.pid)
    signalled = list(alive)
    for sig, timeout in ((signal.SIGINT, sigint_timeout_s), (signal.SIGTERM, sigterm_timeout_s),
                         (signal.SIGKILL, sigkill_timeout_s)):
        if not alive:
            break
        for child in alive:
            _signal_group(child, sig)
        alive = _wait_all(alive, timeout)
    # The leader's exit does not end its group: under `ros2 run` the node is the leader's child.
    for child in signalled:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(child.process.pid, signal.SIGKILL)


def stop_in_waves(children: Sequence[Child], waves: Sequence[Sequence[str]],
                  **timeouts: float) -> None:
    """
    Stop children wave by wave: those whose name ends with a wave's entries, then the rest.

    The ros runtime passes graph.STOP_WAVES (why that order: see there).
    """
    remaining = list(children)
    for wave in waves:
        batch = [c for c in remaining if c.spec.name.split('/')[-1] in wave]
        remaining = [c for c in remaining if c not in batch]
        stop_children(batch, **timeouts)
    stop_children(remaining, **timeouts)


def first_dead(children: Sequence[Child]) -> Optional[Child]:
    """Return the first child (in start order) that has exited, or None."""
    return next((c for c in children if c.process.poll() is not None), None)
