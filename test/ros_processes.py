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
Helpers of the multi-process tests: an isolated DDS domain, a probe node, leftover checks.

Imported as `ros_processes` from the test modules (like node_harness). Every test gets its own
random ROS_DOMAIN_ID, discovery limited to this host, and a check that none of the processes
started in its domain is left running.
"""

from collections.abc import Iterator
import contextlib
import os
from pathlib import Path
import random
import signal
import sys
import time
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _ancestors() -> set:
    """Return the pids of this process and of those above it (pytest, colcon, the shell)."""
    pids, pid = set(), os.getpid()
    while pid > 1 and pid not in pids:
        pids.add(pid)
        try:
            pid = int(Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            break
    return pids


def _domains_by_process() -> dict:
    """Return {pid: ROS_DOMAIN_ID} of the live processes, less this one and its ancestors."""
    skip = _ancestors()
    found = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) in skip:
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
            state = (entry / 'stat').read_text().rsplit(')', 1)[1].split()[0]
        except OSError:
            continue
        if state == 'Z':
            continue
        for item in environ:
            if item.startswith(b'ROS_DOMAIN_ID='):
                found[int(entry.name)] = item[len(b'ROS_DOMAIN_ID='):].decode(errors='replace')
    return found


def processes_in_domain(domain_id: int) -> list:
    """
    Return the pids of live processes whose environment has the domain id.

    This process and its ancestors are never counted: the test runner's own ROS_DOMAIN_ID
    (scripts/test exports one) must not make colcon or pytest a leftover to kill.
    """
    return [pid for pid, domain in _domains_by_process().items() if domain == str(domain_id)]


def domain_environment(domain_id: int) -> dict:
    """Return this process's environment for children in the test's domain."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
               MPLBACKEND='Agg')
    install = ROOT / 'install' / 'hilbert_coverage_ros'
    if install.is_dir():  # colcon build ran: the installed executables, as ros2 run finds them
        env['AMENT_PREFIX_PATH'] = os.pathsep.join(
            [str(install)] + [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p])
    env['PYTHONPATH'] = os.pathsep.join(
        [str(ROOT)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    env.pop('HILBERT_COVERAGE_MSGS', None)
    return env


def random_domain_id() -> int:
    """
    Return a free domain id for one test (Fast DDS admits 0-232 on its default ports).

    Free: not this process's own ROS_DOMAIN_ID and no live process in it, so the test's
    leftover check can neither see nor kill anything that it did not start.
    """
    taken = set(_domains_by_process().values()) | {os.environ.get('ROS_DOMAIN_ID', '0')}
    free = [d for d in range(1, 201) if str(d) not in taken]
    return random.SystemRandom().choice(free)


def kill_leftovers(domain_id: int) -> list:
    """SIGKILL every process left in the domain; return their pids."""
    left = processes_in_domain(domain_id)
    for pid in left:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    return left


@contextlib.contextmanager
def probe_node(domain_id: int, name: str = 'probe') -> Iterator[Any]:
    """Yield (node, executor) of an rclpy node of the test's own, in its domain."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    context = Context()
    rclpy.init(context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    node = Node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown(timeout_sec=0.0)
        node.destroy_node()
        context.try_shutdown()


def spin_until(executor: Any, predicate: Any, timeout_s: float) -> bool:
    """Spin an executor until predicate() is true or timeout_s of wall time passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=0.05)
    return bool(predicate())


def python_module(module: str) -> list:
    """Return the command that runs a module with this Python."""
    return [sys.executable, '-m', module]
