"""The global vision pipeline of thesis chapter 3, no rclpy.

    VisionPipeline(camera, config).process(rgb) -> VisionResult

classify (3.2.1) -> run-length encode and join runs into blobs (3.2.2, 3.2.3) -> select the
ball, home robots (Tables 3.4, 3.5) and opponents (3.3) -> sub-pixel centres -> undistort and
project each object onto the plane at its own height (patch tops, ball centre).
Expected blob areas and search windows come from the camera model and the cover geometry,
so any resolution and camera works.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.colors import ColorId
from soccer_msgs_py.geometry import BALL, COVER, NUM_HOME_ROBOTS, NUM_OPPONENTS
from soccer_msgs_py.types import Ball, RobotPose

from .blobs import Blobs, find_blobs
from .classify import Classifier
from .config import VisionConfig
from .identify import fit_pose, order_left_right, robot_id
from .refine import (blend_weights, estimate_colour, gather, ring_median, unmix_weights,
                     weighted_centres)

# Errors reported in /vision/status (INTERFACES.md: ball lost, two balls, more than three
# opponents, robot lost).
BALL_LOST = 'ball lost'
TWO_BALLS = 'more than one ball'
TOO_MANY_OPPONENTS = 'more than three opponents'
ROBOT_LOST = 'robot {} lost'
DUPLICATE_ID = 'robot {} seen twice'
UNKNOWN_PATTERN = 'blue patch without a valid id pattern'

# Patch weights of the pose fit: by patch area (the blue centre is the best measured).
_FIT_WEIGHTS = (COVER.centre_patch_diameter ** 2, COVER.front_patch_diameter ** 2,
                COVER.front_patch_diameter ** 2)
_PATCH_COLOURS = (ColorId.BLUE, ColorId.YELLOW, ColorId.MAGENTA)


def _disc_area(d: float) -> float:
    return math.pi * d * d / 4.0


@dataclass
class VisionResult:
    home: tuple[RobotPose, ...]
    opponents: list[tuple[float, float]]
    ball: Ball
    errors: list[str]
    counts: dict[str, int]
    seconds: float
    # image positions (pixels) of what was found, for the debug image
    home_px: list[tuple[float, float] | None] = field(default_factory=list)
    opponents_px: list[tuple[float, float]] = field(default_factory=list)
    ball_px: tuple[float, float] | None = None
    ball_like_px: list[tuple[float, float]] = field(default_factory=list)


class VisionPipeline:
    def __init__(self, camera: CameraModel, config: VisionConfig = VisionConfig()) -> None:
        self.config = config
        self.classifier = Classifier(config)
        self.camera = camera
        self._patch_fallback = np.array([config.patch_rgb[n] for n in ('blue', 'yellow', 'magenta')],
                                        dtype=np.float64).T  # columns: blue, yellow, magenta
        self._red_fallback = np.asarray(config.patch_rgb['red'], dtype=np.float64)

    def set_camera(self, camera: CameraModel) -> None:
        self.camera = camera

    # --- geometry ---------------------------------------------------------------------
    def _plane(self, uv: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Field points of pixels on planes z, and the floor area (m^2) of a pixel there."""
        n = uv.shape[0]
        pts = np.concatenate([uv, uv + (1.0, 0.0), uv + (0.0, 1.0)])
        xy = self.camera.pixel_to_plane(pts, np.concatenate([z, z, z]))
        p, pu, pv = xy[:n], xy[n:2 * n], xy[2 * n:]
        du, dv = pu - p, pv - p
        return p, np.abs(du[:, 0] * dv[:, 1] - du[:, 1] * dv[:, 0])

    def _on_cover(self, rgb: np.ndarray, idx: np.ndarray, uv: np.ndarray,
                  xy: np.ndarray) -> np.ndarray:
        """Which blobs sit on a dark cover (the ring between patch and cover edge is dark)."""
        if idx.size == 0:
            return np.zeros(0, dtype=bool)
        r = (COVER.centre_patch_diameter / 2 + COVER.cover_diameter / 2) / 2
        a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        c = xy[idx]
        ring = np.stack([c[:, None, 0] + r * np.cos(a), c[:, None, 1] + r * np.sin(a),
                         np.full((idx.size, a.size), COVER.top_height)], axis=-1)
        px = self.camera.project(ring.reshape(-1, 3))
        h, w = rgb.shape[:2]
        pu = np.clip(np.rint(px[:, 0]), 0, w - 1).astype(np.int64)
        pv = np.clip(np.rint(px[:, 1]), 0, h - 1).astype(np.int64)
        ring_v = np.median(rgb[pv, pu].max(axis=1).reshape(idx.size, a.size), axis=1)
        cu = np.clip(np.rint(uv[idx, 0]), 0, w - 1).astype(np.int64)
        cv = np.clip(np.rint(uv[idx, 1]), 0, h - 1).astype(np.int64)
        centre_v = rgb[cv, cu].max(axis=1).astype(np.float64)
        return ring_v <= self.config.ring_ratio * centre_v

    # --- sub-pixel centres ----------------------------------------------------------------
    def _refine_patches(self, rgb: np.ndarray, labels: np.ndarray, uv: np.ndarray,
                        colour: np.ndarray, radius_px: np.ndarray) -> np.ndarray:
        if uv.shape[0] == 0 or not self.config.subpixel:
            return uv
        margin = self.config.refine_margin_px
        k = int(math.ceil(float(radius_px.max()) + margin + 1.0))
        vals, xs, ys, inside = gather(rgb, uv, k)
        labs = labels[np.clip(ys, 0, labels.shape[0] - 1), np.clip(xs, 0, labels.shape[1] - 1)]
        basis = self._patch_fallback.copy()
        for i, c in enumerate(_PATCH_COLOURS):  # this frame's colours: light and cast included
            basis[:, i] = estimate_colour(vals, (labs == c) & inside, basis[:, i])
        gain = np.linalg.norm(basis, axis=0).mean() / np.linalg.norm(self._patch_fallback, axis=0).mean()
        dark = np.asarray(self.config.cover_rgb, dtype=np.float64) * gain
        frac = unmix_weights(vals, basis, dark)                     # (N, n, n, 3)
        which = np.searchsorted(np.array([int(c) for c in _PATCH_COLOURS]), colour)
        w = np.take_along_axis(frac, which[:, None, None, None], axis=3)[..., 0]
        w = np.where(inside, w, 0.0)
        c, tot = weighted_centres(w, xs, ys, uv, radius_px + margin)
        return np.where((tot > 0)[:, None], c, uv)

    def _refine_ball(self, rgb: np.ndarray, labels: np.ndarray, uv: np.ndarray,
                     radius_px: np.ndarray) -> np.ndarray:
        if uv.shape[0] == 0 or not self.config.subpixel:
            return uv
        margin = self.config.refine_margin_px
        k = int(math.ceil(float(radius_px.max()) + margin + 1.0))
        vals, xs, ys, inside = gather(rgb, uv, k)
        labs = labels[np.clip(ys, 0, labels.shape[0] - 1), np.clip(xs, 0, labels.shape[1] - 1)]
        red = np.stack([estimate_colour(vals[i], (labs[i] == ColorId.RED) & inside[i],
                                        self._red_fallback) for i in range(len(uv))])
        bg = ring_median(vals)
        w = np.where(inside, blend_weights(vals, red, bg), 0.0)
        c, tot = weighted_centres(w, xs, ys, uv, radius_px + margin)
        return np.where((tot > 0)[:, None], c, uv)

    # --- the pipeline -------------------------------------------------------------------------
    def process(self, rgb: np.ndarray) -> VisionResult:
        t0 = time.perf_counter()
        cfg = self.config
        if rgb.shape[0] != self.camera.height or rgb.shape[1] != self.camera.width:
            raise ValueError(f'image {rgb.shape[1]}x{rgb.shape[0]} does not match the camera '
                             f'{self.camera.width}x{self.camera.height}')
        labels = self.classifier.classify(rgb)
        _, blobs = find_blobs(labels, cfg.connectivity)
        b = blobs.take(blobs.area >= cfg.min_blob_area)
        errors: list[str] = []

        uv = np.stack([b.cx, b.cy], axis=1) if len(b) else np.zeros((0, 2))
        is_red = b.color == ColorId.RED
        z = np.where(is_red, BALL.centre_height, COVER.top_height)
        xy, pix_area = self._plane(uv, z)
        with np.errstate(divide='ignore', invalid='ignore'):
            ratio_ball = b.area * pix_area / _disc_area(BALL.diameter)
            ratio_centre = b.area * pix_area / _disc_area(COVER.centre_patch_diameter)
            ratio_front = b.area * pix_area / _disc_area(COVER.front_patch_diameter)
            ratio_opp = b.area * pix_area / _disc_area(COVER.opponent_patch_diameter)
            # metres -> pixels near each blob, for the refinement apertures
            px_per_m = 1.0 / np.sqrt(pix_area)
        finite = np.all(np.isfinite(xy), axis=1)

        def like(r: np.ndarray) -> np.ndarray:
            return finite & (r >= cfg.area_lo) & (r <= cfg.area_hi)

        # --- ball (3.2.3, 3.3.3): the red blob nearest the expected area; two is an error
        ball_idx = np.flatnonzero(is_red & like(ratio_ball))
        ball = Ball()
        ball_px = None
        ball_like_px = [tuple(uv[i]) for i in ball_idx]
        if ball_idx.size == 0:
            errors.append(BALL_LOST)
        elif ball_idx.size > 1:
            errors.append(TWO_BALLS)
        else:
            i = ball_idx[0]
            r_px = np.array([BALL.radius * px_per_m[i]])
            buv = self._refine_ball(rgb, labels, uv[i:i + 1], r_px)
            bxy = self.camera.pixel_to_plane(buv, BALL.centre_height)[0]
            ball = Ball(float(bxy[0]), float(bxy[1]))
            ball_px = (float(buv[0, 0]), float(buv[0, 1]))

        # --- home robots (3.3.2): blue, then two front patches in the window around it
        blue_idx = np.flatnonzero((b.color == ColorId.BLUE) & like(ratio_centre))
        blue_idx = blue_idx[self._on_cover(rgb, blue_idx, uv, xy)]
        front_mask = ((b.color == ColorId.YELLOW) | (b.color == ColorId.MAGENTA)) & like(ratio_front)
        front_idx = np.flatnonzero(front_mask)
        # refine every patch that takes part once, all together
        part = np.concatenate([blue_idx, front_idx])
        radius_m = np.where(b.color[part] == ColorId.BLUE, COVER.centre_patch_diameter / 2,
                            COVER.front_patch_diameter / 2)
        ruv = self._refine_patches(rgb, labels, uv[part], b.color[part], radius_m * px_per_m[part])
        rxy = self.camera.pixel_to_plane(ruv, COVER.top_height) if part.size else np.zeros((0, 2))
        ref_xy = {int(i): rxy[k] for k, i in enumerate(part)}
        ref_uv = {int(i): ruv[k] for k, i in enumerate(part)}

        candidates: dict[int, list[tuple[float, RobotPose, int, tuple[int, int]]]] = {}
        used_front: set[int] = set()
        for bi in blue_idx:
            c = ref_xy[int(bi)]
            near = [int(f) for f in front_idx
                    if np.hypot(*(ref_xy[int(f)] - c)) <= cfg.window_m]
            best = None
            for a_k in range(len(near)):
                for b_k in range(a_k + 1, len(near)):
                    fa, fb = near[a_k], near[b_k]
                    pa, pb = ref_xy[fa] - c, ref_xy[fb] - c
                    ang_a = math.degrees(math.atan2(pa[1], pa[0]))
                    ang_b = math.degrees(math.atan2(pb[1], pb[0]))
                    li, ri = order_left_right(ang_a, ang_b)
                    left, right = (fa, fb)[li], (fa, fb)[ri]
                    _, _, th, rms = fit_pose(tuple(c), tuple(ref_xy[left]), tuple(ref_xy[right]),
                                             weights=_FIT_WEIGHTS)
                    if rms <= cfg.layout_tol_m and (best is None or rms < best[0]):
                        # position: the blue disc's centre (INTERFACES.md), the best measured
                        # patch; heading: the rigid fit of all three patches
                        best = (rms, RobotPose(float(c[0]), float(c[1]), th), left, right)
            if best is None:
                errors.append(UNKNOWN_PATTERN)
                continue
            rms, pose, left, right = best
            rid = robot_id(ColorId(int(b.color[left])), ColorId(int(b.color[right])))
            if rid is None:
                errors.append(UNKNOWN_PATTERN)
                continue
            candidates.setdefault(rid, []).append((rms, pose, int(bi), (left, right)))

        home = [RobotPose.lost() for _ in range(NUM_HOME_ROBOTS)]
        home_px: list[tuple[float, float] | None] = [None] * NUM_HOME_ROBOTS
        for rid, cands in candidates.items():
            cands.sort(key=lambda t: t[0])
            if len(cands) > 1:
                errors.append(DUPLICATE_ID.format(rid))
            rms, pose, bi, pair = cands[0]
            home[rid] = pose
            home_px[rid] = (float(ref_uv[bi][0]), float(ref_uv[bi][1]))
            used_front.update(pair)
        for rid in range(NUM_HOME_ROBOTS):
            if not home[rid].active:
                errors.append(ROBOT_LOST.format(rid))

        # --- opponents: lonely yellow blobs (3.3.2, 3.3.3); more than three is an error
        blue_any = np.flatnonzero((b.color == ColorId.BLUE) & finite & (ratio_centre >= cfg.area_lo))
        opp_idx = []
        for yi in np.flatnonzero((b.color == ColorId.YELLOW) & like(ratio_opp)):
            if int(yi) in used_front:
                continue
            if blue_any.size and np.min(np.hypot(*(xy[blue_any] - xy[yi]).T)) <= cfg.lonely_m:
                continue
            opp_idx.append(int(yi))
        if opp_idx:
            keep = self._on_cover(rgb, np.array(opp_idx), uv, xy)
            opp_idx = [i for i, k in zip(opp_idx, keep) if k]
        if len(opp_idx) > NUM_OPPONENTS:
            errors.append(TOO_MANY_OPPONENTS)
            opp_idx.sort(key=lambda i: abs(math.log(ratio_opp[i])))
            opp_idx = opp_idx[:NUM_OPPONENTS]
        opp_idx = np.array(sorted(opp_idx), dtype=np.int64)
        ouv = self._refine_patches(rgb, labels, uv[opp_idx], b.color[opp_idx],
                                   COVER.opponent_patch_diameter / 2 * px_per_m[opp_idx])
        oxy = self.camera.pixel_to_plane(ouv, COVER.top_height) if opp_idx.size else np.zeros((0, 2))
        opponents = [(float(p[0]), float(p[1])) for p in oxy]

        counts = {'blobs': int(len(blobs)), 'ball_like': int(ball_idx.size),
                  'blue': int(blue_idx.size), 'front': int(front_idx.size),
                  'home': sum(1 for r in home if r.active), 'opponents': len(opponents)}
        return VisionResult(tuple(home), opponents, ball, errors, counts,
                            time.perf_counter() - t0, home_px,
                            [(float(p[0]), float(p[1])) for p in ouv], ball_px, ball_like_px)
