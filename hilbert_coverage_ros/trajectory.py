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

"""Time parameterisation: the pinned public path of :mod:`hilbert_coverage_ros.motion`."""

from hilbert_coverage_ros.motion.path import manhattan_path
from hilbert_coverage_ros.motion.sampling import Se2Trajectory, time_parameterize

__all__ = ['Se2Trajectory', 'manhattan_path', 'time_parameterize']
