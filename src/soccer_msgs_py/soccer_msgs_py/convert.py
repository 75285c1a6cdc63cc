"""Conversions between the domain types and the ROS messages of INTERFACES.md.

What no camera can see counts as not seen here, for every node at once: a pose with a non-finite
value, a non-unit quaternion or a position beyond the walls by more than PLAUSIBLE_MARGIN_M is
a lost robot (a missing opponent, no ball, no goal). A message in a frame other than `field`
is refused (RefusedInput: the node's callback guard logs it and the node goes on).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PointStamped, Pose, PoseArray, PoseStamped, Quaternion
from nav_msgs.msg import Path
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import Header, UInt8MultiArray

from .camera import CameraModel
from .geometry import FIELD, NUM_HOME_ROBOTS, quaternion_to_yaw, yaw_to_quaternion
from .node_runner import RefusedInput
from .topics import CAMERA_FRAME, FIELD_FRAME
from .types import NAN, Ball, Command, RobotPose, WorldSnapshot
from .wire import cdr

# Beyond the walls by more than this: no piece on the field can be there (a goal is 0.15 m
# deep, a robot 0.1 m across).
PLAUSIBLE_MARGIN_M = 0.3
# A unit quaternion, up to what float32 publishers and rounding leave.
QUATERNION_NORM_TOLERANCE = 1e-3


def plausible_xy(x: float, y: float) -> bool:
    """Finite and on the field or at most PLAUSIBLE_MARGIN_M beyond its walls."""
    return (math.isfinite(x) and math.isfinite(y)
            and FIELD.inside(x, y, margin=-PLAUSIBLE_MARGIN_M))


def plausible_quaternion(x: float, y: float, z: float, w: float) -> bool:
    n = x * x + y * y + z * z + w * w   # NaN compares False
    return abs(n - 1.0) <= 2.0 * QUATERNION_NORM_TOLERANCE


def check_frame(frame_id: str, expected: str = FIELD_FRAME) -> None:
    """Raises RefusedInput unless a message is in the expected frame."""
    if frame_id != expected:
        raise RefusedInput(f"frame_id {frame_id!r}, expected {expected!r}")


# --- time ------------------------------------------------------------------------------
def stamp_to_sec(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_to_ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def ns_to_stamp(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def sec_to_stamp(t: float) -> Time:
    return ns_to_stamp(int(round(t * 1e9)))


def header(stamp: Time, frame_id: str = FIELD_FRAME) -> Header:
    return Header(stamp=stamp, frame_id=frame_id)


# --- poses -----------------------------------------------------------------------------
def pose_from_xy_yaw(x: float, y: float, yaw: float = 0.0, z: float = 0.0) -> Pose:
    qx, qy, qz, qw = yaw_to_quaternion(yaw)
    return Pose(position=Point(x=float(x), y=float(y), z=float(z)),
                orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def robot_to_pose(r: RobotPose) -> Pose:
    if not r.active:
        return pose_from_xy_yaw(NAN, NAN, 0.0)
    return pose_from_xy_yaw(r.x, r.y, r.theta)


def pose_to_robot(p: Pose) -> RobotPose:
    o = p.orientation
    return _pose7_to_robot((p.position.x, p.position.y, p.position.z, o.x, o.y, o.z, o.w))


def home_to_msg(robots: Sequence[RobotPose], stamp: Time) -> PoseArray:
    """One pose per home robot, index = robot id; lost robots have NaN x/y."""
    return PoseArray(header=header(stamp), poses=[robot_to_pose(r) for r in robots])


def msg_to_home(msg: PoseArray, count: int = NUM_HOME_ROBOTS) -> tuple[RobotPose, ...]:
    check_frame(msg.header.frame_id)
    robots = [pose_to_robot(p) for p in msg.poses[:count]]
    robots += [RobotPose.lost()] * (count - len(robots))
    return tuple(robots)


def opponents_to_msg(opponents: Iterable[tuple[float, float]], stamp: Time) -> PoseArray:
    return PoseArray(header=header(stamp),
                     poses=[pose_from_xy_yaw(x, y, 0.0) for x, y in opponents])


def msg_to_opponents(msg: PoseArray) -> tuple[tuple[float, float], ...]:
    check_frame(msg.header.frame_id)
    return tuple((p.position.x, p.position.y) for p in msg.poses
                 if plausible_xy(p.position.x, p.position.y))


def ball_to_msg(ball: Ball, stamp: Time, z: float = 0.0) -> PointStamped:
    zz = z if ball.active else NAN
    return PointStamped(header=header(stamp), point=Point(x=float(ball.x), y=float(ball.y), z=zz))


def msg_to_ball(msg: PointStamped) -> Ball:
    check_frame(msg.header.frame_id)
    if not plausible_xy(msg.point.x, msg.point.y):
        return Ball()
    return Ball(msg.point.x, msg.point.y)


def point_to_msg(xy: tuple[float, float] | None, stamp: Time) -> PointStamped:
    """A goal point; None becomes the NaN 'no goal'."""
    x, y = (NAN, NAN) if xy is None else xy
    return PointStamped(header=header(stamp), point=Point(x=float(x), y=float(y), z=0.0))


def msg_to_point(msg: PointStamped) -> tuple[float, float] | None:
    """A goal; NaN (no goal) and an implausible point are None."""
    check_frame(msg.header.frame_id)
    if not plausible_xy(msg.point.x, msg.point.y):
        return None
    return (msg.point.x, msg.point.y)


# --- world -----------------------------------------------------------------------------
def world_to_msgs(w: WorldSnapshot) -> tuple[PoseArray, PoseArray, PointStamped]:
    stamp = sec_to_stamp(w.stamp)
    return (home_to_msg(w.home, stamp), opponents_to_msg(w.opponents, stamp),
            ball_to_msg(w.ball, stamp))


def msgs_to_world(home: PoseArray, opponents: PoseArray, ball: PointStamped) -> WorldSnapshot:
    return WorldSnapshot(stamp=stamp_to_sec(home.header.stamp), home=msg_to_home(home),
                         opponents=msg_to_opponents(opponents), ball=msg_to_ball(ball))


# --- commands and paths ----------------------------------------------------------------------
def command_to_msg(c: Command) -> UInt8MultiArray:
    return UInt8MultiArray(data=bytes([c.way, c.power]))


def msg_to_command(msg: UInt8MultiArray) -> Command:
    """Raises ValueError for anything but [way 1..9, power 0..10]."""
    data = bytes(msg.data)
    if len(data) != 2:
        raise ValueError(f'command must have 2 bytes [way, power], got {len(data)}')
    return Command(data[0], data[1])


def path_to_msg(points: Sequence[tuple[float, float]], stamp: Time) -> Path:
    h = header(stamp)
    return Path(header=h,
                poses=[PoseStamped(header=h, pose=pose_from_xy_yaw(x, y)) for x, y in points])


def msg_to_path(msg: Path) -> list[tuple[float, float]]:
    return [(p.pose.position.x, p.pose.position.y) for p in msg.poses]


# --- camera ----------------------------------------------------------------------------
def camera_to_info(cam: CameraModel, stamp: Time) -> CameraInfo:
    info = CameraInfo(header=header(stamp, CAMERA_FRAME), height=cam.height, width=cam.width,
                      distortion_model='plumb_bob')
    info.d = [float(v) for v in cam.distortion]
    info.k = [cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0]
    info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    info.p = [cam.fx, 0.0, cam.cx, 0.0, 0.0, cam.fy, cam.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return info


def info_to_camera(info: CameraInfo, pose: PoseStamped | None = None) -> CameraModel:
    """A camera model from CameraInfo (and the camera's pose, default pose when None)."""
    d = list(info.d) + [0.0] * 5
    if info.distortion_model not in ('plumb_bob', 'rational_polynomial', ''):
        raise ValueError(f'unsupported distortion model {info.distortion_model!r}')
    k = info.k
    # A NaN or zero focal length would put every pixel nowhere: vision says why instead.
    for name, v in (('fx', k[0]), ('fy', k[4])):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f'focal length {name} must be finite and positive, got {v}')
    for name, v in (('cx', k[2]), ('cy', k[5])):
        if not math.isfinite(v):
            raise ValueError(f'principal point {name} must be finite, got {v}')
    if not all(math.isfinite(v) for v in d[:5]):
        raise ValueError(f'distortion must be finite, got {list(info.d)}')
    cam = CameraModel(int(info.width), int(info.height), k[0], k[4], k[2], k[5],
                      tuple(float(v) for v in d[:5]))
    if pose is not None:
        p, o = pose.pose.position, pose.pose.orientation
        cam = cam.with_pose((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
    return cam


def camera_pose_msg(cam: CameraModel, stamp: Time) -> PoseStamped:
    x, y, z = cam.position
    qx, qy, qz, qw = cam.orientation
    return PoseStamped(header=header(stamp),
                       pose=Pose(position=Point(x=x, y=y, z=z),
                                 orientation=Quaternion(x=qx, y=qy, z=qz, w=qw)))


def image_to_msg(rgb, stamp: Time):
    """An HxWx3 uint8 array as an rgb8 Image (tobytes: assigning the array is ~1000x slower)."""
    from sensor_msgs.msg import Image
    h, w = rgb.shape[:2]
    return Image(header=header(stamp, CAMERA_FRAME), height=h, width=w, encoding='rgb8',
                 is_bigendian=0, step=w * 3, data=rgb.tobytes())


def msg_to_image(msg):
    """An rgb8/bgr8 Image as an HxWx3 uint8 RGB array (a view when already rgb8)."""
    import numpy as np
    if msg.encoding not in ('rgb8', 'bgr8'):
        raise ValueError(f'unsupported image encoding {msg.encoding!r} (need rgb8 or bgr8)')
    if msg.width <= 0 or msg.height <= 0:
        raise ValueError(f'image size must be positive, got {msg.width}x{msg.height}')
    buf = np.frombuffer(msg.data, dtype=np.uint8)
    img = buf.reshape(msg.height, msg.step)[:, :msg.width * 3].reshape(msg.height, msg.width, 3)
    return img[:, :, ::-1] if msg.encoding == 'bgr8' else img


# --- the same messages serialized (CDR bytes), for raw publishers and subscriptions ------------
# Each *_to_cdr makes exactly the bytes rclpy would serialize from the matching *_to_msg, and
# each cdr_to_* returns what the matching msg_to_* returns from the deserialized message (with
# the header stamp in ns first); tests/test_cdr.py checks both against rclpy. Stamps are ns.
def sec_to_ns(t: float) -> int:
    """The stamp of sec_to_stamp(t), in ns."""
    return int(round(t * 1e9))


def _pose7(x: float, y: float, yaw: float, z: float = 0.0) -> tuple[float, ...]:
    return (float(x), float(y), float(z)) + yaw_to_quaternion(yaw)


def _robot_pose7(r: RobotPose) -> tuple[float, ...]:
    return _pose7(NAN, NAN, 0.0) if not r.active else _pose7(r.x, r.y, r.theta)


def _pose7_to_robot(p: Sequence[float]) -> RobotPose:
    """NaN x/y is a lost robot; so is any pose no camera could have seen."""
    if not (plausible_xy(p[0], p[1]) and plausible_quaternion(p[3], p[4], p[5], p[6])):
        return RobotPose.lost()
    return RobotPose(p[0], p[1], quaternion_to_yaw(p[3], p[4], p[5], p[6]))


def poses_to_cdr(poses: Iterable[tuple[float, float, float]], stamp_ns: int,
                 frame_id: str = FIELD_FRAME) -> bytes:
    """A PoseArray of (x, y, yaw) poses on the floor, each as pose_from_xy_yaw makes it."""
    return cdr.encode_pose_array(cdr.ns_to_stamp(stamp_ns), frame_id,
                                 [_pose7(x, y, yaw) for x, y, yaw in poses])


def home_to_cdr(robots: Sequence[RobotPose], stamp_ns: int) -> bytes:
    return cdr.encode_pose_array(cdr.ns_to_stamp(stamp_ns), FIELD_FRAME,
                                 [_robot_pose7(r) for r in robots])


def cdr_to_home(data: bytes, count: int = NUM_HOME_ROBOTS) -> tuple[int, tuple[RobotPose, ...]]:
    stamp, frame, poses = cdr.decode_pose_array(data)
    check_frame(frame)
    robots = [_pose7_to_robot(p) for p in poses[:count]]
    robots += [RobotPose.lost()] * (count - len(robots))
    return cdr.stamp_to_ns(stamp), tuple(robots)


def opponents_to_cdr(opponents: Iterable[tuple[float, float]], stamp_ns: int) -> bytes:
    return cdr.encode_pose_array(cdr.ns_to_stamp(stamp_ns), FIELD_FRAME,
                                 [_pose7(x, y, 0.0) for x, y in opponents])


def cdr_to_opponents(data: bytes) -> tuple[int, tuple[tuple[float, float], ...]]:
    stamp, frame, poses = cdr.decode_pose_array(data)
    check_frame(frame)
    return cdr.stamp_to_ns(stamp), tuple((p[0], p[1]) for p in poses if plausible_xy(p[0], p[1]))


def ball_to_cdr(ball: Ball, stamp_ns: int, z: float = 0.0) -> bytes:
    return cdr.encode_point_stamped(cdr.ns_to_stamp(stamp_ns), FIELD_FRAME, float(ball.x),
                                    float(ball.y), z if ball.active else NAN)


def cdr_to_ball(data: bytes) -> tuple[int, Ball]:
    stamp, frame, (x, y, _z) = cdr.decode_point_stamped(data)
    check_frame(frame)
    ball = Ball(x, y) if plausible_xy(x, y) else Ball()
    return cdr.stamp_to_ns(stamp), ball


def point_to_cdr(xy: tuple[float, float] | None, stamp_ns: int) -> bytes:
    """A goal point; None becomes the NaN 'no goal' (as point_to_msg)."""
    x, y = (NAN, NAN) if xy is None else xy
    return cdr.encode_point_stamped(cdr.ns_to_stamp(stamp_ns), FIELD_FRAME, float(x), float(y), 0.0)


def cdr_to_point(data: bytes) -> tuple[int, tuple[float, float] | None]:
    stamp, frame, (x, y, _z) = cdr.decode_point_stamped(data)
    check_frame(frame)
    xy = (x, y) if plausible_xy(x, y) else None
    return cdr.stamp_to_ns(stamp), xy


_COMMAND_CDR = {}


def command_to_cdr(c: Command) -> bytes:
    b = _COMMAND_CDR.get(c)
    if b is None:
        b = _COMMAND_CDR[c] = cdr.encode_uint8_multi_array(bytes([c.way, c.power]))
    return b


def cdr_to_command_bytes(data: bytes) -> bytes:
    """The data of a serialized UInt8MultiArray (what bytes(msg.data) gives)."""
    return cdr.decode_uint8_multi_array(data)[2]


def cdr_to_command(data: bytes) -> Command:
    """Raises ValueError for anything but [way 1..9, power 0..10] (as msg_to_command)."""
    d = cdr_to_command_bytes(data)
    if len(d) != 2:
        raise ValueError(f'command must have 2 bytes [way, power], got {len(d)}')
    return Command(d[0], d[1])


def path_to_cdr(points: Sequence[tuple[float, float]], stamp_ns: int) -> bytes:
    q = yaw_to_quaternion(0.0)
    return cdr.encode_path(cdr.ns_to_stamp(stamp_ns), FIELD_FRAME,
                           [(float(x), float(y), 0.0) + q for x, y in points])


def cdr_to_path(data: bytes) -> tuple[int, list[tuple[float, float]]]:
    stamp, xy = cdr.path_xy(data)
    return cdr.stamp_to_ns(stamp), xy


def image_to_cdr(rgb, stamp_ns: int, frame_id: str = CAMERA_FRAME) -> bytes:
    """image_to_msg's Image serialized; the array is copied once, straight into the bytes."""
    import numpy as np
    h, w = rgb.shape[:2]
    return cdr.encode_image(cdr.ns_to_stamp(stamp_ns), frame_id, h, w, 'rgb8', w * 3,
                            np.ascontiguousarray(rgb, dtype=np.uint8))


def cdr_to_image(data: bytes):
    """(stamp ns, the Image's fields, msg_to_image of it: a view into data, no copy).

    Raises ValueError as msg_to_image does (encoding, or data that does not fit the size)."""
    f = cdr.decode_image(data)
    return cdr.stamp_to_ns(f.stamp), f, msg_to_image(f)
