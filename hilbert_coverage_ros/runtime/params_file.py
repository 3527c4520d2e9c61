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
ROS 2 parameter YAML files read as rcl reads them, and checked against a node's dataclass.

A file maps node keys ('/**', '/**/planner', '/robot_0/planner') to `ros__parameters`; these
functions find what a file gives a node, and what it sets that a node does not declare.
"""

import dataclasses
import difflib
from pathlib import Path
import re
from typing import Any, Optional

from hilbert_coverage_ros.runtime.params import check_value, field_defaults, in_range, param_spec
import yaml

_PARAMS_KEY = 'ros__parameters'


def _flatten(prefix: str, tree: Any, out: dict[str, Any]) -> None:
    if isinstance(tree, dict):
        for key, value in tree.items():
            _flatten(f'{prefix}.{key}' if prefix else str(key), value, out)
    else:
        out[prefix] = tree


def _node_sections(tree: Any, prefix: str, out: list[tuple]) -> None:
    # A key maps either straight to {ros__parameters: ...} (a node) or to a namespace level.
    if not isinstance(tree, dict):
        raise ValueError(f'parameters file: {prefix or "/"} must map to a dictionary')
    for key, value in tree.items():
        name = f'{prefix}/{str(key).strip("/")}' if prefix else str(key)
        if isinstance(value, dict) and _PARAMS_KEY in value:
            params: dict[str, Any] = {}
            _flatten('', value[_PARAMS_KEY] or {}, params)
            out.append((name if name.startswith('/') else '/' + name, params))
        else:
            _node_sections(value, name, out)


# libyaml's safe loader where PyYAML has it: the same documents, parsed several times faster.
_SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def parse_ros2_params(text: str, source: str = '<string>') -> list[tuple]:
    """Return [(node key with leading '/', {flat parameter: value}), ...] in file order."""
    try:
        tree = yaml.load(text, Loader=_SAFE_LOADER)
    except yaml.YAMLError as exc:
        raise ValueError(f'{source}: not valid YAML ({exc})') from exc
    if tree is None:
        return []
    sections: list[tuple] = []
    _node_sections(tree, '', sections)
    return sections


def _key_pattern(key: str) -> 're.Pattern[str]':
    # As rclcpp's parameter_map: '/**' matches zero or more tokens, '/*' exactly one.
    tokens = key.strip('/').split('/')
    pattern = ''
    for token in tokens:
        if token == '**':
            pattern += r'(/[^/]+)*'
        elif token == '*':
            pattern += r'/[^/]+'
        else:
            pattern += '/' + re.escape(token)
    return re.compile(pattern)


def node_matches(key: str, node_fqn: str) -> bool:
    """
    Return whether a parameters-file node key ('/**', '/**/planner', '/robot_0/planner') applies.

    As in rcl, a key without a leading '/' is taken from the root: 'planner' names '/planner'.
    """
    key = key if key.startswith('/') else '/' + key
    return _key_pattern(key).fullmatch(node_fqn) is not None


def load_ros2_params_yaml(path: Any, node_fqn: Optional[str] = None) -> dict[str, Any]:
    """
    Return the parameters a ROS 2 parameters file gives the node `node_fqn` ('/ns/name').

    Sections that match apply in file order, later ones overriding earlier ones. Without
    node_fqn, every section's parameters are merged.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'parameters file {str(path)!r} not found')
    merged: dict[str, Any] = {}
    for key, params in parse_ros2_params(path.read_text(encoding='utf-8'), str(path)):
        if node_fqn is None or node_matches(key, node_fqn):
            merged.update(params)
    return merged


def params_file_mismatches(path: Any, node_fqn: str, params_class: type[Any]) -> list[str]:
    """
    Return the differences between a parameters file's keys for a node and a dataclass.

    An empty list means the file sets exactly the dataclass's fields, each with a value of the
    field's type inside the field's range; tests assert on it (STYLE.md, 'One source of truth
    per setting').
    """
    values = load_ros2_params_yaml(path, node_fqn)
    defaults = field_defaults(params_class)
    specs = {field.name: param_spec(field) for field in dataclasses.fields(params_class)}
    problems = [f'missing in file: {name}' for name in sorted(set(defaults) - set(values))]
    problems += [f'not a field of {params_class.__name__}: {name}'
                 for name in sorted(set(values) - set(defaults))]
    for name in sorted(set(values) & set(defaults)):
        try:
            value = check_value(name, values[name], defaults[name])
        except ValueError as exc:
            problems.append(str(exc))
            continue
        spec = specs[name]
        if spec is not None and spec.lo is not None and not in_range(value, spec.lo, spec.hi):
            problems.append(f'parameter {name!r}: {value!r} lies outside {spec.range_text()}')
        if isinstance(defaults[name], float) and isinstance(values[name], int):
            # rclpy refuses an integer for a double parameter; write 1.0, not 1.
            problems.append(f'parameter {name!r}: write {values[name]} as a float')
    return problems


# Parameters rclpy declares on every node itself.
RCL_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})


def params_class_of(module: Any) -> type:
    """Return the parameters dataclass a node module defines (the one `*Params` class)."""
    found = [value for name, value in vars(module).items()
             if name.endswith('Params') and dataclasses.is_dataclass(value)
             and value.__module__ == module.__name__]
    if len(found) != 1:
        raise ValueError(f'{module.__name__}: expected one *Params dataclass, found {found}')
    return found[0]


def names_node(key: str) -> Optional[str]:
    """Return the node name a parameters-file key ends in ('/**/planner': 'planner'), or None."""
    last = key.strip('/').split('/')[-1]
    return None if last in ('*', '**') else last


def unknown_parameters(sections: list, node_fqn: str, known: Any) -> list[str]:
    """
    Return 'key (section S)' for each parameter that a section naming this node sets, unknown.

    Only sections whose key ends in the node's own name count ('/**/spot_bridge',
    '/robot_0/spot_bridge'): a '/**' section speaks to every node, and what it sets is checked
    against all of them by the orchestrator.
    """
    node_name = node_fqn.rsplit('/', 1)[-1]
    allowed = set(known) | RCL_PARAMETERS
    return [f'{name} (section {key})' for key, values in sections
            if names_node(key) == node_name and node_matches(key, node_fqn)
            for name in values if name not in allowed]


def spelling_hint(name: str, known: Any) -> str:
    """Return " (did you mean 'x'?)" for the closest known name, or ''."""
    close = difflib.get_close_matches(name.split(' ')[0], sorted(known), n=1)
    return f' (did you mean {close[0]!r}?)' if close else ''
