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
from soccer_msgs_py.geometry import BALL, COVER, FIELD, NUM_HOME_ROBOTS, NUM_OPPONENTS
from soccer_msgs_py.types import Ball, RobotPose

from .blobs import Blobs, Runs, find_blobs, split_pair
from .classify import WORD_MASK, Classifier
from .config import VisionConfig
from .identify import fit_pose, order_left_right, robot_id
from .refine import (
    blend_weights,
    estimate_colours,
    median_axis1,
    ring_median,
    unmix_weights,
    weighted_centres,
    window_index,
)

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
_PATCH_IDS = np.array([int(c) for c in _PATCH_COLOURS])
# plain ints of the classes for the per-frame comparisons (an IntEnum member lookup costs more)
_RED, _BLUE, _YELLOW, _MAGENTA = (int(c) for c in (ColorId.RED, ColorId.BLUE, ColorId.YELLOW,
                                                   ColorId.MAGENTA))
_RED_OWN = max(int(c) for c in ColorId) + 1  # estimate key: red pixels of the ball's windows
# Object areas seen from above (m^2): the patches, and the ball's silhouette.
_A_BALL = math.pi * BALL.radius ** 2
_A_CENTRE = math.pi * (COVER.centre_patch_diameter / 2) ** 2
_A_FRONT = math.pi * (COVER.front_patch_diameter / 2) ** 2
_A_OPP = math.pi * (COVER.opponent_patch_diameter / 2) ** 2
# The ring checked for the dark cover: half way between patch edge and cover edge.
_RING_M = (COVER.centre_patch_diameter / 2 + COVER.cover_diameter / 2) / 2
_RING_ANGLES = np.linspace(0, 2 * np.pi, 16, endpoint=False)
_RING = np.concatenate([np.stack([np.cos(_RING_ANGLES), np.sin(_RING_ANGLES)], axis=1),
                        [[0.0, 0.0]]])   # 16 unit ring offsets, then the centre


def _inverse3(m: list[list[float]]) -> list[list[float]] | None:
    """The inverse of a 3x3 matrix (rows of floats), by its adjugate; None if singular."""
    (a, b, c), (d, e, f), (g, h, i) = m
    co = [[e * i - f * h, c * h - b * i, b * f - c * e],
          [f * g - d * i, a * i - c * g, c * d - a * f],
          [d * h - e * g, b * g - a * h, a * e - b * d]]
    det = a * co[0][0] + b * co[1][0] + c * co[2][0]
    if det == 0.0:
        return None
    return [[x / det for x in row] for row in co]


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
    def __init__(self, camera: CameraModel, config: VisionConfig | None = None) -> None:
        if config is None:
            config = VisionConfig()
        self.config = config
        self.classifier = Classifier(config)
        self.camera = camera
        self._set_masks(camera)
        self._set_rays(camera)
        self._patch_fallback = np.array(
            [config.patch_rgb[n] for n in ('blue', 'yellow', 'magenta')], dtype=np.float64
        ).T  # columns: blue, yellow, magenta
        self._red_fallback = np.asarray(config.patch_rgb['red'], dtype=np.float64)
        self._patch_fallback_norm = float(np.linalg.norm(self._patch_fallback, axis=0).sum())
        self._cover_rgb = np.asarray(config.cover_rgb, dtype=np.float64)
        # fallback colour per estimate key (rows: ColorId, then _RED_OWN)
        self._colour_fallback = np.zeros((_RED_OWN + 1, 3))
        self._colour_fallback[_PATCH_IDS] = self._patch_fallback.T
        self._colour_fallback[_RED_OWN] = self._red_fallback

    def set_camera(self, camera: CameraModel) -> None:
        self.camera = camera
        self._set_masks(camera)
        self._set_rays(camera)

    def _set_rays(self, cam: CameraModel) -> None:
        """Without distortion a pixel's ray is affine in (u, v): rays = uv @ A + b."""
        self._rays = None
        if cam.has_distortion:
            return
        r = cam.rotation
        a = np.stack([r[:, 0] / cam.fx, r[:, 1] / cam.fy])
        self._rays = (a, r[:, 2] - cam.cx * a[0] - cam.cy * a[1])
        self._cam_xy = np.asarray(cam.position[:2], dtype=np.float64)
        self._cam_z = float(cam.position[2])

    def _to_plane(self, uv: np.ndarray, z) -> np.ndarray:
        """CameraModel.pixel_to_plane (the same points, NaN where a ray misses the plane),
        with the undistortion and its array set-up skipped when there is no distortion."""
        if self._rays is None:
            return self.camera.pixel_to_plane(uv, z)
        a, b = self._rays
        rays = uv @ a + b
        with np.errstate(divide='ignore', invalid='ignore'):
            s = (z - self._cam_z) / rays[:, 2]
        s = np.where(s > 0, s, np.nan)
        return self._cam_xy + rays[:, :2] * s[:, None]

    def _regions(self, cam: CameraModel) -> tuple[np.ndarray, np.ndarray]:
        """HxW bool images: where only red counts (outside), and where colours count although
        the floor point is beyond the field's lines (beyond).

        A patch sits at the cover's height, so parallax shows it farther out than its floor
        point: a robot at the line, or a keeper in its goal, has its patches over pixels
        whose floor point is beyond the line. Colours count wherever the floor point is on
        the field or the point at cover height is on the field or in a goal's volume.
        """
        u, v = np.meshgrid(np.arange(cam.width, dtype=float), np.arange(cam.height, dtype=float))
        uv = np.stack([u.ravel(), v.ravel()], axis=1)
        hl, hw = FIELD.half_length, FIELD.half_width
        p = cam.pixel_to_plane(uv, 0.0)
        q = cam.pixel_to_plane(uv, COVER.top_height)
        with np.errstate(invalid='ignore'):
            floor_in = (np.abs(p[:, 0]) <= hl) & (np.abs(p[:, 1]) <= hw)
            in_goal = ((np.abs(q[:, 0]) <= hl + FIELD.goal_depth)
                       & (np.abs(q[:, 1]) <= FIELD.goal_width / 2))
            top_in = ((np.abs(q[:, 0]) <= hl) & (np.abs(q[:, 1]) <= hw)) | in_goal
        outside = ~(floor_in | top_in)
        beyond = top_in & ~floor_in
        return outside.reshape(cam.height, cam.width), beyond.reshape(cam.height, cam.width)

    def _set_masks(self, cam: CameraModel) -> None:
        """The classifier's per-pixel mask, and per row the running count of beyond pixels
        (a run's count is two reads: _goal_merges)."""
        self._word_mask = WORD_MASK
        self._beyond = None
        if not self.config.mask_outside_field:
            return
        outside, beyond = self._regions(cam)
        self._word_mask = self.classifier.word_mask(outside)
        if beyond.any():
            self._beyond = beyond.reshape(-1)
            cum = np.zeros((cam.height, cam.width + 1), dtype=np.int32)
            np.cumsum(beyond, axis=1, out=cum[:, 1:])
            self._beyond_cum = cum.reshape(-1)

    def _goal_merges(self, runs: Runs, blobs: Blobs) -> np.ndarray | None:
        """Flat pixels to clear: the beyond-the-line part of every blob that reaches across
        the line and is larger than any patch (a patch joined to a goal floor of its colour,
        e.g. through blur). None when there is none (the usual case: one check per run)."""
        w1 = self.camera.width + 1
        base = runs.row * w1
        cum = self._beyond_cum
        n_beyond = cum.take(base + runs.end + 1) - cum.take(base + runs.start)
        if not n_beyond.any():
            return None
        per_blob = np.bincount(blobs.run_blob, weights=n_beyond, minlength=len(blobs))
        cand = ((per_blob > 0) & (per_blob < blobs.area) & (blobs.color != _RED)).nonzero()[0]
        if cand.size == 0:
            return None
        uv = np.stack([blobs.cx[cand], blobs.cy[cand]], axis=1)
        _, pix_area = self._plane(uv, np.full(cand.size, COVER.top_height))
        big = cand[blobs.area[cand] * pix_area > self.config.area_hi * _A_CENTRE]
        if big.size == 0:
            return None
        r = np.isin(blobs.run_blob, big).nonzero()[0]
        length = runs.end[r] - runs.start[r] + 1
        first = runs.row[r] * self.camera.width + runs.start[r]
        px = np.repeat(first - (np.cumsum(length) - length), length) + np.arange(int(length.sum()))
        return px[self._beyond[px]]

    # --- geometry ---------------------------------------------------------------------
    def _plane(self, uv: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Field points of pixels on planes z, and the floor area (m^2) of a pixel there."""
        n = uv.shape[0]
        pts = np.concatenate([uv, uv + (1.0, 0.0), uv + (0.0, 1.0)])
        xy = self._to_plane(pts, np.concatenate([z, z, z]))
        p, pu, pv = xy[:n], xy[n:2 * n], xy[2 * n:]
        du, dv = pu - p, pv - p
        return p, np.abs(du[:, 0] * dv[:, 1] - du[:, 1] * dv[:, 0])

    def _on_cover(self, rgb: np.ndarray, uv: np.ndarray, ring_px: np.ndarray) -> np.ndarray:
        """Which blobs sit on a dark cover: a ring between patch and cover edge is dark."""
        if uv.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        h, w = rgb.shape[:2]
        # 16 ring points and the centre (the last) of every blob, rounded to pixels, one take
        p = np.rint(uv[:, None, :] + ring_px[:, None, None] * _RING).astype(np.intp)
        np.minimum(np.maximum(p, 0, out=p), (w - 1, h - 1), out=p)
        px = rgb.reshape(-1, 3).take(p[:, :, 1] * w + p[:, :, 0], axis=0)   # (N, 17, 3)
        v = np.maximum(np.maximum(px[:, :, 0], px[:, :, 1]), px[:, :, 2])    # not max(axis=)
        ring_v = median_axis1(v[:, :-1])
        centre_v = v[:, -1].astype(np.float64)
        return ring_v <= self.config.ring_ratio * centre_v

    # --- sub-pixel centres ----------------------------------------------------------------
    def _refine(self, rgb: np.ndarray, labels: np.ndarray, uv: np.ndarray, colour: np.ndarray,
                radius_px: np.ndarray) -> np.ndarray:
        """Sub-pixel centres of blobs: patches by unmixing against the cover, the ball by
        its blend with the local background. One window stack for all."""
        if uv.shape[0] == 0 or not self.config.subpixel:
            return uv
        margin = self.config.refine_margin_px
        k = int(math.ceil(float(radius_px.max()) + margin + 1.0))
        h, w = labels.shape
        flat, xs, ys, inside = window_index(h, w, uv, k)
        n = uv.shape[0]
        # the windows as three planes (3, N, n, n) of floats: take() is far faster than []
        planes = rgb.reshape(-1, 3).take(flat.reshape(-1), axis=0).T.astype(np.float64, order='C')
        labs = labels.reshape(-1).take(flat)
        if inside is not None:
            labs = np.where(inside, labs, 0)
        red = colour == _RED
        # every class colour of this frame in one pass (light, cast included): the patch
        # colours from all windows, the ball's from its own windows only (key _RED_OWN)
        keys = labs
        if red.any():
            keys = np.where((labs == _RED) & red[:, None, None], _RED_OWN, labs)
        est = estimate_colours(planes, keys, _RED_OWN + 1, self._colour_fallback)
        planes = planes.reshape(3, n, *flat.shape[1:])
        # patches: unmix against the cover, computed for every window (red ones overwritten)
        # (3x3 sizes: plain Python floats, not numpy calls)
        blue, yellow, magenta = est[_PATCH_IDS].tolist()
        gain = ((math.hypot(*blue) + math.hypot(*yellow) + math.hypot(*magenta))
                / self._patch_fallback_norm)
        dark = [c * gain for c in self._cover_rgb.tolist()]
        inv = _inverse3([[p[i] - dark[i] for p in (blue, yellow, magenta)] for i in range(3)])
        if inv is None:  # the three colours are not independent: keep the binary centroids
            return uv
        wt = unmix_weights(planes, np.array(inv)[_PATCH_IDS.searchsorted(colour)],
                           np.array(dark))
        if red.any():
            rv = planes[:, red]
            bg = ring_median(rv)
            wt[red] = blend_weights(rv, est[_RED_OWN], bg)
        if inside is not None:
            wt = np.where(inside, wt, 0.0)
        c, tot = weighted_centres(wt, xs, ys, uv, radius_px + margin)
        return np.where((tot > 0)[:, None], c, uv)

    def _merged_twins(self, rgb, labels, runs, blobs, kept, bi, cx, cy, xy, is_yel, r_front):
        """Robot 0's two yellow front patches joined into one blob (blur, low resolution):
        split it by its second moments and fit the halves as the pair."""
        cfg = self.config
        near = (
            is_yel
            & (r_front >= 1.3)
            & (r_front <= 2 * cfg.area_hi)
            & (np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) <= cfg.window_m)
        ).nonzero()[0]
        best = None
        for yi in near.tolist():
            p, q = split_pair(runs, int(kept[yi]), blobs.run_blob)
            r_px = COVER.front_patch_diameter / 2 / self.camera.metres_per_pixel(COVER.top_height)
            halves = self._refine(rgb, labels, np.stack([p, q]), np.full(2, ColorId.YELLOW),
                                  np.full(2, r_px))
            pa, pb = self._to_plane(halves, COVER.top_height)
            li, _ = order_left_right(math.degrees(math.atan2(pa[1] - cy, pa[0] - cx)),
                                     math.degrees(math.atan2(pb[1] - cy, pb[0] - cx)))
            left, right = (pa, pb) if li == 0 else (pb, pa)
            _, _, th, rms = fit_pose((cx, cy), tuple(left), tuple(right), _FIT_WEIGHTS)
            if rms <= cfg.layout_tol_m and (best is None or rms < best[0]):
                best = (rms, RobotPose(cx, cy, th), yi, yi)
        return best

    # --- the pipeline -------------------------------------------------------------------------
    def process(self, rgb: np.ndarray) -> VisionResult:
        t0 = time.perf_counter()
        cfg = self.config
        if rgb.shape[0] != self.camera.height or rgb.shape[1] != self.camera.width:
            raise ValueError(f'image {rgb.shape[1]}x{rgb.shape[0]} does not match the camera '
                             f'{self.camera.width}x{self.camera.height}')
        # outside the field (and its goals at cover height) only the ball may be seen
        labels = self.classifier.classify(rgb, self._word_mask)
        runs, blobs = find_blobs(labels, cfg.connectivity)
        if self._beyond is not None:
            cut = self._goal_merges(runs, blobs)
            if cut is not None:
                labels.reshape(-1)[cut] = 0
                runs, blobs = find_blobs(labels, cfg.connectivity)
        kept = (blobs.area >= cfg.min_blob_area).nonzero()[0]
        b = blobs.take(kept)
        errors: list[str] = []

        # where each blob is (binary centroid on its own plane) and how big it should be
        uv = np.stack([b.cx, b.cy], axis=1)
        col = b.color
        is_red = col == _RED
        z = np.where(is_red, BALL.centre_height, COVER.top_height)
        xy, pix_area = self._plane(uv, z)
        finite = np.isfinite(xy[:, 0]) & np.isfinite(xy[:, 1])
        pix_area = np.where(finite, pix_area, np.inf)
        area_m2 = b.area * pix_area
        px_per_m = 1.0 / np.sqrt(pix_area)
        r_ball = area_m2 / _A_BALL
        r_centre = area_m2 / _A_CENTRE
        r_front = area_m2 / _A_FRONT
        r_opp = area_m2 / _A_OPP
        lo, hi = cfg.area_lo, cfg.area_hi
        is_blue = col == _BLUE
        is_yel = col == _YELLOW
        is_mag = col == _MAGENTA
        ball_like = is_red & (r_ball >= lo) & (r_ball <= hi)
        blue_like = is_blue & (r_centre >= lo) & (r_centre <= hi)
        front_like = (is_yel | is_mag) & (r_front >= lo) & (r_front <= hi)
        opp_like = is_yel & (r_opp >= cfg.opp_area_lo) & (r_opp <= hi)
        # centre and opponent patches must sit on a dark cover
        cov_idx = (blue_like | opp_like).nonzero()[0]
        on_cover = np.zeros(len(b), dtype=bool)
        on_cover[cov_idx] = self._on_cover(rgb, uv[cov_idx], _RING_M * px_per_m[cov_idx])
        blue_like &= on_cover
        # a yellow blob near a blue patch is a front patch, else (lonely) an opponent's
        bxy = xy[blue_like]
        lonely = np.ones(len(b), dtype=bool)
        yel_idx = is_yel.nonzero()[0]
        if bxy.shape[0] and yel_idx.size:
            d = np.hypot(
                xy[yel_idx, 0, None] - bxy[None, :, 0], xy[yel_idx, 1, None] - bxy[None, :, 1]
            )
            lonely[yel_idx] = d.min(axis=1) > cfg.lonely_m
        opp_like &= on_cover & lonely
        opp_i = opp_like.nonzero()[0]
        comp = front_like.nonzero()[0]
        if opp_i.size and comp.size:
            d = np.hypot(
                xy[opp_i, 0, None] - xy[None, comp, 0], xy[opp_i, 1, None] - xy[None, comp, 1]
            )
            d[opp_i[:, None] == comp[None, :]] = np.inf
            opp_like[opp_i[d.min(axis=1) <= cfg.companion_m]] = False
        front_like &= ~opp_like
        as_opp = opp_like

        # sub-pixel centres of everything that may be used, then onto each one's plane
        sel = (ball_like | blue_like | front_like | opp_like).nonzero()[0]
        radius_m = np.where(is_red[sel], BALL.radius,
                            np.where(is_blue[sel] | as_opp[sel], COVER.centre_patch_diameter / 2,
                                     COVER.front_patch_diameter / 2))
        ruv = uv.copy()
        ruv[sel] = self._refine(rgb, labels, uv[sel], col[sel], radius_m * px_per_m[sel])
        rxy = xy.copy()
        if sel.size:
            rxy[sel] = self._to_plane(ruv[sel], z[sel])

        # --- ball (3.2.3, 3.3.3): the red blob nearest the expected area; two is an error
        ball_idx = ball_like.nonzero()[0]
        ball = Ball()
        ball_px = None
        if ball_idx.size == 0:
            errors.append(BALL_LOST)
        elif ball_idx.size > 1:
            errors.append(TWO_BALLS)
        else:
            i = int(ball_idx[0])
            ball = Ball(float(rxy[i, 0]), float(rxy[i, 1]))
            ball_px = (float(ruv[i, 0]), float(ruv[i, 1]))

        # --- home robots (3.3.2): each blue patch, then two front patches in its window
        blue_idx = blue_like.nonzero()[0]
        front_idx = front_like.nonzero()[0]
        fxy = rxy[front_idx]
        rl = rxy.tolist()  # Python floats for the scalar work below: same values, no numpy scalars
        candidates: dict[int, list] = {}
        # the front patches in each blue patch's window, for all blue patches at once
        bxy_r = rxy[blue_idx]
        in_window = (np.hypot(fxy[None, :, 0] - bxy_r[:, 0, None],
                              fxy[None, :, 1] - bxy_r[:, 1, None]) <= cfg.window_m).tolist()
        front_list = front_idx.tolist()
        for bi, inside in zip(blue_idx.tolist(), in_window):
            cx, cy = rl[bi]
            near = [f for f, ok in zip(front_list, inside) if ok]
            best = None
            for ka in range(len(near)):
                for kb in range(ka + 1, len(near)):
                    fa, fb = near[ka], near[kb]
                    ax, ay = rl[fa][0] - cx, rl[fa][1] - cy
                    bx, by = rl[fb][0] - cx, rl[fb][1] - cy
                    li, _ = order_left_right(math.degrees(math.atan2(ay, ax)),
                                             math.degrees(math.atan2(by, bx)))
                    left, right = (fa, fb) if li == 0 else (fb, fa)
                    _, _, th, rms = fit_pose((cx, cy), tuple(rl[left]), tuple(rl[right]),
                                             _FIT_WEIGHTS)
                    if rms <= cfg.layout_tol_m and (best is None or rms < best[0]):
                        # position: the blue disc's centre (INTERFACES.md), the best measured
                        # patch; heading: the rigid fit of all three patches
                        best = (rms, RobotPose(cx, cy, th), left, right)
            if best is None:
                best = self._merged_twins(rgb, labels, runs, blobs, kept, int(bi), cx, cy, xy,
                                          is_yel, r_front)
            if best is None:
                errors.append(UNKNOWN_PATTERN)
                continue
            rms, pose, left, right = best
            rid = robot_id(ColorId(int(col[left])), ColorId(int(col[right])))
            if rid is None:
                errors.append(UNKNOWN_PATTERN)
                continue
            candidates.setdefault(rid, []).append((rms, pose, int(bi), (left, right)))

        home = [RobotPose.lost() for _ in range(NUM_HOME_ROBOTS)]
        home_px: list[tuple[float, float] | None] = [None] * NUM_HOME_ROBOTS
        used_front: set[int] = set()
        for rid, cands in candidates.items():
            cands.sort(key=lambda t: t[0])
            if len(cands) > 1:
                errors.append(DUPLICATE_ID.format(rid))
            rms, pose, bi, pair = cands[0]
            home[rid] = pose
            home_px[rid] = (float(ruv[bi, 0]), float(ruv[bi, 1]))
            used_front.update(pair)
        for rid in range(NUM_HOME_ROBOTS):
            if not home[rid].active:
                errors.append(ROBOT_LOST.format(rid))

        # --- opponents: lonely yellow blobs (3.3.2, 3.3.3); more than three is an error
        opp_idx = [i for i in opp_like.nonzero()[0].tolist() if i not in used_front]
        if len(opp_idx) > NUM_OPPONENTS:
            errors.append(TOO_MANY_OPPONENTS)
            opp_idx.sort(key=lambda i: abs(math.log(r_opp[i])))
            opp_idx = sorted(opp_idx[:NUM_OPPONENTS])
        opponents = [tuple(rl[i]) for i in opp_idx]

        counts = {'blobs': int(len(blobs)), 'ball_like': int(ball_idx.size),
                  'blue': int(blue_idx.size), 'front': int(front_idx.size),
                  'home': sum(1 for r in home if r.active), 'opponents': len(opponents)}
        return VisionResult(tuple(home), opponents, ball, errors, counts,
                            time.perf_counter() - t0, home_px,
                            [(float(ruv[i, 0]), float(ruv[i, 1])) for i in opp_idx], ball_px,
                            [(float(uv[i, 0]), float(uv[i, 1])) for i in ball_idx])
