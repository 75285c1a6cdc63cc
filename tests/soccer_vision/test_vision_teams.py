"""Vision for either team (INTERFACES.md, "Two teams"): `team` decides whose robots are home;
the other team's are the opponents, with their headings where their front patches are seen."""
from __future__ import annotations

import math

import numpy as np
import pytest
from vision_render import Scene, VisionRenderer, make_camera, random_scene
from vision_score import evaluate

from soccer_msgs_py.colors import TEAM_COLOURS, ColorId
from soccer_msgs_py.geometry import COVER
from soccer_msgs_py.types import RobotPose, Team
from soccer_vision.pipeline import VisionPipeline

SIZES = [(320, 240), (640, 480)]
HEADING_TOL = math.radians(5)   # one robot's heading (the targets are medians of 1.5 deg)


def _angle(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


def test_the_team_colours_are_distinct_where_they_must_be():
    blue, yellow = TEAM_COLOURS[Team.BLUE], TEAM_COLOURS[Team.YELLOW]
    assert (blue.centre, yellow.centre) == (ColorId.BLUE, ColorId.YELLOW)
    for tc in (blue, yellow):
        # an id colour like its own centre would join the centre disc into one blob; blue
        # front patches would pass for small blue centres; red is the ball
        assert tc.centre not in tc.front and ColorId.BLUE not in tc.front
        assert ColorId.RED not in tc.front and tc.zero != tc.one
        assert sorted(tc.pattern) == [0, 1, 2] and len(set(tc.pattern.values())) == 3


@pytest.mark.parametrize('size', SIZES)
def test_yellow_team_vision_finds_the_yellow_robots_by_id_and_heading(size):
    r = evaluate(*size, 'noise', 15, seed=21, team=Team.YELLOW)
    assert r['id_rate'] >= 0.995 and r['false_positives'] == 0, r
    assert r['pos_median_mm'] <= 1.5 and r['head_median_deg'] <= 1.5, r
    # its opponents are the blue robots, each with its heading
    assert r['opp_rate'] >= 0.99 and r['opp_head_rate'] >= 0.99, r


@pytest.mark.parametrize('size', SIZES)
def test_both_teams_on_one_frame_each_vision_sees_the_other_as_opponents(size):
    cam = make_camera(*size)
    ren = VisionRenderer(cam)
    pipes = {t: VisionPipeline(cam, team=t) for t in Team}
    rng = np.random.default_rng(8)
    checked = 0
    for _ in range(8):
        scene = random_scene(rng)
        img = ren.render(scene, noise=3.0, rng=rng)
        res = {t: pipes[t].process(img) for t in Team}
        truth = {Team.BLUE: scene.home, Team.YELLOW: dict(enumerate(scene.opponents))}
        for t in Team:
            for rid, (x, y, th) in truth[t].items():
                mine = res[t].home[rid]
                assert math.hypot(mine.x - x, mine.y - y) < 0.003, (t, rid, res[t].errors)
                assert _angle(mine.theta, th) < HEADING_TOL
                # the other team's vision has this robot among its opponents, same heading
                other = res[t.other]
                k = min(range(len(other.opponents)),
                        key=lambda i: math.hypot(other.opponents[i][0] - x,
                                                 other.opponents[i][1] - y))
                ox, oy = other.opponents[k]
                assert math.hypot(ox - x, oy - y) < 0.003
                assert other.opponent_headings[k] is not None
                assert _angle(other.opponent_headings[k], th) < HEADING_TOL
                checked += 1
            assert len(res[t].opponents) == len(truth[t.other])
    assert checked == 8 * 6


def test_an_opponent_whose_front_patches_are_hidden_has_no_heading():
    cam = make_camera(320, 240)
    ren, pipe = VisionRenderer(cam), VisionPipeline(cam, team=Team.BLUE)
    s = Scene(home={1: (-0.3, 0.2, 0.4)}, opponents=[(0.3, -0.2, 2.0), (0.5, 0.3)],
              balls=[(0.0, 0.0)])
    img = ren.render(s, noise=2.0, rng=np.random.default_rng(1))
    # the first yellow robot's front patches painted over with its black cover
    x, y, th = s.opponents[0]
    vv, uu = np.mgrid[0:cam.height, 0:cam.width]
    r_px = 0.014 / cam.metres_per_pixel(COVER.top_height)
    for px, py in (COVER.left_front, COVER.right_front):
        gx = x + px * math.cos(th) - py * math.sin(th)
        gy = y + px * math.sin(th) + py * math.cos(th)
        u, v = cam.project(np.array([[gx, gy, COVER.top_height]]))[0]
        img[np.hypot(uu - u, vv - v) <= r_px] = ren.paint['cover']
    res = pipe.process(img)
    assert len(res.opponents) == 2
    by_x = sorted(zip(res.opponents, res.opponent_headings))
    (p0, h0), (p1, h1) = by_x
    assert math.hypot(p0[0] - 0.3, p0[1] + 0.2) < 0.003 and h0 is None
    # the second has only its centre disc (the thesis's opponent): position, no heading
    assert math.hypot(p1[0] - 0.5, p1[1] - 0.3) < 0.003 and h1 is None
    assert res.home[1].active


def test_a_yellow_team_vision_with_no_yellow_robot_in_view_says_so():
    cam = make_camera(320, 240)
    ren, pipe = VisionRenderer(cam), VisionPipeline(cam, team='yellow')
    s = Scene(home={0: (-0.3, 0.2, 0.4), 1: (0.2, 0.1, -1.0), 2: (0.4, -0.4, 3.0)},
              balls=[(0.0, 0.0)])
    res = pipe.process(ren.render(s, noise=2.0, rng=np.random.default_rng(2)))
    assert not any(r.active for r in res.home)
    assert all(f'robot {i} lost' in res.errors for i in range(3))
    assert len(res.opponents) == 3 and all(h is not None for h in res.opponent_headings)


@pytest.mark.parametrize('size', SIZES)
def test_yellow_team_vision_on_the_simulators_images(size):
    from soccer_sim.renderer import Renderer
    cam = make_camera(*size)
    ren = Renderer(cam, noise=2.0, seed=3)
    pipes = {t: VisionPipeline(cam, team=t) for t in Team}
    rng = np.random.default_rng(4)
    for _ in range(6):
        scene = random_scene(rng)
        blue = [RobotPose(*scene.home[i]) for i in range(3)]
        yellow = [RobotPose(*o) for o in scene.opponents]
        img = ren.render_poses(blue, yellow, scene.balls[0])
        res = pipes[Team.YELLOW].process(img)
        for rid, p in enumerate(yellow):
            got = res.home[rid]
            assert math.hypot(got.x - p.x, got.y - p.y) < 0.003, (rid, res.errors)
            assert _angle(got.theta, p.theta) < HEADING_TOL
        heads = pipes[Team.BLUE].process(img)
        for (ox, oy), oh in zip(heads.opponents, heads.opponent_headings):
            p = min(yellow, key=lambda q: math.hypot(q.x - ox, q.y - oy))
            assert math.hypot(p.x - ox, p.y - oy) < 0.003
            assert oh is not None and _angle(oh, p.theta) < HEADING_TOL
        assert len(heads.opponents) == 3


# --- the node: parameter team -----------------------------------------------------------------
def test_node_with_team_yellow_reports_the_yellow_robots_and_the_blue_headings(ros_context):
    from geometry_msgs.msg import PoseArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rosutil import spin_until
    from sensor_msgs.msg import CameraInfo, Image

    from soccer_msgs_py import convert, qos, topics
    from soccer_vision.node import VisionNode
    cam = make_camera(320, 240)
    scene = random_scene(np.random.default_rng(6))
    img = VisionRenderer(cam).render(scene, noise=3.0, rng=np.random.default_rng(7))
    vision = VisionNode(context=ros_context,
                        parameter_overrides=[Parameter('team', value='yellow')])
    driver = Node('team_driver', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(vision)
    ex.add_node(driver)
    got: dict[str, list] = {'home': [], 'opp': []}
    driver.create_subscription(PoseArray, topics.VISION_HOME, got['home'].append, qos.SENSOR_SUB)
    driver.create_subscription(PoseArray, topics.VISION_OPPONENTS, got['opp'].append,
                               qos.SENSOR_SUB)
    pub_img = driver.create_publisher(Image, topics.CAMERA_IMAGE, qos.SENSOR_PUB)
    pub_info = driver.create_publisher(CameraInfo, topics.CAMERA_INFO, qos.SENSOR_PUB)
    try:
        assert spin_until(ex, lambda: pub_img.get_subscription_count() > 0, 30.0)
        for k in range(1, 40):
            stamp = convert.sec_to_stamp(k * 0.04)
            pub_img.publish(convert.image_to_msg(img, stamp))
            pub_info.publish(convert.camera_to_info(cam, stamp))
            if spin_until(ex, lambda: got['home'] and got['opp'], 0.2):
                break
        assert got['home'] and got['opp']
        home = convert.msg_to_home(got['home'][-1])
        for rid, (x, y, th) in enumerate(scene.opponents):   # the yellow robots, by id
            assert math.hypot(home[rid].x - x, home[rid].y - y) < 0.003
            assert _angle(home[rid].theta, th) < HEADING_TOL
        opp = [convert.pose_to_robot(p) for p in got['opp'][-1].poses]
        assert len(opp) == len(scene.home)
        for x, y, th in scene.home.values():   # the blue robots, with their headings
            o = min(opp, key=lambda o: math.hypot(o.x - x, o.y - y))
            assert math.hypot(o.x - x, o.y - y) < 0.003 and _angle(o.theta, th) < HEADING_TOL
    finally:
        ex.remove_node(vision)
        ex.remove_node(driver)
        vision.destroy_node()
        driver.destroy_node()
        ex.shutdown()


def test_node_refuses_an_unknown_team(ros_context):
    from rclpy.parameter import Parameter

    from soccer_msgs_py.node_runner import StartupError
    from soccer_vision.node import VisionNode
    with pytest.raises(StartupError, match='team'):
        VisionNode(context=ros_context, parameter_overrides=[Parameter('team', value='red')])
