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

"""Simulated time as a node of the embedded runtime sees it: rclpy's Time, Duration and Clock."""

from typing import Any, TYPE_CHECKING

from hilbert_coverage_ros.runtime import conversions

if TYPE_CHECKING:
    from hilbert_coverage_ros.runtime.sim_executor import SimExecutor


class SimDuration:
    """A span of simulated time, like rclpy.duration.Duration."""

    __slots__ = ('nanoseconds',)

    def __init__(self, *, seconds: float = 0.0, nanoseconds: int = 0) -> None:
        """Make a duration of seconds + nanoseconds."""
        self.nanoseconds = int(round(seconds * 1e9)) + int(nanoseconds)

    def to_msg(self) -> Any:
        """Return builtin_interfaces/Duration."""
        return conversions.duration_msg(self.nanoseconds)

    def __eq__(self, other: object) -> bool:
        """Compare equal to a duration of the same length."""
        return isinstance(other, SimDuration) and other.nanoseconds == self.nanoseconds

    def __lt__(self, other: 'SimDuration') -> bool:
        """Order by length."""
        return self.nanoseconds < other.nanoseconds

    def __hash__(self) -> int:
        """Hash by length."""
        return hash(self.nanoseconds)

    def __repr__(self) -> str:
        """Show the length."""
        return f'SimDuration(nanoseconds={self.nanoseconds})'


class SimTime:
    """A point in simulated time, like rclpy.time.Time."""

    __slots__ = ('nanoseconds',)

    def __init__(self, *, seconds: float = 0.0, nanoseconds: int = 0) -> None:
        """Make a time of seconds + nanoseconds since the simulation epoch."""
        self.nanoseconds = (int(round(seconds * 1e9)) if seconds else 0) + int(nanoseconds)

    def to_msg(self) -> Any:
        """Return builtin_interfaces/Time."""
        return conversions.time_msg(self.nanoseconds)

    def seconds_nanoseconds(self) -> tuple[int, int]:
        """Return (seconds, nanoseconds) as rclpy does."""
        return self.nanoseconds // 1_000_000_000, self.nanoseconds % 1_000_000_000

    def __sub__(self, other: Any) -> Any:
        """Time - Time is a SimDuration; Time - Duration is a SimTime."""
        if isinstance(other, SimTime):
            return SimDuration(nanoseconds=self.nanoseconds - other.nanoseconds)
        if isinstance(other, SimDuration):
            return SimTime(nanoseconds=self.nanoseconds - other.nanoseconds)
        return NotImplemented

    def __add__(self, other: Any) -> 'SimTime':
        """Time + Duration is a SimTime."""
        if isinstance(other, SimDuration):
            return SimTime(nanoseconds=self.nanoseconds + other.nanoseconds)
        return NotImplemented

    def __eq__(self, other: object) -> bool:
        """Compare equal to the same instant."""
        return isinstance(other, SimTime) and other.nanoseconds == self.nanoseconds

    def __lt__(self, other: 'SimTime') -> bool:
        """Order by instant."""
        return self.nanoseconds < other.nanoseconds

    def __le__(self, other: 'SimTime') -> bool:
        """Order by instant."""
        return self.nanoseconds <= other.nanoseconds

    def __hash__(self) -> int:
        """Hash by instant."""
        return hash(self.nanoseconds)

    def __repr__(self) -> str:
        """Show the instant."""
        return f'SimTime(nanoseconds={self.nanoseconds})'


class SimClock:
    """The executor's clock as a node sees it (get_clock())."""

    def __init__(self, executor: 'SimExecutor') -> None:
        """Read time from this executor."""
        self._executor = executor

    def now(self) -> SimTime:
        """Return the current simulated time."""
        return SimTime(nanoseconds=self._executor.now_ns)
