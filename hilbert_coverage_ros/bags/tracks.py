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


"""Accumulators of one position source: lateral deviation from the plan in force, and a trace."""

from typing import Optional

from hilbert_coverage_ros.bags import decode
import numpy as np

DISTANCE_BLOCK = 1 << 18  # samples x segments evaluated at once (bounds the scratch memory)
TRACE_POINTS = 20000  # most executed positions kept per robot for plots


def distance_to_polyline(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """
    Lateral distance (m) of each point (N, 2) to the polyline through vertices (M, 2).

    The polyline is the chain of segments between consecutive vertices; the lateral distance of a
    point is its Euclidean distance to the closest point on any segment (a perpendicular foot, or a
    segment end). A single vertex is a degenerate polyline: the distance to that point.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    if len(vertices) == 0:
        raise ValueError('vertices: a plan needs at least one waypoint, got 0')
    starts = vertices[:-1] if len(vertices) > 1 else vertices
    spans = np.diff(vertices, axis=0) if len(vertices) > 1 else np.zeros((1, 2))
    span_sq = np.einsum('ij,ij->i', spans, spans)
    # A segment too short for 1 / length² to be finite (below 1.5e-154 m) counts as its start.
    inv_sq = np.divide(1.0, span_sq, out=np.zeros_like(span_sq),
                       where=span_sq > np.finfo(np.float64).tiny)
    out = np.empty(len(points))
    block = max(1, DISTANCE_BLOCK // len(starts))
    for lo in range(0, len(points), block):
        rel = points[lo:lo + block, None, :] - starts[None, :, :]  # (K, S, 2)
        along = np.clip(np.einsum('ksj,sj->ks', rel, spans) * inv_sq, 0.0, 1.0)
        off = rel - along[:, :, None] * spans[None, :, :]
        out[lo:lo + block] = np.sqrt(np.einsum('ksj,ksj->ks', off, off).min(axis=1))
    return out


class Trace:
    """A bounded, uniformly decimated copy of a stream of points (for plots)."""

    def __init__(self, cap: int = TRACE_POINTS) -> None:
        self.cap = cap
        self.stride = 1
        self.seen = 0
        self.parts: list = []
        self.size = 0

    def add(self, xy: np.ndarray) -> None:
        first = (-self.seen) % self.stride
        kept = xy[first::self.stride]
        self.seen += len(xy)
        self.parts.append(kept)
        self.size += len(kept)
        if self.size > self.cap:
            merged = np.concatenate(self.parts)[::2]
            self.parts, self.size, self.stride = [merged], len(merged), self.stride * 2

    def points(self) -> np.ndarray:
        return np.concatenate(self.parts) if self.parts else np.zeros((0, 2))


class Track:
    """Path fidelity of one position source (odom or ground truth) against the plan in force."""

    def __init__(self) -> None:
        self.raws: list = []  # CDR odometry messages not decoded yet
        self.stamps: list = []
        self.undecodable = 0
        self.samples = 0
        self.without_plan = 0
        self.deviation_sum = 0.0
        self.deviation_max = 0.0
        self.scored = 0

    def take(self) -> tuple:
        """Decode the buffer into (points (N, 2), times (N,) ns) and empty it."""
        xy, kept = decode.odometry_xy_batch(self.raws)
        stamps = np.array(self.stamps, np.int64)[kept]
        self.raws, self.stamps = [], []
        self.samples += len(stamps)
        self.undecodable += int(len(kept) - len(stamps))
        return xy, stamps

    def score(self, xy: np.ndarray, plan: Optional[np.ndarray]) -> None:
        if len(xy) == 0:
            return
        if plan is None or len(plan) == 0:
            self.without_plan += len(xy)
            return
        deviation = distance_to_polyline(xy, plan)
        self.deviation_sum += float(deviation.sum())
        self.deviation_max = max(self.deviation_max, float(deviation.max()))
        self.scored += len(xy)

    def summary(self, prefix: str) -> dict:
        scored = self.scored > 0
        return {
            f'{prefix}mean_lateral_deviation_m':
                self.deviation_sum / self.scored if scored else None,
            f'{prefix}max_lateral_deviation_m': self.deviation_max if scored else None,
            f'{prefix}samples': self.samples,
            f'{prefix}samples_without_plan': self.without_plan,
        }
