"""Round trips of every conversion between domain types and ROS messages."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_msgs_py import convert as cv
from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.geometry import GRID, normalize_angle, quaternion_to_yaw, yaw_to_quaternion
from soccer_msgs_py.types import Ball, Command, RobotPose, WorldSnapshot


def test_angles_normalised_to_half_open_interval():
    assert normalize_angle(math.pi) == pytest.approx(math.pi)
    assert normalize_angle(-math.pi) == pytest.approx(math.pi)
    assert normalize_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    for a in np.linspace(-3.1, 3.1, 25):
        assert quaternion_to_yaw(*yaw_to_quaternion(a)) == pytest.approx(a)


def test_world_round_trip_with_nan_conventions():
    poses = (RobotPose(0.1, -0.2, 1.0), RobotPose.lost(), RobotPose(-0.5, 0.3, -2.5))
    w = WorldSnapshot(stamp=12.34, home=poses, opponents=((0.2, 0.2), (-0.7, 0.1)),
                      ball=Ball(0.05, -0.01))
    home, opp, ball = cv.world_to_msgs(w)
    assert len(home.poses) == 3 and math.isnan(home.poses[1].position.x)
    assert home.header.frame_id == 'field'
    assert cv.stamp_to_sec(home.header.stamp) == pytest.approx(12.34)
    back = cv.msgs_to_world(home, opp, ball)
    assert back.stamp == pytest.approx(12.34)
    assert not back.home[1].active and back.home[0].active
    for a, b in ((back.home[0], w.home[0]), (back.home[2], w.home[2])):
        assert (a.x, a.y, a.theta) == pytest.approx((b.x, b.y, b.theta))
    assert np.allclose(back.opponents, w.opponents)
    assert (back.ball.x, back.ball.y) == pytest.approx((0.05, -0.01))


def test_lost_ball_is_nan():
    msg = cv.ball_to_msg(Ball(), cv.sec_to_stamp(1.0))
    assert math.isnan(msg.point.x) and math.isnan(msg.point.y)
    assert not cv.msg_to_ball(msg).active


def test_short_home_array_pads_with_lost():
    home = cv.home_to_msg([RobotPose(0, 0, 0)], cv.sec_to_stamp(0))
    got = cv.msg_to_home(home)
    assert len(got) == 3 and got[0].active and not got[1].active and not got[2].active


def test_command_round_trip_and_rejects():
    for way in range(1, 10):
        for power in range(11):
            assert cv.msg_to_command(cv.command_to_msg(Command(way, power))) == Command(way, power)
    from std_msgs.msg import UInt8MultiArray
    for bad in ([8], [8, 10, 1], [0, 5], [8, 11]):
        with pytest.raises(ValueError):
            cv.msg_to_command(UInt8MultiArray(data=bytes(bad)))


def test_goal_point_round_trip():
    assert cv.msg_to_point(cv.point_to_msg(None, cv.sec_to_stamp(0))) is None
    point = cv.msg_to_point(cv.point_to_msg((0.3, -0.4), cv.sec_to_stamp(0)))
    assert point == pytest.approx((0.3, -0.4))


def test_path_round_trip():
    pts = [GRID.cell_centre(i, j) for i, j in ((3, 4), (4, 5), (5, 5))]
    assert np.allclose(cv.msg_to_path(cv.path_to_msg(pts, cv.sec_to_stamp(2.0))), pts)


def test_stamp_ns_round_trip():
    for ns in (0, 1, 999_999_999, 1_000_000_000, 123_456_789_012):
        assert cv.stamp_to_ns(cv.ns_to_stamp(ns)) == ns


@pytest.mark.parametrize('w,h', [(320, 240), (640, 480), (333, 201)])
def test_camera_info_round_trip(w, h):
    cam = CameraModel.default(w, h, distortion=(-0.1, 0.02, 0.001, -0.001, 0.0))
    info = cv.camera_to_info(cam, cv.sec_to_stamp(0))
    assert info.header.frame_id == 'camera_optical' and info.distortion_model == 'plumb_bob'
    assert info.k[2] == pytest.approx((w - 1) / 2) and info.k[5] == pytest.approx((h - 1) / 2)
    pose = cv.camera_pose_msg(cam, cv.sec_to_stamp(0))
    back = cv.info_to_camera(info, pose)
    assert back == cam


def test_image_round_trip_rgb_and_bgr():
    rgb = np.random.default_rng(0).integers(0, 255, (24, 32, 3), dtype=np.uint8)
    msg = cv.image_to_msg(rgb, cv.sec_to_stamp(0))
    assert msg.encoding == 'rgb8' and msg.step == 96
    assert np.array_equal(cv.msg_to_image(msg), rgb)
    msg.encoding = 'bgr8'
    assert np.array_equal(cv.msg_to_image(msg), rgb[:, :, ::-1])
    msg.encoding = 'mono8'
    with pytest.raises(ValueError):
        cv.msg_to_image(msg)
