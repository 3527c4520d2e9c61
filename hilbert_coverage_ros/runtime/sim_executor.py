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
The embedded runtime's scheduler: one simulated clock and message bus for the SimNodes on it.

`SimExecutor` fires timers in time order and delivers messages by resolved topic name, one
callback at a time; `SimTimer` is the timer handle it schedules.
"""

import collections
from collections.abc import Callable
import heapq
from pathlib import Path
import traceback
from typing import Any, Optional, TYPE_CHECKING

from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.qos import spec_of
from hilbert_coverage_ros.runtime.sim_logger import LogRecord

if TYPE_CHECKING:
    from hilbert_coverage_ros.runtime.sim import SimNode, SimPublisher, SimSubscription

# Deliveries allowed at one instant before the executor calls it a message storm (a cycle of
# callbacks that publish to each other without time advancing).
MAX_DELIVERIES_PER_INSTANT = 200_000


class SimTimer:
    """Timer returned by SimNode.create_timer; first fires one period after creation."""

    def __init__(self, node: 'SimNode', period_ns: int, callback: Callable[[], None],
                 order: int) -> None:
        """Fire callback every period_ns of simulated time."""
        self.node = node
        self.timer_period_ns = period_ns
        self.callback = callback
        self.order = order
        self._canceled = False
        self._generation = 0
        self.next_call_ns = 0

    def cancel(self) -> None:
        """Stop firing."""
        self._canceled = True
        self._generation += 1

    def is_canceled(self) -> bool:
        """Return whether the timer was cancelled."""
        return self._canceled

    def reset(self) -> None:
        """Restart: fire one period from now (also after cancel)."""
        self._canceled = False
        self._generation += 1
        self.node.executor.schedule(self, self.node.executor.now_ns + self.timer_period_ns)


class SimExecutor:
    """
    Simulated clock and message bus for SimNodes in one process.

    Timers fire in time order (ties in creation order). A published message is queued and
    delivered, at the same simulated time, to every subscription of its resolved topic after
    the running callback returns, in publish order. A callback that raises is logged through
    its node's logger and the executor carries on.
    """

    def __init__(self, start_time_ns: int = 0) -> None:
        """Start the clock at start_time_ns."""
        self.now_ns = int(start_time_ns)
        self.nodes: list[SimNode] = []
        self.log_records: list[LogRecord] = []
        self.callback_errors: list[tuple[str, str]] = []  # (node fqn, error summary)
        self._timers: list[tuple[int, int, int, SimTimer]] = []
        self._timer_count = 0
        self._queue: collections.deque[tuple[SimSubscription, Any]] = collections.deque()
        self._subscriptions: dict[str, list[SimSubscription]] = {}
        self._publishers: dict[str, list[SimPublisher]] = {}
        self._topic_types: dict[str, type] = {}
        self._publish_hooks: list[Callable[[str, Any, int], None]] = []
        self._deliveries_at_instant = 0
        self.message_count = 0
        self.callback_count = 0

    @property
    def now_s(self) -> float:
        """Return the simulated time in seconds."""
        return self.now_ns * 1e-9

    def add_node(self, node: 'SimNode') -> None:
        """Register a node (SimNode does this itself); fully qualified names must be unique."""
        fqn = node.get_fully_qualified_name()
        if any(n.get_fully_qualified_name() == fqn for n in self.nodes):
            raise ValueError(f'node {fqn} already exists on this executor')
        self.nodes.append(node)

    def remove_node(self, node: 'SimNode') -> None:
        """Unregister a node: its timers stop and its subscriptions receive nothing more."""
        for timer in node.timers:
            timer.cancel()
        for subscription in node.subscriptions:
            self._subscriptions[subscription.topic_name].remove(subscription)
        node.subscriptions.clear()
        for publisher in node.publishers:
            self._publishers[publisher.topic_name].remove(publisher)
        node.publishers.clear()
        self._queue = collections.deque(item for item in self._queue if item[0].node is not node)
        if node in self.nodes:
            self.nodes.remove(node)

    def _check_type(self, node: 'SimNode', topic: str, msg_type: type) -> None:
        known = self._topic_types.setdefault(topic, msg_type)
        if known is not msg_type:
            raise ValueError(f'topic {topic}: {node.get_fully_qualified_name()} uses '
                             f'{msgs.type_name(msg_type)}, but the topic carries '
                             f'{msgs.type_name(known)}')

    def add_publisher(self, publisher: 'SimPublisher') -> None:
        """Register a publisher; one message type per topic, as in ROS."""
        self._check_type(publisher.node, publisher.topic_name, publisher.msg_type)
        self._publishers.setdefault(publisher.topic_name, []).append(publisher)

    def add_subscription(self, subscription: 'SimSubscription') -> None:
        """
        Register a subscription.

        A transient-local subscription receives what the topic's transient-local publishers
        keep (their last `depth` messages), as a late joiner does over DDS.
        """
        self._check_type(subscription.node, subscription.topic_name, subscription.msg_type)
        self._subscriptions.setdefault(subscription.topic_name, []).append(subscription)
        if spec_of(subscription.qos).transient_local:
            for publisher in self._publishers.get(subscription.topic_name, ()):
                for msg in publisher.latched or ():
                    self._queue.append((subscription, msg))

    def subscriptions(self, topic: str) -> list['SimSubscription']:
        """Return the subscriptions of a resolved topic."""
        return list(self._subscriptions.get(topic, ()))

    def publishers(self, topic: str) -> list['SimPublisher']:
        """Return the publishers of a resolved topic."""
        return list(self._publishers.get(topic, ()))

    def topic_types(self) -> dict[str, str]:
        """Return {topic: type name} of every topic with a publisher or subscription."""
        return {topic: msgs.type_name(cls) for topic, cls in sorted(self._topic_types.items())}

    def add_publish_hook(self, hook: Callable[[str, Any, int], None]) -> None:
        """Call hook(topic, msg, time_ns) on every publish (the bag recorder uses this)."""
        self._publish_hooks.append(hook)

    def remove_publish_hook(self, hook: Callable[[str, Any, int], None]) -> None:
        """Stop calling a publish hook."""
        self._publish_hooks.remove(hook)

    def add_timer(self, node: 'SimNode', period_ns: int, callback: Callable[[], None]) -> SimTimer:
        """Create a timer whose first call is one period from now."""
        self._timer_count += 1
        timer = SimTimer(node, period_ns, callback, self._timer_count)
        self.schedule(timer, self.now_ns + period_ns)
        return timer

    def schedule(self, timer: SimTimer, due_ns: int) -> None:
        """Schedule a timer's next call."""
        timer.next_call_ns = due_ns
        heapq.heappush(self._timers, (due_ns, timer.order, timer._generation, timer))

    def publish(self, publisher: 'SimPublisher', msg: Any) -> None:
        """Queue msg for the subscriptions of the publisher's topic (SimPublisher calls this)."""
        topic = publisher.topic_name
        self.message_count += 1
        if publisher.latched is not None:
            publisher.latched.append(msg)
        for hook in self._publish_hooks:
            hook(topic, msg, self.now_ns)
        for subscription in self._subscriptions.get(topic, ()):
            self._queue.append((subscription, msg))

    def _invoke(self, node: 'SimNode', callback: Callable[..., None], *args: Any) -> None:
        self.callback_count += 1
        try:
            callback(*args)
        except Exception as exc:  # noqa: BLE001 - a failing callback must not stop the swarm
            frames = traceback.extract_tb(exc.__traceback__)[1:]
            where = ' <- '.join(f'{Path(f.filename).name}:{f.lineno} in {f.name}'
                                for f in reversed(frames[-3:]))
            name = getattr(callback, '__qualname__', repr(callback))
            summary = f'{type(exc).__name__}: {exc}'
            self.callback_errors.append((node.get_fully_qualified_name(), summary))
            node.get_logger().error(f'callback {name} raised {summary} (at {where})')

    def _deliver_one(self) -> None:
        subscription, msg = self._queue.popleft()
        self._deliveries_at_instant += 1
        if self._deliveries_at_instant > MAX_DELIVERIES_PER_INSTANT:
            self._queue.clear()
            raise RuntimeError(f'message storm: over {MAX_DELIVERIES_PER_INSTANT} deliveries at '
                               f't={self.now_s:.9f} s without time advancing')
        self._invoke(subscription.node, subscription.callback, msg)

    def _next_timer(self) -> Optional[tuple[int, SimTimer]]:
        # Drop heap entries of cancelled or rescheduled timers.
        while self._timers:
            due, _, generation, timer = self._timers[0]
            if timer.is_canceled() or generation != timer._generation:
                heapq.heappop(self._timers)
                continue
            return due, timer
        return None

    def spin_once(self, until_ns: Optional[int] = None) -> bool:
        """
        Deliver one queued message, else fire the next timer due by until_ns.

        Returns False when there was nothing to do (the clock then moves to until_ns).
        """
        if self._queue:
            self._deliver_one()
            return True
        nxt = self._next_timer()
        if nxt is None or (until_ns is not None and nxt[0] > until_ns):
            if until_ns is not None:
                self.now_ns = max(self.now_ns, until_ns)
            return False
        due, timer = nxt
        heapq.heappop(self._timers)
        if due > self.now_ns:
            self.now_ns = due
            self._deliveries_at_instant = 0
        self.schedule(timer, due + timer.timer_period_ns)
        self._invoke(timer.node, timer.callback)
        return True

    def spin_until(self, predicate: Callable[[], bool], max_sim_time_s: float) -> bool:
        """
        Run until predicate() is true or max_sim_time_s more seconds have passed.

        Returns whether the predicate became true; the predicate is checked after each callback.
        """
        until_ns = self.now_ns + int(round(float(max_sim_time_s) * 1e9))
        if predicate():
            return True
        while self.spin_once(until_ns):
            if predicate():
                return True
        return bool(predicate())

    def spin_for(self, seconds: float) -> None:
        """Run for `seconds` of simulated time."""
        until_ns = self.now_ns + int(round(float(seconds) * 1e9))
        while self.spin_once(until_ns):
            pass
