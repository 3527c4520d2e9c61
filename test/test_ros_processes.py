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

"""The multi-process tests' domain helpers never pick, see or kill the test runner's processes."""

import os
from pathlib import Path
import subprocess
import sys

from ros_processes import kill_leftovers, processes_in_domain, random_domain_id

TEST_DIR = Path(__file__).resolve().parent


def test_a_random_domain_is_never_the_runners_own_nor_one_in_use(monkeypatch):
    own = random_domain_id()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(own))
    other = random_domain_id()
    busy = subprocess.Popen(['sleep', '30'], env=dict(os.environ, ROS_DOMAIN_ID=str(other)))
    try:
        draws = {random_domain_id() for _ in range(400)}
        assert own not in draws and other not in draws
        assert processes_in_domain(other) == [busy.pid]
    finally:
        assert kill_leftovers(other) == [busy.pid]
        busy.wait(timeout=10)


def test_the_processes_above_the_caller_are_not_in_its_domain():
    domain = random_domain_id()
    probe = (f'import sys; sys.path.insert(0, {str(TEST_DIR)!r}); '
             f'from ros_processes import processes_in_domain; '
             f'print(processes_in_domain({domain}))')
    # bash (the caller's parent) has the domain in its environment, as colcon has the runner's.
    done = subprocess.run(['bash', '-c', f'{sys.executable} -c "{probe}"; true'],
                          env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
                          capture_output=True, text=True, timeout=60, check=True)
    assert done.stdout.strip() == '[]', done.stdout + done.stderr
