"""soccer_msgs_py.wire.cdr and the *_cdr conversions against rclpy's own serializer (the oracle).

Both directions for every type: our encoder's bytes are rclpy.serialization.serialize_message's
for the same message built as rclpy objects (same length, and rclpy deserializes them into a
message equal to that one field by field; they differ only in alignment padding, which rclpy
leaves uninitialised and we zero), and our decoder's fields are those of the message rclpy
serialized. Random messages: strings of every length mod 4 (alignment
padding), non-ASCII text, empty and long sequences, NaN, infinities, -0.0, extreme stamps,
large and odd-sized images. Floats are compared by their bits, so NaN counts as equal only to
the very same NaN.
"""
from __future__ import annotations

import math
import struct

import cdr_decoders as dec
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, Pose, PoseArray, PoseStamped, Quaternion
from nav_msgs.msg import MapMetaData, OccupancyGrid, Path
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import Header, MultiArrayDimension, MultiArrayLayout, UInt8MultiArray

from soccer_msgs_py import convert as cv
from soccer_msgs_py.types import Ball, Command, RobotPose
from soccer_msgs_py.wire import cdr

RNG = np.random.default_rng(20261212)
SPECIAL = [math.nan, math.inf, -math.inf, -0.0, 0.0, 1e308, -5e-324, 1.0]
TEXT = 'abcdefghijklmnopqrstuvwxyz_/ABC0123456789éß⚽'


def rfloat() -> float:
    if RNG.random() < 0.25:
        return SPECIAL[RNG.integers(len(SPECIAL))]
    return float(RNG.normal() * 10.0 ** int(RNG.integers(-3, 4)))


def rstr(max_len: int = 11) -> str:
    n = int(RNG.integers(0, max_len + 1))
    return ''.join(TEXT[i] for i in RNG.integers(0, len(TEXT), n))


def rstamp() -> tuple[int, int]:
    if RNG.random() < 0.2:
        return (int(RNG.choice([-2**31, 2**31 - 1, 0])), int(RNG.choice([0, 2**32 - 1])))
    return int(RNG.integers(-2**31, 2**31)), int(RNG.integers(0, 2**32))


def rpose() -> tuple[float, ...]:
    return tuple(rfloat() for _ in range(7))


def bits(v):
    """Floats as their bit patterns (so NaN == NaN), recursively through containers."""
    if isinstance(v, float):
        return ('f', struct.pack('<d', v))
    if isinstance(v, (list, tuple)):
        return [bits(x) for x in v]
    return v


def fields(msg):
    """A ROS message as nested lists of its field values (floats as bits)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return [fields(getattr(msg, k)) for k in msg.get_fields_and_field_types()]
    if (getattr(msg, 'typecode', '') in ('B', 'b')
            or getattr(msg, 'dtype', None) in (np.uint8, np.int8)):
        return ('octets', bytes(msg))
    if isinstance(msg, (list, tuple, np.ndarray)) or type(msg).__name__ == 'array':
        return [fields(x) for x in (msg.tolist() if hasattr(msg, 'tolist') else msg)]
    if isinstance(msg, (float, np.floating)):
        return bits(float(msg))
    return msg


def same(ours: bytes, typed) -> bool:
    """ours is the serialized form of the rclpy message typed (see the module's docstring)."""
    ref = serialize_message(typed)
    assert len(ours) == len(ref), (len(ours), len(ref))
    a, b = np.frombuffer(ours, np.uint8), np.frombuffer(ref, np.uint8)
    diff = np.flatnonzero(a != b)
    assert not a[diff].any(), f'differs at {diff[:10]} beyond padding'
    assert fields(deserialize_message(ours, type(typed))) == fields(typed)
    return True


def time_msg(s) -> Time:
    return Time(sec=s[0], nanosec=s[1])


def header_msg(s, f) -> Header:
    return Header(stamp=time_msg(s), frame_id=f)


def pose_msg(p) -> Pose:
    return Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                orientation=Quaternion(x=p[3], y=p[4], z=p[5], w=p[6]))


def pose_tuple(p: Pose) -> tuple[float, ...]:
    return (p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y,
            p.orientation.z, p.orientation.w)


def stamp_of(h: Header) -> tuple[int, int]:
    return (h.stamp.sec, h.stamp.nanosec)


CASES = range(60)


@pytest.mark.parametrize('case', CASES)
def test_clock(case):
    s = rstamp()
    typed = Clock(clock=time_msg(s))
    ref = serialize_message(typed)
    assert same(cdr.encode_clock(s), typed)
    assert cdr.decode_clock(ref) == s


@pytest.mark.parametrize('case', CASES)
def test_pose_array(case):
    s, f = rstamp(), rstr()
    poses = [rpose() for _ in range(int(RNG.integers(0, 9)))]
    typed = PoseArray(header=header_msg(s, f), poses=[pose_msg(p) for p in poses])
    ref = serialize_message(typed)
    assert same(cdr.encode_pose_array(s, f, poses), typed)
    if poses:
        assert same(cdr.encode_pose_array(s, f, np.array(poses)), typed)
    s2, f2, p2 = cdr.decode_pose_array(ref)
    assert (s2, f2) == (s, f) and bits(p2) == bits(poses)
    assert cdr.header_stamp_ns(ref) == s[0] * 10**9 + s[1]


@pytest.mark.parametrize('case', CASES)
def test_point_and_pose_stamped(case):
    s, f, p = rstamp(), rstr(), rpose()
    typed = PointStamped(header=header_msg(s, f), point=Point(x=p[0], y=p[1], z=p[2]))
    ref = serialize_message(typed)
    assert same(cdr.encode_point_stamped(s, f, *p[:3]), typed)
    assert bits(cdr.decode_point_stamped(ref)) == bits((s, f, p[:3]))
    typed = PoseStamped(header=header_msg(s, f), pose=pose_msg(p))
    ref = serialize_message(typed)
    assert same(cdr.encode_pose_stamped(s, f, p), typed)
    assert bits(dec.decode_pose_stamped(ref)) == bits((s, f, p))


@pytest.mark.parametrize('case', CASES)
def test_path(case):
    s, f = rstamp(), rstr()
    n = int(RNG.choice([0, 1, 2, 3, 30, 200]))
    poses = [rpose() for _ in range(n)]
    msg = Path(header=header_msg(s, f),
               poses=[PoseStamped(header=header_msg(s, f), pose=pose_msg(p)) for p in poses])
    ref = serialize_message(msg)
    assert same(cdr.encode_path(s, f, poses), msg)
    got = dec.decode_path(ref)
    assert (got.stamp, got.frame_id) == (s, f) and bits(got.poses) == bits(poses)
    assert got.pose_stamps == [s] * n and got.pose_frames == [f] * n
    assert bits(cdr.path_xy(ref)) == bits((s, [p[:2] for p in poses]))
    # each pose with its own stamp and frame
    stamps, frames = [rstamp() for _ in poses], [rstr() for _ in poses]
    msg = Path(header=header_msg(s, f),
               poses=[PoseStamped(header=header_msg(a, b), pose=pose_msg(p))
                      for a, b, p in zip(stamps, frames, poses)])
    ref = serialize_message(msg)
    assert same(cdr.encode_path(s, f, poses, stamps, frames), msg)
    got = dec.decode_path(ref)
    assert got.pose_stamps == stamps and got.pose_frames == frames
    assert bits(got.poses) == bits(poses)
    assert bits(cdr.path_xy(ref)) == bits((s, [p[:2] for p in poses]))


@pytest.mark.parametrize('case', CASES)
def test_image(case):
    s, f = rstamp(), rstr()
    h, w = int(RNG.integers(0, 9)), int(RNG.integers(0, 9))
    enc = RNG.choice(['rgb8', 'bgr8', 'mono8', '16UC1', rstr()])
    step = w * 3 + int(RNG.integers(0, 3))
    data = RNG.integers(0, 256, h * step, dtype=np.uint8)
    big = int(RNG.integers(0, 2))
    msg = Image(header=header_msg(s, f), height=h, width=w, encoding=str(enc), is_bigendian=big,
                step=step, data=data.tobytes())
    ref = serialize_message(msg)
    assert same(cdr.encode_image(s, f, h, w, str(enc), step, data, big), msg)
    got = cdr.decode_image(ref)
    assert got[:7] == (s, f, h, w, enc, big, step) and bytes(got.data) == data.tobytes()


@pytest.mark.parametrize('size', [(240, 320), (480, 640), (1, 1), (7, 5), (1080, 1920)])
def test_large_image_and_conversions(size):
    rgb = RNG.integers(0, 256, size + (3,), dtype=np.uint8)
    ns = int(RNG.integers(0, 10**12))
    typed = cv.image_to_msg(rgb, cv.ns_to_stamp(ns))
    ref = serialize_message(typed)
    assert same(cv.image_to_cdr(rgb, ns), typed)
    stamp, fields, img = cv.cdr_to_image(ref)
    assert stamp == ns and fields.encoding == 'rgb8'
    typed = cv.msg_to_image(deserialize_message(ref, Image))
    assert img.shape == typed.shape and np.array_equal(img, typed) and np.array_equal(img, rgb)
    assert not img.flags.owndata  # a view into the bytes, no copy
    # a non-contiguous array (a crop) is serialized as its pixels
    crop = rgb[:, ::2]
    assert same(cv.image_to_cdr(crop, ns), cv.image_to_msg(crop, cv.ns_to_stamp(ns)))


def test_bgr_image_and_bad_images_raise_as_msg_to_image():
    rgb = RNG.integers(0, 256, (4, 6, 3), dtype=np.uint8)
    msg = cv.image_to_msg(rgb, cv.ns_to_stamp(5))
    msg.encoding = 'bgr8'
    _, _, img = cv.cdr_to_image(serialize_message(msg))
    assert np.array_equal(img, cv.msg_to_image(msg))
    for bad in ('mono8', 'short'):
        m = cv.image_to_msg(rgb, cv.ns_to_stamp(5))
        if bad == 'mono8':
            m.encoding = 'mono8'
        else:
            m.data = m.data[:-1]
        with pytest.raises(ValueError) as typed:
            cv.msg_to_image(m)
        with pytest.raises(ValueError) as raw:
            cv.cdr_to_image(serialize_message(m))
        assert type(raw.value) is type(typed.value)


@pytest.mark.parametrize('case', CASES)
def test_camera_info(case):
    s, f, model = rstamp(), rstr(), rstr()
    d = tuple(rfloat() for _ in range(int(RNG.choice([0, 1, 5, 8]))))
    k, r, p = (tuple(rfloat() for _ in range(n)) for n in (9, 9, 12))
    roi = tuple(int(v) for v in RNG.integers(0, 2**32, 4)) + (bool(RNG.integers(0, 2)),)
    bx, by = (int(v) for v in RNG.integers(0, 2**32, 2))
    h, w = (int(v) for v in RNG.integers(0, 2**32, 2))
    msg = CameraInfo(header=header_msg(s, f), height=h, width=w, distortion_model=model,
                     d=list(d), k=list(k), r=list(r), p=list(p), binning_x=bx, binning_y=by,
                     roi=RegionOfInterest(x_offset=roi[0], y_offset=roi[1], height=roi[2],
                                          width=roi[3], do_rectify=roi[4]))
    ref = serialize_message(msg)
    info = cdr.CameraInfoFields(s, f, h, w, model, d, k, r, p, bx, by, roi)
    ours = cdr.encode_camera_info(info)
    assert same(ours, msg)
    assert bits(list(dec.decode_camera_info(ref))) == bits(list(info))
    s2 = rstamp()
    msg.header.stamp = time_msg(s2)
    assert same(cdr.with_stamp(ours, s2), msg)


@pytest.mark.parametrize('case', CASES)
def test_diagnostic_array(case):
    s, f = rstamp(), rstr()
    status = [cdr.StatusFields(int(RNG.integers(0, 256)), rstr(), rstr(20), rstr(),
                               [(rstr(), rstr()) for _ in range(int(RNG.integers(0, 6)))])
              for _ in range(int(RNG.integers(0, 5)))]
    msg = DiagnosticArray(header=header_msg(s, f), status=[
        DiagnosticStatus(level=bytes([st.level]), name=st.name, message=st.message,
                         hardware_id=st.hardware_id,
                         values=[KeyValue(key=k, value=v) for k, v in st.values])
        for st in status])
    ref = serialize_message(msg)
    assert same(cdr.encode_diagnostic_array(s, f, status), msg)
    assert cdr.decode_diagnostic_array(ref) == (s, f, status)


@pytest.mark.parametrize('case', CASES)
def test_uint8_multi_array(case):
    data = RNG.integers(0, 256, int(RNG.choice([0, 1, 2, 3, 7, 1000])), dtype=np.uint8).tobytes()
    dims = [(rstr(), int(RNG.integers(0, 2**32)), int(RNG.integers(0, 2**32)))
            for _ in range(int(RNG.choice([0, 0, 1, 3])))]
    off = int(RNG.choice([0, 0, 5, 2**32 - 1]))
    msg = UInt8MultiArray(layout=MultiArrayLayout(
        dim=[MultiArrayDimension(label=a, size=b, stride=c) for a, b, c in dims], data_offset=off),
        data=data)
    ref = serialize_message(msg)
    assert same(cdr.encode_uint8_multi_array(data, dims, off), msg)
    assert cdr.decode_uint8_multi_array(ref) == (dims, off, data)


@pytest.mark.parametrize('case', CASES)
def test_occupancy_grid(case):
    s, f, t = rstamp(), rstr(), rstamp()
    w, h = int(RNG.integers(0, 50)), int(RNG.integers(0, 40))
    cells = RNG.integers(-128, 128, w * h, dtype=np.int8)
    res = float(np.float32(min(abs(rfloat()), 1e30) if RNG.random() < 0.9 else math.nan))
    origin = rpose()
    msg = OccupancyGrid(header=header_msg(s, f))
    msg.info = MapMetaData(map_load_time=time_msg(t), resolution=res, width=w, height=h,
                           origin=pose_msg(origin))
    msg.data = cells.tolist()
    ref = serialize_message(msg)
    info = cdr.GridInfo(t, res, w, h, origin)
    assert same(cdr.encode_occupancy_grid(s, f, info, cells), msg)
    assert same(cdr.encode_occupancy_grid(s, f, info, cells.tolist()), msg)
    # a 2-D array in any memory order goes row by row
    grid = cells.reshape(h, w)
    assert same(cdr.encode_occupancy_grid(s, f, info, np.asfortranarray(grid)), msg)
    s2, f2, info2, cells2 = cdr.decode_occupancy_grid(ref)
    assert (s2, f2) == (s, f) and bits(list(info2)) == bits(list(info))
    assert np.array_equal(cells2, cells)


def _samples() -> list[tuple]:
    """(decoder, serialized message) of every type, for the truncation test."""
    s = (12, 345)
    return [
        (cdr.decode_clock, cdr.encode_clock(s)),
        (cdr.decode_pose_array, cdr.encode_pose_array(s, 'field', [rpose(), rpose()])),
        (cdr.decode_point_stamped, cdr.encode_point_stamped(s, 'abc', 1.0, 2.0, 3.0)),
        (dec.decode_path, cdr.encode_path(s, 'field', [rpose(), rpose(), rpose()])),
        (cdr.path_xy, cdr.encode_path(s, 'field', [rpose(), rpose(), rpose()])),
        (cdr.decode_image, cdr.encode_image(s, 'cam', 2, 2, 'rgb8', 6, bytes(12))),
        (cdr.decode_diagnostic_array, cdr.encode_diagnostic_array(
            s, '', [cdr.StatusFields(1, 'a', 'bc', 'def', [('k', 'v')])])),
        (cdr.decode_uint8_multi_array, cdr.encode_uint8_multi_array(b'\x08\x0a', [('x', 2, 2)])),
        (cdr.decode_occupancy_grid, cdr.encode_occupancy_grid(
            s, 'field', cdr.GridInfo(s, 0.5, 2, 2, rpose()), bytes(4))),
        (dec.decode_camera_info, cdr.encode_camera_info(cdr.CameraInfoFields(
            s, 'camera_optical', 240, 320, 'plumb_bob', (0.0,) * 5, (1.0,) * 9, (0.0,) * 9,
            (0.0,) * 12))),
    ]


def test_truncated_or_foreign_data_raises_value_error():
    for decode, data in _samples():
        decode(data)
        for n in range(len(data)):
            with pytest.raises(ValueError):
                decode(data[:n])
        with pytest.raises(ValueError):
            decode(b'\x00\x03' + data[2:])   # XCDR2 / unknown encapsulation


def test_big_endian_input_is_read():
    be = b'\x00\x00\x00\x00' + struct.pack('>iI', 7, 9) + struct.pack('>I', 6) + b'field\x00' \
        + b'\x00' * 6 + struct.pack('>3d', 1.5, -2.0, math.inf)
    assert cdr.decode_point_stamped(be) == ((7, 9), 'field', (1.5, -2.0, math.inf))
    assert cdr.header_stamp_ns(be) == 7 * 10**9 + 9


# --- the domain conversions: *_to_cdr == serialize(*_to_msg), cdr_to_* == msg_to_*(...) ----------
def _robots() -> list[RobotPose]:
    out = []
    for _ in range(int(RNG.integers(0, 5))):
        out.append(RobotPose.lost() if RNG.random() < 0.3 else
                   RobotPose(rfloat(), rfloat(), float(RNG.uniform(-4, 4))))
    return out


@pytest.mark.parametrize('case', CASES)
def test_domain_conversions_match_typed_ones(case):
    ns = int(RNG.integers(0, 2**31 * 10**9))
    stamp = cv.ns_to_stamp(ns)
    robots = _robots()
    typed = cv.home_to_msg(robots, stamp)
    ref = serialize_message(typed)
    assert same(cv.home_to_cdr(robots, ns), typed)
    s, got = cv.cdr_to_home(ref)
    assert s == ns and bits([(r.x, r.y, r.theta) for r in got]) == bits(
        [(r.x, r.y, r.theta) for r in cv.msg_to_home(deserialize_message(ref, PoseArray))])

    opp = [(rfloat(), rfloat()) for _ in range(int(RNG.integers(0, 5)))]
    typed = cv.opponents_to_msg(opp, stamp)
    ref = serialize_message(typed)
    assert same(cv.opponents_to_cdr(opp, ns), typed)
    s, got = cv.cdr_to_opponents(ref)
    assert s == ns and bits(got) == bits(cv.msg_to_opponents(deserialize_message(ref, PoseArray)))

    ball = Ball() if RNG.random() < 0.3 else Ball(rfloat(), rfloat())
    z = rfloat()
    typed = cv.ball_to_msg(ball, stamp, z)
    ref = serialize_message(typed)
    assert same(cv.ball_to_cdr(ball, ns, z), typed)
    s, got = cv.cdr_to_ball(ref)
    want = cv.msg_to_ball(deserialize_message(ref, PointStamped))
    assert s == ns and bits((got.x, got.y)) == bits((want.x, want.y))

    xy = None if RNG.random() < 0.3 else (rfloat(), rfloat())
    typed = cv.point_to_msg(xy, stamp)
    ref = serialize_message(typed)
    assert same(cv.point_to_cdr(xy, ns), typed)
    s, got = cv.cdr_to_point(ref)
    assert s == ns and bits(got) == bits(cv.msg_to_point(deserialize_message(ref, PointStamped)))

    pts = [(rfloat(), rfloat()) for _ in range(int(RNG.choice([0, 1, 5, 30])))]
    typed = cv.path_to_msg(pts, stamp)
    ref = serialize_message(typed)
    assert same(cv.path_to_cdr(pts, ns), typed)
    s, got = cv.cdr_to_path(ref)
    assert s == ns and bits(got) == bits(cv.msg_to_path(deserialize_message(ref, Path)))

    t = float(RNG.uniform(0, 1e5))
    assert cv.ns_to_stamp(cv.sec_to_ns(t)) == cv.sec_to_stamp(t)


def test_commands_match_typed_ones_and_reject_the_same():
    for way in range(1, 10):
        for power in range(11):
            c = Command(way, power)
            typed = cv.command_to_msg(c)
            ref = serialize_message(typed)
            assert same(cv.command_to_cdr(c), typed)
            want = cv.msg_to_command(deserialize_message(ref, UInt8MultiArray))
            assert cv.cdr_to_command(ref) == want
    for bad in ([8], [8, 10, 1], [0, 5], [8, 11], []):
        typed = UInt8MultiArray(data=bytes(bad))
        ref = serialize_message(typed)
        assert cv.cdr_to_command_bytes(ref) == bytes(bad)
        with pytest.raises(ValueError):
            cv.cdr_to_command(ref)
