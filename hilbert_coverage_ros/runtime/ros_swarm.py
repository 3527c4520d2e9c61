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
The ros runtime's loop: wait for the graph to be discovered, then drive the sim clock.

It works on the objects of runtime.ros (an rclpy session) without importing rclpy itself.

The orchestrator publishes `/clock` in steps of `clock_step_s` at `rate` times real time; every
node runs with `use_sim_time`. The clock waits (back-pressure) while a robot's odometry lags it
by more than `max_lag_s`, so an overloaded machine runs the swarm slower, never out of step.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import signal
import time
from typing import Any, Optional, TYPE_CHECKING

from hilbert_coverage_ros.graph import CLOCK_TOPIC
from hilbert_coverage_ros.runtime import conversions, msgs, qos
from hilbert_coverage_ros.runtime.launch import Child, first_dead

if TYPE_CHECKING:  # runtime.ros imports rclpy; this module runs its objects only
    from hilbert_coverage_ros.runtime.ros import RosSession
    from hilbert_coverage_ros.runtime.stop import StopRequest

POLL_PERIOD_S = 0.2  # s wall, how often children, coverage and the time limit are checked
# s wall: while the clock waits, the hosts runtime has it repeat its time this often. /clock is
# best effort: over UDP a lost last step would leave a node behind, and the clock waiting for it,
# for good (shared memory on one host loses none).
REPEAT_PERIOD_S = 0.1
GRAPH_POLL_PERIOD_S = 0.25  # s wall, how often discovery is checked while starting


@dataclass(frozen=True)
class ClockSettings:
    """How the sim clock runs."""

    rate: float = 10.0  # sim seconds per wall second, at most (back-pressure may slow it)
    step_s: float = 0.02  # s of sim time per /clock message (one 50 Hz simulator step)
    max_lag_s: float = 0.1  # s, the clock waits while a robot's odometry is older than this
    stall_timeout_s: float = 30.0  # s wall without a clock step: the run fails
    startup_timeout_s: float = 120.0  # s wall for every node to be discovered
    # s wall between discovering every endpoint and starting the clock: this process sees the
    # endpoints, not whether the other processes have matched each other yet (measured: up to
    # 0.25 s here; a monitor that matches late misses the robots' first samples).
    settle_s: float = 1.0

    def __post_init__(self) -> None:
        """Refuse settings the loop cannot run with."""
        if not 0.01 <= self.rate <= 1000.0:
            raise ValueError(f'--rate must lie in [0.01, 1000], got {self.rate}')
        if not 1e-4 <= self.step_s <= 1.0:
            raise ValueError(f'clock step must lie in [1e-4, 1] s, got {self.step_s}')


class SimClockPublisher:
    """Publishes rosgraph_msgs/Clock on /clock, from 0 in fixed steps."""

    def __init__(self, node: Any, step_s: float) -> None:
        """Create the publisher (rclcpp's ClockQoS) on node."""
        self.step_ns = int(round(step_s * 1e9))
        self.now_ns = 0
        self.steps = 0
        self._cls = msgs.msg_class('rosgraph_msgs/msg/Clock')
        self._pub = node.create_publisher(self._cls, CLOCK_TOPIC, qos.CLOCK)

    def advance(self) -> None:
        """Step the clock once and publish it."""
        self.publish(self.now_ns + self.step_ns)

    def publish(self, now_ns: int) -> None:
        """Set the clock to now_ns and publish it (a step when it follows another clock)."""
        self.now_ns = now_ns
        self.steps += 1
        self.repeat()

    def repeat(self) -> None:
        """Publish the current time again (not a step): /clock is best effort."""
        self._pub.publish(self._cls(clock=conversions.time_msg(self.now_ns)))


@dataclass
class RunOutcome:
    """How the clocked run ended."""

    code: int  # 0 covered, 1 time limit, 3 a node failed, 128 + signal when stopped
    message: str
    startup_s: float = 0.0  # s wall until the graph was discovered
    wall_s: float = 0.0  # s wall of the clocked run


def stopped_outcome(stop: 'StopRequest') -> RunOutcome:
    """Return the outcome of a run ended by a signal (exit 128 + its number)."""
    return RunOutcome(stop.exit_code, f'stopped by {stop.name}')


def dead_outcome(child: Child) -> RunOutcome:
    """Return the outcome of a run ended by a child's death, naming it."""
    code = child.process.returncode
    how = f'killed by {signal.Signals(-code).name}' if code < 0 else f'exited with code {code}'
    return RunOutcome(3, f'{child.spec.name} {how}')


def wait_for_graph(session: 'RosSession', children: Sequence[Child],
                   missing: Callable[[], Optional[str]], settings: ClockSettings,
                   stop: 'StopRequest') -> Optional[RunOutcome]:
    """
    Spin until missing() finds nothing missing from the graph, then settle_s more; None if ready.

    Otherwise the outcome that ended the wait: a child's death, a stop signal, the timeout
    (naming what was still missing).
    """
    deadline = time.monotonic() + settings.startup_timeout_s
    what = missing()
    next_poll = time.monotonic()
    while what is not None:
        if stop.signal is not None:
            return stopped_outcome(stop)
        dead = first_dead(children)
        if dead is not None:
            return dead_outcome(dead)
        if time.monotonic() > deadline:
            return RunOutcome(3, f'not discovered within {settings.startup_timeout_s:.0f} s: '
                              f'{what}')
        session.spin_once(0.05)
        if time.monotonic() >= next_poll:
            next_poll = time.monotonic() + GRAPH_POLL_PERIOD_S
            what = missing()
    settled = time.monotonic() + settings.settle_s
    while time.monotonic() < settled:
        if stop.signal is not None:
            return stopped_outcome(stop)
        session.spin_once(0.05)
    return None


def drive_clock(session: 'RosSession', children: Sequence[Child], clock: SimClockPublisher,
                lagging: Callable[[int], Optional[str]], covered: Callable[[], bool],
                max_sim_time_s: float, settings: ClockSettings, stop: 'StopRequest',
                on_step: Optional[Callable[[int], None]] = None,
                repeat_s: Optional[float] = None) -> RunOutcome:
    """
    Advance the sim clock at settings.rate until covered, the time limit, a death or a signal.

    lagging(t_ns) names a robot whose latest odometry is older than t_ns (the clock then
    waits for it), or returns None. With repeat_s, the time is published again every repeat_s
    of wall time while the clock waits. on_step(now_ns), if given, runs after every step and
    every repeat (the hosts runtime passes the time on to the robots' hosts and makes its
    faults on time).
    """
    period = clock.step_ns * 1e-9 / settings.rate
    max_ns = int(round(max_sim_time_s * 1e9))
    start = time.monotonic()
    next_tick = last_advance = last_repeat = next_poll = start
    while True:
        now = time.monotonic()
        if now >= next_tick:
            behind = lagging(clock.now_ns - int(round(settings.max_lag_s * 1e9)))
            if behind is None:
                clock.advance()
                last_advance = now
                if on_step is not None:
                    on_step(clock.now_ns)
            elif now - last_advance > settings.stall_timeout_s:
                return RunOutcome(3, f'{behind}: no odometry for {settings.stall_timeout_s:.0f}'
                                  ' s of wall time: the clock could not advance')
            elif repeat_s is not None and now - last_repeat > repeat_s:
                clock.repeat()
                if on_step is not None:
                    on_step(clock.now_ns)
                last_repeat = now
            next_tick = max(next_tick + period, now - period)
        if now >= next_poll:
            next_poll = now + POLL_PERIOD_S
            if stop.signal is not None:
                return stopped_outcome(stop)
            dead = first_dead(children)
            if dead is not None:
                return dead_outcome(dead)
            if covered():
                return RunOutcome(0, 'covered')
            if clock.now_ns >= max_ns:
                return RunOutcome(1, f'not covered within {max_sim_time_s:g} s of sim time')
        session.spin_once(next_tick - time.monotonic())
