"""The shared layer against hostile input (issue 17): what no camera can see is not seen,
wrong frames and stamps from the future are refused, time jumping back starts afresh, and a
failing callback is one throttled line."""
from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import Point, Pose, PoseArray, Quaternion
from sensor_msgs.msg import Image

from soccer_msgs_py import convert, node_runner
from soccer_msgs_py.assembly import Piece, WorldAssembler
from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.node_runner import RefusedInput
from soccer_msgs_py.types import Ball, RobotPose
from soccer_msgs_py.wire import cdr

S = 1_000_000_000


def pose7(x, y, q=(0.0, 0.0, 0.0, 1.0)):
    return (x, y, 0.0) + tuple(q)


def home_cdr(poses, frame='field', stamp=S):
    return cdr.encode_pose_array(cdr.ns_to_stamp(stamp), frame, poses)


@pytest.mark.parametrize('pose', [
    pose7(1e9, 1e9), pose7(1e308, -1e308), pose7(math.inf, 0.0), pose7(0.0, 1.3),
    pose7(0.1, 0.1, (0.0, 0.0, math.nan, math.nan)), pose7(0.1, 0.1, (0.0, 0.0, 0.0, 0.0)),
    pose7(0.1, 0.1, (0.0, 0.0, 0.0, 2.0)), pose7(0.1, 0.1, (0.0, 0.0, 0.0, math.inf))])
def test_implausible_home_pose_is_a_lost_robot(pose):
    _, robots = convert.cdr_to_home(home_cdr([pose, pose7(0.2, -0.3)]))
    assert not robots[0].active and robots[1] == RobotPose(0.2, -0.3, 0.0)
    msg = PoseArray(header=convert.header(convert.ns_to_stamp(S)), poses=[Pose(
        position=Point(x=pose[0], y=pose[1], z=0.0),
        orientation=Quaternion(x=pose[3], y=pose[4], z=pose[5], w=pose[6]))])
    assert not convert.msg_to_home(msg)[0].active


def test_plausible_poses_pass_including_just_beyond_the_walls():
    q = convert.pose_from_xy_yaw(0, 0, 1.0).orientation
    near = pose7(1.1, -0.9, (q.x, q.y, q.z, q.w))   # in the goal, a bit beyond the wall
    _, robots = convert.cdr_to_home(home_cdr([near]))
    assert robots[0].active and robots[0].theta == pytest.approx(1.0)


def test_implausible_opponents_ball_and_goal_are_not_seen():
    opp = cdr.encode_pose_array(cdr.ns_to_stamp(S), 'field',
                                [pose7(0.3, 0.2), pose7(1e308, 0.0), pose7(-5.0, 0.0)])
    assert convert.cdr_to_opponents(opp)[1] == ((0.3, 0.2),)
    assert not convert.cdr_to_ball(convert.ball_to_cdr(Ball(1e308, 1e308), S))[1].active
    assert convert.cdr_to_point(convert.point_to_cdr((1e308, 0.0), S))[1] is None
    assert convert.cdr_to_point(convert.point_to_cdr((0.5, 0.5), S))[1] == (0.5, 0.5)


@pytest.mark.parametrize('frame', ['camera_optical', 'map', ''])
def test_a_message_in_another_frame_is_refused(frame):
    with pytest.raises(RefusedInput, match='frame_id'):
        convert.cdr_to_home(home_cdr([pose7(0.0, 0.0)], frame))
    with pytest.raises(RefusedInput, match='frame_id'):
        convert.cdr_to_opponents(home_cdr([pose7(0.0, 0.0)], frame))
    point = cdr.encode_point_stamped(cdr.ns_to_stamp(S), frame, 0.1, 0.1, 0.0)
    with pytest.raises(RefusedInput):
        convert.cdr_to_ball(point)
    with pytest.raises(RefusedInput):
        convert.cdr_to_point(point)
    msg = convert.point_to_msg((0.1, 0.1), convert.ns_to_stamp(S))
    msg.header.frame_id = frame
    with pytest.raises(RefusedInput):
        convert.msg_to_point(msg)


def test_a_nan_focal_length_says_why():
    info = convert.camera_to_info(CameraModel.default(), convert.ns_to_stamp(0))
    info.k[0] = math.nan
    with pytest.raises(ValueError, match='focal length fx'):
        convert.info_to_camera(info)


def test_an_empty_image_is_a_bad_image_not_a_crash():
    img = Image(width=0, height=0, encoding='rgb8', step=0, data=b'')
    with pytest.raises(ValueError, match='image size must be positive, got 0x0'):
        convert.msg_to_image(img)


# --- assembly ----------------------------------------------------------------------------------
def add_image(a: WorldAssembler, ns: int, now: int | None = None):
    out = None
    for kind, value in ((Piece.HOME, (RobotPose(0, 0, 0),) * 3), (Piece.OPPONENTS, ()),
                        (Piece.BALL, Ball(0, 0))):
        out = a.add(kind, ns, value, now)
    return out


def test_time_jumping_back_starts_afresh():
    a = WorldAssembler()
    assert add_image(a, 20 * S) is not None
    assert add_image(a, 20 * S - 40_000_000) is None   # a late image: dropped
    got = add_image(a, 40_000_000)                     # a restarted simulator
    assert got is not None and got.stamp == pytest.approx(0.04) and a.resets == 1
    assert add_image(a, 80_000_000) is not None


def test_a_stamp_from_the_future_is_refused_and_hides_nothing():
    a = WorldAssembler(max_future_s=1.0)
    now = 100 * S
    with pytest.raises(RefusedInput, match='ahead of the clock'):
        a.add(Piece.HOME, now + 3 * S, (), now)
    with pytest.raises(RefusedInput):
        a.add(Piece.BALL, 2_000_000_000 * S, Ball(), now)
    assert add_image(a, now, now) is not None             # the true image right after it
    assert add_image(a, now + S // 2, now) is not None    # within the bound
    assert add_image(WorldAssembler(), 2_000_000_000 * S, None) is not None  # no clock yet


# --- the callback guard ------------------------------------------------------------------------
class FakeLogger:
    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def warning(self, text):
        self.lines.append(('warning', text))

    def error(self, text):
        self.lines.append(('error', text))


class FakeNode:
    def __init__(self):
        self.logger = FakeLogger()

    def get_logger(self):
        return self.logger


def test_a_failing_callback_is_one_throttled_line_and_the_node_goes_on():
    node = FakeNode()
    seen = []

    def cb(msg):
        seen.append(msg)
        if msg == 'bad':
            raise OverflowError('cannot convert float infinity to integer')
        if msg == 'refused':
            raise RefusedInput('frame_id map, expected field')

    guarded = node_runner._guarded(node, 'callback on /vision/ball', cb)
    for _ in range(100):
        guarded('bad')
    guarded('refused')
    guarded('good')
    assert seen[-1] == 'good' and len(seen) == 102
    lines = node.logger.lines
    assert len(lines) == 2, lines
    assert lines[0][0] == 'error' and 'OverflowError' in lines[0][1]
    assert 'test_msgs_hardening.py' in lines[0][1]   # where it failed
    assert lines[1] == ('warning', 'callback on /vision/ball: refused: frame_id map, '
                                   'expected field')
    # after the period: one more line, with the count of those not shown
    throttle = node.__dict__['_soccer_guard_throttle']
    throttle._next = dict.fromkeys(throttle._next, 0.0)
    guarded('bad')
    assert len(node.logger.lines) == 3 and '99 more' in node.logger.lines[2][1]


def test_the_guard_keeps_the_callback_signature():
    """rclpy passes MessageInfo to callbacks that take two arguments: it reads the signature."""
    import inspect
    node = FakeNode()
    guarded = node_runner._guarded(node, 'x', lambda msg, info: None)
    assert len(inspect.signature(guarded).parameters) == 2
