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

"""Tests for runtime.msgs: builders with defaults, array conversions, CDR round trips."""

import importlib.util
import math
import os
import subprocess
import sys

from hilbert_coverage_ros.runtime import msgs
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from rosbags.interfaces import Nodetype

finite = st.floats(-1e4, 1e4, allow_nan=False)
HAVE_RCLPY = importlib.util.find_spec('rclpy') is not None


def roundtrip(msg):
    """Serialize to CDR and back, as a bag reader sees the message."""
    return msgs.deserialize_cdr(msgs.serialize_cdr(msg), msgs.type_name(msg))


def as_typestore(msg):
    """Return msg as a rosbags typestore message, whichever backend built it."""
    if isinstance(getattr(type(msg), '__msgtype__', None), str):
        return msg
    return roundtrip(msg)


def leaves(msg, name, path=''):
    """Yield (field path, base type, value) of every non-message value, walking the typestore."""
    for field, (kind, detail) in msgs.TYPESTORE.fielddefs[name][1]:
        value, where = getattr(msg, field), f'{path}.{field}'
        if kind == Nodetype.NAME:
            yield from leaves(value, detail, where)
        elif kind == Nodetype.BASE:
            yield where, detail[0], value
        elif detail[0][0] == Nodetype.NAME:
            for i, item in enumerate(value):
                yield from leaves(item, detail[0][1], f'{where}[{i}]')
        else:
            yield where, detail[0][1][0] + '[]', value


def test_make_fills_defaults_recursively_and_rejects_unknown_fields():
    odom = msgs.make('nav_msgs/msg/Odometry', child_frame_id='base_link')
    assert odom.child_frame_id == 'base_link'
    assert odom.header.frame_id == '' and odom.pose.pose.orientation.w == 0.0
    assert np.asarray(odom.pose.covariance).shape == (36,)
    path = msgs.make('nav_msgs/msg/Path', poses=[msgs.pose_stamped(1.0, 2.0, 0.0, 'map', 3)])
    assert len(roundtrip(path).poses) == 1
    with pytest.raises(ValueError, match='unknown field'):
        msgs.make('nav_msgs/msg/Path', pose=[])
    with pytest.raises(ValueError, match='needs 36'):
        msgs.make('geometry_msgs/msg/PoseWithCovariance', covariance=[0.0] * 3)
    with pytest.raises(ValueError):
        msgs.msg_class('nav_msgs/Path')


def test_graph_type_names_resolve_to_the_exported_classes():
    for name in msgs.GRAPH_TYPE_NAMES:
        assert msgs.type_name(msgs.msg_class(name)) == name
    assert msgs.type_name(msgs.Path) == 'nav_msgs/msg/Path'
    assert msgs.type_name(msgs.make('nav_msgs/msg/Odometry')) == 'nav_msgs/msg/Odometry'


@settings(max_examples=50, deadline=None)
@given(st.floats(-math.pi + 1e-9, math.pi, allow_nan=False))
def test_yaw_quaternion_roundtrip(theta):
    assert math.isclose(msgs.quaternion_to_yaw(msgs.quaternion_msg(theta)), theta,
                        abs_tol=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(finite, finite), min_size=0, max_size=12), st.integers(0, 2**40))
def test_path_roundtrip_through_cdr(points, stamp):
    pts = np.array(points, dtype=np.float64).reshape(-1, 2)
    back, frame, stamp_back = msgs.points_from_path(
        roundtrip(msgs.path_from_points(pts, frame_id='map', stamp_ns=stamp)))
    np.testing.assert_allclose(back, pts)
    assert (frame, stamp_back) == ('map', stamp)


def test_path_headings_point_along_the_path():
    msg = msgs.path_from_points(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]]))
    np.testing.assert_allclose(msgs.thetas_from_path(msg), [0.0, math.pi / 2, math.pi / 2])


def test_non_finite_values_are_refused_both_ways():
    with pytest.raises(ValueError, match='non-finite'):
        msgs.path_from_points(np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError):
        msgs.odometry(0.0, 0.0, np.inf, 0.0, 0.0, 0.0, 0)
    bad = msgs.path_from_points(np.array([[0.0, 0.0]]))
    bad.poses[0].pose.position.x = float('nan')
    with pytest.raises(ValueError, match='non-finite'):
        msgs.points_from_path(bad)
    odom = msgs.odometry(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)
    odom.twist.twist.linear.x = float('inf')
    with pytest.raises(ValueError):
        msgs.odometry_to_pose(odom)
    with pytest.raises(ValueError):
        msgs.diagnostic_array([{'name': 'x', 'values': {'v': float('nan')}}], 0)
    with pytest.raises(ValueError):
        msgs.diagnostic_array([{'name': 'x', 'values': {'v': np.float32('inf')}}], 0)


@settings(max_examples=30, deadline=None)
@given(finite, finite, st.floats(-3.0, 3.0), finite, finite, finite, st.integers(0, 2**50))
def test_odometry_roundtrip(x, y, theta, vx, vy, omega, stamp):
    msg = roundtrip(msgs.odometry(x, y, theta, vx, vy, omega, stamp, 'odom', 'base_link'))
    state = msgs.odometry_to_pose(msg)
    np.testing.assert_allclose(state[:6], (x, y, theta, vx, vy, omega), atol=1e-9)
    assert state.stamp_ns == stamp
    assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')


def test_occupancy_grid_keeps_row_col_layout_and_origin():
    data = np.array([[0, 100, -1], [50, 0, 0]], dtype=np.int8)
    msg = roundtrip(msgs.occupancy_grid(data, 2.0, (-1.0, 3.0), 'map', 7))
    assert (msg.info.width, msg.info.height) == (3, 2)
    grid = msgs.grid_from_occupancy(msg)
    np.testing.assert_array_equal(grid.data, data)
    assert (grid.resolution, grid.origin, grid.frame_id, grid.stamp_ns) == (
        2.0, (-1.0, 3.0), 'map', 7)
    with pytest.raises(ValueError, match='-1..100'):
        msgs.occupancy_grid(np.array([[101]]), 1.0)
    with pytest.raises(ValueError, match='resolution'):
        msgs.occupancy_grid(data, 0.0)


def test_multi_dof_trajectory_roundtrip_keeps_times_and_reference():
    t = np.array([0.0, 0.02, 0.5, 1.25])
    cols = [t, t * 2, -t, t / 4, t + 1, t - 1, t * 0.1]
    msg = roundtrip(msgs.multi_dof_joint_trajectory(*cols, reference_ns=3_000_000_123,
                                                    frame_id='map'))
    assert msgs.time_to_ns(msg.points[2].time_from_start) == 500_000_000
    back = msgs.se2_from_trajectory(msg)
    for got, want in zip(back[:7], cols, strict=True):
        np.testing.assert_allclose(got, want, atol=1e-9)
    assert (back.reference_ns, back.frame_id) == (3_000_000_123, 'map')
    with pytest.raises(ValueError, match='non-decreasing'):
        msgs.multi_dof_joint_trajectory(t[::-1], *cols[1:], reference_ns=0)
    with pytest.raises(ValueError, match='length'):
        msgs.multi_dof_joint_trajectory(t, t[:2], *cols[2:], reference_ns=0)


def test_diagnostic_array_roundtrip():
    statuses = [{'name': 'coverage', 'level': 'WARN', 'message': 'stale', 'hardware_id': 'r0',
                 'values': {'coverage_ratio': 0.25, 'covered': 3, 'done': True}}]
    back = msgs.statuses_from_diagnostic_array(roundtrip(msgs.diagnostic_array(statuses, 9)))
    assert back[0]['level'] == 1 and back[0]['message'] == 'stale'
    assert back[0]['values'] == {'coverage_ratio': '0.25', 'covered': '3', 'done': 'True'}
    with pytest.raises(ValueError, match='level'):
        msgs.diagnostic_array([{'name': 'x', 'level': 7}], 0)


def test_time_messages_split_seconds_and_nanoseconds():
    stamp = msgs.time_msg(12_345_678_901)
    assert (stamp.sec, stamp.nanosec) == (12, 345_678_901)
    assert msgs.time_to_ns(stamp) == 12_345_678_901
    with pytest.raises(ValueError):
        msgs.time_msg(-1)


frames = st.text(alphabet='abcdefghij_/', min_size=0, max_size=12)


def graph_samples(n, frame, joint, stamp):
    """Messages of the shapes the graph publishes, and the odd ones the fast encoder declines."""
    rng = np.random.default_rng(n + len(frame))
    t = np.cumsum(rng.uniform(0.0, 0.1, n))
    cols = [rng.normal(size=n) for _ in range(6)]
    sample = [msgs.multi_dof_joint_trajectory(t, *cols, reference_ns=stamp, frame_id=frame,
                                              joint_name=joint),
              msgs.path_from_points(rng.normal(size=(n, 2)), frame_id=frame, stamp_ns=stamp),
              msgs.odometry(*cols[0][:1].tolist() or [0.0], 1.0, 0.5, 0.1, 0.2, 0.3, stamp,
                            frame, joint, 0.01)]
    mixed = msgs.path_from_points(rng.normal(size=(n + 2, 2)), frame_id=frame)
    mixed.poses[-1].header.frame_id = frame + 'x'
    sample.append(mixed)
    odd = msgs.multi_dof_joint_trajectory(t, *cols, reference_ns=stamp)
    if n:
        odd.points[-1].accelerations.append(odd.points[-1].velocities[0])
    sample.append(odd)
    return sample


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 6), frames, frames, st.integers(0, 2**50))
def test_fast_cdr_matches_the_rosbags_serializer_byte_for_byte(n, frame, joint, stamp):
    # The fast encoder serves typestore messages, whichever backend is the default here.
    for msg in map(as_typestore, graph_samples(n, frame, joint, stamp)):
        assert isinstance(msg.__msgtype__, str)
        expected = bytes(msgs.TYPESTORE.serialize_cdr(msg, msgs.type_name(msg)))
        assert msgs.serialize_cdr(msg) == expected, msgs.type_name(msg)


@pytest.mark.skipif(msgs.BACKEND != 'ros', reason='the rosidl classes are not in use')
@settings(max_examples=20, deadline=None)
@given(st.integers(0, 6), frames, frames, st.integers(0, 2**50))
def test_rosidl_messages_serialize_as_rclpy_does_and_read_back_in_the_typestore(
        n, frame, joint, stamp):
    from rclpy.serialization import serialize_message
    for msg in graph_samples(n, frame, joint, stamp) + [
            msgs.occupancy_grid(np.array([[0, 100, -1]]), 2.0, (1.0, -1.0), frame, stamp),
            msgs.diagnostic_array([{'name': frame, 'level': 'ERROR', 'message': joint,
                                    'values': {'k': 0.5}}], stamp)]:
        name = msgs.type_name(msg)
        data, reference = msgs.serialize_cdr(msg), serialize_message(msg)
        # rclpy leaves CDR alignment padding uninitialised (bytes of earlier buffers show
        # through), so the bytes are compared after a typestore round trip, which zeroes it.
        back = msgs.deserialize_cdr(data, name)
        canonical = bytes(msgs.TYPESTORE.serialize_cdr(back, name))
        assert len(data) == len(reference) == len(canonical), name
        assert canonical == bytes(msgs.TYPESTORE.serialize_cdr(
            msgs.deserialize_cdr(reference, name), name)), name
        for (where, kind, value), (_, _, read) in zip(leaves(msg, name), leaves(back, name),
                                                      strict=True):
            if kind in ('byte', 'octet'):
                value = value[0]  # rosidl holds a byte as bytes of length 1
            np.testing.assert_array_equal(np.asarray(value), np.asarray(read), err_msg=where)


@pytest.mark.parametrize('name', [*msgs.GRAPH_TYPE_NAMES, 'geometry_msgs/msg/Quaternion',
                                  'nav_msgs/msg/MapMetaData', 'diagnostic_msgs/msg/KeyValue',
                                  'diagnostic_msgs/msg/DiagnosticStatus'])
def test_make_fills_zeros_in_every_backend(name):
    msg = msgs.make(name)
    assert msgs.type_name(msg) == name and isinstance(msg, msgs.msg_class(name))
    for where, kind, value in leaves(as_typestore(msg), name):
        if kind == 'string':
            assert value == '', where
        elif kind.endswith('[]'):
            assert not np.any(np.asarray(value)), where
        else:
            assert value == 0, where


def python_with_backend(code, backend=None):
    """Run code in a fresh interpreter with HILBERT_COVERAGE_MSGS set to backend (None: unset)."""
    env = {k: v for k, v in os.environ.items() if k != 'HILBERT_COVERAGE_MSGS'}
    if backend is not None:
        env['HILBERT_COVERAGE_MSGS'] = backend
    return subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                          timeout=120, check=False)


SWITCH = """
from hilbert_coverage_ros.runtime import msgs
top = lambda obj: (obj if isinstance(obj, type) else type(obj)).__module__.split('.')[0]
print(msgs.BACKEND, top(msgs.Path))
try:
    msgs.select_backend('ros')
except ValueError as exc:
    print('refused', exc)
else:
    built = msgs.path_from_points([[1.0, 2.0]])
    print(msgs.BACKEND, top(msgs.Path), top(built), top(msgs.make('nav_msgs/msg/Odometry')),
          top(msgs.Odometry), isinstance(built, msgs.Path))
    msgs.select_backend('rosbags')
    print(msgs.BACKEND, top(msgs.Path), top(msgs.path_from_points([[1.0, 2.0]])))
"""


# Makes rclpy unimportable in the child (importlib.util.find_spec then returns None).
NO_RCLPY = "import sys; sys.modules['rclpy'] = None\n"


@pytest.mark.skipif(not HAVE_RCLPY, reason='rclpy is not installed')
def test_select_backend_switches_every_class():
    run = python_with_backend(SWITCH)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == ['rosbags rosbags',
                                       'ros nav_msgs nav_msgs nav_msgs nav_msgs True',
                                       'rosbags rosbags rosbags']


def test_without_rclpy_the_ros_backend_is_refused():
    run = python_with_backend(NO_RCLPY + SWITCH)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == 'rosbags rosbags' and len(lines) == 2
    assert lines[1].startswith("refused backend 'ros': rclpy is not importable")
    run = python_with_backend(NO_RCLPY + 'import hilbert_coverage_ros.runtime.msgs', 'ros')
    assert run.returncode != 0
    assert 'ValueError: HILBERT_COVERAGE_MSGS=ros: rclpy is not importable' in run.stderr


def test_hilbert_coverage_msgs_forces_one_backend_and_is_checked_at_import():
    run = python_with_backend(SWITCH, 'rosbags')
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == 'rosbags rosbags'
    assert lines[1].startswith("refused backend 'ros': HILBERT_COVERAGE_MSGS=rosbags forces")
    run = python_with_backend('import hilbert_coverage_ros.runtime.msgs', 'rosidl')
    assert run.returncode != 0
    assert "ValueError: HILBERT_COVERAGE_MSGS='rosidl': expected one of ros, rosbags" in run.stderr
    with pytest.raises(ValueError, match='expected one of ros, rosbags'):
        msgs.select_backend('rosidl')
    msgs.select_backend(msgs.BACKEND)  # the backend in force is always accepted
