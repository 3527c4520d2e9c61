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

"""Tests for runtime.cdr: the fast encoder against rosbags, rosidl messages against rclpy."""

from cdr_roundtrip import as_typestore, leaves
from hilbert_coverage_ros.runtime import cdr, conversions, msgs
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest


frames = st.text(alphabet='abcdefghij_/', min_size=0, max_size=12)


def graph_samples(n, frame, joint, stamp):
    """Messages of the shapes the graph publishes, and the odd ones the fast encoder declines."""
    rng = np.random.default_rng(n + len(frame))
    t = np.cumsum(rng.uniform(0.0, 0.1, n))
    cols = [rng.normal(size=n) for _ in range(6)]
    sample = [conversions.multi_dof_joint_trajectory(t, *cols, reference_ns=stamp, frame_id=frame,
                                                     joint_name=joint),
              conversions.path_from_points(rng.normal(size=(n, 2)), frame_id=frame,
                                           stamp_ns=stamp),
              conversions.odometry(*cols[0][:1].tolist() or [0.0], 1.0, 0.5, 0.1, 0.2, 0.3, stamp,
                                   frame, joint, 0.01)]
    mixed = conversions.path_from_points(rng.normal(size=(n + 2, 2)), frame_id=frame)
    mixed.poses[-1].header.frame_id = frame + 'x'
    sample.append(mixed)
    odd = conversions.multi_dof_joint_trajectory(t, *cols, reference_ns=stamp)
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
        assert cdr.serialize_cdr(msg) == expected, msgs.type_name(msg)


@pytest.mark.skipif(msgs.BACKEND != 'ros', reason='the rosidl classes are not in use')
@settings(max_examples=20, deadline=None)
@given(st.integers(0, 6), frames, frames, st.integers(0, 2**50))
def test_rosidl_messages_serialize_as_rclpy_does_and_read_back_in_the_typestore(
        n, frame, joint, stamp):
    from rclpy.serialization import serialize_message
    for msg in graph_samples(n, frame, joint, stamp) + [
            conversions.occupancy_grid(np.array([[0, 100, -1]]), 2.0, (1.0, -1.0), frame, stamp),
            conversions.diagnostic_array([{'name': frame, 'level': 'ERROR', 'message': joint,
                                           'values': {'k': 0.5}}], stamp)]:
        name = msgs.type_name(msg)
        data, reference = cdr.serialize_cdr(msg), serialize_message(msg)
        # rclpy leaves CDR alignment padding uninitialised (bytes of earlier buffers show
        # through), so the bytes are compared after a typestore round trip, which zeroes it.
        back = cdr.deserialize_cdr(data, name)
        canonical = bytes(msgs.TYPESTORE.serialize_cdr(back, name))
        assert len(data) == len(reference) == len(canonical), name
        assert canonical == bytes(msgs.TYPESTORE.serialize_cdr(
            cdr.deserialize_cdr(reference, name), name)), name
        for (where, kind, value), (_, _, read) in zip(leaves(msg, name), leaves(back, name),
                                                      strict=True):
            if kind in ('byte', 'octet'):
                value = value[0]  # rosidl holds a byte as bytes of length 1
            np.testing.assert_array_equal(np.asarray(value), np.asarray(read), err_msg=where)
