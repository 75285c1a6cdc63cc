"""The debug image of thesis Figure 3.15: ids, circles and heading arrows on the camera image."""
from __future__ import annotations

import math

import cv2
import numpy as np

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.geometry import COVER

from .pipeline import VisionResult


def draw_debug(rgb: np.ndarray, result: VisionResult, camera: CameraModel) -> np.ndarray:
    img = np.ascontiguousarray(rgb).copy()
    scale = max(1, int(round(img.shape[1] / 320)))
    r = max(4, int(round(0.05 / camera.metres_per_pixel(COVER.top_height))))
    for rid, pose in enumerate(result.home):
        px = result.home_px[rid] if rid < len(result.home_px) else None
        if not pose.active or px is None:
            continue
        c = (int(round(px[0])), int(round(px[1])))
        ahead = [pose.x + 0.07 * math.cos(pose.theta), pose.y + 0.07 * math.sin(pose.theta),
                 COVER.top_height]
        tip = camera.project(np.array([ahead]))[0]
        cv2.circle(img, c, r, (80, 160, 255), scale)
        cv2.arrowedLine(img, c, (int(round(tip[0])), int(round(tip[1]))), (255, 255, 255), scale,
                        tipLength=0.3)
        cv2.putText(img, f'R{rid}', (c[0] + r, c[1] - r), cv2.FONT_HERSHEY_SIMPLEX, 0.35 * scale,
                    (255, 255, 255), scale)
    for (u, v), (x, y), th in zip(result.opponents_px, result.opponents,
                                  result.opponent_headings):
        c = (int(round(u)), int(round(v)))
        cv2.circle(img, c, r, (255, 230, 0), scale)
        if th is not None:   # its heading, where its front patches were seen
            tip = camera.project(np.array([[x + 0.07 * math.cos(th), y + 0.07 * math.sin(th),
                                            COVER.top_height]]))[0]
            cv2.arrowedLine(img, c, (int(round(tip[0])), int(round(tip[1]))), (255, 230, 0),
                            scale, tipLength=0.3)
    if result.ball_px is not None:
        cv2.circle(img, (int(round(result.ball_px[0])), int(round(result.ball_px[1]))),
                   max(3, r // 2), (255, 40, 40), scale)
    for i, e in enumerate(result.errors[:4]):
        cv2.putText(img, e, (3, 12 * scale * (i + 1)), cv2.FONT_HERSHEY_SIMPLEX, 0.33 * scale,
                    (255, 80, 80), 1)
    return img
