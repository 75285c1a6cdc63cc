"""The serialized (CDR) form of the stack's hot message types, without rclpy.

Why: building a Python message object field by field, and rclpy turning it into C and back,
costs more per frame than some of the algorithms (a 30-pose nav_msgs/Path: about 0.3 ms to
build, 0.1 ms to serialize). rclpy publishers take `bytes` (published as they are) and
subscriptions made with `raw=True` hand the callback `bytes`, so a node can skip the objects
altogether. The bytes are the ones rclpy would make (but for alignment padding, which rclpy
leaves uninitialised and this module zeroes), so every other subscriber (a recorder,
foxglove, `ros2 topic echo`) still sees normal typed messages; tests/soccer_msgs_py/test_cdr.py
checks both directions against `rclpy.serialization`. Only the decoders some node needs live
here; the tests' own decoders are in tests/support/cdr_decoders.py.

The format is XCDR1 ("plain CDR"), as ROS 2's Fast DDS and Cyclone DDS send it: a 4-byte
encapsulation header (0x00 0x01 for little endian, 0x00 0x00 options), then the fields in
order, each primitive aligned to its own size (at most 8) counted from the end of that header;
a string is a uint32 length that counts its terminating NUL, then the bytes and the NUL; a
sequence is a uint32 count, then its elements; fixed arrays have no count; nothing pads the
end. Decoding also reads big-endian data (byte 1 of the header is 0).

Stamps are (sec, nanosec) pairs (builtin_interfaces/Time: int32, uint32), poses 7 floats
(position x, y, z, orientation x, y, z, w).
"""
from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

ENCAPSULATION_LE = b'\x00\x01\x00\x00'

Stamp = tuple[int, int]
Pose7 = tuple[float, float, float, float, float, float, float]

_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')
_D3 = struct.Struct('<3d')
_D7 = struct.Struct('<7d')


def ns_to_stamp(ns: int) -> Stamp:
    """(sec, nanosec) of a time in nanoseconds, as soccer_msgs_py.convert.ns_to_stamp."""
    return int(ns // 1_000_000_000), int(ns % 1_000_000_000)


def stamp_to_ns(stamp: Stamp) -> int:
    return stamp[0] * 1_000_000_000 + stamp[1]


# --- writing ---------------------------------------------------------------------------------
class Writer:
    """Appends fields to a growing buffer, aligning each as CDR wants."""

    __slots__ = ('buf',)

    def __init__(self) -> None:
        self.buf = bytearray(ENCAPSULATION_LE)

    def align(self, n: int) -> None:
        pad = (4 - len(self.buf)) % n   # offsets count from the end of the 4-byte header
        if pad:
            self.buf += b'\x00' * pad

    def pack(self, st: struct.Struct, align: int, *values) -> None:
        """Values of one struct whose fields all have alignment align."""
        self.align(align)
        self.buf += st.pack(*values)

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += _U32.pack(v)

    def u8(self, v: int) -> None:
        self.buf.append(v)

    def string(self, s: str) -> None:
        b = s.encode()
        self.align(4)
        self.buf += _U32.pack(len(b) + 1)
        self.buf += b
        self.buf.append(0)

    def stamp(self, stamp: Stamp) -> None:
        self.align(4)
        self.buf += _STAMP.pack(*stamp)

    def header(self, stamp: Stamp, frame_id: str) -> None:
        self.stamp(stamp)
        self.string(frame_id)

    def octets(self, data) -> None:
        """uint8[] / int8[] / byte[]: count, then the bytes (any buffer)."""
        mv = _byte_view(data)
        self.u32(mv.nbytes)
        self.buf += mv

    def doubles(self, values: Sequence[float], counted: bool) -> None:
        """float64[] (counted) or float64[N] (not)."""
        n = len(values)
        if counted:
            self.u32(n)
        if n:
            self.align(8)
            self.buf += struct.pack(f'<{n}d', *values)

    def pose(self, p: Sequence[float]) -> None:
        self.align(8)
        self.buf += _D7.pack(*p)

    def bytes(self) -> bytes:
        return bytes(self.buf)


def _byte_view(data) -> memoryview:
    """A flat byte view of a buffer (a numpy array in C order, copied only if it is not)."""
    if isinstance(data, np.ndarray):
        return memoryview(np.ascontiguousarray(data).reshape(-1).view(np.uint8))
    mv = memoryview(data)
    return mv if mv.ndim == 1 and mv.format in ('B', 'b', 'c') else mv.cast('B')


# Fast paths for the per-frame messages (no Writer/Reader objects: each method call costs as
# much as the field it writes). Offsets below are in the whole buffer, header included, so
# 4-byte alignment is `-pos & 3` and 8-byte alignment `(4 - pos) % 8`.
_PAD = tuple(b'\x00' * n for n in range(8))
_STR_CACHE: dict[str, bytes] = {}


def _str_chunk(s: str) -> bytes:
    """A CDR string without its leading padding: length (with the NUL), bytes, NUL."""
    b = _STR_CACHE.get(s)
    if b is None:
        e = s.encode()
        b = _U32.pack(len(e) + 1) + e + b'\x00'
        if len(_STR_CACHE) < 4096:  # frame ids, keys, labels repeat; numbers in values vary
            _STR_CACHE[s] = b
    return b


def _head(stamp: Stamp, frame_id: str) -> bytes:
    """Encapsulation and std_msgs/Header (it starts every header-first message, aligned)."""
    return ENCAPSULATION_LE + _STAMP.pack(*stamp) + _str_chunk(frame_id)


def _read_head(data: bytes) -> tuple[str, Stamp, str, int]:
    """(byte order, stamp, frame_id, offset after the header) of a header-first message."""
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError('not a plain-CDR message with a header')
    e = '<' if data[1] == 1 else '>'
    sec, nsec, n = struct.unpack_from(e + 'iII', data, 4)
    end = 16 + n
    if n == 0 or end > len(data):
        raise ValueError('bad string in serialized message')
    return e, (sec, nsec), data[16:end - 1].decode(), end


# --- reading ---------------------------------------------------------------------------------
class Reader:
    """Reads fields in order from serialized bytes (either byte order)."""

    __slots__ = ('data', 'pos', 'e')

    def __init__(self, data: bytes) -> None:
        if len(data) < 4:
            raise ValueError(f'serialized message too short ({len(data)} bytes)')
        if data[0] != 0 or data[1] not in (0, 1):
            raise ValueError(f'not plain CDR (encapsulation {bytes(data[:2]).hex()})')
        self.data = data
        self.pos = 4
        self.e = '<' if data[1] == 1 else '>'

    def align(self, n: int) -> None:
        self.pos += (4 - self.pos) % n

    def unpack(self, fmt: str, size: int, align: int):
        self.align(align)
        try:
            v = struct.unpack_from(self.e + fmt, self.data, self.pos)
        except struct.error:
            raise ValueError('serialized message ends early') from None
        self.pos += size
        return v

    def u32(self) -> int:
        return self.unpack('I', 4, 4)[0]

    def u8(self) -> int:
        if self.pos >= len(self.data):
            raise ValueError('serialized message ends early')
        v = self.data[self.pos]
        self.pos += 1
        return v

    def string(self) -> str:
        n = self.u32()
        end = self.pos + n
        if n == 0 or end > len(self.data):
            raise ValueError('bad string in serialized message')
        s = bytes(self.data[self.pos:end - 1]).decode()
        self.pos = end
        return s

    def stamp(self) -> Stamp:
        return self.unpack('iI', 8, 4)

    def header(self) -> tuple[Stamp, str]:
        return self.stamp(), self.string()

    def octets(self) -> memoryview:
        """uint8[]: a view into the data (no copy)."""
        n = self.u32()
        end = self.pos + n
        if end > len(self.data):
            raise ValueError('serialized message ends early')
        v = memoryview(self.data)[self.pos:end]
        self.pos = end
        return v

    def doubles(self, n: int | None = None) -> tuple[float, ...]:
        """float64[] (n None: counted) or float64[n]."""
        if n is None:
            n = self.u32()
        if n == 0:
            return ()
        return self.unpack(f'{n}d', 8 * n, 8)

    def pose(self) -> Pose7:
        return self.unpack('7d', 56, 8)


def header_stamp(data: bytes) -> Stamp:
    """The header stamp of a serialized message that starts with std_msgs/Header."""
    return struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)


def header_stamp_ns(data: bytes) -> int:
    """The stamp (ns) of a serialized message that starts with std_msgs/Header (12 bytes read)."""
    sec, nsec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
    return sec * 1_000_000_000 + nsec


# --- builtin_interfaces/Time, rosgraph_msgs/Clock ------------------------------------------
def encode_clock(stamp: Stamp) -> bytes:
    return ENCAPSULATION_LE + _STAMP.pack(*stamp)


def decode_clock(data: bytes) -> Stamp:
    return Reader(data).stamp()


# --- sensor_msgs/Image -----------------------------------------------------------------------
class ImageFields(NamedTuple):
    stamp: Stamp
    frame_id: str
    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: memoryview     # a view into the serialized bytes


def encode_image(stamp: Stamp, frame_id: str, height: int, width: int, encoding: str,
                 step: int, data, is_bigendian: int = 0) -> bytes:
    """An Image; data is any buffer (a C-contiguous numpy array is copied once, here)."""
    w = Writer()
    w.header(stamp, frame_id)
    w.u32(height)
    w.u32(width)
    w.string(encoding)
    w.u8(is_bigendian)
    mv = _byte_view(data)
    w.u32(step)
    w.u32(mv.nbytes)
    return b''.join((w.buf, mv))


def decode_image(data: bytes) -> ImageFields:
    r = Reader(data)
    stamp, frame = r.header()
    height, width = r.u32(), r.u32()
    encoding = r.string()
    big = r.u8()
    step = r.u32()
    return ImageFields(stamp, frame, height, width, encoding, big, step, r.octets())


# --- sensor_msgs/CameraInfo --------------------------------------------------------------------
class CameraInfoFields(NamedTuple):
    stamp: Stamp
    frame_id: str
    height: int
    width: int
    distortion_model: str
    d: tuple[float, ...]
    k: tuple[float, ...]          # 9
    r: tuple[float, ...]          # 9
    p: tuple[float, ...]          # 12
    binning_x: int = 0
    binning_y: int = 0
    roi: tuple[int, int, int, int, bool] = (0, 0, 0, 0, False)  # x_offset, y_offset, h, w, rectify


def encode_camera_info(m: CameraInfoFields) -> bytes:
    if (len(m.k), len(m.r), len(m.p)) != (9, 9, 12):
        raise ValueError('CameraInfo k, r, p must have 9, 9, 12 values')
    w = Writer()
    w.header(m.stamp, m.frame_id)
    w.u32(m.height)
    w.u32(m.width)
    w.string(m.distortion_model)
    w.doubles(m.d, counted=True)
    for arr in (m.k, m.r, m.p):
        w.doubles(arr, counted=False)
    w.u32(m.binning_x)
    w.u32(m.binning_y)
    x, y, h, wd, rect = m.roi
    for v in (x, y, h, wd):
        w.u32(v)
    w.u8(1 if rect else 0)
    return w.bytes()


def with_stamp(data: bytes, stamp: Stamp) -> bytes:
    """The same serialized message (one that starts with a Header) with another stamp."""
    return data[:4] + struct.pack('<iI' if data[1] == 1 else '>iI', *stamp) + data[12:]


# --- geometry_msgs ------------------------------------------------------------------------------
def encode_pose_array(stamp: Stamp, frame_id: str, poses) -> bytes:
    """PoseArray; poses: a sequence of 7-sequences or an (n, 7) array."""
    head = _head(stamp, frame_id)
    pos = len(head)
    p4 = -pos & 3
    pos += p4 + 4
    if isinstance(poses, np.ndarray):
        a = np.ascontiguousarray(poses, dtype='<f8').reshape(-1, 7)
        n, body = len(a), a.tobytes()
    else:
        n = len(poses)
        body = struct.pack(f'<{7 * n}d', *[v for p in poses for v in p]) if n else b''
        if len(body) != 56 * n:
            raise ValueError('a pose has 7 values')
    return b''.join((head, _PAD[p4], _U32.pack(n), _PAD[(4 - pos) % 8] if n else b'', body))


def decode_pose_array(data: bytes) -> tuple[Stamp, str, list[Pose7]]:
    """(stamp, frame_id, the poses)."""
    e, stamp, frame, pos = _read_head(data)
    pos += -pos & 3
    try:
        n = struct.unpack_from(e + 'I', data, pos)[0]
        pos += 4
        if n == 0:
            return stamp, frame, []
        flat = struct.unpack_from(f'{e}{7 * n}d', data, pos + (4 - pos) % 8)
    except struct.error:
        raise ValueError('serialized message ends early') from None
    return stamp, frame, [flat[i:i + 7] for i in range(0, 7 * n, 7)]


def encode_point_stamped(stamp: Stamp, frame_id: str, x: float, y: float, z: float) -> bytes:
    head = _head(stamp, frame_id)
    return b''.join((head, _PAD[(4 - len(head)) % 8], _D3.pack(x, y, z)))


def decode_point_stamped(data: bytes) -> tuple[Stamp, str, tuple[float, float, float]]:
    e, stamp, frame, pos = _read_head(data)
    try:
        return stamp, frame, struct.unpack_from(e + '3d', data, pos + (4 - pos) % 8)
    except struct.error:
        raise ValueError('serialized message ends early') from None


def encode_pose_stamped(stamp: Stamp, frame_id: str, pose: Sequence[float]) -> bytes:
    w = Writer()
    w.header(stamp, frame_id)
    w.pose(pose)
    return w.bytes()


# --- nav_msgs/Path ------------------------------------------------------------------------------
def encode_path(stamp: Stamp, frame_id: str, poses, pose_stamps: Sequence[Stamp] | None = None,
                pose_frames: Sequence[str] | None = None) -> bytes:
    """Path; each PoseStamped gets the path's stamp and frame unless given its own.

    poses: 7-sequences or an (n, 7) array.
    """
    head = _head(stamp, frame_id)
    pos = len(head)
    p4 = -pos & 3
    pos += p4 + 4
    n = len(poses)
    parts = [head, _PAD[p4], _U32.pack(n)]
    for i in range(n):
        # an element: its header (4-aligned, so no pad before it here), pad to 8, 7 doubles
        eh = _STAMP.pack(*(stamp if pose_stamps is None else pose_stamps[i])) + _str_chunk(
            frame_id if pose_frames is None else pose_frames[i])
        pos += len(eh)
        pad = (4 - pos) % 8
        parts += (eh, _PAD[pad], _D7.pack(*poses[i]))
        pos += pad + 56
    return b''.join(parts)


def path_xy(data: bytes) -> tuple[Stamp, list[tuple[float, float]]]:
    """Only the stamp and each pose's (x, y): what a path follower reads."""
    r = Reader(data)
    stamp, _ = r.header()
    n = r.u32()
    out = []
    e2 = r.e + '2d'
    unpack = struct.unpack_from
    buf = r.data
    try:
        for _ in range(n):
            r.align(4)
            r.pos += 8                          # the pose's stamp
            r.pos += 4 + unpack(r.e + 'I', buf, r.pos)[0]   # its frame_id
            r.align(8)
            out.append(unpack(e2, buf, r.pos))
            r.pos += 56
    except struct.error:
        raise ValueError('serialized message ends early') from None
    if r.pos > len(buf):
        raise ValueError('serialized message ends early')
    return stamp, out


# --- diagnostic_msgs/DiagnosticArray -----------------------------------------------------------
class StatusFields(NamedTuple):
    level: int
    name: str
    message: str
    hardware_id: str
    values: list[tuple[str, str]]


def encode_diagnostic_array(stamp: Stamp, frame_id: str,
                            status: Sequence[StatusFields]) -> bytes:
    buf = bytearray(_head(stamp, frame_id))
    buf += _PAD[-len(buf) & 3]
    buf += _U32.pack(len(status))
    for st in status:
        buf.append(st.level)
        for text in (st.name, st.message, st.hardware_id):
            buf += _PAD[-len(buf) & 3]
            buf += _str_chunk(text)
        buf += _PAD[-len(buf) & 3]
        buf += _U32.pack(len(st.values))
        for k, v in st.values:
            buf += _PAD[-len(buf) & 3]
            buf += _str_chunk(k)
            buf += _PAD[-len(buf) & 3]
            buf += _str_chunk(v)
    return bytes(buf)



def decode_diagnostic_array(data: bytes) -> tuple[Stamp, str, list[StatusFields]]:
    """(stamp, frame_id, statuses): what soccer-console reads of every */status."""
    r = Reader(data)
    stamp, frame = r.header()
    out = []
    for _ in range(r.u32()):
        level = r.u8()
        name, message, hw = r.string(), r.string(), r.string()
        values = [(r.string(), r.string()) for _ in range(r.u32())]
        out.append(StatusFields(level, name, message, hw, values))
    return stamp, frame, out

# --- std_msgs/UInt8MultiArray --------------------------------------------------------------------
def encode_uint8_multi_array(data, dims: Sequence[tuple[str, int, int]] = (),
                             data_offset: int = 0) -> bytes:
    """dims: (label, size, stride) of the layout; data: bytes or any byte buffer."""
    if not dims and data_offset == 0:
        d = bytes(data)
        return _EMPTY_LAYOUT + _U32.pack(len(d)) + d
    w = Writer()
    w.u32(len(dims))
    for label, size, stride in dims:
        w.string(label)
        w.u32(size)
        w.u32(stride)
    w.u32(data_offset)
    w.octets(data)
    return w.bytes()


_EMPTY_LAYOUT = ENCAPSULATION_LE + _U32.pack(0) + _U32.pack(0)


def decode_uint8_multi_array(data: bytes) -> tuple[list[tuple[str, int, int]], int, bytes]:
    """(dims, data_offset, data)."""
    if len(data) >= 16 and data[:8] == _EMPTY_LAYOUT[:8]:  # little endian, no dims: commands
        off, n = struct.unpack_from('<II', data, 8)
        if 16 + n <= len(data):
            return [], off, data[16:16 + n]
    r = Reader(data)
    dims = []
    for _ in range(r.u32()):
        label = r.string()
        dims.append((label, r.u32(), r.u32()))
    off = r.u32()
    return dims, off, bytes(r.octets())


# --- nav_msgs/OccupancyGrid ----------------------------------------------------------------------
class GridInfo(NamedTuple):
    map_load_time: Stamp
    resolution: float          # float32 on the wire
    width: int
    height: int
    origin: Pose7


def encode_occupancy_grid(stamp: Stamp, frame_id: str, info: GridInfo, data) -> bytes:
    """data: int8 values, any buffer of width * height bytes (or a sequence of ints)."""
    w = Writer()
    w.header(stamp, frame_id)
    w.stamp(info.map_load_time)
    w.pack(_F32, 4, info.resolution)
    w.u32(info.width)
    w.u32(info.height)
    w.pose(info.origin)
    if not isinstance(data, (bytes, bytearray, memoryview)):
        data = np.ascontiguousarray(data, dtype=np.int8)   # row by row, as tobytes()
    w.octets(data)
    return w.bytes()


_F32 = struct.Struct('<f')


def decode_occupancy_grid(data: bytes) -> tuple[Stamp, str, GridInfo, np.ndarray]:
    """(stamp, frame_id, info, cells as int8, row by row): soccer-console's potentials."""
    r = Reader(data)
    stamp, frame = r.header()
    t = r.stamp()
    res = r.unpack('f', 4, 4)[0]
    width, height = r.u32(), r.u32()
    origin = r.pose()
    cells = np.frombuffer(r.octets(), dtype=np.int8)
    return stamp, frame, GridInfo(t, res, width, height, origin), cells
