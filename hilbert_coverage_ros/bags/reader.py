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
file: sqlite3 files through ``rosbags`` again, MCAP files record by record (no summary, footer
or metadata.yaml needed), up to where they break.
"""

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
import struct

from rosbags.rosbag2 import Reader, ReaderError

_MCAP_MAGIC = b'\x89MCAP0\r\n'
MAX_CUT_BYTES = 1 << 26  # most bytes read of a record cut by the end of a damaged MCAP file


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


def _zstd_decompress(data: bytes) -> bytes:
    try:
        from compression import zstd  # Python >= 3.14
    except ImportError:
        try:
            from backports import zstd
        except ImportError:
            import zstandard
            return zstandard.ZstdDecompressor().decompressobj().decompress(data)
    return zstd.decompress(data)


def _lz4_decompress(data: bytes) -> bytes:
    from lz4.frame import decompress
    return decompress(data)


_DECOMPRESS = {'': bytes, 'zstd': _zstd_decompress, 'lz4': _lz4_decompress}


class _CutRecord(ValueError):
    """An MCAP record runs past the end of the data; ``body`` holds the bytes that are there."""

    def __init__(self, message: str, opcode: int, body) -> None:
        super().__init__(message)
        self.opcode = opcode
        self.body = body


def _mcap_records(buf, start: int, end: int) -> Iterator[tuple]:
    """Yield (opcode, body) of the MCAP records in buf[start:end]; _CutRecord at a cut."""
    pos = start
    while pos < end:
        if pos + 9 > end:
            raise _CutRecord(f'record header cut at byte {pos}', -1, buf[0:0])
        size = int.from_bytes(buf[pos + 1:pos + 9], 'little')
        if pos + 9 + size > end:
            raise _CutRecord(f'record of {size} bytes cut at byte {pos}', buf[pos],
                             buf[pos + 9:end])
        yield buf[pos], buf[pos + 9:pos + 9 + size]
        pos += 9 + size


def _file_records(stream, size: int) -> Iterator[tuple]:
    """Yield (opcode, body) of the MCAP records read from a file; _CutRecord at a cut."""
    while stream.tell() < size:
        pos = stream.tell()
        head = stream.read(9)
        if len(head) < 9:
            raise _CutRecord(f'record header cut at byte {pos}', -1, memoryview(b''))
        length = int.from_bytes(head[1:], 'little')
        # A cut record is read only up to the end of the file (and at most MAX_CUT_BYTES).
        body = stream.read(min(length, size - pos - 9, MAX_CUT_BYTES))
        if len(body) < length:
            raise _CutRecord(f'record of {length} bytes cut at byte {pos}', head[0],
                             memoryview(body))
        yield head[0], memoryview(body)


def _mcap_string(body, pos: int) -> tuple:
    size = int.from_bytes(body[pos:pos + 4], 'little')
    if pos + 4 + size > len(body):
        raise ValueError(f'string of {size} bytes cut at byte {pos}')
    return bytes(body[pos + 4:pos + 4 + size]).decode(), pos + 4 + size


def _salvage_mcap(path: Path, wanted, problems: list) -> Iterator[tuple]:
    """
    Scan an MCAP file record by record (no summary or footer needed) until it ends or breaks.

    rosbag2 writes chunks in time order; inside a chunk messages are ordered by receive time. An
    uncompressed chunk cut by the end of the file still gives the messages before the cut. Only
    one record is held in memory at a time.
    """
    schemas: dict = {}
    channels: dict = {}  # id -> (topic, msgtype), only the channels `wanted` keeps

    def chunk_messages(body, complete: bool) -> list:
        compression, pos = _mcap_string(body, 28)
        size = int.from_bytes(body[pos:pos + 8], 'little')
        if complete:
            inner = memoryview(_DECOMPRESS[compression](bytes(body[pos + 8:pos + 8 + size])))
        elif compression == '':
            inner = body[pos + 8:pos + 8 + size]
        else:
            return []
        found: list = []
        try:
            for message in body_messages(_mcap_records(inner, 0, len(inner))):
                found.append(message)
        except _CutRecord:
            if complete:
                raise
        return sorted(found, key=lambda m: m[2])

    def body_messages(records) -> Iterator[tuple]:
        for opcode, body in records:
            if opcode == 0x03:
                name, _ = _mcap_string(body, 2)
                schemas[int.from_bytes(body[:2], 'little')] = name
            elif opcode == 0x04:
                topic, _ = _mcap_string(body, 4)
                msgtype = schemas.get(int.from_bytes(body[2:4], 'little'), '')
                if wanted(topic, msgtype):
                    channels[int.from_bytes(body[:2], 'little')] = (topic, msgtype)
            elif opcode == 0x05:
                channel = channels.get(int.from_bytes(body[:2], 'little'))
                if channel is not None and len(body) >= 22:
                    stamp = int.from_bytes(body[6:14], 'little')
                    yield channel[0], channel[1], stamp, bytes(body[22:])
            elif opcode == 0x06:
                yield from chunk_messages(body, complete=True)
            elif opcode in (0x02, 0x0F):  # footer, data end
                return

    with path.open('rb') as stream:
        if stream.read(8) != _MCAP_MAGIC:
            empty = path.stat().st_size == 0
            problems.append(f'{path.name}: ' + ('empty file' if empty else 'not an MCAP file'))
            return
        try:
            yield from body_messages(_file_records(stream, path.stat().st_size))
        except BagError:
            raise
        except _CutRecord as cut:
            if cut.opcode == 0x06:
                yield from chunk_messages(cut.body, complete=False)
            problems.append(f'{path.name}: file ends inside a record ({cut})')
        except (ValueError, KeyError, IndexError, ImportError, UnicodeDecodeError) as err:
            problems.append(f'{path.name}: stopped at damaged data: {one_line(err)}')
        except Exception as err:  # noqa: BLE001 a decompressor's own error class
            problems.append(f'{path.name}: stopped at damaged chunk: {one_line(err)}')
