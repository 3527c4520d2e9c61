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

"""Tests for runtime.msgs: backends, class lookup, builders with defaults."""

import importlib.util
import os
import subprocess
import sys

from cdr_roundtrip import as_typestore, leaves, roundtrip
from hilbert_coverage_ros.runtime import conversions, msgs
import numpy as np
import pytest

HAVE_RCLPY = importlib.util.find_spec('rclpy') is not None


def test_make_fills_defaults_recursively_and_rejects_unknown_fields():
    odom = msgs.make('nav_msgs/msg/Odometry', child_frame_id='base_link')
    assert odom.child_frame_id == 'base_link'
    assert odom.header.frame_id == '' and odom.pose.pose.orientation.w == 0.0
    assert np.asarray(odom.pose.covariance).shape == (36,)
    path = msgs.make('nav_msgs/msg/Path',
                     poses=[conversions.pose_stamped(1.0, 2.0, 0.0, 'map', 3)])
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
from hilbert_coverage_ros.runtime import conversions, msgs
top = lambda obj: (obj if isinstance(obj, type) else type(obj)).__module__.split('.')[0]
print(msgs.BACKEND, top(msgs.Path))
try:
    msgs.select_backend('ros')
except ValueError as exc:
    print('refused', exc)
else:
    built = conversions.path_from_points([[1.0, 2.0]])
    print(msgs.BACKEND, top(msgs.Path), top(built), top(msgs.make('nav_msgs/msg/Odometry')),
          top(msgs.Odometry), isinstance(built, msgs.Path))
    msgs.select_backend('rosbags')
    print(msgs.BACKEND, top(msgs.Path), top(conversions.path_from_points([[1.0, 2.0]])))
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
