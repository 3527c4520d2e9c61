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

"""ROS 2 names as rcl checks and resolves them: node names, namespaces and topic names."""

import re

_TOKEN = r'[A-Za-z_][A-Za-z0-9_]*'
_NODE_NAME_RE = re.compile(rf'^{_TOKEN}$')
_NAMESPACE_RE = re.compile(rf'^(/|(/{_TOKEN})+)$')
_TOPIC_RE = re.compile(rf'^(~|~/{_TOKEN}(/{_TOKEN})*|/?{_TOKEN}(/{_TOKEN})*)$')


def validate_node_name(name: str) -> str:
    """Return a valid node name or raise ValueError (letters, digits, '_'; no leading digit)."""
    if not isinstance(name, str) or not _NODE_NAME_RE.match(name):
        raise ValueError(f'node name {name!r} is invalid')
    return name


def normalize_namespace(namespace: str) -> str:
    """Return an absolute, validated namespace ('' -> '/', 'robot_0' -> '/robot_0')."""
    if not isinstance(namespace, str):
        raise ValueError(f'namespace {namespace!r} is invalid')
    ns = namespace if namespace.startswith('/') else '/' + namespace
    if len(ns) > 1 and ns.endswith('/'):
        ns = ns[:-1]
    if not _NAMESPACE_RE.match(ns):
        raise ValueError(f'namespace {namespace!r} is invalid')
    return ns


def fully_qualified_name(namespace: str, node_name: str) -> str:
    """Return '/namespace/name' of a node ('/' + name in the root namespace)."""
    return ('' if namespace == '/' else namespace) + '/' + node_name


def resolve_topic_name(topic: str, namespace: str, node_name: str) -> str:
    """Resolve a topic name as ROS does: relative in the namespace, '~' the node's private one."""
    if not isinstance(topic, str) or not _TOPIC_RE.match(topic):
        raise ValueError(f'topic name {topic!r} is invalid')
    ns = normalize_namespace(namespace)
    base = ns if ns != '/' else ''
    if topic.startswith('/'):
        return topic
    if topic.startswith('~'):
        return f'{base}/{validate_node_name(node_name)}{topic[1:]}'
    return f'{base}/{topic}'
