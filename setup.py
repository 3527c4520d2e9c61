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

"""ament_python package definition for hilbert_coverage_ros."""

from glob import glob
from pathlib import Path
import runpy

from setuptools import find_packages, setup

PACKAGE = 'hilbert_coverage_ros'
HERE = Path(__file__).resolve().parent
# The node executables come from the graph's table, read without importing the package.
GRAPH = runpy.run_path(str(HERE / PACKAGE / 'graph.py'))

# Programs registered for `ros2 run` and the shell; only programs that exist are listed.
CONSOLE_SCRIPTS = [f'{executable} = {spec.module}:main'
                   for executable, spec in GRAPH['NODES'].items()] + [
    'swarm = hilbert_coverage_ros.orchestrator:main',
    'fidelity = hilbert_coverage_ros.fidelity:main',
    'spot_experiment = hilbert_coverage_ros.spot_experiment:main',
]


def requirements(name: str) -> list:
    """Read one requirements file (the single list of dependencies), skipping comments."""
    lines = (HERE / name).read_text(encoding='utf-8').splitlines()
    return [line.split('#')[0].strip() for line in lines if line.split('#')[0].strip()]


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/params', sorted(glob('params/*.yaml'))),
        ('share/' + PACKAGE + '/policies',
         sorted(glob('policies/*.safetensors') + glob('policies/*.json'))),
    ],
    install_requires=['setuptools'] + requirements('requirements.txt'),
    extras_require={
        'test': requirements('requirements-test.txt'),
        'spot': ['bosdyn-client>=4.0'],
    },
    zip_safe=True,
    maintainer='hilbert_coverage_ros maintainers',
    maintainer_email='maintainers@hilbert-coverage.invalid',
    description='Hilbert-curve-guided multi-robot coverage for ROS 2 Jazzy and Spot.',
    license='Apache-2.0',
    entry_points={'console_scripts': CONSOLE_SCRIPTS},
)
