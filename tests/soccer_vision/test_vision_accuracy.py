"""The pipeline on images of the independent test renderer, under every disturbance, for
either team (both teams' robots carry their patches)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from vision_render import DISTURBANCES, Scene, VisionRenderer, make_camera
from vision_score import evaluate

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.types import Team
from soccer_vision.config import VisionConfig
from soccer_vision.pipeline import BALL_LOST, TOO_MANY_OPPONENTS, TWO_BALLS, VisionPipeline

# The targets: (position median mm, heading median deg) per resolution.
TARGETS = {(320, 240): (1.5, 1.5), (640, 480): (1.0, 1.0)}
FRAMES = {(320, 240): 25, (640, 480): 12}


@pytest.mark.parametrize('team', list(Team))
@pytest.mark.parametrize('disturbance', list(DISTURBANCES))
@pytest.mark.parametrize('size', list(TARGETS))
def test_accuracy_meets_the_targets(size, disturbance, team):
    r = evaluate(*size, disturbance, FRAMES[size], seed=11, team=team)
    pos, head = TARGETS[size]
    assert r['false_positives'] == 0, r
    assert r['id_rate'] >= 0.995, r
    assert r['ball_rate'] >= 0.99, r
    assert r['opp_rate'] >= 0.99, r
    assert r['opp_head_rate'] >= 0.99, r   # the other team's headings, within 5 degrees
    assert r['pos_median_mm'] <= pos, r
    assert r['head_median_deg'] <= head, r


def _pipe(w=320, h=240):
    cam = make_camera(w, h)
    return cam, VisionRenderer(cam), VisionPipeline(cam)


def test_two_balls_are_an_error_and_no_ball():
    cam, ren, pipe = _pipe()
    res = pipe.process(ren.render(Scene(balls=[(0.1, 0.1), (-0.3, 0.2)])))
    assert not res.ball.active and TWO_BALLS in res.errors
    res = pipe.process(ren.render(Scene()))
    assert not res.ball.active and BALL_LOST in res.errors
    assert not any(r.active for r in res.home) and res.opponents == []


def test_more_than_three_opponents_is_an_error_and_three_real_ones_are_kept():
    cam, ren, pipe = _pipe()
    opp = [(-0.6, 0.4), (-0.2, -0.3), (0.3, 0.35), (0.65, -0.4)]
    res = pipe.process(ren.render(Scene(opponents=opp, balls=[(0.0, 0.0)])))
    assert TOO_MANY_OPPONENTS in res.errors
    assert len(res.opponents) == 3
    for ox, oy in res.opponents:
        assert min(math.hypot(ox - x, oy - y) for x, y in opp) < 0.003


def test_front_patches_and_specks_are_not_opponents_and_half_robots_not_robots():
    cam, ren, pipe = _pipe()
    s = Scene(home={0: (0.2, 0.1, 2.5), 2: (-0.4, -0.3, -3.1)}, balls=[(0.5, 0.5)])
    res = pipe.process(ren.render(s))
    assert res.opponents == []
    assert res.home[0].active and res.home[2].active and not res.home[1].active
    assert 'robot 1 lost' in res.errors
    # the same robots with their blue patches covered: nothing is reported at all
    cam2 = cam
    img = ren.render(s)
    for x, y, _ in s.home.values():
        u, v = cam2.project(np.array([[x, y, 0.05]]))[0]
        img[int(v) - 3:int(v) + 4, int(u) - 3:int(u) + 4] = (15, 15, 15)
    res = pipe.process(img)
    assert not any(r.active for r in res.home)
    assert res.opponents == []


def test_a_tilted_camera_and_another_resolution():
    # Not the default pose: 2 cm off centre, 3 degrees tilted, 800x600; still sub-mm.
    # tilt about field y by 3 degrees, then the default looking-down orientation (1, 0, 0, 0)
    c, sn = math.cos(math.radians(1.5)), math.sin(math.radians(1.5))
    cam = CameraModel.default(800, 600).with_pose((0.02, -0.01, 1.5), (c, 0.0, -sn, 0.0))
    axis = cam.rotation @ np.array([0.0, 0.0, 1.0])
    assert math.degrees(math.acos(-axis[2])) == pytest.approx(3.0, abs=1e-6)
    ren, pipe = VisionRenderer(cam), VisionPipeline(cam)
    s = Scene(home={1: (0.3, -0.2, 0.7)}, opponents=[(-0.5, 0.3)], balls=[(0.1, 0.4)])
    res = pipe.process(ren.render(s, noise=3.0))
    x, y, th = s.home[1]
    assert math.hypot(res.home[1].x - x, res.home[1].y - y) < 0.001
    assert abs(math.remainder(res.home[1].theta - th, 2 * math.pi)) < math.radians(1)
    assert math.hypot(res.ball.x - 0.1, res.ball.y - 0.4) < 0.001


def test_thesis_mode_works_in_its_own_light():
    r = evaluate(320, 240, 'clean', 10, seed=3, config=VisionConfig(mode='thesis'))
    assert r['id_rate'] >= 0.99 and r['false_positives'] == 0, r


def test_on_the_simulators_images():
    world = pytest.importorskip('soccer_sim.world')
    render = pytest.importorskip('soccer_sim.renderer')
    if not (hasattr(world, 'SimWorld') and hasattr(render, 'Renderer')):
        pytest.skip('simulator not built yet')
    for size in ((320, 240), (640, 480)):
        cam = CameraModel.default(*size)
        w = world.SimWorld(world.SimConfig(seed=1, opponent='chasers'))
        ren = render.Renderer(cam)
        pipe = VisionPipeline(cam)
        errs, heads, seen, total = [], [], 0, 0
        for _ in range(10):
            w.step(0.2)
            truth = w.ground_truth()
            res = pipe.process(ren.render(w))
            for rid, t in enumerate(truth.home):
                if not t.active:
                    continue
                total += 1
                got = res.home[rid]
                if got.active and math.hypot(got.x - t.x, got.y - t.y) < 0.02:
                    seen += 1
                    errs.append(math.hypot(got.x - t.x, got.y - t.y))
                    heads.append(
                        abs(math.degrees(math.remainder(got.theta - t.theta, 2 * math.pi)))
                    )
        assert seen >= 0.995 * total
        assert np.median(errs) <= TARGETS[size][0] / 1000 and np.median(heads) <= TARGETS[size][1]


def test_robot_0_with_blurred_twin_patches_at_low_resolution():
    # At 320x240 robot 0's two yellow front patches are 2.9 px apart: blur joins them.
    cam, ren, pipe = _pipe()
    found = 0
    for k, th in enumerate(np.linspace(-math.pi, math.pi, 24, endpoint=False)):
        s = Scene(home={0: (-0.3 + 0.025 * k, 0.2 - 0.02 * k, float(th))}, balls=[(0.6, -0.5)])
        res = pipe.process(ren.render(s, blur=1.0, noise=3.0, rng=np.random.default_rng(k)))
        r = res.home[0]
        if r.active and math.hypot(r.x - s.home[0][0], r.y - s.home[0][1]) < 0.003 and \
                abs(math.remainder(r.theta - th, 2 * math.pi)) < math.radians(3):
            found += 1
        assert res.opponents == []
    assert found == 24


@pytest.mark.parametrize('palette', ['pure', 'dull'])
def test_another_renderers_paint_without_calibration(palette):
    # The harness renders with its own code: saturated primaries on a green floor, or dull
    # paint on a grey-green floor; the defaults must still hold under light and cast changes.
    paint = {
        'pure': {
            'red': (255, 0, 0),
            'blue': (0, 0, 255),
            'yellow': (255, 255, 0),
            'magenta': (255, 0, 255),
            'cyan': (0, 255, 255),
            'floor': (0, 110, 0),
            'cover': (0, 0, 0),
        },
        'dull': {
            'red': (200, 60, 40),
            'blue': (40, 70, 200),
            'yellow': (220, 200, 60),
            'magenta': (200, 60, 180),
            'cyan': (60, 180, 200),
            'floor': (60, 80, 60),
            'cover': (30, 30, 30),
        },
    }[palette]
    # cast_any: dull paint under a cast loses patch edges to the saturation gate (issue 17)
    for disturbance, team in (('clean', Team.BLUE), ('dark', Team.BLUE),
                              ('cast_warm', Team.BLUE), ('cast_any', Team.BLUE),
                              ('cast_any', Team.YELLOW)):
        r = evaluate(320, 240, disturbance, 20, seed=3, paint=paint, team=team)
        assert r['id_rate'] >= 0.995 and r['false_positives'] == 0 and r['ball_rate'] >= 0.99, r
        assert r['pos_median_mm'] <= 1.5 and r['head_median_deg'] <= 1.5, r


def _keeper_poses():
    """Robot 0 deep in the home goal (its centre 2-6 cm behind the line), any heading."""
    for x in (-0.92, -0.94, -0.96):
        for y in (-0.12, 0.0, 0.12):
            for th in np.linspace(-math.pi, math.pi, 8, endpoint=False):
                yield x, y, float(th)


@pytest.mark.parametrize('size', [(320, 240), (640, 480)])
def test_a_keeper_deep_in_its_goal_on_both_renderers(size):
    # Its patches are 5 cm up: parallax shows them over pixels whose floor point is 3-4 cm
    # beyond the goal line. The test renderer paints the goal floor blue (as the centre
    # patch), the simulator's is the carpet's colour.
    render = pytest.importorskip('soccer_sim.renderer')
    from soccer_msgs_py.types import RobotPose
    cam = make_camera(*size)
    pipe = VisionPipeline(cam)
    ours, sim = VisionRenderer(cam), render.Renderer(cam, noise=2.0, seed=5)
    other = (0.3, 0.2, 1.0)
    for k, (x, y, th) in enumerate(_keeper_poses()):
        scene = Scene(home={0: (x, y, th), 1: other}, opponents=[(0.5, -0.3)], balls=[(0.1, 0.1)])
        images = (ours.render(scene, noise=3.0, rng=np.random.default_rng(k)),
                  sim.render_poses([RobotPose(x, y, th), RobotPose(*other)],
                                   [RobotPose(0.5, -0.3, 0.0)], (0.1, 0.1)))
        for img in images:
            res = pipe.process(img)
            keeper = res.home[0]
            assert keeper.active, (x, y, th, res.errors)
            assert math.hypot(keeper.x - x, keeper.y - y) < 0.003, (x, y, th, keeper)
            assert abs(math.remainder(keeper.theta - th, 2 * math.pi)) < math.radians(3)
            assert res.home[1].active and not res.home[2].active and res.ball.active
            assert len(res.opponents) == 1, res.opponents


@pytest.mark.parametrize('size', [(320, 240), (640, 480)])
def test_a_front_patch_blurred_into_a_goal_floor_of_its_colour(size):
    # At the opponents' goal line the test renderer's yellow goal floor touches robot 1's
    # yellow front patch once blurred; the part of the joined blob beyond the line is cut
    # off and the patch is found again.
    cam = make_camera(*size)
    ren, pipe = VisionRenderer(cam), VisionPipeline(cam)
    for x in (0.82, 0.84):
        for y in (-0.1, 0.0):
            for k, th in enumerate(np.linspace(-math.pi, math.pi, 16, endpoint=False)):
                s = Scene(home={1: (x, y, float(th))}, balls=[(0.0, 0.3)])
                res = pipe.process(ren.render(s, blur=0.8, noise=3.0, rng=np.random.default_rng(k)))
                r = res.home[1]
                assert r.active and math.hypot(r.x - x, r.y - y) < 0.003, (x, y, th, res.errors)
                assert res.opponents == [] and not res.home[0].active
