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


"""Tests of the lateral distance of positions to a plan polyline."""

from hilbert_coverage_ros.bags import tracks
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest


def test_distance_to_polyline_cases():
    """Perpendicular feet, segment ends and a single-waypoint plan."""
    corner = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    points = np.array([[1.0, 0.3], [-1.0, 0.0], [2.5, 1.0], [3.0, 3.0], [1.0, 1.0]])
    expected = [0.3, 1.0, 0.5, np.hypot(1.0, 1.0), 1.0]
    np.testing.assert_allclose(tracks.distance_to_polyline(points, corner), expected)
    np.testing.assert_allclose(
        tracks.distance_to_polyline(points, np.array([[1.0, 1.0]])),
        np.hypot(points[:, 0] - 1.0, points[:, 1] - 1.0))
    with pytest.raises(ValueError):
        tracks.distance_to_polyline(points, np.zeros((0, 2)))
    # A segment so short that 1 / length² overflows (found by hypothesis): a point, not NaN.
    tiny = np.array([[0.0, 5.333272120481618e-157], [0.0, 0.0]])
    assert tracks.distance_to_polyline(tiny[:1], tiny).tolist() == [0.0]


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=1, max_size=6),
       st.tuples(st.floats(-10, 10), st.floats(-10, 10)))
def test_distance_to_polyline_is_closest_sampled_point(vertices, point):
    """The distance is a lower bound of, and close to, the distance to a dense sampling."""
    vertices = np.array(vertices)
    dense = [vertices[:1]] + [a + np.linspace(0, 1, 401)[:, None] * (b - a)
                              for a, b in zip(vertices[:-1], vertices[1:], strict=False)]
    brute = np.hypot(*(np.concatenate(dense) - np.array(point)).T).min()
    got = tracks.distance_to_polyline(np.array([point]), vertices)[0]
    assert got <= brute + 1e-9
    assert got >= brute - 30.0 / 400
