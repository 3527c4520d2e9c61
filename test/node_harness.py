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
The node tests' shared harness: a node under test on SimNode beside a probe node.

Imported as `node_harness` from the test modules: pytest's default (prepend) import mode puts
test/ on sys.path, whether it runs from the repository root or from colcon's package directory.
"""

from collections.abc import Callable
from typing import Any, Optional

from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor


class NodeGraph:
    """A node class wired to a SimNode, and a probe node that plays its inputs and records."""

    def __init__(self, node_class: type, name: str, namespace: str, *, start_time_ns: int,
                 overrides: dict[str, Any], probe_namespace: Optional[str] = None) -> None:
        self.executor = SimExecutor(start_time_ns=start_time_ns)
        self.node = SimNode(name, namespace, self.executor, parameter_overrides=overrides)
        self.under_test = node_class(self.node)
        self.probe = SimNode('probe', namespace if probe_namespace is None else probe_namespace,
                             self.executor)

    def publisher(self, msg_type: type, topic: str) -> Any:
        """Return a probe publisher on `topic` (resolved in the probe's namespace)."""
        return self.probe.create_publisher(msg_type, topic, 10)

    def record(self, msg_type: type, topic: str) -> list:
        """Return a list the probe appends every message on `topic` to, as it arrives."""
        received = []
        self.probe.create_subscription(msg_type, topic, received.append, 10)
        return received

    def log(self, level: str) -> list[str]:
        """Return the node's log lines at `level` ('INFO', 'WARN', 'ERROR', ...)."""
        return self.node.get_logger().lines(level)

    def warnings(self) -> list[str]:
        """Return the node's WARN lines."""
        return self.log('WARN')

    def warned(self, *texts: str) -> bool:
        """Return whether the node warned once per text, in order, each line holding its text."""
        lines = self.warnings()
        return len(lines) == len(texts) and all(
            text in line for text, line in zip(texts, lines, strict=True))

    def logged(self, level: str, text: str) -> bool:
        """Return whether one of the node's lines at `level` contains `text`."""
        return any(text in line for line in self.log(level))


def raising(error: BaseException) -> Callable[..., Any]:
    """Return a callable that raises `error` whatever it is called with (a failing callback)."""
    def fail(*args: Any, **kwargs: Any) -> Any:
        raise error
    return fail
