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
The robot SDKs a bridge can drive, by the name its `sdk` parameter gives, each made by a factory.

A factory's module is imported only when that SDK is connected, so an optional SDK (bosdyn) is
needed only where it is used. Adding a robot type: its folder under robots/ with a factory
``(SdkSettings) -> RobotSdk``, one line in SDKS, and a parameters file that names it.
"""

from dataclasses import dataclass
import importlib

from hilbert_coverage_ros.robots.sdk import RobotSdk, SdkSettings


@dataclass(frozen=True)
class SdkKind:
    """Where an SDK's factory lives and what the bridge owes it."""

    module: str  # imported on first use
    factory: str  # a function of that module: (SdkSettings) -> RobotSdk
    needs_hostname: bool = False  # robot_hostname must be set
    odometry_state: bool = False  # the SDK takes the robot state from the bridge's odometry


SDKS = {
    'sim': SdkKind('hilbert_coverage_ros.robots.topic_sdk', 'connect', odometry_state=True),
    'bosdyn': SdkKind('hilbert_coverage_ros.robots.spot.bosdyn_sdk', 'connect_from_environment',
                      needs_hostname=True),
}


def sdk_kind(name: str) -> SdkKind:
    """Return the SDK registered as `name`; ValueError naming the choices otherwise."""
    if name not in SDKS:
        raise ValueError(f'sdk must be one of {tuple(SDKS)}, got {name!r}')
    return SDKS[name]


def connect(name: str, settings: SdkSettings) -> RobotSdk:
    """Import the factory of SDK `name` and return its SDK (connected, for a real robot)."""
    kind = sdk_kind(name)
    try:
        return getattr(importlib.import_module(kind.module), kind.factory)(settings)
    except ImportError as exc:  # an optional SDK that is not installed
        raise ValueError(f'sdk {name!r}: {exc}') from exc
