"""What the overhead camera sees of a SimWorld: an anti-aliased RGB image, in perspective.

    r = Renderer(CameraModel.default(320, 240), noise=2.0)
    rgb = r.render(world)            # HxWx3 uint8, RGB

Fast by construction (INTERFACES.md "The camera", issue 10: under 1.5 ms at 320x240):
- the floor, goals and walls never move: they are drawn once, supersampled, into a background;
- per frame only the ball and the robots are drawn, as anti-aliased polygons at sub-pixel
  precision (cv2.fillPoly, LINE_AA, shift), one call per colour layer;
- lighting gain and colour cast scale the palette and the background once, not every pixel
  of every frame; noise is a piece, at a random offset, of one pre-computed field that
  is added with saturation;
- lens distortion (plumb_bob, from the camera model) is one cv2.remap from an ideal pinhole
  canvas, only when the camera has distortion; blur is a Gaussian, only when asked for.

Every shape is projected with the same pinhole as soccer_msgs_py.camera.CameraModel: robot
covers and patches at the cover's top height, the ball's outline at its centre's height.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import cv2
import numpy as np

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.colors import PAINT, TEAM_COLOURS
from soccer_msgs_py.geometry import BALL, COVER, FIELD, BallGeometry, CoverGeometry, FieldGeometry
from soccer_msgs_py.types import RobotPose, Team

from .world import WALL_HALF_THICKNESS, wall_segments

SHIFT = 4                 # fixed-point bits of polygon vertices: 1/16 px
# cv2.fillPoly with LINE_AA covers about 0.65 px beyond a polygon's outline (measured: the
# summed coverage of discs of 2..25 px radius); discs are drawn that much smaller so that
# their area, and so the blobs vision finds, have the right size.
AA_GROWTH_PX = 0.65
SUPERSAMPLE = 4           # the static background is drawn 4x larger, then area-averaged
SURROUND = (70, 70, 70)   # the room around the field (our choice)
BODY = (45, 45, 45)       # the robot's sides below its cover (dark chassis)
WALL_SIDE_SHADE = 0.8     # wall faces are a little darker than their tops
NOISE_SLACK = 4096        # the noise field is this many values longer than an image


def _disc_vertices(radius_px: float, tolerance_px: float = 0.05) -> int:
    """Polygon vertices for a circle of this size to stay within the tolerance of the curve."""
    if radius_px <= tolerance_px:
        return 8
    n = math.pi / math.acos(max(-1.0, 1.0 - tolerance_px / radius_px))
    return int(min(96, max(12, math.ceil(n))))


class _Pinhole:
    """The projection of a CameraModel without distortion (the canvas camera), vectorised."""

    def __init__(self, cam: CameraModel) -> None:
        self.r = np.asarray(cam.rotation, dtype=float)
        self.t = np.asarray(cam.position, dtype=float)
        self.f = np.array([cam.fx, cam.fy])
        self.c = np.array([cam.cx, cam.cy])

    def project(self, p: np.ndarray) -> np.ndarray:
        pc = (p - self.t) @ self.r
        return pc[..., :2] / pc[..., 2:3] * self.f + self.c

    def height_terms(self, z: np.ndarray) -> np.ndarray:
        """The part of each point's camera coordinates that its height gives: (N, 3)."""
        return z[:, None] * self.r[2] - self.t @ self.r

    def project_placed(self, xy: np.ndarray, terms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """project() of points given as complex x + iy and their height_terms() transposed
        (3, N): the pixel columns and rows. Component by component, so every numpy loop
        runs over the points (the same arithmetic as project())."""
        x, y, r = xy.real, xy.imag, self.r
        cx = x * r[0, 0] + y * r[1, 0] + terms[0]
        cy = x * r[0, 1] + y * r[1, 1] + terms[1]
        cz = x * r[0, 2] + y * r[1, 2] + terms[2]
        return cx / cz * self.f[0] + self.c[0], cy / cz * self.f[1] + self.c[1]


class Renderer:
    """Renders a SimWorld (or explicit poses) as the camera `camera` would see it.

    Disturbances (what real cameras do): `noise` pixel noise standard deviation in grey
    levels (0 = none); `gain` overall lighting gain; `cast` per-channel (R, G, B) colour gains;
    `blur` Gaussian blur sigma in pixels (0 = none). Lens distortion is the camera model's own
    plumb_bob coefficients. `seed` makes the noise sequence repeatable.
    """

    def __init__(self, camera: CameraModel, noise: float = 2.0, gain: float = 1.0,
                 cast: Sequence[float] = (1.0, 1.0, 1.0), blur: float = 0.0, seed: int = 0,
                 field: FieldGeometry = FIELD, cover: CoverGeometry = COVER,
                 ball: BallGeometry = BALL) -> None:
        if noise < 0 or gain < 0 or blur < 0 or len(cast) != 3 or min(cast) < 0:
            raise ValueError('noise, gain, blur and the colour cast must be >= 0 (cast: 3 values)')
        self.camera = camera
        self.noise, self.gain, self.blur = float(noise), float(gain), float(blur)
        self.cast = tuple(float(c) for c in cast)
        self.field, self.cover, self.ball = field, cover, ball
        self._scale = np.array(self.cast) * self.gain
        self._setup_canvas()
        self._setup_shapes()
        self._background = self._draw_background()
        self._rng = np.random.default_rng(seed)
        self._noise = self._make_noise() if self.noise > 0 else ()
        self._frame = 0

    # --- set-up -----------------------------------------------------------------------------
    def _color(self, rgb: Sequence[float]) -> tuple[float, float, float]:
        c = np.clip(np.asarray(rgb, dtype=float) * self._scale, 0, 255)
        return tuple(float(v) for v in c)

    def _setup_canvas(self) -> None:
        """The ideal pinhole canvas to draw on: the image itself, or a larger one to distort."""
        cam = self.camera
        self._map = None
        if not cam.has_distortion:
            self._canvas_cam = cam
            return
        # For every output (distorted) pixel, where it looks in the ideal pinhole image.
        u, v = np.meshgrid(np.arange(cam.width, dtype=float), np.arange(cam.height, dtype=float))
        n = cam.undistort_normalized(np.column_stack([u.ravel(), v.ravel()]))
        mx = (n[:, 0] * cam.fx + cam.cx).reshape(cam.height, cam.width)
        my = (n[:, 1] * cam.fy + cam.cy).reshape(cam.height, cam.width)
        # The canvas covers all of it (with a margin), within reason for strong distortion.
        x0 = max(math.floor(mx.min()) - 2, -cam.width)
        y0 = max(math.floor(my.min()) - 2, -cam.height)
        x1 = min(math.ceil(mx.max()) + 3, 2 * cam.width)
        y1 = min(math.ceil(my.max()) + 3, 2 * cam.height)
        self._canvas_cam = CameraModel(x1 - x0, y1 - y0, cam.fx, cam.fy, cam.cx - x0, cam.cy - y0,
                                       (0.0,) * 5, cam.position, cam.orientation)
        self._map = cv2.convertMaps((mx - x0).astype(np.float32), (my - y0).astype(np.float32),
                                    cv2.CV_16SC2)

    def _setup_shapes(self) -> None:
        """Unit-circle templates and the per-frame layers (colour, which discs)."""
        cv, cov, ball = self._canvas_cam, self.cover, self.ball

        def ring(radius: float, z: float) -> np.ndarray:
            mpp = cv.metres_per_pixel(z)
            n = _disc_vertices(radius / mpp)
            a = np.arange(n) * (2 * math.pi / n)
            r = max(0.3 * radius, radius - AA_GROWTH_PX * mpp)
            return np.column_stack([np.cos(a), np.sin(a)]) * r

        # Discs of a robot in its own frame: (centre x, centre y, ring, height, colour name).
        top, body_z = cov.top_height, cov.top_height / 2
        body_ring, cover_ring = ring(cov.body_size / 2, body_z), ring(cov.cover_diameter / 2, top)
        centre_ring = ring(cov.centre_patch_diameter / 2, top)
        front_ring = ring(cov.front_patch_diameter / 2, top)
        # Both teams' covers (INTERFACES.md, "Two teams"): the centre disc and the Table 3.4
        # id pattern in the team's colours (soccer_msgs_py.colors.TEAM_COLOURS).
        discs = {}
        for team in Team:
            tc = TEAM_COLOURS[team]
            discs[team] = []
            for left, right in tc.pattern.values():
                discs[team].append([
                    ((0.0, 0.0), body_ring, body_z, 'body'),
                    ((0.0, 0.0), cover_ring, top, 'cover'),
                    ((0.0, 0.0), centre_ring, top, tc.centre.name.lower()),
                    (cov.left_front, front_ring, top, left.name.lower()),
                    (cov.right_front, front_ring, top, right.name.lower()),
                ])
        self._ball_ring = ring(ball.radius, ball.centre_height)
        self._pinhole = _Pinhole(cv)
        # Painter's order: lower things first. Patches of one colour never overlap each other.
        self._layers = ('red', 'body', 'cover', 'blue', 'yellow', 'magenta', 'cyan')
        paint = dict(PAINT, body=BODY)
        self._paint = {k: self._color(paint[k]) for k in self._layers}
        # Each kind of object as one template: all its outline points in its own frame, their
        # heights, and which slice of them is which disc of which layer.
        self._home_templates = [self._template(d) for d in discs[Team.BLUE]]
        self._opp_templates = [self._template(d) for d in discs[Team.YELLOW]]
        self._ball_template = self._template(
            [((0.0, 0.0), self._ball_ring, ball.centre_height, 'red')])
        self._scenes: dict[tuple[int, ...], tuple] = {}

    def _template(self, discs) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int, int]]]:
        """An object's outline points in its own frame (complex x + iy), their height terms
        for the projection, and which slice of them is which disc of which layer."""
        pts, zs, spans, n = [], [], [], 0
        for (px, py), ring, z, name in discs:
            pts.append(ring + (px, py))
            zs.append(np.full(len(ring), z))
            spans.append((self._layers.index(name), n, n + len(ring)))
            n += len(ring)
        p = np.concatenate(pts)
        return p[:, 0] + 1j * p[:, 1], self._pinhole.height_terms(np.concatenate(zs)), spans

    def _scene(self, templates: tuple) -> tuple:
        """The templates of a set of objects joined (cached: the set rarely changes):
        outlines, height terms, point counts, a buffer for the projected fixed-point
        vertices, and per layer the views of its polygons in that buffer."""
        key = tuple(map(id, templates))
        got = self._scenes.get(key)
        if got is None:
            counts = [len(t[0]) for t in templates]
            layers: list[list[tuple[int, int]]] = [[] for _ in self._layers]
            offset = 0
            for t, n in zip(templates, counts):
                for layer, a, b in t[2]:
                    layers[layer].append((offset + a, offset + b))
                offset += n
            fixed = np.empty((sum(counts), 1, 2), dtype=np.int32)
            views = [[fixed[a:b] for a, b in spans] for spans in layers]
            got = (np.concatenate([t[0] for t in templates]),
                   np.ascontiguousarray(np.concatenate([t[1] for t in templates]).T), counts,
                   fixed, views)
            if len(self._scenes) > 64:
                self._scenes.clear()
            self._scenes[key] = got
        return got

    def _draw_background(self) -> np.ndarray:
        """Surround, field floor, goal floors and walls, supersampled and area-averaged."""
        cv, f, s = self._canvas_cam, self.field, SUPERSAMPLE
        big = CameraModel(cv.width * s, cv.height * s, cv.fx * s, cv.fy * s,
                          (cv.cx + 0.5) * s - 0.5, (cv.cy + 0.5) * s - 0.5, (0.0,) * 5,
                          cv.position, cv.orientation)
        ph = _Pinhole(big)
        img = np.empty((big.height, big.width, 3), np.uint8)
        img[:] = np.round(self._color(SURROUND)).astype(np.uint8)

        def poly(pts3: np.ndarray, color: Sequence[float]) -> None:
            uv = np.round(ph.project(np.asarray(pts3, dtype=float)) * (1 << SHIFT)).astype(np.int32)
            cv2.fillPoly(img, [uv.reshape(-1, 1, 2)], self._color(color), cv2.LINE_8, SHIFT)

        hl, hw, gw, gd = f.half_length, f.half_width, f.goal_width / 2, f.goal_depth
        poly([(-hl, -hw, 0), (hl, -hw, 0), (hl, hw, 0), (-hl, hw, 0)], PAINT['floor'])
        for sgn in (-1, 1):
            x0, x1 = sgn * hl, sgn * (hl + gd)
            poly([(x0, -gw, 0), (x1, -gw, 0), (x1, gw, 0), (x0, gw, 0)], PAINT['goal_floor'])
        t, h = WALL_HALF_THICKNESS, f.wall_height
        boxes = []
        for (ax, ay), (bx, by) in wall_segments(f):
            dx, dy = bx - ax, by - ay
            n = math.hypot(dx, dy)
            ux, uy = dx / n * t, dy / n * t        # along the wall, half a thickness
            nx, ny = -uy, ux                       # across it
            corners = [(ax - ux + nx, ay - uy + ny), (bx + ux + nx, by + uy + ny),
                       (bx + ux - nx, by + uy - ny), (ax - ux - nx, ay - uy - ny)]
            boxes.append(corners)
        side = [c * WALL_SIDE_SHADE for c in PAINT['wall']]
        for corners in boxes:                       # the faces first, then all tops over them
            for i in range(4):
                (x0, y0), (x1, y1) = corners[i], corners[(i + 1) % 4]
                poly([(x0, y0, 0), (x1, y1, 0), (x1, y1, h), (x0, y0, h)], side)
        for corners in boxes:
            poly([(x, y, h) for x, y in corners], PAINT['wall'])
        return cv2.resize(img, (cv.width, cv.height), interpolation=cv2.INTER_AREA)

    def _make_noise(self) -> tuple[np.ndarray, np.ndarray]:
        """Gaussian pixel noise, split into the parts to add and to subtract (with saturation):
        one flat field NOISE_SLACK values longer than an image, of which each frame takes the
        image-sized piece at a seeded random offset (many different noise images from one
        field that stays in the cache, rather than a few whole frames that do not)."""
        size = self.camera.height * self.camera.width * 3 + NOISE_SLACK
        n = np.clip(np.round(self._rng.normal(0.0, self.noise, size)), -255, 255)
        return np.clip(n, 0, 255).astype(np.uint8), np.clip(-n, 0, 255).astype(np.uint8)

    # --- per frame --------------------------------------------------------------------------
    def render(self, world) -> np.ndarray:
        """The camera image of a SimWorld now (HxWx3 uint8 RGB)."""
        return self.render_poses(world.home_poses(), world.opponent_poses(), world.ball_position)

    def render_poses(self, home: Iterable[RobotPose], opponents: Iterable[RobotPose],
                     ball: tuple[float, float] | None) -> np.ndarray:
        """The camera image of robots at these poses and the ball there (None: no ball)."""
        objs = []   # (x, y, heading, template)
        if ball is not None and all(map(math.isfinite, ball)):
            objs.append((ball[0], ball[1], 0.0, self._ball_template))
        for rid, p in enumerate(home):
            if p.active:
                template = self._home_templates[rid % len(self._home_templates)]
                objs.append((p.x, p.y, p.theta, template))
        for rid, p in enumerate(opponents):
            if p.active:
                template = self._opp_templates[rid % len(self._opp_templates)]
                objs.append((p.x, p.y, p.theta, template))
        img = self._background.copy()
        if objs:
            # Every outline point of every object, placed (complex: rotate and shift) and
            # projected in one go.
            local, terms, counts, fixed, views = self._scene(tuple(t for *_, t in objs))
            place = np.array([complex(x, y) for x, y, _, _ in objs]).repeat(counts)
            turn = np.exp(1j * np.array([th for _, _, th, _ in objs])).repeat(counts)
            u, v = self._pinhole.project_placed(place + turn * local, terms)
            # vertices in 1/16 px, written into the buffer the layers' polygon views look at
            np.copyto(fixed[:, 0, 0], np.rint(u * (1 << SHIFT)), casting='unsafe')
            np.copyto(fixed[:, 0, 1], np.rint(v * (1 << SHIFT)), casting='unsafe')
            for name, polys in zip(self._layers, views):
                if polys:
                    cv2.fillPoly(img, polys, self._paint[name], cv2.LINE_AA, SHIFT)
        return self._finish(img)

    def _finish(self, img: np.ndarray) -> np.ndarray:
        if self._map is not None:
            img = cv2.remap(img, self._map[0], self._map[1], cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REPLICATE)
        if self.blur > 0:
            img = cv2.GaussianBlur(img, (0, 0), self.blur)
        if self._noise:
            # A piece of the pre-computed field, picked by the seeded generator so runs repeat.
            at = int(self._rng.integers(NOISE_SLACK + 1))
            plus, minus = (n[at:at + img.size].reshape(img.shape) for n in self._noise)
            img = cv2.add(img, plus)
            cv2.subtract(img, minus, dst=img)
        self._frame += 1
        return img
