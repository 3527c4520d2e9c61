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
Multi-robot grid coverage: a batched numpy core (B envs x N agents) and a PettingZoo wrapper.

Modules: `config` (EnvConfig, the discount), `layout` (a map prepared for the core), `core`
(CoverageCore, the rules), `observation` (the observation layout), `render`, `pettingzoo`
(CoverageEnv) and `episodes` (the evaluation protocol).
"""

from hilbert_coverage_ros.env.config import CHANNELS, EnvConfig, evaluation_horizon, NUM_ACTIONS
from hilbert_coverage_ros.env.core import CoverageCore
from hilbert_coverage_ros.env.layout import MapLayout
from hilbert_coverage_ros.env.observation import build_observation
from hilbert_coverage_ros.env.pettingzoo import CoverageEnv

__all__ = ['build_observation', 'CHANNELS', 'CoverageCore', 'CoverageEnv', 'EnvConfig',
           'evaluation_horizon', 'MapLayout', 'NUM_ACTIONS']
