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


def processes_in_domain(domain_id: int) -> list:
    """Return the pids of live processes (not this one) whose environment has the domain id."""
    marker = f'ROS_DOMAIN_ID={domain_id}'.encode()
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
            state = (entry / 'stat').read_text().rsplit(')', 1)[1].split()[0]
        except OSError:
            continue
        if marker in environ and state != 'Z':
            found.append(int(entry.name))
    return found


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
    """Return a domain id for one test (Fast DDS admits 0-232 on its default ports)."""
    return random.SystemRandom().randint(1, 200)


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
