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
The graph's quality-of-service profiles, as rclpy QoSProfiles under rclpy, else a stand-in.

Nodes pass `qos.LATCHED`, `qos.PLAN`, `qos.STREAM`, `qos.SENSOR` or `qos.CLOCK` to
create_publisher / create_subscription; the embedded runtime reads the same fields (it keeps the
last message of a transient-local publisher for late subscribers, as DDS does).
"""

from typing import Any, NamedTuple


class QosSpec(NamedTuple):
    """The fields of a profile that the graph sets (keep-last history throughout)."""

    depth: int
    reliable: bool
    transient_local: bool


SPECS = {
    # nav2 map_server's map profile: RViz, costmaps and late joiners get the latest map.
    'LATCHED': QosSpec(depth=1, reliable=True, transient_local=True),
    # One-shot plans (waypoints, trajectory, trajectory_path): only the latest counts, and a
    # plan published before discovery completes still reaches a subscriber that joins later.
    'PLAN': QosSpec(depth=1, reliable=True, transient_local=True),
    # Periodic streams (odometry, status, stats) as published.
    'STREAM': QosSpec(depth=10, reliable=True, transient_local=False),
    # Odometry subscriptions: best effort matches reliable and sensor-data publishers alike
    # (a Spot driver publishes odometry best effort).
    'SENSOR': QosSpec(depth=10, reliable=False, transient_local=False),
    # rclcpp's ClockQoS, which rclpy's TimeSource subscribes with.
    'CLOCK': QosSpec(depth=1, reliable=False, transient_local=False),
}


def _policy_name(policy: Any) -> str:
    """Return a QoS policy's name in capitals: an enum member's name, or the text given."""
    return str(getattr(policy, 'name', policy)).upper()


def spec_of(profile: Any) -> QosSpec:
    """Return the QosSpec of a profile: a QosSpec, an rclpy QoSProfile, or a bare depth."""
    if isinstance(profile, QosSpec):
        return profile
    if isinstance(profile, int):
        return QosSpec(depth=profile, reliable=True, transient_local=False)
    # rclpy's policies are IntEnums, whose str() is the number on Python 3.11+: read the name.
    reliability = _policy_name(getattr(profile, 'reliability', 'RELIABLE'))
    durability = _policy_name(getattr(profile, 'durability', 'VOLATILE'))
    return QosSpec(depth=int(profile.depth), reliable='BEST_EFFORT' not in reliability,
                   transient_local='TRANSIENT_LOCAL' in durability)


def rclpy_profile(spec: QosSpec) -> Any:
    """Return the rclpy QoSProfile of a spec (imports rclpy)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local
        else DurabilityPolicy.VOLATILE)


def link(depth: int) -> Any:
    """
    Return the profile of a stream relayed over a lossy link: reliable, transient local, depth.

    Whatever the link dropped in the last `depth` messages is sent again when it comes back
    (or to a reader that joins after a long cut), in order; `--hosts` relays odometry so.
    """
    return profile(QosSpec(depth=depth, reliable=True, transient_local=True))


def profile(spec: QosSpec) -> Any:
    """Return a spec as a profile for the message backend in use (rclpy's classes or ours)."""
    from hilbert_coverage_ros.runtime import msgs
    return rclpy_profile(spec) if msgs.BACKEND == 'ros' else spec


def __getattr__(name: str) -> Any:
    """Return a named profile for the message backend in use (rclpy's classes or ours)."""
    spec = SPECS.get(name)
    if spec is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return profile(spec)
