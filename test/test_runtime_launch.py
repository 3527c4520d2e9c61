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

"""Tests for runtime.launch: how a node is started, and how children are stopped."""

import subprocess
import sys
import time

from hilbert_coverage_ros.runtime import launch
from hilbert_coverage_ros.runtime.launch import Child, ProcessSpec, stop_children, stop_in_waves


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
