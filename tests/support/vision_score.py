"""Scores the vision against the test renderer's ground truth (for tests and the benchmark)."""
from __future__ import annotations

import math

import numpy as np
from vision_render import DISTURBANCES, VisionRenderer, make_camera, random_scene

from soccer_vision.config import VisionConfig
from soccer_vision.pipeline import VisionPipeline

MATCH_M = 0.02  # a report within 2 cm of a true object is that object; farther is false


def evaluate(width: int, height: int, disturbance: str, frames: int, seed: int = 0,
             config: VisionConfig | None = None, overrides: dict | None = None,
             paint: dict | None = None) -> dict:
    d = dict(DISTURBANCES[disturbance])
    d.update(overrides or {})
    dist = d.pop('distortion', (0.0,) * 5)
    n_specks = d.pop('specks', 0)
    cam = make_camera(width, height, dist)
    ren = VisionRenderer(cam, paint=paint)
    pipe = VisionPipeline(cam, config or VisionConfig())
    rng = np.random.default_rng(seed)
    present = ided = 0
    pos_err: list[float] = []
    head_err: list[float] = []
    balls = ball_found = 0
    false_pos = 0
    opp_present = opp_found = 0
    for _ in range(frames):
        scene = random_scene(rng, n_specks=n_specks)
        img = ren.render(scene, rng=rng, **d)
        res = pipe.process(img)
        for rid, pose in enumerate(res.home):
            truth = scene.home.get(rid)
            if truth is not None:
                present += 1
            if not pose.active:
                continue
            if truth is None or math.hypot(pose.x - truth[0], pose.y - truth[1]) > MATCH_M:
                false_pos += 1
                continue
            ided += 1
            pos_err.append(math.hypot(pose.x - truth[0], pose.y - truth[1]))
            dth = (pose.theta - truth[2] + math.pi) % (2 * math.pi) - math.pi
            head_err.append(abs(math.degrees(dth)))
        if len(scene.balls) == 1:
            balls += 1
            if res.ball.active:
                bx, by = scene.balls[0]
                if math.hypot(res.ball.x - bx, res.ball.y - by) <= MATCH_M:
                    ball_found += 1
                else:
                    false_pos += 1
        opp_present += len(scene.opponents)
        for ox, oy in res.opponents:
            if any(math.hypot(ox - tx, oy - ty) <= MATCH_M for tx, ty in scene.opponents):
                opp_found += 1
            else:
                false_pos += 1
    return {
        'resolution': f'{width}x{height}', 'disturbance': disturbance, 'frames': frames,
        'id_rate': ided / max(present, 1),
        'pos_median_mm': 1000 * float(np.median(pos_err)) if pos_err else float('nan'),
        'head_median_deg': float(np.median(head_err)) if head_err else float('nan'),
        'ball_rate': ball_found / max(balls, 1),
        'opp_rate': opp_found / max(opp_present, 1),
        'false_positives': false_pos,
    }
