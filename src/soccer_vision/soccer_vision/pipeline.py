"""The global vision pipeline of thesis chapter 3, no rclpy.

    VisionPipeline(camera, config).process(rgb) -> VisionResult

classify (3.2.1) -> run-length encode and join runs into blobs (3.2.2, 3.2.3) -> select the
ball and the robots of both teams (Tables 3.4, 3.5: a centre patch and two front patches of
its team's colours, INTERFACES.md "Two teams") -> sub-pixel centres -> undistort and project
each object onto the plane at its own height (patch tops, ball centre). The robots of `team`
are the home robots (by id), the other team's are the opponents (with their heading where
their front patches are seen).
Expected blob areas and search windows come from the camera model and the cover geometry,
so any resolution and camera works.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.colors import TEAM_COLOURS, ColorId, TeamColours
from soccer_msgs_py.geometry import BALL, COVER, FIELD, NUM_HOME_ROBOTS, NUM_OPPONENTS
from soccer_msgs_py.types import Ball, RobotPose, Team

from .blobs import Blobs, Runs, find_blobs, split_pair
from .classify import WORD_MASK, Classifier
from .config import VisionConfig
from .identify import fit_pose, order_left_right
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
UNKNOWN_PATTERN = '{} patch without a valid id pattern'   # the home centre colour

# Patch weights of the pose fit: by patch area (the blue centre is the best measured).
_FIT_WEIGHTS = (COVER.centre_patch_diameter ** 2, COVER.front_patch_diameter ** 2,
                COVER.front_patch_diameter ** 2)
_PATCH_COLOURS = (ColorId.BLUE, ColorId.YELLOW, ColorId.MAGENTA, ColorId.CYAN)
_PATCH_IDS = np.array([int(c) for c in _PATCH_COLOURS])
# plain ints of the classes for the per-frame comparisons (an IntEnum member lookup costs more)
_RED, _BLUE, _YELLOW, _MAGENTA, _CYAN = (int(c) for c in (
    ColorId.RED, ColorId.BLUE, ColorId.YELLOW, ColorId.MAGENTA, ColorId.CYAN))
_TEAMS = (Team.BLUE, Team.YELLOW)   # index 0 and 1 of the per-blob team arrays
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
    # each opponent's heading where its front patches were seen, else None (same order)
    opponent_headings: list[float | None] = field(default_factory=list)
    # image positions (pixels) of what was found, for the debug image
    home_px: list[tuple[float, float] | None] = field(default_factory=list)
    opponents_px: list[tuple[float, float]] = field(default_factory=list)
    ball_px: tuple[float, float] | None = None
    ball_like_px: list[tuple[float, float]] = field(default_factory=list)


@dataclass
class _Robot:
    """One robot found in a frame: its pose and fit, and the blobs it is made of."""
    rms: float
    pose: RobotPose
    centre: int
    pair: tuple[int, int]
    rid: int | None     # None: a layout fits but the colours are no id of Table 3.4


class VisionPipeline:
    def __init__(self, camera: CameraModel, config: VisionConfig | None = None,
                 team: Team | str = Team.BLUE) -> None:
        if config is None:
            config = VisionConfig()
        self.config = config
        self.team = Team(team)
        self.classifier = Classifier(config)
        self.camera = camera
        self._set_masks(camera)
        self._set_rays(camera)
        self._patch_fallback = np.array(
            [config.patch_rgb[c.name.lower()] for c in _PATCH_COLOURS], dtype=np.float64
        ).T  # columns: blue, yellow, magenta, cyan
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
                radius_px: np.ndarray, team: np.ndarray) -> np.ndarray:
        """Sub-pixel centres of blobs: patches by unmixing against the cover, the ball by
        its blend with the local background. One window stack for all. `team` (0 blue,
        1 yellow, per blob) says whose three patch colours a patch's window is unmixed by."""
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
        # patches: unmix against the cover, computed for every window (red ones overwritten);
        # a window holds its own robot's three colours, so it is unmixed by its team's three
        # (3x3 sizes: plain Python floats, not numpy calls)
        colours = dict(zip(_PATCH_IDS.tolist(), est[_PATCH_IDS].tolist()))
        gain = sum(math.hypot(*c) for c in colours.values()) / self._patch_fallback_norm
        dark = [c * gain for c in self._cover_rgb.tolist()]
        rows = np.zeros((n, 3))
        for k, t in enumerate(_TEAMS):
            tc = TEAM_COLOURS[t]
            order = [int(tc.centre), int(tc.zero), int(tc.one)]
            inv = _inverse3([[colours[c][i] - dark[i] for c in order] for i in range(3)])
            if inv is None:  # the three colours are not independent: binary centroids
                return uv
            mine = team == k
            for j, c in enumerate(order):
                rows[mine & (colour == c)] = inv[j]
        wt = unmix_weights(planes, rows, np.array(dark))
        if red.any():
            rv = planes[:, red]
            bg = ring_median(rv)
            wt[red] = blend_weights(rv, est[_RED_OWN], bg)
        if inside is not None:
            wt = np.where(inside, wt, 0.0)
        c, tot = weighted_centres(wt, xs, ys, uv, radius_px + margin)
        return np.where((tot > 0)[:, None], c, uv)

    def _merged_twins(self, rgb, labels, runs, blobs, kept, bi, cx, cy, xy, is_zero, r_front,
                      k_team: int) -> _Robot | None:
        """Robot 0's two front patches (its team's bit-0 colour) joined into one blob (blur,
        low resolution): split it by its second moments and fit the halves as the pair."""
        cfg = self.config
        zero = TEAM_COLOURS[_TEAMS[k_team]].zero
        near = (
            is_zero
            & (r_front >= 1.3)
            & (r_front <= 2 * cfg.area_hi)
            & (np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) <= cfg.window_m)
        ).nonzero()[0]
        best = None
        for yi in near.tolist():
            p, q = split_pair(runs, int(kept[yi]), blobs.run_blob)
            r_px = COVER.front_patch_diameter / 2 / self.camera.metres_per_pixel(COVER.top_height)
            halves = self._refine(rgb, labels, np.stack([p, q]), np.full(2, int(zero)),
                                  np.full(2, r_px), np.full(2, k_team))
            pa, pb = self._to_plane(halves, COVER.top_height)
            li, _ = order_left_right(math.degrees(math.atan2(pa[1] - cy, pa[0] - cx)),
                                     math.degrees(math.atan2(pb[1] - cy, pb[0] - cx)))
            left, right = (pa, pb) if li == 0 else (pb, pa)
            _, _, th, rms = fit_pose((cx, cy), tuple(left), tuple(right), _FIT_WEIGHTS)
            if rms <= cfg.layout_tol_m and (best is None or rms < best.rms):
                best = _Robot(rms, RobotPose(cx, cy, th), bi, (yi, yi), 0)
        return best

    def _robots(self, rgb, labels, runs, blobs, kept, k_team: int, centres: np.ndarray,
                fronts: np.ndarray, rl: list, rxy: np.ndarray, xy: np.ndarray, col: np.ndarray,
                r_front: np.ndarray, twins: bool = True) -> list[tuple[int, _Robot | None]]:
        """Each centre patch of a team with the two of its front patches (of its team's
        colours, within window_m) whose layout fits the cover best; None where none fits."""
        cfg = self.config
        tc: TeamColours = TEAM_COLOURS[_TEAMS[k_team]]
        ids = tc.ids
        fxy = rxy[fronts]
        bxy = rxy[centres]
        in_window = (np.hypot(fxy[None, :, 0] - bxy[:, 0, None],
                              fxy[None, :, 1] - bxy[:, 1, None]) <= cfg.window_m).tolist()
        front_list = fronts.tolist()
        is_zero = col == int(tc.zero)
        out: list[tuple[int, _Robot | None]] = []
        for bi, inside in zip(centres.tolist(), in_window):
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
                    if rms <= cfg.layout_tol_m and (best is None or rms < best.rms):
                        # position: the centre disc's centre (INTERFACES.md), the best measured
                        # patch; heading: the rigid fit of all three patches
                        best = _Robot(rms, RobotPose(cx, cy, th), bi, (left, right),
                                      ids.get((ColorId(int(col[left])),
                                               ColorId(int(col[right])))))
            if best is None and twins:
                best = self._merged_twins(rgb, labels, runs, blobs, kept, int(bi), cx, cy, xy,
                                          is_zero, r_front, k_team)
            out.append((int(bi), best))
        return out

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
        is_cyan = col == _CYAN
        ball_like = is_red & (r_ball >= lo) & (r_ball <= hi)
        front_like = (is_yel | is_mag | is_cyan) & (r_front >= lo) & (r_front <= hi)
        # centre patches: blue ones, and yellow ones of the centre patch's size (yellow is also
        # the blue team's bit-0 colour: a front patch has 0.4 of that area)
        blue_like = is_blue & (r_centre >= lo) & (r_centre <= hi)
        yel_any = is_yel & (r_opp >= lo) & (r_opp <= hi)
        # centre patches must sit on a dark cover
        cov_idx = (blue_like | yel_any).nonzero()[0]
        on_cover = np.zeros(len(b), dtype=bool)
        on_cover[cov_idx] = self._on_cover(rgb, uv[cov_idx], _RING_M * px_per_m[cov_idx])
        blue_like &= on_cover
        # a yellow blob near a blue patch is that robot's front patch
        bxy = xy[blue_like]
        lonely = np.ones(len(b), dtype=bool)
        yel_idx = is_yel.nonzero()[0]
        if bxy.shape[0] and yel_idx.size:
            d = np.hypot(
                xy[yel_idx, 0, None] - bxy[None, :, 0], xy[yel_idx, 1, None] - bxy[None, :, 1]
            )
            lonely[yel_idx] = d.min(axis=1) > cfg.lonely_m
        yel_any &= on_cover & lonely
        yel_like = yel_any & (r_opp >= cfg.opp_area_lo)
        # ... and so is one with another yellow front-like blob this close (a blue robot
        # whose blue patch was missed; a yellow robot has no yellow front patch)
        yel_i = yel_like.nonzero()[0]
        comp = (front_like & is_yel).nonzero()[0]
        if yel_i.size and comp.size:
            d = np.hypot(
                xy[yel_i, 0, None] - xy[None, comp, 0], xy[yel_i, 1, None] - xy[None, comp, 1]
            )
            d[yel_i[:, None] == comp[None, :]] = np.inf
            yel_like[yel_i[d.min(axis=1) <= cfg.companion_m]] = False
        # A smaller yellow blob is a centre patch too when a yellow robot's front patches lie
        # around it as on its cover: dull paint under a cast loses its edge pixels to the
        # saturation gate, and a blue robot's yellow front patch has no such pair.
        weak = (yel_any & ~yel_like).nonzero()[0]
        if weak.size:
            tc = TEAM_COLOURS[Team.YELLOW]
            fronts = (front_like & ((col == int(tc.zero)) | (col == int(tc.one)))).nonzero()[0]
            for bi, robot in self._robots(rgb, labels, runs, blobs, kept, 1, weak, fronts,
                                          xy.tolist(), xy, xy, col, r_front, twins=False):
                yel_like[bi] = robot is not None
        front_like &= ~yel_like
        centre_like = blue_like | yel_like

        # whose colours each patch is unmixed by: a front patch belongs to the nearest centre
        # patch's robot (magenta is both teams'; yellow fronts are blue's, cyan yellow's)
        team_of = np.where(is_blue | (is_yel & ~yel_like), 0, 1)
        mag_i = (front_like & is_mag).nonzero()[0]
        cen_i = centre_like.nonzero()[0]
        if mag_i.size and cen_i.size:
            d = np.hypot(xy[mag_i, 0, None] - xy[None, cen_i, 0],
                         xy[mag_i, 1, None] - xy[None, cen_i, 1])
            team_of[mag_i] = np.where(is_blue[cen_i[d.argmin(axis=1)]], 0, 1)

        # sub-pixel centres of everything that may be used, then onto each one's plane; the
        # other team's front patches only give its robots' headings: binary centroids do
        k_home = _TEAMS.index(self.team)
        sel = (ball_like | centre_like | (front_like & (team_of == k_home))).nonzero()[0]
        radius_m = np.where(is_red[sel], BALL.radius,
                            np.where(centre_like[sel], COVER.centre_patch_diameter / 2,
                                     COVER.front_patch_diameter / 2))
        ruv = uv.copy()
        ruv[sel] = self._refine(rgb, labels, uv[sel], col[sel], radius_m * px_per_m[sel],
                                team_of[sel])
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

        # --- robots (3.3.2): each centre patch, then two front patches of its team's colours
        # in its window
        rl = rxy.tolist()  # Python floats for the scalar work below: same values, no numpy scalars
        found = []
        for k, (cen, t) in enumerate(((blue_like, Team.BLUE), (yel_like, Team.YELLOW))):
            tc = TEAM_COLOURS[t]
            fronts = (front_like & ((col == int(tc.zero)) | (col == int(tc.one)))).nonzero()[0]
            found.append(self._robots(rgb, labels, runs, blobs, kept, k, cen.nonzero()[0],
                                      fronts, rl, rxy, xy, col, r_front))

        # --- home robots: the robots of `team`, index = id
        candidates: dict[int, list[_Robot]] = {}
        unknown = UNKNOWN_PATTERN.format(TEAM_COLOURS[self.team].centre.name.lower())
        for _, robot in found[k_home]:
            if robot is None or robot.rid is None:
                errors.append(unknown)
                continue
            candidates.setdefault(robot.rid, []).append(robot)
        home = [RobotPose.lost() for _ in range(NUM_HOME_ROBOTS)]
        home_px: list[tuple[float, float] | None] = [None] * NUM_HOME_ROBOTS
        used_front: set[int] = set()
        for rid, cands in candidates.items():
            cands.sort(key=lambda r: r.rms)
            if len(cands) > 1:
                errors.append(DUPLICATE_ID.format(rid))
            best = cands[0]
            home[rid] = best.pose
            home_px[rid] = (float(ruv[best.centre, 0]), float(ruv[best.centre, 1]))
            used_front.update(best.pair)
        for rid in range(NUM_HOME_ROBOTS):
            if not home[rid].active:
                errors.append(ROBOT_LOST.format(rid))

        # --- opponents: the other team's centre patches (3.3.2, 3.3.3), with the heading of
        # their front patches where a layout fits; more than three is an error
        opps = [(i, r) for i, r in found[1 - k_home] if i not in used_front]
        if len(opps) > NUM_OPPONENTS:
            errors.append(TOO_MANY_OPPONENTS)
            opps.sort(key=lambda ir: abs(math.log(r_centre[ir[0]])))
            opps = sorted(opps[:NUM_OPPONENTS], key=lambda ir: ir[0])
        opponents = [tuple(rl[i]) for i, _ in opps]
        headings = [None if r is None else r.pose.theta for _, r in opps]
        front_idx = front_like.nonzero()[0]

        counts = {'blobs': int(len(blobs)), 'ball_like': int(ball_idx.size),
                  'centre': len(found[k_home]), 'front': int(front_idx.size),
                  'home': sum(1 for r in home if r.active), 'opponents': len(opponents)}
        return VisionResult(tuple(home), opponents, ball, errors, counts,
                            time.perf_counter() - t0, headings, home_px,
                            [(float(ruv[i, 0]), float(ruv[i, 1])) for i, _ in opps], ball_px,
                            [(float(uv[i, 0]), float(uv[i, 1])) for i in ball_idx])
