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

"""Tests of the rosbag replay analysis on small bags written here by rosbags (MCAP, sqlite3)."""

import json
from pathlib import Path
import subprocess
import sys

import tempfile

from hilbert_coverage_ros import fidelity
from hilbert_coverage_ros.core import grid
from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.core.coverage_tracking import CoverageTracker
from hypothesis import example, given, settings, strategies as st
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
STORAGES = [StoragePlugin.MCAP, StoragePlugin.SQLITE3]
NS = 1_000_000_000
DT = 20_000_000  # 50 Hz odometry


def _header(t_ns: int, frame: str):
    return T['std_msgs/msg/Header'](
        stamp=T['builtin_interfaces/msg/Time'](sec=t_ns // NS, nanosec=t_ns % NS), frame_id=frame)


def _pose(x: float, y: float):
    return T['geometry_msgs/msg/Pose'](
        position=T['geometry_msgs/msg/Point'](x=x, y=y, z=0.0),
        orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0))


def odom(t_ns: int, x: float, y: float, frame: str = 'odom', child: str = 'base_link'):
    """Build a nav_msgs/Odometry at (x, y)."""
    zero = T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
    return T['nav_msgs/msg/Odometry'](
        header=_header(t_ns, frame), child_frame_id=child,
        pose=T['geometry_msgs/msg/PoseWithCovariance'](
            pose=_pose(x, y), covariance=np.zeros(36)),
        twist=T['geometry_msgs/msg/TwistWithCovariance'](
            twist=T['geometry_msgs/msg/Twist'](linear=zero, angular=zero),
            covariance=np.zeros(36)))


def plan(t_ns: int, points) -> object:
    """Build a nav_msgs/Path of waypoints (x, y) in frame map."""
    poses = [T['geometry_msgs/msg/PoseStamped'](header=_header(t_ns, 'map'), pose=_pose(x, y))
             for x, y in points]
    return T['nav_msgs/msg/Path'](header=_header(t_ns, 'map'), poses=poses)


def occupancy(t_ns: int, free_mask: np.ndarray, resolution: float, origin=(0.0, 0.0)):
    """Build a nav_msgs/OccupancyGrid: 0 free, 100 obstacle, row 0 at the origin."""
    height, width = free_mask.shape
    info = T['nav_msgs/msg/MapMetaData'](
        map_load_time=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), resolution=resolution,
        width=width, height=height, origin=_pose(*origin))
    data = np.where(free_mask, 0, 100).astype(np.int8).ravel()
    return T['nav_msgs/msg/OccupancyGrid'](header=_header(t_ns, 'map'), info=info, data=data)


TYPES = {'odom': 'nav_msgs/msg/Odometry', 'ground_truth': 'nav_msgs/msg/Odometry',
         'waypoints': 'nav_msgs/msg/Path', 'map': 'nav_msgs/msg/OccupancyGrid'}


def write_bag(path: Path, storage, messages: list, custom: dict = None) -> Path:
    """
    Write (topic, t_ns, msg) messages, in time order, to a rosbag2 bag at path.

    ``custom`` maps topic -> (msgtype, msgdef, raw) for messages of a type unknown to the store.
    """
    with Writer(path, version=9, storage_plugin=storage) as writer:
        conns = {}
        for topic, _, msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=TS)
        for topic, (msgtype, msgdef, _) in (custom or {}).items():
            conns[topic] = writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01='RIHS01_'
                                                 + '0' * 64)
        for topic, t_ns, msg in sorted(messages, key=lambda m: m[1]):
            writer.write(conns[topic], t_ns, TS.serialize_cdr(msg, msg.__msgtype__))
        for topic, (_, _, raw) in (custom or {}).items():
            writer.write(conns[topic], 1, raw)
    return path


def line_run(robot: str, points: np.ndarray, start_ns: int = 0, topic: str = 'odom') -> list:
    """Odometry messages at 50 Hz through the given positions."""
    return [(f'/{robot}/{topic}', start_ns + i * DT, odom(start_ns + i * DT, float(x), float(y)))
            for i, (x, y) in enumerate(points)]


def run_cli(argv: list, capsys) -> tuple:
    """Run the CLI in-process; return (exit code, stdout, stderr lines)."""
    code = fidelity.main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, [line for line in out.err.splitlines() if line]


# --- decoding ----------------------------------------------------------------------------------

@settings(max_examples=30, deadline=None)
@given(frame=st.text(max_size=12), child=st.text(max_size=12),
       x=st.floats(-1e6, 1e6), y=st.floats(-1e6, 1e6), little=st.booleans())
def test_odometry_fast_path_matches_typestore(frame, child, x, y, little):
    """Decoding at computed offsets agrees with the typestore for any frame ids and endianness."""
    raw = TS.serialize_cdr(odom(123 * NS + 7, x, y, frame, child), 'nav_msgs/msg/Odometry',
                           little_endian=little)
    msg = TS.deserialize_cdr(raw, 'nav_msgs/msg/Odometry')
    assert fidelity.odometry_xy(raw) == (msg.pose.pose.position.x, msg.pose.pose.position.y)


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
    xy, mask = fidelity.odometry_xy_batch(raws)
    assert mask.tolist() == kept
    np.testing.assert_array_equal(xy, np.array(expected).reshape(-1, 2))


def test_odometry_fast_path_rejects_bad_bytes():
    """Truncated or non-CDR bytes raise ValueError, never struct.error."""
    raw = bytes(TS.serialize_cdr(odom(0, 1.0, 2.0), 'nav_msgs/msg/Odometry'))
    for bad in (raw[:30], b'\x07\x07' + raw[2:], raw[:12] + b'\xff\xff\xff\x7f' + raw[16:]):
        with pytest.raises(ValueError):
            fidelity.odometry_xy(bad)


def test_distance_to_polyline_cases():
    """Perpendicular feet, segment ends and a single-waypoint plan."""
    corner = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    points = np.array([[1.0, 0.3], [-1.0, 0.0], [2.5, 1.0], [3.0, 3.0], [1.0, 1.0]])
    expected = [0.3, 1.0, 0.5, np.hypot(1.0, 1.0), 1.0]
    np.testing.assert_allclose(fidelity.distance_to_polyline(points, corner), expected)
    np.testing.assert_allclose(
        fidelity.distance_to_polyline(points, np.array([[1.0, 1.0]])),
        np.hypot(points[:, 0] - 1.0, points[:, 1] - 1.0))
    with pytest.raises(ValueError):
        fidelity.distance_to_polyline(points, np.zeros((0, 2)))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=1, max_size=6),
       st.tuples(st.floats(-10, 10), st.floats(-10, 10)))
def test_distance_to_polyline_is_closest_sampled_point(vertices, point):
    """The distance is a lower bound of, and close to, the distance to a dense sampling."""
    vertices = np.array(vertices)
    dense = [vertices[:1]] + [a + np.linspace(0, 1, 401)[:, None] * (b - a)
                              for a, b in zip(vertices[:-1], vertices[1:], strict=False)]
    brute = np.hypot(*(np.concatenate(dense) - np.array(point)).T).min()
    got = fidelity.distance_to_polyline(np.array([point]), vertices)[0]
    assert got <= brute + 1e-9
    assert got >= brute - 30.0 / 400


# --- metrics on written bags -------------------------------------------------------------------

@pytest.mark.parametrize('storage', STORAGES)
def test_known_lateral_offset_recovered(tmp_path, storage):
    """A robot driving 0.25 m beside an L-shaped plan gives mean and max 0.25 m within 1 mm."""
    offset = 0.25
    leg = np.linspace(0.0, 4.0, 120)
    track = np.concatenate([np.column_stack([leg, np.full_like(leg, -offset)]),
                            np.column_stack([np.full_like(leg, 4.0 + offset), leg])])
    messages = [('/robot_0/waypoints', 0, plan(0, [(0, 0), (4, 0), (4, 4)]))]
    messages += line_run('robot_0', track, start_ns=DT)
    bag = write_bag(tmp_path / 'bag', storage, messages)
    result = fidelity.analyse(str(bag))
    r = result.robots['robot_0']
    assert not result.partial
    assert abs(r['mean_lateral_deviation_m'] - offset) < 1e-3
    assert abs(r['max_lateral_deviation_m'] - offset) < 1e-3
    assert r['samples_without_plan'] == 0
    assert r['odom_samples'] == len(track)
    assert r['path_length_m'] == pytest.approx(np.hypot(*np.diff(track, axis=0).T).sum())


@pytest.mark.parametrize('storage', STORAGES)
def test_plan_replaced_mid_run_is_honoured_from_arrival(tmp_path, storage):
    """Samples use the latest plan received before them; samples before any plan are skipped."""
    track = np.column_stack([np.linspace(0, 5, 100), np.zeros(100)])  # along y = 0
    first_plan_ns, replan_ns = 10 * DT + DT // 2, 60 * DT + DT // 2
    messages = line_run('robot_0', track)
    messages += [('/robot_0/waypoints', first_plan_ns, plan(first_plan_ns, [(0, 0), (5, 0)])),
                 ('/robot_0/waypoints', replan_ns, plan(replan_ns, [(0, 1.5), (5, 1.5)]))]
    result = fidelity.analyse(str(write_bag(tmp_path / 'bag', storage, messages)))
    r = result.robots['robot_0']
    # samples 0..10 precede the first plan, 11..60 follow plan 1 (on it), 61..99 plan 2 (1.5 m)
    assert r['samples_without_plan'] == 11
    assert r['mean_lateral_deviation_m'] == pytest.approx(1.5 * 39 / 89, abs=1e-9)
    assert r['max_lateral_deviation_m'] == pytest.approx(1.5)
    assert r['replans'] == 1


def _cell_path(cells: list, dwell: int, resolution: float) -> np.ndarray:
    """Positions dwelling `dwell` samples at each cell's centre, in order."""
    return np.repeat((np.array(cells, float) + 0.5) * resolution, dwell, axis=0)


@pytest.mark.parametrize('storage', STORAGES)
def test_coverage_time_and_redundancy_match_hand_counts(tmp_path, storage):
    """Visits are cell entries; coverage time runs from the first sample to the last new cell."""
    resolution, dwell = 2.0, 5
    free = np.ones((2, 3), bool)
    free[1, 2] = False  # obstacle at x=2, y=1: 5 free cells
    # robot_0: (0,0) (1,0) (0,0) (1,0) (2,0): 5 visits of 3 cells, new cells at samples 0, 5, 20
    cells_0 = [(0, 0), (1, 0), (0, 0), (1, 0), (2, 0)]
    # robot_1 starts 3 samples later: (0,1) (1,1) (1,0): 3 visits of 3 cells, last new at 10
    cells_1 = [(0, 1), (1, 1), (1, 0)]
    messages = [('/coverage/map', 0, occupancy(0, free, resolution))]
    messages += line_run('robot_0', _cell_path(cells_0, dwell, resolution), start_ns=DT)
    messages += line_run('robot_1', _cell_path(cells_1, dwell, resolution), start_ns=4 * DT)
    result = fidelity.analyse(str(write_bag(tmp_path / 'bag', storage, messages)))
    r0, r1, swarm = result.robots['robot_0'], result.robots['robot_1'], result.swarm
    assert (r0['visits'], r0['unique_cells'], r0['redundancy']) == (5, 3, pytest.approx(5 / 3))
    assert r0['revisits_per_cell'] == pytest.approx(2 / 3)
    assert r0['coverage_time_s'] == pytest.approx(20 * DT / NS)
    assert r0['coverage_ratio'] == pytest.approx(3 / 5)
    assert (r1['visits'], r1['redundancy']) == (3, pytest.approx(1.0))
    assert r1['coverage_time_s'] == pytest.approx(10 * DT / NS)
    # swarm: 8 visits of 5 cells; every free cell first entered by t = 1 + 20 samples (robot_0's
    # (2,0)); robot_1's (1,1) at 4 + 5 samples is earlier. From the first sample (1 sample in).
    assert swarm['coverage_ratio'] == pytest.approx(1.0)
    assert swarm['redundancy'] == pytest.approx(8 / 5)
    assert swarm['coverage_time_s'] == pytest.approx(20 * DT / NS)
    assert result.robots['robot_0']['mean_lateral_deviation_m'] is None  # no plan in the bag


@settings(max_examples=10, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 1), st.integers(0, 4), st.integers(1, 3)),
                min_size=1, max_size=20))
def test_visits_agree_with_the_coverage_monitor_tracker(moves):
    """Random walks (leaving the map, hitting the obstacle) count as coverage_tracking counts."""
    free = np.ones((3, 4), bool)
    free[1, 1] = False
    cells = {0: np.array([0, 0]), 1: np.array([3, 2])}
    tracker = CoverageTracker(free, robots=2)
    messages, t_ns = [], 0
    for robot, action, dwell in moves:
        cells[robot] = np.clip(cells[robot] + grid.ACTION_DELTAS[action], -1, 4)
        for _ in range(dwell):
            t_ns += DT
            x, y = (cells[robot] + 0.5) * 0.5 + 0.01 * np.sin(t_ns)  # 0.5 m cells, jitter
            messages.append((f'/robot_{robot}/odom', t_ns, odom(t_ns, float(x), float(y))))
            tracker.observe(robot, grid.point_to_cell(np.array([[x, y]]), 0.5)[0], t_ns / NS)
    messages.append(('/coverage/map', 0, occupancy(0, free, 0.5)))
    with tempfile.TemporaryDirectory() as tmp:
        result = fidelity.analyse(str(write_bag(Path(tmp) / 'b', StoragePlugin.MCAP, messages)))
    expected = tracker.stats()
    swarm = result.swarm
    assert (swarm['visits'], swarm['unique_cells']) == (expected.visits, expected.unique_cells)
    assert swarm['coverage_ratio'] == pytest.approx(expected.coverage_ratio)
    if expected.unique_cells:
        assert swarm['coverage_time_s'] == pytest.approx(expected.coverage_time_s, abs=1e-9)
        assert swarm['redundancy'] == pytest.approx(expected.redundancy)
    else:  # nothing covered: undefined here, where the monitor publishes 0
        assert swarm['coverage_time_s'] is None and swarm['redundancy'] is None
    for name, robot in result.robots.items():
        assert robot['visits'] == expected.robot_visits[int(name[-1])]


def test_map_file_overrides_the_bag(tmp_path):
    """--map FILE (nav2 YAML) gives the geometry when the bag has no /coverage/map."""
    free = np.ones((2, 4), bool)
    free[0, 3] = False
    map_files.save_map(grid.GridMap(free, np.zeros_like(free), resolution=0.5),
                       tmp_path / 'm.yaml')
    track = _cell_path([(0, 0), (1, 0), (2, 0), (3, 0)], 3, 0.5)
    bag = write_bag(tmp_path / 'bag', StoragePlugin.SQLITE3, line_run('robot_0', track))
    assert fidelity.analyse(str(bag)).swarm['coverage_ratio'] is None
    result = fidelity.analyse(str(bag), world=map_files.load_map(tmp_path / 'm.yaml'))
    assert result.swarm['coverage_ratio'] == pytest.approx(3 / 7)
    assert result.robots['robot_0']['coverage_time_s'] == pytest.approx(6 * DT / NS)


def test_ground_truth_is_scored_separately(tmp_path):
    """Ground truth gets its own deviation keys; odometry keys stay those of odom."""
    track = np.column_stack([np.linspace(0, 3, 50), np.full(50, 0.1)])
    messages = [('/robot_0/waypoints', 0, plan(0, [(0, 0), (3, 0)]))]
    messages += line_run('robot_0', track, start_ns=DT)
    messages += line_run('robot_0', track * [1, 0.5], start_ns=DT + 1, topic='ground_truth')
    r = fidelity.analyse(str(write_bag(tmp_path / 'b', StoragePlugin.MCAP, messages)))
    r = r.robots['robot_0']
    assert r['mean_lateral_deviation_m'] == pytest.approx(0.1)
    assert r['ground_truth_mean_lateral_deviation_m'] == pytest.approx(0.05)
    assert r['ground_truth_samples'] == 50


def test_robot_positions_reads_each_robots_ground_truth_or_odometry(tmp_path):
    track = np.column_stack([np.linspace(0, 3, 50), np.full(50, 0.1)])
    messages = line_run('robot_0', track) + line_run('robot_1', track * 2, topic='ground_truth')
    messages += line_run('robot_0', track + 1, start_ns=1, topic='ground_truth')
    bag = str(write_bag(tmp_path / 'b', StoragePlugin.MCAP, messages))
    truth = fidelity.robot_positions(bag)
    assert sorted(truth) == ['/robot_0', '/robot_1']
    assert np.allclose(truth['/robot_0'], track + 1) and np.allclose(truth['/robot_1'], track * 2)
    assert list(fidelity.robot_positions(bag, 'odom')) == ['/robot_0']
    with pytest.raises(ValueError, match='role'):
        fidelity.robot_positions(bag, 'waypoints')


# --- robustness and CLI ------------------------------------------------------------------------

def _long_bag(tmp_path: Path, storage, samples: int = 4000) -> Path:
    """Write a bag of several MCAP chunks (rosbags closes a chunk at 1 MiB)."""
    track = np.column_stack([np.linspace(0, 10, samples), np.full(samples, 0.2)])
    messages = [('/robot_0/waypoints', 0, plan(0, [(0, 0), (10, 0)]))]
    return write_bag(tmp_path / 'long', storage, messages + line_run('robot_0', track, DT))


def test_truncated_mcap_gives_a_partial_result(tmp_path, capsys):
    """An MCAP cut mid-stream (no summary, no footer) still yields the chunks before the cut."""
    bag = _long_bag(tmp_path, StoragePlugin.MCAP)
    mcap = next(bag.glob('*.mcap'))
    mcap.write_bytes(mcap.read_bytes()[:int(mcap.stat().st_size * 0.6)])
    code, out, err = run_cli([bag, '--json'], capsys)
    doc = json.loads(out)
    assert code == 0 and doc['partial'] is True
    r = doc['robots']['robot_0']
    assert 0 < r['odom_samples'] < 4000
    assert r['mean_lateral_deviation_m'] == pytest.approx(0.2)
    assert len(err) == 1 and 'partial' in err[0]


def test_mcap_without_metadata_yaml_is_salvaged(tmp_path):
    """A recorder killed before writing metadata.yaml leaves a readable .mcap: partial result."""
    bag = _long_bag(tmp_path, StoragePlugin.MCAP, samples=200)
    (bag / 'metadata.yaml').unlink()
    result = fidelity.analyse(str(bag))
    assert result.partial and result.robots['robot_0']['odom_samples'] == 200


@pytest.mark.parametrize('storage', STORAGES)
@pytest.mark.parametrize('keep', [0.0, 0.02, 0.5])
def test_truncated_bag_never_tracebacks(tmp_path, capsys, storage, keep):
    """Any cut gives exit 2 with one stderr line, or a partial result."""
    bag = _long_bag(tmp_path, storage, samples=1600)
    data = next(p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3'))
    data.write_bytes(data.read_bytes()[:int(data.stat().st_size * keep)])
    code, out, err = run_cli([bag, '--json'], capsys)
    assert len(err) == 1
    if code == 0:
        assert json.loads(out)['partial'] is True
    else:
        assert code == 2 and err[0].startswith('fidelity: error:') and out == ''


@pytest.mark.parametrize('storage', STORAGES)
def test_corrupted_bytes_never_traceback(tmp_path, capsys, storage):
    """Overwritten bytes in the middle of the file: an error line or a partial result."""
    bag = _long_bag(tmp_path, storage, samples=1600)
    data = next(p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3'))
    raw = bytearray(data.read_bytes())
    rng = np.random.default_rng(3)
    for at in rng.integers(len(raw) // 4, len(raw), size=40):
        raw[at:at + 16] = rng.integers(0, 256, 16, dtype=np.uint8).tobytes()
    data.write_bytes(bytes(raw))
    code, out, err = run_cli([bag, '--json'], capsys)
    assert code in (0, 2)
    if code == 2:
        assert len(err) == 1 and out == ''
    else:
        assert isinstance(json.loads(out)['partial'], bool)


def test_corrupted_odometry_payloads_are_skipped_and_marked(tmp_path):
    """A message whose bytes do not decode is counted, skipped, and makes the result partial."""
    bag = tmp_path / 'bag'
    good = TS.serialize_cdr(odom(0, 1.0, 0.0), 'nav_msgs/msg/Odometry')
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection('/robot_0/odom', 'nav_msgs/msg/Odometry', typestore=TS)
        writer.write(conn, 1, good)
        writer.write(conn, 2, good[:20])
    result = fidelity.analyse(str(bag))
    assert result.partial and result.robots['robot_0']['odom_samples'] == 1
    assert any('undecodable' in p for p in result.problems)


@pytest.mark.parametrize('storage', STORAGES)
def test_bag_without_robot_topics_is_an_error(tmp_path, capsys, storage):
    """No <namespace>/odom topic: one clear line, exit 2."""
    bag = write_bag(tmp_path / 'bag', storage, [('/chatter/waypoints', 1, plan(1, [(0, 0)]))])
    code, out, err = run_cli([bag], capsys)
    assert code == 2 and out == '' and len(err) == 1 and 'no <namespace>/odom' in err[0]
    with Writer(tmp_path / 'empty', version=9, storage_plugin=storage) as writer:
        writer.add_connection('/robot_0/odom', 'nav_msgs/msg/Odometry', typestore=TS)
    code, out, err = run_cli([tmp_path / 'empty'], capsys)
    assert code == 2 and len(err) == 1 and 'without messages' in err[0]


CUSTOM_DEF = 'float64 a\nstring note\n'


@pytest.mark.parametrize('storage', STORAGES)
def test_unknown_message_type_on_odom_is_an_error(tmp_path, capsys, storage):
    """An odom topic of a type the analysis does not know: one line naming it, exit 2."""
    custom = {'/robot_0/odom': ('acme_msgs/msg/Blob', CUSTOM_DEF, b'\x00\x01\x00\x00' + bytes(16))}
    bag = write_bag(tmp_path / 'bag', storage, [], custom=custom)
    code, out, err = run_cli([bag], capsys)
    assert code == 2 and len(err) == 1 and 'acme_msgs/msg/Blob' in err[0]


def test_unknown_message_type_on_another_topic_is_ignored(tmp_path):
    """Topics the analysis does not need may carry any type."""
    track = np.column_stack([np.linspace(0, 1, 20), np.zeros(20)])
    custom = {'/robot_0/blob': ('acme_msgs/msg/Blob', CUSTOM_DEF, b'\x00\x01\x00\x00' + bytes(16))}
    bag = write_bag(tmp_path / 'bag', StoragePlugin.MCAP, line_run('robot_0', track), custom)
    result = fidelity.analyse(str(bag))
    assert not result.partial and result.robots['robot_0']['odom_samples'] == 20


def test_cli_json_table_and_plots(tmp_path, capsys):
    """--json has DESIGN.md's keys, the default is a table, --plot writes PNGs."""
    free = np.ones((2, 2), bool)
    track = _cell_path([(0, 0), (1, 0), (1, 1)], 10, 1.0)
    messages = [('/coverage/map', 0, occupancy(0, free, 1.0)),
                ('/robot_0/waypoints', 0, plan(0, [(0.5, 0.5), (1.5, 0.5), (1.5, 1.5)]))]
    bag = write_bag(tmp_path / 'bag', StoragePlugin.MCAP, messages + line_run('robot_0', track))
    code, out, err = run_cli([bag, '--json', '--plot', tmp_path / 'png'], capsys)
    doc = json.loads(out)
    assert code == 0 and err == []
    assert doc['partial'] is False
    assert {'mean_lateral_deviation_m', 'max_lateral_deviation_m', 'coverage_time_s',
            'path_length_m', 'replans'} <= set(doc['robots']['robot_0'])
    assert {'coverage_ratio', 'redundancy', 'coverage_time_s'} <= set(doc['swarm'])
    assert doc['swarm']['coverage_ratio'] == pytest.approx(0.75)
    pngs = sorted(p.name for p in (tmp_path / 'png').iterdir())
    assert pngs == ['coverage_heatmap.png', 'robot_0_path.png']
    assert all((tmp_path / 'png' / p).read_bytes()[:4] == b'\x89PNG' for p in pngs)
    code, out, err = run_cli([bag], capsys)
    assert code == 0 and 'robot_0' in out and 'swarm' in out


def test_cli_missing_bag_and_module_entry(tmp_path, capsys):
    """A missing path exits 2 with one line; ``python -m`` runs the same CLI."""
    code, out, err = run_cli([tmp_path / 'nope'], capsys)
    assert code == 2 and len(err) == 1 and 'nope' in err[0]
    done = subprocess.run([sys.executable, '-m', 'hilbert_coverage_ros.fidelity', '--help'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and '--plot' in done.stdout


def test_bag_recorded_from_the_sim_graph_agrees_with_the_coverage_monitor(tmp_path):
    """A SimBagRecorder bag of the real coverage monitor: fidelity's coverage is the monitor's."""
    from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorNode
    from hilbert_coverage_ros.runtime import conversions, msgs
    from hilbert_coverage_ros.runtime.sim import SimNode
    from hilbert_coverage_ros.runtime.sim_bag import SimBagRecorder
    from hilbert_coverage_ros.runtime.sim_executor import SimExecutor

    executor = SimExecutor(start_time_ns=5 * NS)
    monitor = CoverageMonitorNode(SimNode('coverage_monitor', '/', executor, parameter_overrides={
        'robots': 2, 'map_width_cells': 4, 'map_height_cells': 3, 'map_obstacle_density': 0.0,
        'map_cell_size_m': 1.0, 'publish_period_s': 0.5}))
    probe = SimNode('probe', '/', executor)
    odom_pubs = [probe.create_publisher(msgs.Odometry, f'/robot_{i}/odom', 10) for i in range(2)]
    plan_pub = probe.create_publisher(msgs.Path, '/robot_0/waypoints', 10)
    rng = np.random.default_rng(7)
    with SimBagRecorder(executor, tmp_path / 'bag') as recorder:
        executor.spin_for(0.6)  # the first /coverage/map is in the bag before any odometry
        plan_pub.publish(conversions.path_from_points(np.array([[0.5, 0.5], [3.5, 0.5]]),
                                                      stamp_ns=executor.now_ns))
        cells = np.array([[0, 0], [3, 2]])
        for _ in range(60):
            for robot in range(2):
                cells[robot] = np.clip(cells[robot] + grid.ACTION_DELTAS[rng.integers(5)], 0,
                                       [3, 2])
                x, y = cells[robot] + 0.5 + rng.normal(0.0, 0.05, 2)
                odom_pubs[robot].publish(
                    conversions.odometry(x, y, 0.0, 0.0, 0.0, 0.0, executor.now_ns))
            executor.spin_for(0.1)
        executor.spin_for(0.5)
    assert recorder.counts['/robot_0/odom'] == 60
    expected = monitor.tracker.stats()
    result = fidelity.analyse(str(tmp_path / 'bag'))
    assert result.map_source == '/coverage/map' and not result.partial
    swarm = result.swarm
    assert (swarm['visits'], swarm['unique_cells']) == (expected.visits, expected.unique_cells)
    assert swarm['coverage_ratio'] == pytest.approx(expected.coverage_ratio)
    assert swarm['redundancy'] == pytest.approx(expected.redundancy)
    assert swarm['coverage_time_s'] == pytest.approx(expected.coverage_time_s)
    assert result.robots['robot_0']['mean_lateral_deviation_m'] is not None
    assert result.robots['robot_1']['mean_lateral_deviation_m'] is None  # it had no plan


def test_robots_are_listed_in_natural_order(tmp_path):
    """robot_2 comes before robot_10; any namespace with odom is a robot."""
    point = np.zeros((2, 2))
    messages = (line_run('robot_10', point) + line_run('robot_2', point)
                + line_run('spot/base', point))
    result = fidelity.analyse(str(write_bag(tmp_path / 'b', StoragePlugin.MCAP, messages)))
    assert list(result.robots) == ['robot_2', 'robot_10', 'spot/base']
