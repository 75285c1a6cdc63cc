"""soccer-vision-calibrate: references from one frame, written as a parameter file."""
from __future__ import annotations

import subprocess

import cv2
import numpy as np
import yaml

from rosutil import BIN
from soccer_vision.config import VisionConfig
from soccer_vision.params import params_to_config
from vision_render import VisionRenderer, make_camera, random_scene
from vision_score import evaluate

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
