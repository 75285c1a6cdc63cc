"""soccer-vision against hostile input and parameters (issue 17)."""
from __future__ import annotations

import math
import signal

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import spin_until, start_node, stop_node
from sensor_msgs.msg import CameraInfo, Image

from soccer_msgs_py import convert, qos, topics
from soccer_msgs_py.camera import CameraModel


class Harness:
    def __init__(self, ctx):
        self.node = n = Node('vision_hardening', context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(n)
        self.image = n.create_publisher(Image, topics.CAMERA_IMAGE, qos.SENSOR_PUB)
        self.info = n.create_publisher(CameraInfo, topics.CAMERA_INFO, qos.SENSOR_PUB)
        self.home: list[PoseArray] = []
        self.status: list[DiagnosticArray] = []
        n.create_subscription(PoseArray, topics.VISION_HOME, self.home.append, qos.SENSOR_SUB)
        n.create_subscription(DiagnosticArray, topics.VISION_STATUS, self.status.append,
                              qos.SENSOR_SUB)

    def until(self, cond, resend, timeout=30.0) -> bool:
        return spin_until(self.ex, cond, timeout, resend, spin_s=0.05)

    def messages(self) -> list[str]:
        return [s.message for a in self.status for s in a.status]

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()


@pytest.fixture
def harness(ros_context):
    h = Harness(ros_context)
    yield h
    h.close()


def finish(proc) -> str:
    rc, _out, err = stop_node(proc, signal.SIGINT)
    assert rc == 0 and 'Traceback' not in err, err
    return err


def test_an_empty_image_is_answered_and_the_node_goes_on(ros_domain, harness):
    h = harness
    proc = start_node('soccer-vision', ros_domain)
    stamp = [10**9]
    try:
        def empty():
            stamp[0] += 40_000_000
            h.image.publish(Image(header=convert.header(convert.ns_to_stamp(stamp[0]),
                                                        topics.CAMERA_FRAME),
                                  width=0, height=0, encoding='rgb8', step=0, data=b''))

        assert h.until(lambda: any('0x0' in m for m in h.messages()), empty), h.messages()
        assert proc.poll() is None, 'a 0x0 image stopped soccer-vision'
        n = len(h.home)

        def frame():
            stamp[0] += 40_000_000
            rgb = np.zeros((240, 320, 3), np.uint8)
            h.image.publish(convert.image_to_msg(rgb, convert.ns_to_stamp(stamp[0])))

        assert h.until(lambda: len(h.home) > n + 1, frame), 'no answer after the empty image'
    finally:
        finish(proc)


def test_a_nan_focal_length_is_reported_in_the_status(ros_domain, harness):
    h = harness
    proc = start_node('soccer-vision', ros_domain)
    stamp = [10**9]
    try:
        def frame():
            stamp[0] += 40_000_000
            st = convert.ns_to_stamp(stamp[0])
            info = convert.camera_to_info(CameraModel.default(), st)
            info.k[0] = math.nan
            h.info.publish(info)
            h.image.publish(convert.image_to_msg(np.zeros((240, 320, 3), np.uint8), st))

        assert h.until(lambda: any('focal length fx' in m for m in h.messages()), frame), \
            h.messages()[-3:]
    finally:
        finish(proc)


@pytest.mark.parametrize('args', [['-p', 'window_m:=-1.0'],
                                  ['-p', 'area_lo:=3.0', '-p', 'area_hi:=2.0'],
                                  ['-p', 'min_blob_area:=-3'], ['-p', 'min_saturation:=1.5']])
def test_bad_parameter_is_one_line_and_non_zero(ros_domain, args):
    proc = start_node('soccer-vision', ros_domain, *args)
    try:
        _out, err = proc.communicate(timeout=60)
    except Exception:
        proc.kill()
        raise
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert proc.returncode != 0 and len(lines) == 1 and 'cannot start' in lines[0], err
