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

"""The graph's table agrees with the node modules, setup.py and what the nodes really create."""

import ast
import importlib
from pathlib import Path
import runpy
import sys

from hilbert_coverage_ros import graph
from hilbert_coverage_ros.runtime import msgs, qos
from hilbert_coverage_ros.runtime.params_file import params_class_of
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
from hilbert_coverage_ros.swarm.config import default_params_file, SwarmConfig
from hilbert_coverage_ros.swarm.sim_run import build_sim_swarm
import pytest
import setuptools

ROOT = Path(__file__).resolve().parent.parent


def test_the_table_imports_only_the_standard_library():
    tree = ast.parse((ROOT / 'hilbert_coverage_ros' / 'graph.py').read_text(encoding='utf-8'))
    imported = {alias.name.split('.')[0] for node in tree.body
                if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module.split('.')[0] for node in tree.body
                 if isinstance(node, ast.ImportFrom)}
    assert imported and imported <= set(sys.stdlib_module_names), imported


@pytest.mark.parametrize('executable', list(graph.NODES))
def test_each_node_spec_names_its_module_main_class_and_params(executable):
    spec = graph.NODES[executable]
    module = importlib.import_module(spec.module)
    assert callable(module.main)
    assert spec.params_class() is params_class_of(module)
    assert spec.node_class().__module__ == spec.module
    assert spec.role in ('swarm', 'robot', 'recorder')


def test_setup_registers_every_node_executable(monkeypatch):
    captured = {}
    monkeypatch.setattr(setuptools, 'setup', lambda **kwargs: captured.update(kwargs))
    monkeypatch.chdir(ROOT)
    runpy.run_path(str(ROOT / 'setup.py'))
    scripts = dict(line.split(' = ') for line in captured['entry_points']['console_scripts'])
    for executable, spec in graph.NODES.items():
        assert scripts[executable] == f'{spec.module}:main'
    assert scripts['swarm'] == 'hilbert_coverage_ros.orchestrator:main'


def test_every_graph_node_is_in_a_stop_wave_and_the_topics_name_only_graph_nodes():
    waves = [exe for wave in graph.STOP_WAVES for exe in wave]
    assert sorted(waves) == sorted(graph.SWARM_EXECUTABLES + graph.ROBOT_EXECUTABLES)
    for spec in graph.TOPICS.values():
        assert {spec.publisher, *spec.readers, *spec.optional_readers} <= set(waves)
        assert spec.qos in qos.SPECS and spec.reader_qos in qos.SPECS
    assert graph.node_names(1) == ['/coverage_monitor', '/robot_0/kinematic_sim',
                                   '/robot_0/spot_bridge', '/robot_0/trajectory',
                                   '/robot_0/planner']


def table_entry(topic: str) -> graph.TopicSpec:
    """Return the table's spec of a resolved topic name ('/robot_1/odom' -> 'odom')."""
    return graph.TOPICS.get(topic) or graph.TOPICS[topic.split('/', 2)[2]]


def test_the_nodes_create_exactly_the_endpoints_of_the_table():
    cfg = SwarmConfig(robots=2, params_file=default_params_file(), max_sim_time_s=1.0,
                      bag=None, grid_width=4, grid_height=4, density=0.0,
                      policy='baseline:hilbert_sweep')
    executor = SimExecutor()
    build_sim_swarm(cfg, executor)
    executor.spin_until(lambda: False, 1.0)  # the planners subscribe to each other's plans
    published, read = set(), set()
    for node in executor.nodes:
        fqn = node.get_fully_qualified_name()
        executable = node.get_name()
        for publisher in node.publishers:
            spec = table_entry(publisher.topic_name)
            assert spec.publisher == executable, (fqn, publisher.topic_name)
            assert msgs.type_name(publisher.msg_type) == spec.msg_type
            assert qos.spec_of(publisher.qos) == qos.SPECS[spec.qos], publisher.topic_name
            published.add((publisher.topic_name, fqn))
        for subscription in node.subscriptions:
            spec = table_entry(subscription.topic_name)
            assert executable in spec.readers + spec.optional_readers, (
                fqn, subscription.topic_name)
            assert msgs.type_name(subscription.msg_type) == spec.msg_type
            assert qos.spec_of(subscription.qos) == qos.SPECS[spec.reader_qos], (
                fqn, subscription.topic_name)
            read.add((subscription.topic_name, fqn))
    edges = graph.edges(2)
    assert published == {(topic, publisher) for topic, publisher, _ in edges}
    assert {(topic, reader) for topic, _, readers in edges for reader in readers} <= read
    assert ('/robot_1/waypoints', '/robot_0/planner') in read  # an optional reader
