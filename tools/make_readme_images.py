#!/usr/bin/env python3
"""Draws the README's pictures: a simulated camera frame and vision's debug image of it."""
from __future__ import annotations

import pathlib

import cv2

from soccer_msgs_py.camera import CameraModel
from soccer_sim.renderer import Renderer
from soccer_sim.world import SimConfig, SimWorld
from soccer_vision.debug import draw_debug
from soccer_vision.pipeline import VisionPipeline

OUT = pathlib.Path(__file__).resolve().parent.parent / 'docs' / 'img'


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    w = SimWorld(SimConfig(seed=3, opponent='chasers'))
    w.step(1.5)  # let the chasers leave the kickoff formation
    cam = CameraModel.default(640, 480)
    rgb = Renderer(cam).render(w)
    result = VisionPipeline(cam).process(rgb)
    debug = draw_debug(rgb, result, cam)
    cv2.imwrite(str(OUT / 'camera.png'), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(OUT / 'vision_debug.png'), cv2.cvtColor(debug, cv2.COLOR_RGB2BGR))
    print('wrote', OUT / 'camera.png', OUT / 'vision_debug.png')


if __name__ == '__main__':
    main()
