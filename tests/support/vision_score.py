"""Scores the vision against the test renderer's ground truth (for tests and the benchmark)."""
from __future__ import annotations

import math

import numpy as np
from vision_render import DISTURBANCES, VisionRenderer, make_camera, random_scene

from soccer_msgs_py.types import Team
from soccer_vision.config import VisionConfig
from soccer_vision.pipeline import VisionPipeline

MATCH_M = 0.02  # a report within 2 cm of a true object is that object; farther is false


def _angle_deg(a: float, b: float) -> float:
    return abs(math.degrees((a - b + math.pi) % (2 * math.pi) - math.pi))


def _teams(scene, team: Team) -> tuple[dict, list]:
    """The scene's robots as (home by id, opponents) for a vision of `team`."""
    if team is Team.BLUE:
        return scene.home, list(scene.opponents)
    return dict(enumerate(scene.opponents)), [(x, y, th) for x, y, th in scene.home.values()]


def evaluate(width: int, height: int, disturbance: str, frames: int, seed: int = 0,
             config: VisionConfig | None = None, overrides: dict | None = None,
             paint: dict | None = None, team: Team = Team.BLUE) -> dict:
    d = dict(DISTURBANCES[disturbance])
    d.update(overrides or {})
    dist = d.pop('distortion', (0.0,) * 5)
    n_specks = d.pop('specks', 0)
    cast_range = d.pop('cast_range', None)
    cam = make_camera(width, height, dist)
    ren = VisionRenderer(cam, paint=paint)
    pipe = VisionPipeline(cam, config or VisionConfig(), team)
    rng = np.random.default_rng(seed)
    present = ided = 0
    pos_err: list[float] = []
    head_err: list[float] = []
    balls = ball_found = 0
    false_pos = 0
    opp_present = opp_found = 0
    opp_head_err: list[float] = []
    for _ in range(frames):
        scene = random_scene(rng, n_specks=n_specks)
        if cast_range is not None:
            d['cast'] = tuple(float(g) for g in rng.uniform(*cast_range, 3))
        img = ren.render(scene, rng=rng, **d)
        res = pipe.process(img)
        home, opps = _teams(scene, Team(team))
        for rid, pose in enumerate(res.home):
            truth = home.get(rid)
            if truth is not None:
                present += 1
            if not pose.active:
                continue
            if truth is None or math.hypot(pose.x - truth[0], pose.y - truth[1]) > MATCH_M:
                false_pos += 1
                continue
            ided += 1
            pos_err.append(math.hypot(pose.x - truth[0], pose.y - truth[1]))
            head_err.append(_angle_deg(pose.theta, truth[2]))
        if len(scene.balls) == 1:
            balls += 1
            if res.ball.active:
                bx, by = scene.balls[0]
                if math.hypot(res.ball.x - bx, res.ball.y - by) <= MATCH_M:
                    ball_found += 1
                else:
                    false_pos += 1
        opp_present += len(opps)
        for (ox, oy), oth in zip(res.opponents, res.opponent_headings):
            near = [t for t in opps if math.hypot(ox - t[0], oy - t[1]) <= MATCH_M]
            if not near:
                false_pos += 1
                continue
            opp_found += 1
            if len(near[0]) > 2:   # a patched opponent: its heading is due
                opp_head_err.append(180.0 if oth is None else _angle_deg(oth, near[0][2]))
    return {
        'resolution': f'{width}x{height}', 'disturbance': disturbance, 'frames': frames,
        'id_rate': ided / max(present, 1),
        'pos_median_mm': 1000 * float(np.median(pos_err)) if pos_err else float('nan'),
        'head_median_deg': float(np.median(head_err)) if head_err else float('nan'),
        'ball_rate': ball_found / max(balls, 1),
        'opp_rate': opp_found / max(opp_present, 1),
        'opp_head_median_deg': float(np.median(opp_head_err)) if opp_head_err else float('nan'),
        'opp_head_rate': sum(e <= 5.0 for e in opp_head_err) / max(len(opp_head_err), 1),
        'false_positives': false_pos,
    }
