"""The --hardware path without hardware: the OpenCV capture node on an image sequence, and
soccer-match --hardware with its bridge writing to a pseudo-terminal as to a USB radio."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rosutil import node_env, spin_until, stop_node

pytestmark = pytest.mark.timeout(600)


def _frames(tmp_path: Path, n: int = 3, width: int = 320, height: int = 240) -> tuple[str, list]:
    """PNG frames of the simulator's field (lossless, unlike a video codec)."""
    import cv2

    from soccer_msgs_py.camera import CameraModel
    from soccer_sim.renderer import Renderer
    from soccer_sim.world import SimConfig, SimWorld
    w = SimWorld(SimConfig(seed=1, opponent='idle'))
    r = Renderer(CameraModel.default(width, height), noise=0.0)
    imgs = []
    for i in range(n):
        rgb = r.render(w)
        imgs.append(rgb.copy())
        cv2.imwrite(str(tmp_path / f'frame_{i:03d}.png'), rgb[:, :, ::-1])
        w.step(0.2)
    return str(tmp_path / 'frame_%03d.png'), imgs


def test_capture_node_publishes_the_camera_topics(tmp_path, ros_domain, ros_context):
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import CameraInfo, Image

    from soccer_msgs_py import topics
    from soccer_msgs_py.camera import CameraModel
    from soccer_msgs_py.convert import info_to_camera, msg_to_image, stamp_to_ns
    from soccer_msgs_py.qos import LATCHED, SENSOR_SUB
    pattern, imgs = _frames(tmp_path)
    node = Node('test_capture_listener', context=ros_context)
    images, infos, poses = [], [], []
    node.create_subscription(Image, topics.CAMERA_IMAGE, images.append, SENSOR_SUB)
    node.create_subscription(CameraInfo, topics.CAMERA_INFO, infos.append, SENSOR_SUB)
    node.create_subscription(PoseStamped, topics.CAMERA_POSE, poses.append, LATCHED)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    p = subprocess.Popen([sys.executable, '-m', 'soccer_vision.capture', '--ros-args',
                          '-p', f'device:={pattern}', '-p', 'width:=320', '-p', 'height:=240'],
                         env=node_env(ros_domain), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        assert spin_until(ex, lambda: len(infos) >= 8 and poses, 60.0), 'no camera topics'
    finally:
        rc, _, err = stop_node(p)
        ex.shutdown()
        node.destroy_node()
    assert rc == 0 and 'Traceback' not in err, err
    info_stamps = {stamp_to_ns(i.header.stamp) for i in infos}
    for msg in images:
        assert msg.encoding == 'rgb8' and (msg.width, msg.height) == (320, 240)
        assert stamp_to_ns(msg.header.stamp) in info_stamps or msg is images[-1]
        rgb = msg_to_image(msg)
        assert any(np.array_equal(rgb, ref) for ref in imgs)  # the frames, looped, unchanged
    assert info_to_camera(infos[0]) == CameraModel.default(320, 240)
    assert poses[0].pose.position.z == pytest.approx(1.5)


def test_match_in_hardware_mode_drives_the_radio_from_the_camera(tmp_path, ros_domain):
    from soccer_msgs_py.rf_protocol import StreamDecoder
    pattern, _ = _frames(tmp_path)
    master, slave = os.openpty()
    os.set_blocking(master, False)
    summary = tmp_path / 'summary.json'
    cmd = [str(Path(sys.executable).parent / 'soccer-match'), '--hardware',
           '--domain', str(ros_domain),
           '--camera-device', pattern, '--serial-port', os.ttyname(slave), '--duration', '4',
           '--no-progress', '--summary', str(summary), '--log-dir', str(tmp_path / 'logs')]
    p = subprocess.Popen(cmd, env=node_env(ros_domain), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    wire = bytearray()
    end = time.monotonic() + 300
    while p.poll() is None and time.monotonic() < end:
        try:
            wire += os.read(master, 4096)
        except BlockingIOError:
            time.sleep(0.02)
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    os.close(master)
    os.close(slave)
    assert p.returncode == 0, err[-3000:]
    s = json.loads(summary.read_text())
    assert s['mode'] == 'hardware' and 'sim' not in s['exit_codes']
    assert s['frames']['capture'] > 0
    assert set(s['exit_codes']) == {'capture', 'vision', 'planner', 'strategy', 'rf_bridge'}
    assert s['frames']['vision'] > 0 and s['frames']['strategy'] > 0
    frames = StreamDecoder().feed(bytes(wire))
    assert {f.robot for f in frames} == {0, 1, 2}, f'{len(wire)} bytes on the wire'
