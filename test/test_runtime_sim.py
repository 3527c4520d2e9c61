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

"""Tests for runtime.sim: names, timers, delivery order, failing callbacks, parameters, bags."""

from hilbert_coverage_ros.runtime import msgs
from hilbert_coverage_ros.runtime.sim import (
    normalize_namespace, resolve_topic_name, SimBagRecorder, SimExecutor, SimNode)
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from rosbags.rosbag2 import Reader
import yaml


@pytest.mark.parametrize('topic, namespace, expected', [
    ('waypoints', '/robot_0', '/robot_0/waypoints'),
    ('waypoints', 'robot_0', '/robot_0/waypoints'),
    ('sdk/se2_trajectory', '/robot_1', '/robot_1/sdk/se2_trajectory'),
    ('/coverage/map', '/robot_0', '/coverage/map'),
    ('odom', '/', '/odom'),
    ('~/debug', '/robot_0', '/robot_0/planner/debug'),
    ('~', '/', '/planner'),
])
def test_topic_names_resolve_as_in_ros(topic, namespace, expected):
    assert resolve_topic_name(topic, namespace, 'planner') == expected


@pytest.mark.parametrize('topic', ['', 'a//b', 'odom/', '1odom', 'a b', 'x~'])
def test_invalid_topic_names_are_refused(topic):
    with pytest.raises(ValueError, match='topic name'):
        resolve_topic_name(topic, '/robot_0', 'planner')


def test_invalid_node_names_and_namespaces_are_refused():
    executor = SimExecutor()
    with pytest.raises(ValueError, match='node name'):
        SimNode('my-node', '/', executor)
    with pytest.raises(ValueError, match='namespace'):
        SimNode('planner', '/robot 0', executor)
    assert normalize_namespace('') == '/'
    node = SimNode('planner', 'robot_0', executor)
    assert (node.get_name(), node.get_namespace()) == ('planner', '/robot_0')
    with pytest.raises(ValueError, match='already exists'):
        SimNode('planner', '/robot_0', executor)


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
            pub.publish(msgs.path_from_points(np.array([[x, 0.0]]), stamp_ns=executor.now_ns))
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
        seen.append(msgs.time_to_ns(msg.stamp))
        if len(seen) < 5000:
            pub.publish(msgs.header(len(seen), ''))

    node.create_subscription(msgs.Header, 'count', relay, 10)
    pub.publish(msgs.header(0, ''))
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


def test_publishing_the_wrong_type_is_an_error_logged_and_not_delivered():
    executor = SimExecutor()
    node = SimNode('planner', '/robot_0', executor)
    pub = node.create_publisher(msgs.Path, 'waypoints', 10)
    received = []
    node.create_subscription(msgs.Path, 'waypoints', received.append, 10)
    node.create_timer(1.0, lambda: pub.publish(msgs.odometry(0, 0, 0, 0, 0, 0, 0)))
    executor.spin_for(1.0)
    assert received == []
    assert 'expected nav_msgs/msg/Path' in node.get_logger().lines('ERROR')[0]
    with pytest.raises(ValueError, match='carries nav_msgs/msg/Path'):
        node.create_subscription(msgs.Odometry, 'waypoints', received.append, 10)


def test_spin_until_stops_when_the_predicate_holds_or_at_the_limit():
    executor = SimExecutor()
    node = SimNode('clock', '/', executor)
    ticks = []
    node.create_timer(0.02, lambda: ticks.append(executor.now_ns))
    assert executor.spin_until(lambda: len(ticks) >= 10, max_sim_time_s=5.0)
    assert executor.now_ns == 200_000_000
    assert not executor.spin_until(lambda: False, max_sim_time_s=1.0)
    assert executor.now_ns == 1_200_000_000


def test_clock_and_logger_follow_sim_time():
    executor = SimExecutor(start_time_ns=1_500_000_000)
    node = SimNode('clock', '/robot_2', executor)
    now = node.get_clock().now()
    assert now.nanoseconds == 1_500_000_000 and now.seconds_nanoseconds() == (1, 500_000_000)
    assert msgs.time_to_ns(now.to_msg()) == 1_500_000_000
    node.create_timer(0.5, lambda: node.get_logger().info('tick', throttle_duration_sec=1.0))
    executor.spin_for(2.0)
    records = node.get_logger().records
    assert [r.time_ns for r in records] == [2_000_000_000, 3_000_000_000]
    assert records[0].logger == 'robot_2.clock'
    assert (node.get_clock().now() - now).nanoseconds == 2_000_000_000


def test_parameters_take_overrides_of_the_same_ros_type_only(tmp_path):
    params = tmp_path / 'p.yaml'
    params.write_text('/**/planner:\n  ros__parameters:\n    horizon: 12\n    rate: 2.0\n',
                      encoding='utf-8')
    executor = SimExecutor()
    node = SimNode('planner', '/robot_0', executor, params_files=[params],
                   parameter_overrides={'rate': 4.0, 'name': 'x'})
    assert node.declare_parameter('horizon', 8).value == 12
    assert not node.has_parameter('rate')
    assert node.declare_parameter('rate', 1.0).value == 4.0
    assert node.declare_parameter('unset', 'default').value == 'default'
    with pytest.raises(ValueError, match="'name'.*does not match"):
        node.declare_parameter('name', 3)
    with pytest.raises(ValueError, match='not declared'):
        node.get_parameter('missing')
    other = SimNode('planner', '/robot_1', executor, parameter_overrides={'rate': 1})
    with pytest.raises(ValueError, match='rate'):
        other.declare_parameter('rate', 1.0)


def _descriptor(lo, hi, step=0, description='limit'):
    if isinstance(lo, float):
        limits = msgs.make('rcl_interfaces/msg/FloatingPointRange', from_value=lo, to_value=hi,
                           step=float(step))
        return msgs.make('rcl_interfaces/msg/ParameterDescriptor', description=description,
                         read_only=True, floating_point_range=[limits])
    limits = msgs.make('rcl_interfaces/msg/IntegerRange', from_value=lo, to_value=hi, step=step)
    return msgs.make('rcl_interfaces/msg/ParameterDescriptor', description=description,
                     read_only=True, integer_range=[limits])


@pytest.mark.parametrize('lo, hi, step, value, accepted', [
    (0.0, 1.0, 0, 1.0, True),
    (0.0, 1.0, 0, 0.0, True),
    (0.0, 1.0, 0, 1.0 + 1e-7, True),  # rclpy's PARAM_REL_TOL (1e-6) on the bound
    (0.0, 1.0, 0, 1.0 + 1e-5, False),
    (0.0, 1.0, 0, -1e-300, False),
    (0.0, 1.0, 0, float('nan'), False),
    (0.0, 1.0, 0, float('inf'), False),
    (1.0, 0.0, 0, 0.5, True),  # from_value > to_value: rclpy takes min and max
    (0.0, 1.0, 0.25, 0.5, True),
    (0.0, 1.0, 0.25, 0.6, False),
    (1, 10, 0, 10, True),
    (1, 10, 0, 11, False),
    (1, 10, 0, 0, False),
    (1, 10, 3, 7, True),
    (1, 10, 3, 8, False),
    (1, 10, 3, 10, True),  # a bound is always valid, step or not
])
def test_declare_parameter_applies_the_descriptor_range_as_rclpy_does(
        lo, hi, step, value, accepted):
    default = lo if lo <= hi else hi
    node = SimNode('limits', '/robot_0', SimExecutor(), parameter_overrides={'limit': value})
    descriptor = _descriptor(lo, hi, step)
    if accepted:
        assert node.declare_parameter('limit', default, descriptor).value == value
        assert node.describe_parameter('limit') is descriptor
    else:
        with pytest.raises(ValueError, match='Invalid parameter value .* out of range|step'):
            node.declare_parameter('limit', default, descriptor)
        assert not node.has_parameter('limit')
        with pytest.raises(ValueError, match='not declared'):
            node.describe_parameter('limit')


def test_declare_parameter_checks_the_default_and_keeps_name_and_type_in_the_descriptor():
    node = SimNode('limits', '/', SimExecutor())
    with pytest.raises(ValueError, match='Min: 1, Max: 10, value: 0'):
        node.declare_parameter('count', 0, _descriptor(1, 10))
    descriptor = _descriptor(0.0, 1.0)
    descriptor.name, descriptor.type = 'ignored', 0
    node.declare_parameter('gain', 0.5, descriptor)
    described = node.describe_parameter('gain')
    assert (described.name, described.type, described.read_only) == ('gain', 3, True)
    # Without a descriptor: one with the type of the default, as rclpy makes it.
    node.declare_parameter('frame', 'map')
    plain = node.describe_parameter('frame')
    assert (plain.name, plain.type, plain.read_only, plain.dynamic_typing) == (
        'frame', 4, False, False)
    node.declare_parameter('anything')
    assert node.describe_parameter('anything').dynamic_typing


def test_a_range_of_the_other_number_type_does_not_apply():
    node = SimNode('limits', '/', SimExecutor())
    assert node.declare_parameter('n', 50, _descriptor(0.0, 1.0)).value == 50
    assert node.declare_parameter('x', 50.0, _descriptor(0, 1)).value == 50.0


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_bag_recorder_writes_a_rosbag2_that_rosbags_reads(tmp_path, storage):
    executor = SimExecutor(start_time_ns=1_000)
    node = SimNode('kinematic_sim', '/robot_0', executor)
    odom = node.create_publisher(msgs.Odometry, 'odom', 10)
    grid = node.create_publisher(msgs.OccupancyGrid, '/coverage/map', 1)
    node.create_timer(0.02, lambda: odom.publish(
        msgs.odometry(executor.now_s, 0.0, 0.0, 1.0, 0.0, 0.0, executor.now_ns)))
    node.create_timer(1.0, lambda: grid.publish(
        msgs.occupancy_grid(np.zeros((2, 3), np.int8), 1.0, stamp_ns=executor.now_ns)))
    with SimBagRecorder(executor, tmp_path / 'bag', storage=storage) as recorder:
        executor.spin_for(2.0)
    assert recorder.counts == {'/robot_0/odom': 100, '/coverage/map': 2}
    metadata = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text(encoding='utf-8'))
    assert metadata['rosbag2_bagfile_information']['storage_identifier'] == storage
    with Reader(tmp_path / 'bag') as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {'/robot_0/odom': 'nav_msgs/msg/Odometry',
                         '/coverage/map': 'nav_msgs/msg/OccupancyGrid'}
        stamps = []
        for connection, timestamp, raw in reader.messages():
            msg = msgs.deserialize_cdr(raw, connection.msgtype)
            assert msgs.time_to_ns(msg.header.stamp) == timestamp
            stamps.append(timestamp)
    assert stamps == sorted(stamps) and stamps[0] == 20_001_000


def test_bag_recorder_filters_topics_and_refuses_existing_paths(tmp_path):
    executor = SimExecutor()
    node = SimNode('n', '/', executor)
    a = node.create_publisher(msgs.Header, 'a', 10)
    b = node.create_publisher(msgs.Header, 'b', 10)
    with SimBagRecorder(executor, tmp_path / 'bag', topics=['/b']) as recorder:
        a.publish(msgs.header(0, ''))
        b.publish(msgs.header(0, ''))
    assert recorder.counts == {'/b': 1}
    with pytest.raises(FileExistsError):
        SimBagRecorder(executor, tmp_path / 'bag')
