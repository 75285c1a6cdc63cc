"""Writing, opening and recovering rosbag2 MCAP recordings (no rclpy).

The file is written by rosbags' rosbag2 writer (version 9, MCAP storage), so rosbags, the
`ros2 bag` tools, Foxglove and the `mcap` CLI all open it. On top of rosbags this adds what a
match recorder needs:
- chunk compression zstd (rosbags' own) or lz4 (its compressor swapped for lz4 frames, which
  is what MCAP's "lz4" means), or none;
- a chunk is closed at least every `chunk_seconds`, and flushed to disk, so a hard kill loses
  at most the chunk being filled; `recover()` rebuilds a bag from what reached the disk;
- a full disk (or any write error) ends the recording with a readable file: the failed chunk is
  cut off, a small reserve file is freed, and the index and metadata.yaml are written.
"""
from __future__ import annotations

import contextlib
import errno
import os
import struct
import time
from collections import defaultdict
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path

from rosbags.interfaces import Qos
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2.storage_mcap import McapWriter, PendingChunk
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg

COMPRESSIONS = ('zstd', 'lz4', 'none')
RESERVE_NAME = '.soccer-record-reserve'
RESERVE_BYTES = 2 * 2**20  # room for the index and metadata when the disk is full
MSGDEF_SEPARATOR = '=' * 80 + '\n'
IMAGE_TYPES = ('sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage')

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class RecordingError(Exception):
    """A recording cannot be opened or written: the message is the one line shown."""


class DiskFull(RecordingError):
    """Writing failed (disk full or other write error); the file was closed readable."""


# --- message definitions ------------------------------------------------------------------
def _msg_from_fields(msgtype: str, fields: dict[str, str]) -> str:
    """A .msg text from rclpy's get_fields_and_field_types() (for types rosbags lacks)."""
    lines = []
    for name, typ in fields.items():
        bound = ''
        if typ.startswith('sequence<'):
            inner = typ[len('sequence<'):-1]
            if ',' in inner:
                inner, n = inner.split(',')
                bound = f'<={n.strip()}'
            typ = f'{inner}[{bound}]'
        typ = (typ.replace('boolean', 'bool').replace('double', 'float64')
               .replace('float', 'float32'))
        typ = typ.replace('float3232', 'float32').replace('octet', 'byte')
        lines.append(f'{typ} {name}')
    return '\n'.join(lines) + '\n'


def register_from_msgdef(msgtype: str, msgdef: str) -> None:
    """Teaches the shared typestore a type from a full (multi-section) message definition."""
    if msgtype in _TYPESTORE.fielddefs:
        return
    sections = msgdef.split(MSGDEF_SEPARATOR)
    types = dict(get_types_from_msg(sections[0], msgtype))
    for sec in sections[1:]:
        head, _, body = sec.partition('\n')
        name = head.removeprefix('MSG: ').strip()
        if '/msg/' not in name:
            name = name.replace('/', '/msg/')
        types.update(get_types_from_msg(body, name))
    _TYPESTORE.register(types)


def register_from_class(msgtype: str, cls: type) -> None:
    """Teaches the typestore a type (and its nested types) from an rclpy message class."""
    import importlib
    if msgtype in _TYPESTORE.fielddefs:
        return
    fields = cls.get_fields_and_field_types()
    for typ in fields.values():
        inner = typ.removeprefix('sequence<').split(',')[0].rstrip('>').split('[')[0]
        if '/' in inner:
            pkg, name = inner.split('/')
            sub = f'{pkg}/msg/{name}'
            register_from_class(sub, getattr(importlib.import_module(f'{pkg}.msg'), name))
    _TYPESTORE.register(get_types_from_msg(_msg_from_fields(msgtype, fields), msgtype))


def msgdef_and_hash(msgtype: str, cls: type | None = None) -> tuple[str, str]:
    """The ros2msg definition text and RIHS01 hash of a type (rosbags' Jazzy typestore)."""
    if msgtype not in _TYPESTORE.fielddefs:
        if cls is None:
            raise RecordingError(f'unknown message type {msgtype}')
        register_from_class(msgtype, cls)
    msgdef, _ = _TYPESTORE.generate_msgdef(msgtype, ros_version=2)
    return msgdef, _TYPESTORE.hash_rihs01(msgtype)


def typestore():
    return _TYPESTORE


# --- writing ------------------------------------------------------------------------------
class _CrcMcapStorage(McapWriter):
    """rosbags' MCAP storage, plus the chunk CRC (rosbags writes 0 = none), so that readers
    (rosbags, mcap, recover()) detect a damaged chunk instead of returning garbage."""

    def close_chunk(self) -> None:
        from binascii import crc32
        crc = crc32(self.chunk.bio.getbuffer())
        start = self.bio.tell()
        super().close_chunk()
        end = self.bio.tell()
        # Chunk record: opcode (1), length (8), start, end, uncompressed size (3 x 8), crc.
        self.bio.seek(start + 33)
        self.bio.write(struct.pack('<I', crc))
        self.bio.seek(end)


class _Writer(Writer):
    STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: _CrcMcapStorage}


def _free_bytes(path: Path) -> int:
    st = os.statvfs(path)
    return st.f_bavail * st.f_frsize


@dataclass
class WriterStats:
    messages: int = 0
    bytes: int = 0
    chunks: int = 0
    per_topic: dict[str, int] = field(default_factory=lambda: defaultdict(int))


class BagWriter:
    """A rosbag2 (MCAP) directory being written; messages are raw CDR bytes.

    `free_bytes` (default statvfs) and `clock` (default time.monotonic) can be replaced in tests.
    """

    def __init__(self, path: str | Path, compression: str = 'zstd', chunk_seconds: float = 1.0,
                 min_free_bytes: int = 50 * 2**20,
                 free_bytes: Callable[[Path], int] = _free_bytes,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if compression not in COMPRESSIONS:
            raise RecordingError(f'compression must be one of {", ".join(COMPRESSIONS)}, '
                                 f'got {compression!r}')
        self.path = Path(path)
        if self.path.exists():
            raise RecordingError(f'{self.path} exists already; give a new directory')
        parent = self.path.parent if str(self.path.parent) else Path('.')
        if not parent.is_dir():
            raise RecordingError(f'cannot create {self.path}: {parent} is not a directory')
        self.compression = compression
        self.chunk_seconds = chunk_seconds
        self.min_free_bytes = min_free_bytes
        self._free = free_bytes
        self._clock = clock
        if self._free(parent) < min_free_bytes + RESERVE_BYTES:
            raise RecordingError(f'only {self._free(parent) / 2**20:.0f} MB free on {parent}, '
                                 f'need {min_free_bytes / 2**20:.0f} MB')
        self._w = _Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compression == 'zstd':
            self._w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self._w.open()
        except Exception as e:
            raise RecordingError(f'cannot create {self.path}: {e}') from None
        st = self._w.storage
        if compression == 'lz4':
            import lz4.frame
            st.compression = 'lz4'
            st.compressor = lz4.frame.compress
        self._reserve = self.path / RESERVE_NAME
        with open(self._reserve, 'wb') as f:
            f.write(b'\0' * RESERVE_BYTES)
        st.bio.flush()
        self._good_end = st.bio.tell()  # end of the last chunk known to be on disk
        self._chunk_started = self._clock()
        self._conns: dict[str, object] = {}
        self.stats = WriterStats()
        self.closed = False
        self.error: str | None = None

    def has_topic(self, topic: str) -> bool:
        return topic in self._conns

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = (),
                  msgdef: str | None = None, rihs01: str | None = None,
                  cls: type | None = None) -> None:
        """Declares a topic; its type's definition comes from the typestore (or cls)."""
        if topic in self._conns:
            return
        if msgdef is None:
            msgdef, h = msgdef_and_hash(msgtype, cls)
            rihs01 = rihs01 or h
        elif rihs01 is None:
            register_from_msgdef(msgtype, msgdef)
            rihs01 = _TYPESTORE.hash_rihs01(msgtype)
        self._conns[topic] = self._w.add_connection(topic, msgtype, msgdef=msgdef, rihs01=rihs01,
                                                    offered_qos_profiles=list(qos))

    def write(self, topic: str, t_ns: int, data: bytes | memoryview) -> None:
        """Appends one message; raises DiskFull (file closed readable) when writing fails."""
        if self.closed:
            raise RecordingError('recording is closed')
        st = self._w.storage
        n_chunks, pending = len(st.chunks), st.chunk
        try:
            self._w.write(self._conns[topic], t_ns, data)
            if len(st.chunks) != n_chunks:
                self._chunk_done()
        except OSError as e:
            self._fail(e, n_chunks, pending)
        self.stats.messages += 1
        self.stats.bytes += len(data)
        self.stats.per_topic[topic] += 1
        if self._clock() - self._chunk_started >= self.chunk_seconds:
            self.flush()

    def flush(self) -> None:
        """Closes the chunk being filled and puts it on disk."""
        if self.closed:
            return
        st = self._w.storage
        self._chunk_started = self._clock()
        if not st.chunk.msgs:
            return
        n_chunks, pending = len(st.chunks), st.chunk
        try:
            st.close_chunk()
            self._chunk_done()
        except OSError as e:
            self._fail(e, n_chunks, pending)

    def _chunk_done(self) -> None:
        st = self._w.storage
        st.bio.flush()
        self._good_end = st.bio.tell()
        self._chunk_started = self._clock()
        self.stats.chunks = len(st.chunks)
        free = self._free(self.path)
        if free < self.min_free_bytes:
            self.error = (f'disk almost full ({free / 2**20:.0f} MB left, limit '
                          f'{self.min_free_bytes / 2**20:.0f} MB): recording stopped')
            self.close()
            raise DiskFull(self.error)

    def _fail(self, e: OSError, n_chunks: int, pending: PendingChunk) -> None:
        """Cuts the failed chunk off the file, fixes the counts, and closes the bag."""
        st = self._w.storage
        what = ('disk full' if e.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)
                else 'write error')
        # The buffered bytes that failed are dropped; the descriptor is closed either way.
        with contextlib.suppress(OSError):
            st.bio.close()
        self._reserve.unlink(missing_ok=True)
        f = open(st.path, 'r+b')  # noqa: SIM115 (it becomes the writer's file, closed by it)
        f.truncate(self._good_end)
        f.seek(self._good_end)
        st.bio = f
        del st.chunks[n_chunks:]
        if st.chunk is not pending:  # failed while writing the closed chunk to the file
            st.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
        lost = sum(len(v) for v in pending.msgs.values())
        for cid, msgs in pending.msgs.items():
            st.channel_stats[cid] -= len(msgs)
        st.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
        for cid in self._w.counts:
            self._w.counts[cid] = st.channel_stats[cid]
        times = [struct.unpack_from('<QQ', rec.getbuffer()) for rec in st.chunks]
        if times:
            st.message_start_time = self._w.min_timestamp = min(t[0] for t in times)
            st.message_end_time = self._w.max_timestamp = max(t[1] for t in times)
        self.error = (f'{what} ({e.strerror or e}) writing {st.path.name}: recording stopped, '
                      f'the last {lost} messages are lost, the rest is readable')
        try:
            self.close()
        except OSError as e2:
            self.closed = True
            self.error += (f'; the index could not be written either ({e2.strerror}): '
                           f'run soccer-record --recover {self.path}')
        raise DiskFull(self.error)

    def close(self) -> None:
        """Writes the last chunk, the MCAP summary and metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        self._reserve.unlink(missing_ok=True)
        self._w.close()


# --- reading ------------------------------------------------------------------------------
@dataclass
class BagMessage:
    topic: str
    msgtype: str
    t_ns: int  # reception time (log time)
    data: bytes


@dataclass
class TopicInfo:
    topic: str
    msgtype: str
    count: int
    qos: list[Qos]


class BagReader:
    """An existing recording, opened with clear one-line errors (RecordingError)."""

    def __init__(self, path: str | Path) -> None:
        from rosbags.rosbag2 import Reader
        self.path = Path(path)
        if not self.path.exists():
            raise RecordingError(f'no recording at {self.path}')
        if self.path.is_file():
            raise RecordingError(f'{self.path} is a file: give the recording directory '
                                 '(with metadata.yaml)')
        if not (self.path / 'metadata.yaml').exists():
            if list(self.path.glob('*.mcap')):
                raise RecordingError(f'{self.path} has no metadata.yaml (recorder killed?): '
                                     f'run soccer-record --recover {self.path}')
            raise RecordingError(f'{self.path} is not a recording (no metadata.yaml)')
        try:
            self._r = Reader(self.path)
            self._r.open()
        except Exception as e:
            raise RecordingError(f'{self.path} is truncated or corrupt ({_one_line(e)}): '
                                 f'try soccer-record --recover {self.path}') from None
        self.topics: dict[str, TopicInfo] = {}
        for c in self._r.connections:
            self.topics[c.topic] = TopicInfo(c.topic, c.msgtype, c.msgcount,
                                             list(c.ext.offered_qos_profiles))
        self.start_ns = self._r.start_time if self._r.message_count else 0
        self.end_ns = self._r.end_time if self._r.message_count else 0
        self.message_count = self._r.message_count

    def messages(self, topics: Sequence[str] | None = None, start_ns: int | None = None,
                 stop_ns: int | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order; start inclusive, stop exclusive."""
        conns = [c for c in self._r.connections if topics is None or c.topic in topics]
        if not conns:
            return
        try:
            for c, t, data in self._r.messages(connections=conns, start=start_ns, stop=stop_ns):
                yield BagMessage(c.topic, c.msgtype, t, bytes(data))
        except RecordingError:
            raise
        except Exception as e:
            raise RecordingError(f'{self.path} is corrupt ({_one_line(e)}): '
                                 f'try soccer-record --recover {self.path}') from None

    def deserialize(self, m: BagMessage):
        return _TYPESTORE.deserialize_cdr(m.data, m.msgtype)

    def close(self) -> None:
        self._r.close()


def _one_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return text[0] if text else type(e).__name__


# --- recovery -----------------------------------------------------------------------------
MCAP_MAGIC = b'\x89MCAP0\r\n'


def recover(src: str | Path, dst: str | Path | None = None) -> tuple[Path, int]:
    """Rebuilds a readable bag from a recording whose recorder was killed hard.

    Reads the .mcap sequentially until the first damaged record (the chunk being written when
    the recorder died) and writes every message before it to `dst` (default SRC-recovered).
    Returns (dst, messages).
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from rosbags.rosbag2.metadata import parse_qos

    src = Path(src)
    files = [src] if src.is_file() else sorted(src.glob('*.mcap'))
    if not files:
        raise RecordingError(f'no .mcap file in {src}')
    for fpath in files:   # random bytes would "recover" 0 messages and look fine
        with open(fpath, 'rb') as f:
            if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise RecordingError(f'{fpath} is not an MCAP file (no MCAP magic at its start)')
    dst = Path(dst) if dst else src.with_name(src.name + '-recovered')
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    out = BagWriter(dst, compression='zstd', chunk_seconds=1e9, min_free_bytes=0)
    n = 0
    try:
        for fpath in files:
            with open(fpath, 'rb') as f:
                try:
                    for rec in StreamReader(f, validate_crcs=True,
                                            record_size_limit=2**31).records:
                        if isinstance(rec, Schema):
                            schemas[rec.id] = rec
                        elif isinstance(rec, Channel):
                            channels[rec.id] = rec
                        elif isinstance(rec, Message):
                            ch = channels[rec.channel_id]
                            if not out.has_topic(ch.topic):
                                sc = schemas[ch.schema_id]
                                qos = parse_qos(ch.metadata.get('offered_qos_profiles', ''))
                                out.add_topic(ch.topic, sc.name, qos, msgdef=sc.data.decode())
                            out.write(ch.topic, rec.log_time, rec.data)
                            n += 1
                except Exception:
                    pass  # the damaged tail: everything before it is kept
    finally:
        out.close()
    return dst, n
