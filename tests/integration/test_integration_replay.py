"""A recording of a run, replayed into a fresh vision node, gives the recorded vision outputs."""
from __future__ import annotations

import math

import pytest
from rosutil import spin_until

from soccer_bringup.config import MatchConfig
from soccer_bringup.lockstep import LockstepMatch

pytestmark = pytest.mark.timeout(600)
CAMERA = ('/camera/image_raw', '/camera/camera_info', '/camera/pose')
VISION = ('/vision/home_robots', '/vision/opponents', '/vision/ball')


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def _key(topic: str, msg) -> tuple:
    """A vision output as plain numbers (NaN-aware comparison below)."""
    if topic == '/vision/ball':
        return (msg.point.x, msg.point.y)
    return tuple(v for p in msg.poses for v in (p.position.x, p.position.y, p.orientation.z,
                                                 p.orientation.w))


def test_recording_replays_into_vision_with_the_same_outputs(tmp_path, ros_context):
    from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import CameraInfo, Image

    from soccer_msgs_py.convert import stamp_to_ns
    from soccer_msgs_py.qos import LATCHED, SENSOR_PUB, SENSOR_SUB
    from soccer_recording.bagfile import BagReader
    from soccer_vision.node import VisionNode

    rec = tmp_path / 'rec'
    with LockstepMatch(MatchConfig(opponent='chasers', seed=4, record=str(rec)),
                       context=ros_context) as m:
        for _ in range(50):
            assert m.step()
    types = {'/vision/home_robots': PoseArray, '/vision/opponents': PoseArray,
             '/vision/ball': PointStamped}
    reader = BagReader(rec)
    try:
        camera = [(b.topic, b.data) for b in reader.messages(list(CAMERA))]
        recorded: dict[tuple[str, int], tuple] = {}
        for b in reader.messages(list(VISION)):
            msg = deserialize_message(b.data, types[b.topic])
            recorded[(b.topic, stamp_to_ns(msg.header.stamp))] = _key(b.topic, msg)
    finally:
        reader.close()
    images = [d for t, d in camera if t == '/camera/image_raw']
    assert len(images) >= 45 and len(recorded) >= 3 * 45

    # A fresh vision node, fed the recorded camera one image at a time.
    feeder = Node('test_feeder', context=ros_context)
    pubs = {'/camera/image_raw': feeder.create_publisher(Image, CAMERA[0], SENSOR_PUB),
            '/camera/camera_info': feeder.create_publisher(CameraInfo, CAMERA[1], SENSOR_PUB),
            '/camera/pose': feeder.create_publisher(PoseStamped, CAMERA[2], LATCHED)}
    got: dict[tuple[str, int], tuple] = {}
    for topic, typ in types.items():
        feeder.create_subscription(
            typ, topic, lambda msg, topic=topic: got.__setitem__(
                (topic, stamp_to_ns(msg.header.stamp)), _key(topic, msg)), SENSOR_SUB)
    vision = VisionNode(context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(feeder)
    ex.add_node(vision)
    try:
        assert spin_until(ex, lambda: feeder.count_subscribers(CAMERA[0]) >= 1
                          and all(feeder.count_publishers(t) >= 1 for t in VISION), 30.0)
        for topic, data in camera:
            if topic == '/camera/pose':
                pubs[topic].publish(data)
        n_images = 0
        for topic, data in camera:
            if topic == '/camera/pose':
                continue
            pubs[topic].publish(data)
            if topic == '/camera/camera_info':  # an image and its info are out: wait for vision
                stamp = stamp_to_ns(deserialize_message(data, CameraInfo).header.stamp)
                n_images += 1
                assert spin_until(ex, lambda s=stamp: all((t, s) in got for t in VISION), 20.0), \
                    f'no vision output for the image at {stamp * 1e-9:.2f} s'
        assert n_images >= 45
    finally:
        ex.shutdown()
        vision.destroy_node()
        feeder.destroy_node()
    common = set(got) & set(recorded)
    assert len(common) >= 3 * 45
    for k in sorted(common):
        a, b = got[k], recorded[k]
        assert len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b)), f'{k}: {a} != {b}'
