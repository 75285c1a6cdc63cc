"""soccer-vision as a process: camera topics in, all four outputs per image, debug image."""
from __future__ import annotations

import math
import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import spin_until, start_node, stop_node
from sensor_msgs.msg import CameraInfo, Image
from vision_render import DISTORTION, VisionRenderer, make_camera, random_scene

from soccer_msgs_py import convert, qos, topics
from soccer_msgs_py.camera import FRAME_PERIOD_S

pytestmark = pytest.mark.timeout(120)


def _stamp_key(h) -> int:
    return convert.stamp_to_ns(h.stamp)


# The vision outputs a test driver keeps, each by its image stamp.
OUTPUTS = {
    'home': (PoseArray, topics.VISION_HOME),
    'opp': (PoseArray, topics.VISION_OPPONENTS),
    'ball': (PointStamped, topics.VISION_BALL),
    'status': (DiagnosticArray, topics.VISION_STATUS),
    'debug': (Image, topics.VISION_DEBUG_IMAGE),
}


def keep_by_stamp(node: Node, got: dict[str, dict[int, object]], *names: str) -> None:
    """Subscribes `node` to the named outputs, keeping each message in got[name][stamp]."""
    for name in names:
        typ, topic = OUTPUTS[name]
        got.setdefault(name, {})
        node.create_subscription(
            typ,
            topic,
            lambda m, k=name: got[k].__setitem__(_stamp_key(m.header), m),
            qos.SENSOR_SUB,
        )


def test_node_answers_every_image_with_all_outputs(ros_domain, ros_context):
    cam = make_camera(320, 240, DISTORTION)  # distortion travels in CameraInfo
    scene = random_scene(np.random.default_rng(3))
    img = VisionRenderer(cam).render(scene, noise=3.0, rng=np.random.default_rng(4))
    proc = start_node('soccer-vision', ros_domain)
    node = Node('vision_test_driver', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    try:
        got: dict[str, dict[int, object]] = {'debug': {}}
        keep_by_stamp(node, got, 'home', 'opp', 'ball', 'status')
        pub_img = node.create_publisher(Image, topics.CAMERA_IMAGE, qos.SENSOR_PUB)
        pub_info = node.create_publisher(CameraInfo, topics.CAMERA_INFO, qos.SENSOR_PUB)
        pub_pose = node.create_publisher(PoseStamped, topics.CAMERA_POSE, qos.LATCHED)
        pub_pose.publish(convert.camera_pose_msg(cam, convert.sec_to_stamp(0.0)))
        assert spin_until(ex, lambda: pub_img.get_subscription_count() > 0, 60.0), 'node not up'
        sent: list[int] = []
        frame = [0]

        def send() -> None:
            frame[0] += 1
            stamp = convert.sec_to_stamp(frame[0] * FRAME_PERIOD_S)
            pub_img.publish(convert.image_to_msg(img, stamp))
            pub_info.publish(convert.camera_to_info(cam, stamp))
            sent.append(convert.stamp_to_ns(stamp))

        def complete() -> list[int]:
            return [s for s in sent if all(s in got[k] for k in ('home', 'opp', 'ball', 'status'))]

        end = time.monotonic() + 60.0
        while len(complete()) < 3 and time.monotonic() < end:
            send()
            spin_until(ex, lambda: False, 0.1)
        done = complete()
        assert len(done) >= 3, f'outputs: { {k: len(v) for k, v in got.items()} }'
        s = done[-1]
        home = convert.msg_to_home(got['home'][s])
        for rid, (x, y, th) in scene.home.items():
            assert home[rid].active
            assert math.hypot(home[rid].x - x, home[rid].y - y) < 0.003
            assert abs(math.remainder(home[rid].theta - th, 2 * math.pi)) < math.radians(3)
        assert got['home'][s].header.frame_id == topics.FIELD_FRAME
        opp = [convert.pose_to_robot(p) for p in got['opp'][s].poses]
        assert len(opp) == len(scene.opponents)
        for tx, ty, tth in scene.opponents:   # the yellow robots, each with its heading
            o = min(opp, key=lambda o: math.hypot(o.x - tx, o.y - ty))
            assert math.hypot(o.x - tx, o.y - ty) < 0.003
            assert abs(math.remainder(o.theta - tth, 2 * math.pi)) < math.radians(3)
        ball = convert.msg_to_ball(got['ball'][s])
        bx, by = scene.balls[0]
        assert math.hypot(ball.x - bx, ball.y - by) < 0.003
        status = got['status'][s].status[0]
        keys = {kv.key: kv.value for kv in status.values}
        assert float(keys['processing_ms']) > 0 and int(keys['home']) == 3

        # the debug image: only produced once someone listens, then with the image's stamp
        keep_by_stamp(node, got, 'debug')
        end = time.monotonic() + 60.0
        while not got['debug'] and time.monotonic() < end:
            send()
            spin_until(ex, lambda: bool(got['debug']), 0.1)
        assert got['debug'], 'no debug image'
        dbg = next(iter(got['debug'].values()))
        assert (dbg.width, dbg.height, dbg.encoding) == (320, 240, 'rgb8')
        drawn = convert.msg_to_image(dbg)
        assert np.any(drawn != img)  # labels, circles and arrows were drawn
    finally:
        node.destroy_node()
        rc, out, err = stop_node(proc, signal.SIGINT)
    assert rc == 0, err
    assert 'Traceback' not in err


def test_node_rejects_bad_parameters_in_one_line(ros_domain):
    p = start_node('soccer-vision', ros_domain, '-p', 'mode:=nonsense')
    out, err = p.communicate(timeout=60.0)
    assert p.returncode != 0
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and 'mode' in lines[0], err


def test_node_exits_cleanly_on_sigterm(ros_domain, ros_context):
    p = start_node('soccer-vision', ros_domain)
    probe = Node('vision_probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(probe)
    try:
        up = spin_until(ex, lambda: 'soccer_vision' in probe.get_node_names(), 60.0)
    finally:
        probe.destroy_node()
        rc, out, err = stop_node(p, signal.SIGTERM, timeout=60.0)
    assert up, err
    assert rc == 0, err
    assert 'Traceback' not in err


def _vision_in_process(ros_context):
    """The vision node and a driver node in this process (typed publishers and subscribers,
    as any camera driver and user would have; the node itself takes and sends CDR bytes)."""
    from soccer_vision.node import VisionNode
    vision = VisionNode(context=ros_context)
    drv = Node('vision_raw_driver', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(vision)
    ex.add_node(drv)
    got: dict[str, dict[int, object]] = {}
    keep_by_stamp(drv, got, 'home', 'ball', 'status')
    pubs = (drv.create_publisher(Image, topics.CAMERA_IMAGE, qos.SENSOR_PUB),
            drv.create_publisher(CameraInfo, topics.CAMERA_INFO, qos.SENSOR_PUB))
    return vision, drv, ex, got, pubs


def test_changed_camera_info_is_used_and_unchanged_info_keeps_the_camera(ros_context):
    # Two cameras that differ only in their lens: positions seen through the wrong model are
    # centimetres off near the edges, so answers from the right one prove the info was taken.
    cam_a, cam_b = make_camera(320, 240, DISTORTION), make_camera(320, 240)
    scene = random_scene(np.random.default_rng(11))
    imgs = {c: VisionRenderer(c).render(scene, noise=2.0, rng=np.random.default_rng(5))
            for c in (cam_a, cam_b)}
    from soccer_vision.pipeline import VisionPipeline
    wrong = VisionPipeline(cam_a).process(imgs[cam_b]).home   # the test's own guard
    worst_wrong = max(math.hypot(wrong[r].x - x, wrong[r].y - y) if wrong[r].active else 1.0
                      for r, (x, y, _) in scene.home.items())
    assert worst_wrong > 0.01
    vision, drv, ex, got, (pub_img, pub_info) = _vision_in_process(ros_context)
    try:
        assert spin_until(ex, lambda: pub_img.get_subscription_count() > 0, 30.0)
        seen_cameras = []
        for k, cam in enumerate([cam_a, cam_a, cam_a, cam_b, cam_b]):
            stamp = convert.sec_to_stamp((k + 1) * FRAME_PERIOD_S)
            pub_img.publish(convert.image_to_msg(imgs[cam], stamp))
            pub_info.publish(convert.camera_to_info(cam, stamp))
            s = convert.stamp_to_ns(stamp)
            assert spin_until(ex, lambda s=s: s in got['home'] and s in got['status'], 30.0)
            seen_cameras.append(vision._camera)
            home = convert.msg_to_home(got['home'][s])
            for rid, (x, y, _) in scene.home.items():
                assert home[rid].active
                assert math.hypot(home[rid].x - x, home[rid].y - y) < 0.003, (k, rid)
        # the same info with new stamps is not taken again: one camera object for frames 1-3
        assert seen_cameras[0] is seen_cameras[1] is seen_cameras[2]
        assert seen_cameras[3] == cam_b.with_pose(cam_b.position, cam_b.orientation)
    finally:
        vision.destroy_node()
        drv.destroy_node()


def test_unreadable_image_still_gets_every_output_nothing_seen(ros_context):
    vision, drv, ex, got, (pub_img, pub_info) = _vision_in_process(ros_context)
    try:
        assert spin_until(ex, lambda: pub_img.get_subscription_count() > 0, 30.0)
        stamp = convert.sec_to_stamp(1.0)
        msg = convert.image_to_msg(np.zeros((240, 320, 3), np.uint8), stamp)
        msg.encoding = 'mono16'
        pub_img.publish(msg)
        pub_info.publish(convert.camera_to_info(make_camera(320, 240), stamp))
        s = convert.stamp_to_ns(stamp)
        assert spin_until(ex, lambda: all(s in got[k] for k in got), 30.0)
        home = convert.msg_to_home(got['home'][s])
        assert len(got['home'][s].poses) == 3 and not any(r.active for r in home)
        assert not convert.msg_to_ball(got['ball'][s]).active
        st = got['status'][s].status[0]
        assert st.level == DiagnosticStatus.WARN and 'mono16' in st.message
        assert got['home'][s].header.frame_id == topics.FIELD_FRAME
    finally:
        vision.destroy_node()
        drv.destroy_node()
