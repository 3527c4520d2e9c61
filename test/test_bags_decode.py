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


"""Tests of the CDR decoding of odometry positions against the rosbags typestore."""

import math
import struct

from bag_messages import NS, occupancy, odom, plan, TS
from hilbert_coverage_ros.bags import decode
from hypothesis import example, given, settings, strategies as st
import numpy as np
import pytest


@settings(max_examples=30, deadline=None)
@given(frame=st.text(max_size=12), child=st.text(max_size=12),
       x=st.floats(-1e6, 1e6), y=st.floats(-1e6, 1e6), little=st.booleans())
def test_odometry_fast_path_matches_typestore(frame, child, x, y, little):
    """Decoding at computed offsets agrees with the typestore for any frame ids and endianness."""
    raw = TS.serialize_cdr(odom(123 * NS + 7, x, y, frame, child), 'nav_msgs/msg/Odometry',
                           little_endian=little)
    msg = TS.deserialize_cdr(raw, 'nav_msgs/msg/Odometry')
    assert decode.odometry_xy(raw) == (msg.pose.pose.position.x, msg.pose.pose.position.y)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(['odom', 'map', 'o', '']),
                          st.sampled_from(['base_link', 'b', 'base_footprint']),
                          st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.booleans(),
                          st.sampled_from([None, 'cut', 'nan'])), max_size=12))
@example([('', 'base_footprint', 1.0, 2.0, True, None),  # one length, two layouts
          ('odom', 'base_link', 3.0, 4.0, True, None)])
def test_odometry_batch_decoding_matches_typestore(messages):
    """Batches of mixed layouts decode as the typestore does; bad messages are dropped."""
    raws, expected, kept = [], [], []
    for frame, child, x, y, little, damage in messages:
        msg = odom(5, x if damage != 'nan' else float('nan'), y, frame, child)
        raw = bytes(TS.serialize_cdr(msg, 'nav_msgs/msg/Odometry', little_endian=little))
        raws.append(raw[:40] if damage == 'cut' else raw)
        kept.append(damage is None)
        if damage is None:
            decoded = TS.deserialize_cdr(raw, 'nav_msgs/msg/Odometry').pose.pose.position
            expected.append((decoded.x, decoded.y))
    xy, mask = decode.odometry_xy_batch(raws)
    assert mask.tolist() == kept
    np.testing.assert_array_equal(xy, np.array(expected).reshape(-1, 2))


def test_odometry_fast_path_rejects_bad_bytes():
    """Truncated or non-CDR bytes raise ValueError, never struct.error."""
    raw = bytes(TS.serialize_cdr(odom(0, 1.0, 2.0), 'nav_msgs/msg/Odometry'))
    for bad in (raw[:30], b'\x07\x07' + raw[2:], raw[:12] + b'\xff\xff\xff\x7f' + raw[16:]):
        with pytest.raises(ValueError):
            decode.odometry_xy(bad)


def test_header_stamps_outside_the_int64_range_are_refused():
    """The receive time stands in for bytes that are not CDR; no stamp may leave 0..2**63-1."""
    raw = bytes(TS.serialize_cdr(odom(3 * NS + 4, 0.0, 0.0), 'nav_msgs/msg/Odometry'))
    assert decode.header_stamp_ns(raw, 99) == 3 * NS + 4
    assert decode.header_stamp_ns(b'\xff' * 20, 2**63 - 1) == decode.MAX_STAMP_NS
    for raw, default in ((b'\xff' * 20, 2**63), (b'', -1),
                         (TS.serialize_cdr(odom(-NS, 0.0, 0.0), 'nav_msgs/msg/Odometry'), 0)):
        with pytest.raises(ValueError, match='stamp'):
            decode.header_stamp_ns(bytes(raw), default)


def test_damaged_plans_and_maps_raise_value_error_only():
    """What the typestore cannot read (SerdeError, struct and UTF-8 errors) is a ValueError."""
    path = bytes(TS.serialize_cdr(plan(NS, [(0.0, 0.0), (1.0, 2.0)]), decode.PATH))
    grid_msg = bytes(TS.serialize_cdr(occupancy(NS, np.ones((2, 3), bool), 0.5, (12.25, 0.0)),
                                      decode.OCCUPANCY_GRID))
    assert decode.path_points(path).tolist() == [[0.0, 0.0], [1.0, 2.0]]
    assert decode.map_from_occupancy(grid_msg).free_mask.shape == (2, 3)
    frame_at = path.index(b'map')
    bad_text = path[:frame_at] + b'\xff\xfe\xfd' + path[frame_at + 3:]
    origin_at = grid_msg.index(struct.pack('<d', 12.25))
    nan_origin = grid_msg[:origin_at] + struct.pack('<d', math.nan) + grid_msg[origin_at + 8:]
    for decoder, raw in ((decode.path_points, b'\x00\x07' + path[2:]),
                         (decode.path_points, bad_text), (decode.path_points, path[:30]),
                         (decode.map_from_occupancy, grid_msg[:40]),
                         (decode.map_from_occupancy, nan_origin)):
        with pytest.raises(ValueError):
            decoder(raw)
