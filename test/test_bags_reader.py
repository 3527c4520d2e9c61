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


"""Tests of reading bags, and of salvaging damaged MCAP files with the mcap package."""

import json
from pathlib import Path

from bag_messages import CUSTOM_DEF, DT, line_run, long_bag, NS, odom, TS, write_bag
from hilbert_coverage_ros import fidelity
from hilbert_coverage_ros.bags import analysis
from hilbert_coverage_ros.bags.reader import BagError, BagStream
from mcap.writer import CompressionType, Writer
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin

ODOMETRY = 'nav_msgs/msg/Odometry'
COMPRESSIONS = [CompressionType.NONE, CompressionType.ZSTD, CompressionType.LZ4]


def write_mcap(bag: Path, stamps: list, compression, chunk_size: int = 1 << 20,
               damaged: tuple = ()) -> list:
    """
    Write odometry on /robot_0/odom at the given receive times (ns) to bag/run.mcap.

    The file is written by the mcap package as rosbag2 would (no metadata.yaml beside it, so
    reading it salvages); return the (topic, msgtype, time_ns, raw) messages in writing order.
    `damaged` adds (receive time, raw bytes) messages after them.
    """
    bag.mkdir()
    messages = [('/robot_0/odom', ODOMETRY, t,
                 bytes(TS.serialize_cdr(odom(t, 0.01 * i, 0.0), ODOMETRY)))
                for i, t in enumerate(stamps)]
    messages += [('/robot_0/odom', ODOMETRY, t, raw) for t, raw in damaged]
    with (bag / 'run.mcap').open('wb') as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=compression)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema(ODOMETRY, 'ros2msg', b'')
        channel = writer.register_channel('/robot_0/odom', 'cdr', schema)
        for _, _, t, raw in messages:
            writer.add_message(channel, log_time=t, data=raw, publish_time=t)
        writer.finish()
    return messages


def chunks_of(data: bytes) -> list:
    """Return (offset, length) of the top-level chunk records of an MCAP file's bytes."""
    found, at = [], 8
    while data[at] != 0x0F:  # data end
        length = int.from_bytes(data[at + 1:at + 9], 'little')
        if data[at] == 0x06:
            found.append((at, length))
        at += 9 + length
    return found


def read_all(bag: Path) -> tuple:
    """Return (every message of the bag, the problems seen)."""
    stream = BagStream(bag)
    return list(stream.messages(lambda topic, msgtype: True)), stream.problems


def test_mcap_without_metadata_yaml_is_salvaged(tmp_path):
    """A recorder killed before writing metadata.yaml leaves a readable .mcap: partial result."""
    bag = long_bag(tmp_path, StoragePlugin.MCAP, samples=200)
    (bag / 'metadata.yaml').unlink()
    result = analysis.analyse(str(bag))
    assert result.partial and result.robots['robot_0']['odom_samples'] == 200


@pytest.mark.parametrize('compression', COMPRESSIONS)
def test_salvage_reads_every_chunk_whatever_its_compression(tmp_path, compression):
    """Chunks stored plain, zstd or lz4 all give their messages back, in receive order."""
    written = write_mcap(tmp_path / 'bag', list(range(1, 2001)), compression, chunk_size=1 << 14)
    messages, problems = read_all(tmp_path / 'bag')
    assert messages == written
    assert len(problems) == 1 and problems[0].startswith('bag damaged')


def test_messages_of_a_chunk_come_sorted_by_receive_time(tmp_path):
    """A chunk whose messages were written out of order yields them in receive order."""
    written = write_mcap(tmp_path / 'bag', [5, 3, 9, 1], CompressionType.ZSTD)
    messages, _ = read_all(tmp_path / 'bag')
    assert messages == sorted(written, key=lambda m: m[2])


@pytest.mark.parametrize('compression', COMPRESSIONS)
def test_a_cut_chunk_keeps_what_comes_before_the_cut_when_uncompressed(tmp_path, compression):
    """A file cut inside its one chunk: a plain chunk keeps the messages before the cut."""
    written = write_mcap(tmp_path / 'bag', list(range(1, 401)), compression)
    mcap = tmp_path / 'bag' / 'run.mcap'
    data = mcap.read_bytes()
    [(at, length)] = chunks_of(data)
    mcap.write_bytes(data[:at + 9 + length // 2])
    messages, problems = read_all(tmp_path / 'bag')
    if compression == CompressionType.NONE:
        assert 0 < len(messages) < len(written) and messages == written[:len(messages)]
    else:
        assert messages == []
    assert 'file ends inside a record (record of' in problems[-1]


def test_a_record_longer_than_the_salvage_reads_ends_it(tmp_path):
    """A chunk whose length says 1 TiB stops the salvage there; the chunks before it count."""
    written = write_mcap(tmp_path / 'bag', list(range(1, 2001)), CompressionType.ZSTD,
                         chunk_size=1 << 14)
    mcap = tmp_path / 'bag' / 'run.mcap'
    data = bytearray(mcap.read_bytes())
    chunks = chunks_of(bytes(data))
    at, _ = chunks[len(chunks) // 2]
    data[at + 1:at + 9] = (1 << 40).to_bytes(8, 'little')
    mcap.write_bytes(bytes(data))
    messages, problems = read_all(tmp_path / 'bag')
    assert 0 < len(messages) < len(written) and messages == written[:len(messages)]
    assert 'damaged data: RecordLengthLimitExceeded' in problems[-1]


def test_files_that_are_not_mcap_are_reported(tmp_path):
    """An empty file and one of another format are named in the problems, nothing is read."""
    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'a.mcap').write_bytes(b'')
    (bag / 'b.mcap').write_bytes(b'SQLite format 3\x00' + bytes(100))
    messages, problems = read_all(bag)
    assert messages == []
    assert problems[1:] == ['a.mcap: empty file', 'b.mcap: not an MCAP file']


def test_a_salvaged_odom_topic_of_another_type_is_an_error(tmp_path):
    """The topic checks hold on the salvage path too: BagError naming the type."""
    custom = {'/robot_0/odom': ('acme_msgs/msg/Blob', CUSTOM_DEF, b'\x00\x01\x00\x00' + bytes(16))}
    bag = write_bag(tmp_path / 'bag', StoragePlugin.MCAP,
                    line_run('robot_1', np.zeros((3, 2))), custom=custom)
    (bag / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match='acme_msgs/msg/Blob'):
        analysis.analyse(str(bag))


def test_stamps_out_of_the_int64_range_are_skipped_as_undecodable(tmp_path, capsys):
    """
    A damaged message with a receive time of 2**63 ns or more gives a partial result.

    Its bytes are not CDR, so the receive time stands for its stamp; that and a negative header
    stamp are counted as undecodable messages; the CLI prints its result and one warning line.
    """
    negative = bytes(TS.serialize_cdr(odom(-5 * NS, 1.0, 0.0), ODOMETRY))
    write_mcap(tmp_path / 'bag', list(range(DT, 51 * DT, DT)), CompressionType.NONE,
               damaged=((2**63 + 5, b'\xff' * 30), (2**64 - 1, b'\x00\x01'), (52 * DT, negative)))
    assert fidelity.main([str(tmp_path / 'bag'), '--json']) == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc['partial'] and doc['robots']['robot_0']['odom_samples'] == 50
    assert doc['problems'][-1] == '/robot_0/odom: 3 undecodable message(s) skipped'
    assert err.count('\n') == 1 and err.startswith('fidelity: warning: partial result')
