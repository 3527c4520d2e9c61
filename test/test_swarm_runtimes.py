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

"""Tests for swarm.runtimes: every registered runtime provides what the command line calls."""

from hilbert_coverage_ros.swarm import runtimes
import pytest


@pytest.mark.parametrize('name', list(runtimes.RUNTIMES))
def test_every_registered_runtime_has_a_help_a_prepare_and_a_run(name):
    runtime = runtimes.load_runtime(name)
    assert isinstance(runtime.HELP, str) and runtime.HELP
    assert callable(runtime.prepare) and callable(runtime.run)


def test_the_help_names_each_runtime_and_marks_the_default():
    assert runtimes.DEFAULT_RUNTIME == 'sim'
    assert runtimes.runtimes_help() == (
        'sim: embedded, one process (default); ros: every node its own rclpy process over DDS, '
        'on a sim clock')
    with pytest.raises(ValueError, match="--runtime 'nope'"):
        runtimes.load_runtime('nope')
