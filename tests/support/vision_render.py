"""An independent test renderer for the vision (not the simulator's).

Draws the field, robots of both teams with the exact cover geometry of INTERFACES.md ("Two
teams": the yellow robots' patches in their own colours) and the ball through
a CameraModel (distortion included) with analytic anti-aliasing: each pixel near an object is
supersampled and every sample is traced back to the object's own plane (or to the sphere).
Then disturbances: gain, colour cast, Gaussian blur, noise, distractor specks.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.colors import PAINT, TEAM_COLOURS
from soccer_msgs_py.geometry import BALL, COVER, FIELD
from soccer_msgs_py.types import Team

OUTSIDE = (70, 70, 75)


@dataclass
class Scene:
    home: dict[int, tuple[float, float, float]] = field(default_factory=dict)  # id -> pose
    # the yellow robots, id = index: (x, y, heading) with its id patches, or (x, y) with the
    # centre disc only (the thesis's opponent)
    opponents: list[tuple[float, ...]] = field(default_factory=list)
    balls: list[tuple[float, float]] = field(default_factory=list)
    specks: list[tuple[float, float, float, tuple[int, int, int]]] = field(default_factory=list)


def random_scene(rng: np.random.Generator, n_home: int = 3, n_opp: int = 3, n_ball: int = 1,
                 n_specks: int = 0, margin: float = 0.07) -> Scene:
    """Robots and ball at random non-overlapping places on the field, random headings."""
    placed: list[tuple[float, float, float]] = []  # x, y, radius

    def place(radius: float) -> tuple[float, float]:
        for _ in range(1000):
            x = rng.uniform(-FIELD.half_length + margin, FIELD.half_length - margin)
            y = rng.uniform(-FIELD.half_width + margin, FIELD.half_width - margin)
            if all(math.hypot(x - px, y - py) > radius + pr + 0.005 for px, py, pr in placed):
                placed.append((x, y, radius))
                return x, y
        raise RuntimeError('no room')

    s = Scene()
    ids = list(rng.permutation(3)[:n_home])
    for rid in ids:
        x, y = place(COVER.body_size / 2)
        s.home[int(rid)] = (x, y, float(rng.uniform(-math.pi, math.pi)))
    for _ in range(n_opp):
        s.opponents.append((*place(COVER.body_size / 2), float(rng.uniform(-math.pi, math.pi))))
    for _ in range(n_ball):
        s.balls.append(place(BALL.radius))
    palette = [PAINT['red'], PAINT['blue'], PAINT['yellow'], PAINT['magenta'], PAINT['cyan'],
               (255, 255, 255), (200, 120, 30)]
    for _ in range(n_specks):
        x = rng.uniform(-FIELD.half_length, FIELD.half_length)
        y = rng.uniform(-FIELD.half_width, FIELD.half_width)
        r = rng.uniform(0.0015, 0.004)
        s.specks.append((x, y, r, palette[int(rng.integers(len(palette)))]))
    return s


class VisionRenderer:
    def __init__(self, camera: CameraModel, supersample: int = 4,
                 paint: dict | None = None) -> None:
        self.cam = camera
        self.ss = supersample
        self.paint = dict(PAINT, **(paint or {}))  # another renderer's colours, if given
        PAINT_ = self.paint
        h, w = camera.height, camera.width
        u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
        floor = camera.pixel_to_plane(np.stack([u.ravel(), v.ravel()], 1), 0.0).reshape(h, w, 2)
        bg = np.empty((h, w, 3))
        bg[:] = PAINT_['floor']
        fx, fy = floor[..., 0], floor[..., 1]
        out = (np.abs(fx) > FIELD.half_length) | (np.abs(fy) > FIELD.half_width)
        wall = (
            out & (np.abs(fx) <= FIELD.half_length + 0.02) & (np.abs(fy) <= FIELD.half_width + 0.02)
        )
        bg[out] = OUTSIDE
        bg[wall] = PAINT_['wall']
        goal = (np.abs(fy) < FIELD.goal_width / 2) & (np.abs(fx) > FIELD.half_length) & \
               (np.abs(fx) < FIELD.half_length + FIELD.goal_depth)
        bg[goal & (fx < 0)] = PAINT_['goal_home']
        bg[goal & (fx > 0)] = PAINT_['goal_opponent']
        self.background = bg

    # --- sample grids ---------------------------------------------------------------------
    def _box(self, x: float, y: float, z: float, r: float):
        a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
        pts = np.stack([x + r * np.cos(a), y + r * np.sin(a), np.full_like(a, z)], 1)
        uv = self.cam.project(pts)
        u0 = max(int(math.floor(uv[:, 0].min())) - 2, 0)
        u1 = min(int(math.ceil(uv[:, 0].max())) + 2, self.cam.width - 1)
        v0 = max(int(math.floor(uv[:, 1].min())) - 2, 0)
        v1 = min(int(math.ceil(uv[:, 1].max())) + 2, self.cam.height - 1)
        if u1 < u0 or v1 < v0:
            return None
        ss = self.ss
        o = (np.arange(ss) + 0.5) / ss - 0.5
        us = np.arange(u0, u1 + 1)[None, :, None, None] + o[None, None, None, :]
        vs = np.arange(v0, v1 + 1)[:, None, None, None] + o[None, None, :, None]
        us, vs = np.broadcast_arrays(us, vs)
        return (v0, v1, u0, u1), np.stack([us.ravel(), vs.ravel()], 1), us.shape

    def _blend(self, img, box, cov, colour):
        v0, v1, u0, u1 = box
        sub = img[v0:v1 + 1, u0:u1 + 1]
        sub *= (1 - cov)[..., None]
        sub += cov[..., None] * np.asarray(colour, dtype=float)

    def disc(self, img, x, y, z, diameter, colour):
        g = self._box(x, y, z, diameter / 2)
        if g is None:
            return
        box, uv, shape = g
        p = self.cam.pixel_to_plane(uv, z)
        inside = ((p[:, 0] - x) ** 2 + (p[:, 1] - y) ** 2) <= (diameter / 2) ** 2
        cov = inside.reshape(shape).mean(axis=(2, 3))
        self._blend(img, box, cov, colour)

    def sphere(self, img, x, y, colour, shade: bool = True):
        zc, r = BALL.centre_height, BALL.radius
        g = self._box(x, y, zc, r * 1.05)
        if g is None:
            return
        box, uv, shape = g
        p = self.cam.pixel_to_plane(uv, zc)
        cam = np.asarray(self.cam.position)
        d = np.concatenate([p, np.full((p.shape[0], 1), zc)], 1) - cam
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        oc = cam - np.array([x, y, zc])
        bq = np.sum(oc * d, axis=1)
        disc = bq * bq - (float(oc @ oc) - r * r)
        hit = disc >= 0
        if shade:  # Lambert from above: the rim darker than the top, as a real ball
            t = -bq - np.sqrt(np.maximum(disc, 0))
            nz = (oc[2] + t * d[:, 2]) / r
            s = np.where(hit, 0.55 + 0.45 * np.clip(nz, 0, 1), 0.0)
        else:
            s = hit.astype(float)
        cov = hit.reshape(shape).mean(axis=(2, 3))
        shade_mean = s.reshape(shape).sum(axis=(2, 3)) / np.maximum(
            hit.reshape(shape).sum(axis=(2, 3)), 1
        )
        v0, v1, u0, u1 = box
        sub = img[v0:v1 + 1, u0:u1 + 1]
        col = shade_mean[..., None] * np.asarray(colour, dtype=float)
        sub *= (1 - cov)[..., None]
        sub += cov[..., None] * col

    # --- scene ------------------------------------------------------------------------------
    def render(self, scene: Scene, gain: float = 1.0, cast=(1.0, 1.0, 1.0), blur: float = 0.0,
               noise: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
        img = self.background.copy()
        top = COVER.top_height
        for x, y, r, col in scene.specks:
            self.disc(img, x, y, 0.0, 2 * r, col)
        for x, y in scene.balls:
            self.sphere(img, x, y, self.paint['red'])
        robots = [(Team.BLUE, rid, pose) for rid, pose in scene.home.items()]
        robots += [(Team.YELLOW, rid, pose) for rid, pose in enumerate(scene.opponents)]
        for team, rid, pose in robots:
            tc = TEAM_COLOURS[team]
            x, y = pose[:2]
            self.disc(img, x, y, 0.0, COVER.body_size, self.paint['cover'])
            self.disc(img, x, y, top, COVER.cover_diameter, self.paint['cover'])
            self.disc(img, x, y, top, COVER.centre_patch_diameter,
                      self.paint[tc.centre.name.lower()])
            if len(pose) < 3:
                continue
            th = pose[2]
            for (px, py), c in zip((COVER.left_front, COVER.right_front), tc.pattern[rid % 3]):
                gx = x + px * math.cos(th) - py * math.sin(th)
                gy = y + px * math.sin(th) + py * math.cos(th)
                self.disc(img, gx, gy, top, COVER.front_patch_diameter,
                          self.paint[c.name.lower()])
        img = img * gain * np.asarray(cast, dtype=float)
        if blur > 0:
            img = cv2.GaussianBlur(img, (0, 0), blur)
        if noise > 0:
            rng = rng or np.random.default_rng(0)
            img = img + rng.normal(0.0, noise, img.shape)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)


# Disturbances the accuracy tests and the benchmark run (name -> render kwargs, camera
# distortion, specks, a range of per-channel gains drawn for each frame). Levels are what the
# issues ask for: +-30 % light, a mild cast, and any cast of a camera whose white balance is
# off (issue 17: each channel's gain 0.85 to 1.15).
DISTORTION = (-0.22, 0.06, 0.0, 0.0, 0.0)
DISTURBANCES: dict[str, dict] = {
    'clean': {},
    'noise': {'noise': 6.0},
    'dark': {'gain': 0.7, 'noise': 3.0},
    'bright': {'gain': 1.3, 'noise': 3.0},
    'cast_warm': {'cast': (1.12, 1.0, 0.85), 'noise': 3.0},
    'cast_cool': {'cast': (0.88, 1.0, 1.12), 'noise': 3.0},
    'cast_any': {'cast_range': (0.85, 1.15), 'noise': 3.0},
    'blur': {'blur': 0.8, 'noise': 3.0},
    'distortion': {'distortion': DISTORTION, 'noise': 3.0},
    'specks': {'specks': 40, 'noise': 3.0},
}


def make_camera(width: int, height: int, distortion=(0.0,) * 5) -> CameraModel:
    return CameraModel.default(width, height, distortion=distortion)
