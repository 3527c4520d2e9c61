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

"""Tests for runtime.sim_executor: timers, delivery order, failing callbacks, spinning."""

from hilbert_coverage_ros.runtime import conversions, msgs
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_executor import SimExecutor
from hypothesis import given, settings, strategies as st
import numpy as np


def test_timers_fire_in_time_order_with_ties_in_creation_order():
    executor = SimExecutor()
    node = SimNode('clock', '/', executor)
    calls = []
    node.create_timer(0.5, lambda: calls.append(('a', executor.now_ns)))
    node.create_timer(0.25, lambda: calls.append(('b', executor.now_ns)))
    executor.spin_for(1.0)
    assert calls == [('b', 250_000_000), ('a', 500_000_000), ('b', 500_000_000),
                     ('b', 750_000_000), ('a', 1_000_000_000), ('b', 1_000_000_000)]
    assert executor.now_ns == 1_000_000_000


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(1, 50), min_size=1, max_size=5), st.integers(1, 300))
def test_each_timer_fires_floor_duration_over_period_times(periods_ms, duration_ms):
    executor = SimExecutor()
    node = SimNode('clock', '/', executor)
    counts = [0] * len(periods_ms)
    for i, period in enumerate(periods_ms):
        node.create_timer(period / 1000, lambda i=i: counts.__setitem__(i, counts[i] + 1))
    executor.spin_for(duration_ms / 1000)
    assert counts == [duration_ms // p for p in periods_ms]


def test_cancelled_timer_stops_and_reset_restarts_it():
    executor = SimExecutor()
    node = SimNode('clock', '/', executor)
    calls = []
    timer = node.create_timer(0.1, lambda: calls.append(executor.now_ns))
    executor.spin_for(0.25)
    timer.cancel()
    executor.spin_for(1.0)
    assert len(calls) == 2 and timer.is_canceled()
    timer.reset()
    executor.spin_for(0.15)
    assert calls[-1] == executor.now_ns - 50_000_000 and len(calls) == 3


def test_messages_are_queued_after_the_callback_in_publish_order_at_the_same_time():
    executor = SimExecutor(start_time_ns=7)
    talker = SimNode('talker', '/robot_0', executor)
    listener = SimNode('listener', '/robot_0', executor)
    pub = talker.create_publisher(msgs.Path, 'waypoints', 10)
    events = []

    def tick():
        for x in (1.0, 2.0):
            pub.publish(conversions.path_from_points(np.array([[x, 0.0]]),
                                                     stamp_ns=executor.now_ns))
            events.append(('published', x))

    def on_path(msg):
        events.append(('received', msg.poses[0].pose.position.x, executor.now_ns))

    listener.create_subscription(msgs.Path, '/robot_0/waypoints', on_path, 10)
    SimNode('other', '/robot_1', executor).create_subscription(
        msgs.Path, 'waypoints', lambda m: events.append('wrong namespace'), 10)
    talker.create_timer(0.1, tick)
    executor.spin_for(0.1)
    t = 100_000_007
    assert events == [('published', 1.0), ('published', 2.0), ('received', 1.0, t),
                      ('received', 2.0, t)]
    assert pub.topic_name == '/robot_0/waypoints' and pub.get_subscription_count() == 1


def test_chains_of_publishing_callbacks_run_without_recursion():
    executor = SimExecutor()
    node = SimNode('relay', '/', executor)
    pub = node.create_publisher(msgs.Header, 'count', 10)
    seen = []

    def relay(msg):
        seen.append(conversions.time_to_ns(msg.stamp))
        if len(seen) < 5000:
            pub.publish(conversions.header(len(seen), ''))

    node.create_subscription(msgs.Header, 'count', relay, 10)
    pub.publish(conversions.header(0, ''))
    executor.spin_for(0.0)
    assert len(seen) == 5000 and seen[-1] == 4999


def test_a_raising_callback_is_logged_and_the_node_keeps_running():
    executor = SimExecutor()
    node = SimNode('planner', '/robot_0', executor)
    ticks = []

    def flaky():
        ticks.append(executor.now_ns)
        if len(ticks) == 2:
            raise RuntimeError('policy exploded')

    node.create_timer(1.0, flaky)
    executor.spin_for(4.0)
    assert len(ticks) == 4
    errors = node.get_logger().lines('ERROR')
    assert len(errors) == 1 and 'RuntimeError: policy exploded' in errors[0]
    assert 'flaky' in errors[0]
    assert executor.callback_errors == [('/robot_0/planner', 'RuntimeError: policy exploded')]


def test_spin_until_stops_when_the_predicate_holds_or_at_the_limit():
    executor = SimExecutor()
    node = SimNode('clock', '/', executor)
    ticks = []
    node.create_timer(0.02, lambda: ticks.append(executor.now_ns))
    assert executor.spin_until(lambda: len(ticks) >= 10, max_sim_time_s=5.0)
    assert executor.now_ns == 200_000_000
    assert not executor.spin_until(lambda: False, max_sim_time_s=1.0)
    assert executor.now_ns == 1_200_000_000
