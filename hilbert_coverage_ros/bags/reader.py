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
Reading a rosbag2 bag (MCAP or sqlite3) as one stream of messages in receive-time order.

Healthy bags are read by ``rosbags``. A bag it cannot open is salvaged storage file by storage
file: sqlite3 files through ``rosbags`` again, MCAP files record by record through the ``mcap``
package's ``StreamReader`` (no summary, footer or metadata.yaml needed), up to where they break.
"""

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
import io
import mmap
from pathlib import Path
import struct
from typing import Optional

from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema
from mcap.stream_reader import breakup_chunk, StreamReader
from rosbags.rosbag2 import Reader, ReaderError

_MCAP_MAGIC = b'\x89MCAP0\r\n'
MAX_RECORD_BYTES = 1 << 26  # largest MCAP record the salvage reads; a larger one ends it


class BagError(ValueError):
    """A bag that cannot be analysed: unreadable, wrong topics or unknown message types."""


@dataclass
class BagStream:
    """Messages of one bag in receive-time order, with what went wrong while reading them."""

    path: Path
    problems: list = field(default_factory=list)  # one line per damage seen; non-empty = partial

    def messages(self, wanted: Callable[[str, str], bool]) -> Iterator[tuple]:
        """
        Yield (topic, msgtype, timestamp_ns, raw) of the topics ``wanted(topic, type)`` keeps.

        A bag that rosbags cannot open is salvaged file by file where possible (an MCAP without
        summary or footer is scanned record by record); read errors after the first message end
        the stream and are recorded in ``problems`` instead of raising.
        """
        try:
            yield from _read_with_rosbags(self.path, wanted, self.problems)
        except _Unopenable as err:
            files = self._storage_files()
            if not files:
                raise BagError(f'cannot read bag {self.path}: {err}') from None
            self.problems.append(f'bag damaged ({err}); salvaged what could be read')
            for path in files:
                if path.suffix == '.mcap':
                    yield from _salvage_mcap(path, wanted, self.problems)
                elif path != self.path:
                    try:
                        yield from _read_with_rosbags(path, wanted, self.problems)
                    except _Unopenable as file_err:
                        self.problems.append(f'{path.name}: {file_err}')

    def _storage_files(self) -> list:
        if self.path.is_dir():
            return sorted(self.path.glob('*.mcap')) + sorted(self.path.glob('*.db3'))
        return [self.path] if self.path.suffix in ('.mcap', '.db3') else []


class _Unopenable(Exception):
    """rosbags could not open the bag or storage file (the message says why)."""


def _read_with_rosbags(path: Path, wanted, problems: list) -> Iterator[tuple]:
    try:
        reader = Reader(path)
        reader.open()
    except (ReaderError, OSError, ValueError, KeyError, struct.error) as err:
        raise _Unopenable(one_line(err)) from None
    try:
        conns = [c for c in reader.connections if wanted(c.topic, c.msgtype)]
        if conns:
            for conn, stamp, raw in reader.messages(conns):
                yield conn.topic, conn.msgtype, stamp, raw
    except BagError:
        raise
    except (ReaderError, OSError, ValueError, KeyError, IndexError, struct.error) as err:
        problems.append(f'read stopped: {one_line(err)}')
    except Exception as err:  # noqa: BLE001 the sqlite driver's own errors (apsw or sqlite3)
        problems.append(f'read stopped: {type(err).__name__}: {one_line(err)}')
    finally:
        reader.close()


def one_line(err: BaseException) -> str:
    """Return an exception's message on one line (its class name when it has none)."""
    return ' '.join(str(err).split()) or type(err).__name__


def _salvage_mcap(path: Path, wanted, problems: list) -> Iterator[tuple]:
    """
    Read an MCAP file record by record (no summary or footer needed) until it ends or breaks.

    rosbag2 writes chunks in time order; the messages of a chunk are yielded sorted by receive
    time. An uncompressed chunk cut by the end of the file still gives the messages before the
    cut. The file is memory-mapped: one record at a time is copied out of it.
    """
    with path.open('rb') as file:
        if file.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
            empty = path.stat().st_size == 0
            problems.append(f'{path.name}: ' + ('empty file' if empty else 'not an MCAP file'))
            return
        with mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_READ) as data:
            data.seek(len(_MCAP_MAGIC))
            channels = _Channels(wanted)
            record_at = data.tell()
            cut = False
            try:
                for record in StreamReader(data, skip_magic=True, emit_chunks=True,
                                           record_size_limit=MAX_RECORD_BYTES).records:
                    if isinstance(record, (DataEnd, Footer)):
                        return
                    yield from channels.messages(record)
                    record_at = data.tell()
            except BagError:
                raise
            except Exception as err:  # noqa: BLE001 mcap's, struct's and a decompressor's errors
                cut = isinstance(err, (EndOfFile, struct.error)) and data.tell() >= data.size()
                problems.append(f'{path.name}: ' + (_cut_record(data, record_at) if cut else
                                f'stopped at damaged data: {type(err).__name__}: {one_line(err)}'))
            if cut:
                yield from channels.cut_chunk(data[record_at:])


class _Channels:
    """The schemas and wanted channels of one MCAP file so far, and the messages on them."""

    def __init__(self, wanted: Callable[[str, str], bool]) -> None:
        self.wanted = wanted
        self.schemas: dict = {}  # id -> message type
        self.topics: dict = {}  # channel id -> (topic, msgtype), only the channels kept

    def message(self, record) -> Optional[tuple]:
        """Note a schema or channel; (topic, msgtype, log_time_ns, data) of a wanted message."""
        if isinstance(record, Schema):
            self.schemas[record.id] = record.name
        elif isinstance(record, Channel):
            msgtype = self.schemas.get(record.schema_id, '')
            if self.wanted(record.topic, msgtype):
                self.topics[record.id] = (record.topic, msgtype)
        elif isinstance(record, Message) and record.channel_id in self.topics:
            return (*self.topics[record.channel_id], record.log_time, record.data)
        return None

    def messages(self, record) -> list:
        """Return the wanted messages of a record (a chunk's sorted by receive time)."""
        if isinstance(record, Chunk):
            return _by_time(map(self.message, breakup_chunk(record)))
        message = self.message(record)
        return [] if message is None else [message]

    def cut_chunk(self, record: bytes) -> list:
        """Return the wanted messages before the cut of a record cut by the end of the file."""
        found: list = []
        if record[:1] != bytes([Opcode.CHUNK]):
            return found
        try:
            chunk = Chunk.read(ReadDataStream(io.BytesIO(record[9:])))
            if chunk.compression == '':  # a compressed one cannot be decompressed in part
                for inner in StreamReader(io.BytesIO(chunk.data), skip_magic=True).records:
                    found.append(self.message(inner))
        except BagError:
            raise
        except Exception:  # noqa: BLE001 the cut, whatever the record parser makes of it
            pass
        return _by_time(found)


def _cut_record(data: mmap.mmap, at: int) -> str:
    head = data[at:at + 9]
    if len(head) < 9:
        return f'file ends inside a record (record header cut at byte {at})'
    return f'file ends inside a record (record of {int.from_bytes(head[1:], "little")} bytes ' \
        f'cut at byte {at})'


def _by_time(messages) -> list:
    return sorted((m for m in messages if m is not None), key=lambda m: m[2])
