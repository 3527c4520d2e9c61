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


"""Tests of the fidelity command: exit codes, one-line errors, JSON, table and plots."""

import json
import subprocess
import sys

from bag_messages import (
    cell_path, CUSTOM_DEF, line_run, long_bag, occupancy, plan, STORAGES, TS, write_bag)
from hilbert_coverage_ros import fidelity
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer


def run_cli(argv: list, capsys) -> tuple:
    """Run the CLI in-process; return (exit code, stdout, stderr lines)."""
    code = fidelity.main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, [line for line in out.err.splitlines() if line]


def test_truncated_mcap_gives_a_partial_result(tmp_path, capsys):
    """An MCAP cut mid-stream (no summary, no footer) still yields the chunks before the cut."""
    bag = long_bag(tmp_path, StoragePlugin.MCAP)
    mcap = next(bag.glob('*.mcap'))
    mcap.write_bytes(mcap.read_bytes()[:int(mcap.stat().st_size * 0.6)])
    code, out, err = run_cli([bag, '--json'], capsys)
    doc = json.loads(out)
    assert code == 0 and doc['partial'] is True
    r = doc['robots']['robot_0']
    assert 0 < r['odom_samples'] < 4000
    assert r['mean_lateral_deviation_m'] == pytest.approx(0.2)
    assert len(err) == 1 and 'partial' in err[0]


@pytest.mark.parametrize('storage', STORAGES)
@pytest.mark.parametrize('keep', [0.0, 0.02, 0.5])
def test_truncated_bag_never_tracebacks(tmp_path, capsys, storage, keep):
    """Any cut gives exit 2 with one stderr line, or a partial result."""
    bag = long_bag(tmp_path, storage, samples=1600)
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
    bag = long_bag(tmp_path, storage, samples=1600)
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


@pytest.mark.parametrize('storage', STORAGES)
def test_unknown_message_type_on_odom_is_an_error(tmp_path, capsys, storage):
    """An odom topic of a type the analysis does not know: one line naming it, exit 2."""
    custom = {'/robot_0/odom': ('acme_msgs/msg/Blob', CUSTOM_DEF, b'\x00\x01\x00\x00' + bytes(16))}
    bag = write_bag(tmp_path / 'bag', storage, [], custom=custom)
    code, out, err = run_cli([bag], capsys)
    assert code == 2 and len(err) == 1 and 'acme_msgs/msg/Blob' in err[0]


def test_cli_json_table_and_plots(tmp_path, capsys):
    """--json has docs/design.md's keys, the default is a table, --plot writes PNGs."""
    free = np.ones((2, 2), bool)
    track = cell_path([(0, 0), (1, 0), (1, 1)], 10, 1.0)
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


def test_cli_entry_margin_defaults_to_the_monitors_and_a_bad_one_exits_2(tmp_path, capsys):
    """--entry-margin (m): the monitor's default; 0 counts every flicker on a border."""
    from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorParams

    x = np.concatenate([np.full(5, 0.5), 1.0 + 0.01 * (-1.0) ** np.arange(6), np.full(5, 1.5)])
    messages = [('/coverage/map', 0, occupancy(0, np.ones((1, 2), bool), 1.0))]
    bag = write_bag(tmp_path / 'bag', StoragePlugin.MCAP,
                    messages + line_run('robot_0', np.column_stack([x, np.full(16, 0.5)])))
    assert fidelity.build_parser().get_default('entry_margin') == \
        CoverageMonitorParams().entry_margin_m
    docs = [json.loads(run_cli([bag, '--json', *extra], capsys)[1])
            for extra in ([], ['--entry-margin', '0'])]
    assert [d['swarm']['visits'] for d in docs] == [2, 8]
    assert [d['entry_margin_m'] for d in docs] == [CoverageMonitorParams().entry_margin_m, 0.0]
    code, _, err = run_cli([bag, '--entry-margin', '-0.5'], capsys)
    assert code == 2 and len(err) == 1 and 'entry_margin_m' in err[0]
