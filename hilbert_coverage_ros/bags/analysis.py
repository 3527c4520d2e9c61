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
Rosbag replay of a coverage run: path fidelity, coverage time and redundancy per robot and swarm.

One streaming pass over the needed topics in receive-time order (``bags.reader``), holding only
per-robot accumulators, so memory does not grow with the bag. Robots are the namespaces with an
``odom`` topic. Definitions (docs/design.md):

- plan in force: the latest ``waypoints`` of the robot received (bag timestamp) before a sample;
  samples before the first plan are skipped and counted (``samples_without_plan``);
- lateral deviation of a sample: distance from its position to the closest point of the plan's
  polyline (segments between consecutive waypoints; a one-waypoint plan is that point). Odometry
  positions are read in the plan's frame (``odom`` coincides with ``map`` in the simulation);
- visit: an entry into a free cell of the map (``/coverage/map`` in the bag or ``--map``), the
  start cell counting once, counted with the monitor's hysteresis (a change of cell counts once
  the position is ``entry_margin_m`` inside the new cell, core.visits); coverage time runs
  from a robot's (the swarm's) first odometry sample to its last first entry of a cell. A
  sample's time is its header stamp (when it was measured, as the coverage monitor counts it; on
  the embedded runtime it equals the bag's receive time, over DDS receive times lag it);
  messages are taken in receive order.
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
import re
from typing import Optional

from hilbert_coverage_ros.bags import decode
from hilbert_coverage_ros.bags.reader import BagError, BagStream
from hilbert_coverage_ros.bags.tracks import Trace, Track
from hilbert_coverage_ros.core import grid, metrics, visits
from hilbert_coverage_ros.graph import MAP_TOPIC
import numpy as np

# Robot topics, relative to the robot's namespace, and the one type each must have.
ROBOT_TOPICS = {'odom': decode.ODOMETRY, 'ground_truth': decode.ODOMETRY,
                'waypoints': decode.PATH}

FLUSH_SAMPLES = 4096  # samples buffered per track before the vectorised update
TRACE_PLANS = 256  # most plans kept per robot for plots


# --- visit counting: core.visits counts, core.metrics gives the figures ----------------------

class _Coverage:
    """Visits (entries into cells, `core.visits`) of all robots over a grid, for the swarm."""

    def __init__(self, world: grid.GridMap, entry_margin_m: float) -> None:
        self.world = world
        self.entry_margin_m = visits.entry_margin(entry_margin_m, world.resolution)
        self.counter = visits.VisitCounter(world.free_mask.size, time_dtype=np.int64)

    def figures(self, start_ns: Optional[int]) -> dict:
        """Return the swarm's coverage figures, its coverage time counted from start_ns."""
        return _visit_figures(self.counter, self.world.free_mask, start_ns)

    def point_keys(self, xy: np.ndarray) -> tuple:
        """Return the points' cell keys and which are inside by the margin (visits.point_keys)."""
        return visits.point_keys(xy, self.world.free_mask, self.world.resolution,
                                 self.world.origin, self.entry_margin_m)


class _RobotVisits:
    """One robot's entries into the free cells of a _Coverage (each one counts for the swarm)."""

    def __init__(self, coverage: _Coverage) -> None:
        self.coverage = coverage
        self.counter = visits.VisitCounter(coverage.counter.cells, time_dtype=np.int64)
        self.last_key = visits.NO_CELL

    def count(self, xy: np.ndarray, stamps: np.ndarray) -> None:
        """Count the entries of the next samples (positions xy, header stamps in ns)."""
        keys, inside = self.coverage.point_keys(xy)
        entering, self.last_key = visits.entries(keys, self.last_key, inside)
        keys, stamps = keys[entering], stamps[entering]
        self.coverage.counter.enter(keys, stamps)
        self.counter.enter(keys, stamps, check=False)  # checked by the swarm's counter

    def figures(self, start_ns: Optional[int]) -> dict:
        """Return the robot's coverage figures, its coverage time counted from start_ns."""
        return _visit_figures(self.counter, self.coverage.world.free_mask, start_ns)


def _visit_figures(counter: Optional[visits.VisitCounter] = None,
                   free_mask: Optional[np.ndarray] = None, start_ns: Optional[int] = None) -> dict:
    """
    Return the coverage figures of `counter`'s visits (`core.metrics`), time from start_ns.

    None where undefined: no map (counter None), no sample (start_ns None), nothing visited.
    """
    unique = counter.unique if counter is not None else 0
    out = {'coverage_ratio': None, 'redundancy': None, 'revisits_per_cell': None,
           'coverage_time_s': None, 'visits': counter.total if counter is not None else 0,
           'unique_cells': unique}
    if counter is None or start_ns is None:
        return out
    counts = counter.visits.reshape(free_mask.shape)
    if free_mask.any():
        out['coverage_ratio'] = float(metrics.coverage_ratio(counts, free_mask))
    if unique:
        # Times from the start as exact integers first: float64 ns since 1970 would round.
        since_ns = np.where(counts > 0, counter.first_entry.reshape(counts.shape) - start_ns, -1)
        out.update({'redundancy': float(metrics.redundancy(counts)),
                    'revisits_per_cell': float(metrics.revisits_per_unique_cell(counts)),
                    'coverage_time_s': float(metrics.coverage_time(since_ns)) * 1e-9})
    return out


# --- per robot ---------------------------------------------------------------------------------

class _Robot:
    """Everything accumulated for one robot namespace."""

    def __init__(self, name: str, coverage: Optional[_Coverage], keep_trace: bool) -> None:
        self.name = name
        self.has_odom = False
        self.odom = Track()
        self.truth: Optional[Track] = None
        self.plan: Optional[np.ndarray] = None
        self.plans = 0
        self.first_ns: Optional[int] = None
        self.last_ns: Optional[int] = None
        self.last_xy: Optional[np.ndarray] = None
        self.path_length = 0.0
        self.cells = None if coverage is None else _RobotVisits(coverage)
        self.odom_trace = Trace() if keep_trace else None
        self.truth_trace = Trace() if keep_trace else None
        self.plan_trace: Optional[list] = [] if keep_trace else None

    def add_plan(self, points: np.ndarray) -> None:
        self.flush()
        self.plan = points
        self.plans += 1
        if self.plan_trace is not None:
            self.plan_trace.append(points)
            if len(self.plan_trace) > TRACE_PLANS:
                self.plan_trace = self.plan_trace[::2]

    def flush(self) -> None:
        if self.odom.stamps:
            self._flush_odom()
        if self.truth is not None and self.truth.stamps:
            xy, _ = self.truth.take()
            self.truth.score(xy, self.plan)
            if self.truth_trace is not None:
                self.truth_trace.add(xy)

    def _flush_odom(self) -> None:
        xy, stamps = self.odom.take()
        if len(stamps) == 0:
            return
        self.odom.score(xy, self.plan)
        if self.first_ns is None:
            self.first_ns = int(stamps[0])
        self.last_ns = int(stamps[-1])
        path = xy if self.last_xy is None else np.vstack([self.last_xy, xy])
        self.path_length += float(np.hypot(*np.diff(path, axis=0).T).sum())
        self.last_xy = xy[-1:].copy()
        if self.odom_trace is not None:
            self.odom_trace.add(xy)
        if self.cells is not None:
            self.cells.count(xy, stamps)

    def summary(self) -> dict:
        self.flush()
        out = self.odom.summary('')
        out['odom_samples'] = out.pop('samples')
        out.update(_visit_figures() if self.cells is None else self.cells.figures(self.first_ns))
        out.update({
            'path_length_m': self.path_length,
            'duration_s': _seconds(self.last_ns, self.first_ns),
            'plans': self.plans,
            'replans': max(0, self.plans - 1),
        })
        if self.truth is not None:
            out.update(self.truth.summary('ground_truth_'))
        return out


def _seconds(end_ns: Optional[int], start_ns: Optional[int]) -> Optional[float]:
    if end_ns is None or start_ns is None:
        return None
    return (end_ns - start_ns) * 1e-9


# --- analysis ----------------------------------------------------------------------------------

def _robot_topic(topic: str) -> Optional[tuple]:
    """(namespace, role) of a robot topic such as ``/robot_0/odom``; None for other topics."""
    namespace, _, role = topic.rpartition('/')
    if role in ROBOT_TOPICS and topic.startswith('/'):
        return namespace, role
    return None


def _check_type(topic: str, msgtype: str, expected: str) -> None:
    if msgtype != expected:
        raise BagError(f'topic {topic} has message type {msgtype!r}, expected {expected}')


def robot_positions(bag: str, role: str = 'ground_truth') -> dict:
    """
    Return each robot's positions in a bag, {namespace: (N, 2) metres in receive order}.

    ``role`` is 'ground_truth' (where the simulator put the robot) or 'odom'; undecodable
    messages are skipped. Raises BagError for an unreadable bag or a topic of another type.
    """
    if role not in ('odom', 'ground_truth'):
        raise ValueError(f"role must be 'odom' or 'ground_truth', got {role!r}")
    raws: dict = {}

    def wanted(topic: str, msgtype: str) -> bool:
        found = _robot_topic(topic)
        if found is None or found[1] != role:
            return False
        _check_type(topic, msgtype, decode.ODOMETRY)
        return True

    for topic, _, _, raw in BagStream(Path(bag)).messages(wanted):
        raws.setdefault(_robot_topic(topic)[0], []).append(raw)
    return {namespace: decode.odometry_xy_batch(batch)[0] for namespace, batch in raws.items()}


@dataclass
class Analysis:
    """The outcome of analysing one bag (``as_dict`` is the ``--json`` document)."""

    bag: str
    partial: bool
    problems: list
    robots: dict
    swarm: dict
    map_source: Optional[str]
    world: Optional[grid.GridMap] = None
    traces: dict = field(default_factory=dict)
    visit_counts: Optional[np.ndarray] = None
    entry_margin_m: float = visits.DEFAULT_ENTRY_MARGIN_M

    def as_dict(self) -> dict:
        """Return the machine-readable result (the keys docs/design.md fixes first)."""
        return _finite({'partial': self.partial, 'robots': self.robots, 'swarm': self.swarm,
                        'bag': self.bag, 'map_source': self.map_source,
                        'entry_margin_m': self.entry_margin_m, 'problems': self.problems})


def _finite(value):
    """Replace non-finite floats by None, recursively, so the JSON stays standard."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _bag_map(path: Path) -> Optional[grid.GridMap]:
    """Read ahead to the first /coverage/map of the bag and decode it."""
    stream = BagStream(path)
    try:
        for _, _, _, raw in stream.messages(
                lambda t, m: t == MAP_TOPIC and m == decode.OCCUPANCY_GRID):
            try:
                return decode.map_from_occupancy(raw)
            except ValueError:
                continue
    except BagError:  # unreadable: the main pass reports it
        return None
    return None


def analyse(bag: str, world: Optional[grid.GridMap] = None, keep_traces: bool = False,
            map_source: Optional[str] = None,
            entry_margin_m: float = visits.DEFAULT_ENTRY_MARGIN_M) -> Analysis:
    """
    Analyse a bag in one streaming pass; ``world`` overrides the bag's /coverage/map.

    Visits count with hysteresis ``entry_margin_m`` (m; core.visits.point_keys, 0: none).

    Raises BagError when nothing can be analysed (unreadable bag, no robot odometry, a needed
    topic of an unexpected type); FileNotFoundError when the bag does not exist.
    """
    path = Path(bag)
    if not path.exists():
        raise FileNotFoundError(f'bag: no such file or directory: {bag}')
    if world is None:
        world = _bag_map(path)
        map_source = MAP_TOPIC if world is not None else None
    visits.entry_margin(entry_margin_m, 1.0)  # a bad margin is refused with or without a map
    coverage = _Coverage(world, entry_margin_m) if world is not None else None
    robots: dict = {}
    corrupt: dict = {}
    stream = BagStream(path)

    def robot(namespace: str) -> _Robot:
        if namespace not in robots:
            robots[namespace] = _Robot(namespace.lstrip('/') or '/', coverage, keep_traces)
        return robots[namespace]

    def wanted(topic: str, msgtype: str) -> bool:
        if topic == MAP_TOPIC:
            _check_type(topic, msgtype, decode.OCCUPANCY_GRID)
        found = _robot_topic(topic)
        if found is None:
            return False
        _check_type(topic, msgtype, ROBOT_TOPICS[found[1]])
        if found[1] == 'odom':
            robot(found[0]).has_odom = True
        return True

    flush_at = FLUSH_SAMPLES
    routes: dict = {}
    for topic, _, stamp, raw in stream.messages(wanted):
        route = routes.get(topic)
        if route is None:
            namespace, role = _robot_topic(topic)
            state = robot(namespace)
            if role == 'ground_truth' and state.truth is None:
                state.truth = Track()
            route = routes[topic] = (state, role)
        state, role = route
        if role == 'waypoints':
            try:
                state.add_plan(decode.path_points(raw))
            except ValueError:
                corrupt[topic] = corrupt.get(topic, 0) + 1
            continue
        track = state.odom if role == 'odom' else state.truth
        try:
            stamp_ns = decode.header_stamp_ns(raw, stamp)
        except ValueError:
            track.undecodable += 1
            continue
        track.raws.append(raw)
        track.stamps.append(stamp_ns)
        if len(track.stamps) >= flush_at:
            state.flush()

    with_odom = {ns: r for ns, r in robots.items() if r.has_odom}
    ordered = sorted(with_odom.values(), key=lambda r: natural_key(r.name))
    summaries = {r.name: r.summary() for r in ordered}
    for namespace, state in robots.items():  # summary() decoded every buffered sample
        for role, track in (('odom', state.odom), ('ground_truth', state.truth)):
            if track is not None and track.undecodable:
                corrupt[f'{namespace}/{role}'] = track.undecodable
    problems = list(stream.problems)
    problems += [f'{topic}: {n} undecodable message(s) skipped' for topic, n in corrupt.items()]
    if not any(r['odom_samples'] for r in summaries.values()):
        if problems:
            raise BagError(f'cannot analyse bag {bag}: {problems[-1]}')
        found = 'odom topics without messages' if with_odom else 'no <namespace>/odom topic'
        raise BagError(f'bag {bag} has no robot odometry ({found}; expected {decode.ODOMETRY})')
    swarm = _swarm_summary(list(with_odom.values()), coverage)
    traces = {}
    if keep_traces:
        traces = {r.name: (r.odom_trace.points(),
                           r.truth_trace.points() if r.truth is not None else None,
                           r.plan_trace) for r in with_odom.values()}
    return Analysis(bag=str(bag), partial=bool(problems), problems=problems, robots=summaries,
                    swarm=swarm, map_source=map_source, world=world, traces=traces,
                    visit_counts=None if coverage is None else coverage.counter.visits.copy(),
                    entry_margin_m=float(entry_margin_m))


def natural_key(name: str) -> list:
    """Sort key that puts robot_2 before robot_10."""
    return [int(part) if part.isdigit() else part for part in re.split(r'(\d+)', name)]


def _swarm_summary(robots: list, coverage: Optional[_Coverage]) -> dict:
    scored = sum(r.odom.scored for r in robots)
    starts = [r.first_ns for r in robots if r.first_ns is not None]
    return {
        'robots': len(robots),
        'mean_lateral_deviation_m':
            sum(r.odom.deviation_sum for r in robots) / scored if scored else None,
        'max_lateral_deviation_m': max(r.odom.deviation_max for r in robots) if scored else None,
        **(_visit_figures() if coverage is None else
           coverage.figures(min(starts) if starts else None)),
        'free_cells': None if coverage is None else int(coverage.world.free_mask.sum()),
    }


def ground_truth_tracks(bag: str) -> dict:
    """
    Return {robot namespace: (t (N,) s, xy (N, 2) m)} of every `<ns>/ground_truth` in a bag.

    Times are the messages' header stamps (sim time), sorted; for keep_apart.min_pairwise_distance.
    Undecodable messages are skipped.
    """
    samples: dict = {}
    stream = BagStream(Path(bag))
    for topic, _, time_ns, raw in stream.messages(
            lambda topic, _: topic.endswith('/ground_truth')):
        try:
            sample = (decode.header_stamp_ns(raw, time_ns) * 1e-9, *decode.odometry_xy(raw))
        except ValueError:
            continue
        samples.setdefault(topic.rpartition('/')[0], []).append(sample)
    tracks = {}
    for namespace, rows in sorted(samples.items(), key=lambda kv: natural_key(kv[0])):
        arr = np.array(sorted(rows), dtype=np.float64).reshape(-1, 3)
        tracks[namespace] = (arr[:, 0], arr[:, 1:])
    return tracks
