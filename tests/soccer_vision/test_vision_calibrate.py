"""soccer-vision-calibrate: references from one frame, written as a parameter file."""
from __future__ import annotations

import subprocess

import cv2
import numpy as np
import yaml
from rosutil import BIN
from vision_render import VisionRenderer, make_camera, random_scene
from vision_score import evaluate

from soccer_msgs_py import topics
from soccer_vision.config import VisionConfig
from soccer_vision.params import params_to_config

STRONG_CAST = {'cast': (1.35, 1.0, 0.7), 'noise': 3.0}  # well beyond "mild"


def test_calibration_command_writes_a_parameter_file_that_works(tmp_path):
    cam = make_camera(320, 240)
    img = VisionRenderer(cam).render(random_scene(np.random.default_rng(21)),
                                     rng=np.random.default_rng(22), **STRONG_CAST)
    frame = tmp_path / 'frame.png'
    cv2.imwrite(str(frame), img[:, :, ::-1])
    out = tmp_path / 'vision.yaml'
    p = subprocess.run([str(BIN / 'soccer-vision-calibrate'), str(frame), '-o', str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert 'wrote' in p.stdout
    params = yaml.safe_load(out.read_text())['soccer_vision']['ros__parameters']
    cfg = params_to_config(params)
    assert cfg != VisionConfig()
    # the cast moved the references: yellow now leans to red, as the camera sees it
    assert cfg.references['yellow'][1] < VisionConfig().references['yellow'][1]
    # on other frames with the same light: every robot, no false positive
    r = evaluate(320, 240, 'clean', 12, seed=5, config=cfg, overrides=STRONG_CAST)
    assert r['id_rate'] >= 0.99 and r['false_positives'] == 0 and r['ball_rate'] >= 0.99, r


def test_calibration_fails_in_one_line_without_objects(tmp_path):
    frame = tmp_path / 'empty.png'
    cv2.imwrite(str(frame), np.full((240, 320, 3), 60, np.uint8))
    p = subprocess.run([str(BIN / 'soccer-vision-calibrate'), str(frame), '-o',
                        str(tmp_path / 'x.yaml')], capture_output=True, text=True, timeout=120)
    assert p.returncode != 0
    assert len(p.stderr.strip().splitlines()) == 1 and 'no robot or ball' in p.stderr
    p = subprocess.run([str(BIN / 'soccer-vision-calibrate'), str(tmp_path / 'missing.png')],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and len(p.stderr.strip().splitlines()) == 1


def _write_bag(path, images, cam):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    with Writer(path, version=8) as w:
        # A recording has the fully qualified names.
        ci = w.add_connection(topics.absolute(topics.CAMERA_INFO), 'sensor_msgs/msg/CameraInfo',
                              typestore=ts)
        c = w.add_connection(topics.absolute(topics.CAMERA_IMAGE), 'sensor_msgs/msg/Image',
                             typestore=ts)
        for i, img in enumerate(images):
            h = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=i, nanosec=0),
                                         frame_id='camera_optical')
            m = T['sensor_msgs/msg/Image'](header=h, height=img.shape[0], width=img.shape[1],
                                           encoding='rgb8', is_bigendian=0, step=img.shape[1] * 3,
                                           data=np.frombuffer(img.tobytes(), np.uint8))
            w.write(c, 2 * i + 1, ts.serialize_cdr(m, 'sensor_msgs/msg/Image'))
            info = T['sensor_msgs/msg/CameraInfo'](
                header=h, height=cam.height, width=cam.width, distortion_model='plumb_bob',
                d=np.array(cam.distortion, float),
                k=np.array([cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1.0]), r=np.eye(3).ravel(),
                p=np.zeros(12), binning_x=0, binning_y=0,
                roi=T['sensor_msgs/msg/RegionOfInterest'](x_offset=0, y_offset=0, height=0, width=0,
                                                          do_rectify=False))
            w.write(ci, 2 * i + 2, ts.serialize_cdr(info, 'sensor_msgs/msg/CameraInfo'))


def test_calibration_from_a_bag_uses_its_camera_info(tmp_path):
    from vision_render import DISTORTION

    from soccer_vision.calibrate import load_frame
    cam = make_camera(320, 240, DISTORTION)
    ren = VisionRenderer(cam)
    rng = np.random.default_rng(8)
    imgs = [ren.render(random_scene(rng), rng=rng, **STRONG_CAST) for _ in range(3)]
    bag = tmp_path / 'bag'
    _write_bag(bag, imgs, cam)
    rgb, got = load_frame(str(bag), index=1)
    assert np.array_equal(rgb, imgs[1])
    assert got.distortion == cam.distortion and got.fx == cam.fx
    out = tmp_path / 'v.yaml'
    p = subprocess.run(
        [str(BIN / 'soccer-vision-calibrate'), str(bag), '--index', '2', '-o', str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert '3 home robots' in p.stdout
