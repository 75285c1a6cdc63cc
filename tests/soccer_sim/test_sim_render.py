"""The renderer against the published camera model: shapes land where CameraModel projects them."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.colors import PAINT, REFERENCES, TEAM_COLOURS, ColorId
from soccer_msgs_py.geometry import BALL, COVER
from soccer_msgs_py.types import RobotPose, Team
from soccer_sim.renderer import Renderer
from soccer_sim.world import SimConfig, SimWorld

PATCH_PAINT = {ColorId.YELLOW: 'yellow', ColorId.MAGENTA: 'magenta'}

CAMERAS = {
    'default': CameraModel.default(320, 240),
    'distorted_tilted': CameraModel.default(320, 240, distortion=(-0.22, 0.05, 0.001, -0.001, 0.0))
    .with_pose((0.03, -0.02, 1.45), (0.9995, 0.02, -0.02, 0.01)),
    'large': CameraModel.default(800, 600),
}


def classify(rgb: np.ndarray, color: ColorId, scale: float = 0.6) -> np.ndarray:
    """Pixels within Table 3.2's RGB distance of a reference colour, as the thesis's vision
    (by default tighter than the thesis, so that AA edges and neighbours stay out)."""
    ref = next(r for r in REFERENCES if r.color == color)
    d = np.linalg.norm(rgb.astype(float) - np.array(ref.rgb, dtype=float), axis=2)
    return d < ref.radius * scale


def half_covered(rgb: np.ndarray, color: ColorId) -> np.ndarray:
    """Pixels that are more than half a patch of this colour on the black cover: nearer the
    paint than half its distance to the cover (an unbiased threshold of the AA blend)."""
    paint = np.array(PAINT[color.name.lower()], dtype=float)
    d = np.linalg.norm(rgb.astype(float) - paint, axis=2)
    return d < 0.5 * np.linalg.norm(paint - np.array(PAINT['cover'], dtype=float))


def centroid_near(mask: np.ndarray, uv: np.ndarray, window: int) -> np.ndarray | None:
    u0, v0 = int(round(uv[0])), int(round(uv[1]))
    sub = mask[max(0, v0 - window):v0 + window + 1, max(0, u0 - window):u0 + window + 1]
    vs, us = np.nonzero(sub)
    if len(us) == 0:
        return None
    return np.array([us.mean() + max(0, u0 - window), vs.mean() + max(0, v0 - window)])


def patch_centres(p: RobotPose) -> dict[str, tuple[float, float, float]]:
    """Field points of the patch centres, from INTERFACES.md's cover geometry."""
    c, s = math.cos(p.theta), math.sin(p.theta)
    out = {'centre': (p.x, p.y, COVER.top_height)}
    for name, (fx, fy) in (('left', COVER.left_front), ('right', COVER.right_front)):
        out[name] = (p.x + c * fx - s * fy, p.y + s * fx + c * fy, COVER.top_height)
    return out


def spread_world() -> SimWorld:
    w = SimWorld(SimConfig(seed=1, opponent='idle', kickoff_jitter=0.0))
    poses = [(0.75, 0.5, 0.7), (-0.6, -0.45, -2.4), (0.1, -0.2, 2.0)]
    for i, (x, y, th) in enumerate(poses):
        w.place_robot('home', i, x, y, th)
    w.place_ball(-0.78, 0.55)
    poses = [(-0.2, 0.45, -0.9), (0.45, -0.1, 3.0), (-0.5, 0.1, 0.2)]
    for i, (x, y, th) in enumerate(poses):
        w.place_robot('opponent', i, x, y, th)
    return w


@pytest.mark.parametrize('name', list(CAMERAS))
def test_patches_land_where_the_camera_model_projects_them_with_the_id_pattern(name):
    cam = CAMERAS[name]
    w = spread_world()
    img = Renderer(cam, noise=0.0).render(w)
    px_per_m = 1.0 / cam.metres_per_pixel(COVER.top_height)
    front_px = COVER.front_patch_diameter * px_per_m
    win = int(math.ceil(0.6 * front_px)) + 1
    # both teams: blue robots (home) and yellow ones, each with its team's id pattern
    robots = [(Team.BLUE, rid, p) for rid, p in enumerate(w.home_poses())]
    robots += [(Team.YELLOW, rid, p) for rid, p in enumerate(w.opponent_poses())]
    for team, rid, pose in robots:
        centres = patch_centres(pose)
        uv = {k: cam.project(np.array([v]))[0] for k, v in centres.items()}
        tc = TEAM_COLOURS[team]
        left, right = tc.pattern[rid]
        for part, color in (('centre', tc.centre), ('left', left), ('right', right)):
            u, v = np.round(uv[part]).astype(int)
            # The pixel under the projected centre has the patch's colour and only that one.
            hits = [r.color for r in REFERENCES
                    if classify(img[v:v + 1, u:u + 1], r.color, 1.0)[0, 0]]
            assert hits == [color], (rid, part, img[v, u])
            if front_px >= 6:   # patches big enough for a thresholded centroid to be exact
                c = centroid_near(half_covered(img, color), uv[part], win)
                assert np.hypot(*(c - uv[part])) < 0.25, (rid, part, c, uv[part])


def projected_area(cam: CameraModel, x: float, y: float, z: float, radius: float) -> float:
    """Pixel area of a horizontal disc through the camera model (shoelace of its outline)."""
    a = np.linspace(0, 2 * math.pi, 360, endpoint=False)
    ring = np.column_stack([x + radius * np.cos(a), y + radius * np.sin(a), np.full(360, z)])
    uv = cam.project(ring)
    u, v = uv[:, 0], uv[:, 1]
    return 0.5 * abs(np.dot(u, np.roll(v, 1)) - np.dot(v, np.roll(u, 1)))


def unmixed_coverage(img: np.ndarray, uv: np.ndarray, window: int, back: tuple,
                     colours: list[tuple]) -> tuple[np.ndarray, float]:
    """Centroid and area of the first of `colours` from each pixel's unmixed share of it
    (pixel = back + sum of shares x (colour - back), linear in the AA blend): the other
    patches in the window count nothing."""
    u0, v0 = np.round(uv).astype(int)
    sub = img[v0 - window:v0 + window + 1, u0 - window:u0 + window + 1].astype(float)
    m = np.array(colours, dtype=float).T - np.array(back, dtype=float)[:, None]
    shares = (sub - np.array(back, dtype=float)) @ np.linalg.inv(m).T
    a = np.clip(shares[..., 0], 0.0, 1.0)
    vs, us = np.mgrid[v0 - window:v0 + window + 1, u0 - window:u0 + window + 1]
    return np.array([(a * us).sum() / a.sum(), (a * vs).sum() / a.sum()]), float(a.sum())


def coverage_centroid(img: np.ndarray, uv: np.ndarray, window: int, channel: int,
                      back: float, fore: float) -> tuple[np.ndarray, float]:
    """Centroid and area of a disc from its pixels' coverage (linear in the AA blend)."""
    u0, v0 = np.round(uv).astype(int)
    sub = img[v0 - window:v0 + window + 1, u0 - window:u0 + window + 1, channel].astype(float)
    a = np.clip((sub - back) / (fore - back), 0.0, 1.0)
    vs, us = np.mgrid[v0 - window:v0 + window + 1, u0 - window:u0 + window + 1]
    return np.array([(a * us).sum() / a.sum(), (a * vs).sum() / a.sum()]), float(a.sum())


@pytest.mark.parametrize('name', list(CAMERAS))
def test_a_patch_centroid_and_area_at_any_resolution(name):
    """An opponent's yellow patch on its black cover, measured by coverage (sub-pixel; its
    front patches in the same window are unmixed away)."""
    cam = CAMERAS[name]
    w = SimWorld(SimConfig(seed=1, opponent='idle', kickoff_jitter=0.0))
    w.place_robot('opponent', 2, 0.55, 0.35, 0.3)
    img = Renderer(cam, noise=0.0).render(w)
    p = w.opponent_poses()[2]
    uv = cam.project(np.array([[p.x, p.y, COVER.top_height]]))[0]
    r_px = COVER.opponent_patch_diameter / 2 / cam.metres_per_pixel(COVER.top_height)
    c, area = unmixed_coverage(img, uv, int(r_px + 3), PAINT['cover'],
                               [PAINT['yellow'], PAINT['cyan'], PAINT['magenta']])
    assert np.hypot(*(c - uv)) < 0.15
    assert area == pytest.approx(projected_area(cam, p.x, p.y, COVER.top_height,
                                                COVER.opponent_patch_diameter / 2), rel=0.1)


def test_patches_are_drawn_at_the_cover_height_not_the_floor():
    cam = CAMERAS['default']
    w = spread_world()
    img = Renderer(cam, noise=0.0).render(w)
    p = w.home_poses()[0]   # near a corner: 5 cm of height moves it several pixels
    top = cam.project(np.array([[p.x, p.y, COVER.top_height]]))[0]
    floor = cam.project(np.array([[p.x, p.y, 0.0]]))[0]
    assert np.hypot(*(top - floor)) > 3.0
    c = centroid_near(classify(img, ColorId.BLUE), top, 6)
    assert np.hypot(*(c - top)) < np.hypot(*(c - floor)) / 10


@pytest.mark.parametrize('name', list(CAMERAS))
def test_ball_is_drawn_at_its_centre_height(name):
    cam = CAMERAS[name]
    w = spread_world()
    img = Renderer(cam, noise=0.0).render(w)
    bx, by = w.ball_position
    uv = cam.project(np.array([[bx, by, BALL.centre_height]]))[0]
    floor = cam.project(np.array([[bx, by, 0.0]]))[0]
    assert np.hypot(*(uv - floor)) > 1.0   # the height matters here
    r_px = BALL.radius / cam.metres_per_pixel(BALL.centre_height)
    c, area = coverage_centroid(img, uv, int(r_px + 3), 0, PAINT['floor'][0], PAINT['red'][0])
    assert np.hypot(*(c - uv)) < 0.15
    want = projected_area(cam, bx, by, BALL.centre_height, BALL.radius)
    assert area == pytest.approx(want, rel=0.1)


def test_opponents_have_a_yellow_centre_patch_and_no_blue():
    cam = CAMERAS['default']
    w = SimWorld(SimConfig(seed=1, opponent='idle', kickoff_jitter=0.0))
    for i in range(3):
        w.place_robot('home', i, -0.8 + 0.15 * i, 0.6, 0.0)
    w.place_robot('opponent', 1, 0.3, -0.3, 1.0)
    img = Renderer(cam, noise=0.0).render(w)
    p = w.opponent_poses()[1]
    uv = cam.project(np.array([[p.x, p.y, COVER.top_height]]))[0]
    yellow, blue = classify(img, ColorId.YELLOW), classify(img, ColorId.BLUE)
    c = centroid_near(yellow, uv, 6)
    assert np.hypot(*(c - uv)) < 0.25
    u, v = np.round(uv).astype(int)
    assert not blue[v - 8:v + 9, u - 8:u + 9].any()
    # The patch's size follows its diameter (a yellow disc of 35 mm; no yellow id patch).
    n = yellow[v - 8:v + 9, u - 8:u + 9].sum()
    r_px = COVER.opponent_patch_diameter / 2 / cam.metres_per_pixel(COVER.top_height)
    assert n == pytest.approx(math.pi * r_px ** 2, rel=0.25)


def test_edges_are_anti_aliased():
    cam = CAMERAS['default']
    w = spread_world()
    img = Renderer(cam, noise=0.0).render(w).astype(int)
    bx, by = w.ball_position
    u, v = np.round(cam.project(np.array([[bx, by, BALL.centre_height]]))[0]).astype(int)
    patch = img[v - 5:v + 6, u - 5:u + 6, 0]
    floor_r, red_r = PAINT['floor'][0], PAINT['red'][0]
    between = (patch > floor_r + 20) & (patch < red_r - 20)
    assert between.sum() >= 4   # a ring of mixed pixels, not a hard edge


def test_noise_has_the_asked_spread_and_changes_per_frame():
    cam = CAMERAS['default']
    w = spread_world()
    clean = Renderer(cam, noise=0.0).render(w).astype(float)
    r = Renderer(cam, noise=4.0, seed=3)
    a, b = r.render(w).astype(float), r.render(w).astype(float)
    d = a - clean
    # Away from saturation the noise is the asked Gaussian: mean 0, sigma 4.
    ok = (clean > 20) & (clean < 235)
    assert abs(d[ok].mean()) < 0.1
    assert d[ok].std() == pytest.approx(4.0, rel=0.05)
    assert np.abs(a - b).mean() > 1.0
    # Same seed, same images.
    r2 = Renderer(cam, noise=4.0, seed=3)
    assert np.array_equal(r2.render(w), a.astype(np.uint8))


def test_gain_and_colour_cast_scale_the_colours():
    cam = CAMERAS['default']
    w = spread_world()
    img = Renderer(cam, noise=0.0, gain=0.8, cast=(1.2, 1.0, 0.5)).render(w)
    u, v = np.round(cam.project(np.array([[0.4, 0.4, 0.0]]))[0]).astype(int)  # plain floor
    want = np.array(PAINT['floor']) * 0.8 * np.array([1.2, 1.0, 0.5])
    assert np.abs(img[v, u] - want).max() <= 1.0
    p = w.home_poses()[2]
    u, v = np.round(cam.project(np.array([[p.x, p.y, COVER.top_height]]))[0]).astype(int)
    want = np.clip(np.array(PAINT['blue']) * 0.8 * np.array([1.2, 1.0, 0.5]), 0, 255)
    assert np.abs(img[v, u] - want).max() <= 1.0


def test_blur_softens_edges():
    cam = CAMERAS['default']
    w = spread_world()
    sharp = Renderer(cam, noise=0.0).render(w).astype(float)
    soft = Renderer(cam, noise=0.0, blur=1.5).render(w).astype(float)
    def energy(im):   # squared gradients: a blurred step has the same rise, spread wider
        return (np.diff(im, axis=1) ** 2).sum() + (np.diff(im, axis=0) ** 2).sum()
    assert energy(soft) < 0.5 * energy(sharp)


def test_field_corners_land_at_their_projection_under_distortion():
    cam = CAMERAS['distorted_tilted']
    img = Renderer(cam, noise=0.0).render_poses([], [], None).astype(int)
    floor = np.abs(img - np.array(PAINT['floor'])).max(axis=2) <= 3
    # Just inside each field corner is floor; just outside (beyond the wall) is not.
    for sx in (-1, 1):
        for sy in (-1, 1):
            inside = cam.project(np.array([[sx * 0.86, sy * 0.66, 0.0]]))[0]
            u, v = np.round(inside).astype(int)
            assert floor[v, u], (sx, sy)
            wall = cam.project(np.array([[sx * 0.91, sy * 0.5, 0.05]]))[0]
            u, v = np.round(wall).astype(int)
            assert not floor[v, u]


def test_any_resolution_and_bad_parameters():
    for w_, h_ in ((64, 48), (1024, 768)):
        img = Renderer(CameraModel.default(w_, h_)).render(spread_world())
        assert img.shape == (h_, w_, 3) and img.dtype == np.uint8
    with pytest.raises(ValueError):
        Renderer(CAMERAS['default'], noise=-1.0)
    with pytest.raises(ValueError):
        Renderer(CAMERAS['default'], cast=(1.0, 1.0))
