"""The opponent panel (soccer_sim.panel) against TeamViews built here, driven through a tiny
unicycle integrator (no pymunk)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_msgs_py.geometry import BALL, COVER, FIELD, normalize_angle
from soccer_sim import panel
from soccer_sim.builtin import Chasers
from soccer_sim.policies import (
    OpponentPolicy,
    PolicyContext,
    RobotView,
    TeamView,
    load_policy,
    policy_names,
)

TOP = 0.6
TRACK = 0.08
RR = COVER.body_size / 2.0
PANEL = ('chasers_fast', 'chasers_defender', 'keeper_pushers', 'all_chase')
KEEPER_X = FIELD.half_length - RR - panel.KEEPER_OFF_LINE   # yellow defends +x


def ctx(seed: int = 1, max_speed: float = 0.36) -> PolicyContext:
    return PolicyContext(top_speed=TOP, max_speed=max_speed, track=TRACK, robot_radius=RR,
                         ball_radius=BALL.radius, rng=np.random.default_rng(seed))


def view(own, ball=(0.0, 0.0), others=(), t=0.0, ball_v=(0.0, 0.0)) -> TeamView:
    return TeamView(time=t, own=tuple(RobotView(*r) for r in own),
                    others=tuple(RobotView(*r) for r in others), ball=ball, ball_velocity=ball_v)


def step(pose, wheels, dt=0.005):
    """One step of a differential drive with perfect motors."""
    x, y, th = pose
    v, w = (wheels[0] + wheels[1]) / 2.0, (wheels[1] - wheels[0]) / TRACK
    th2 = th + w * dt
    mid = th + 0.5 * w * dt
    return (x + v * math.cos(mid) * dt, y + v * math.sin(mid) * dt, normalize_angle(th2))


def run(policy: OpponentPolicy, own, ball, seconds: float, watch=None):
    """Drives the team for `seconds` with the ball held still; `watch(poses)` every step."""
    poses = [tuple(p) for p in own]
    t = 0.0
    while t < seconds:
        ws = policy.wheels(view(poses, ball, t=t))
        poses = [step(p, w) for p, w in zip(poses, ws)]
        if watch is not None:
            watch(poses)
        t += 0.005
    return poses


def test_every_panel_name_is_registered_and_loads():
    for name in PANEL:
        assert name in policy_names()
        cls = load_policy(name)
        assert issubclass(cls, OpponentPolicy) and cls.name == name


@pytest.mark.parametrize('name', PANEL)
def test_panel_wheels_stay_within_our_top_speed(name):
    p = load_policy(name)(ctx())
    rng = np.random.default_rng(5)
    for k in range(200):
        own = [(*rng.uniform(-0.8, 0.8, 2) * (1.0, 0.8), rng.uniform(-3, 3)) for _ in range(3)]
        ws = p.wheels(view(own, tuple(rng.uniform(-0.7, 0.7, 2)), t=0.01 * k))
        assert len(ws) == 3
        for left, right in ws:
            assert abs(left) <= TOP + 1e-9 and abs(right) <= TOP + 1e-9


@pytest.mark.parametrize('name', PANEL)
def test_panel_randomness_only_from_the_context_generator(name):
    def play(seed):
        p = load_policy(name)(ctx(seed))
        return run(p, [(0.8, 0.0, math.pi), (0.3, 0.2, math.pi), (0.3, -0.2, math.pi)],
                   (0.1, 0.1), 2.0)
    assert play(3) == play(3)
    assert play(3) != play(4)   # the hesitation makes seeds differ


def test_drive_to_reaches_points_ahead_and_behind():
    p = load_policy('keeper_pushers')(ctx())
    for target in ((0.3, -0.2), (-0.25, 0.1), (0.0, 0.4)):
        pose = (0.0, 0.0, 0.0)
        for _ in range(1000):
            pose = step(pose, p.drive_to(RobotView(*pose), *target))
        assert math.hypot(pose[0] - target[0], pose[1] - target[1]) < 0.03, target
    # A point straight behind: it reverses rather than turning round.
    pose = (0.0, 0.0, 0.0)
    for _ in range(200):
        pose = step(pose, p.drive_to(RobotView(*pose), -0.2, 0.0))
    assert abs(normalize_angle(pose[2])) < 0.1 and pose[0] < -0.15


def test_drive_to_turns_to_face_once_there():
    p = load_policy('keeper_pushers')(ctx())
    pose = (0.1, 0.1, 0.3)
    for _ in range(400):
        pose = step(pose, p.drive_to(RobotView(*pose), 0.1, 0.1, face=math.pi / 2))
    assert abs(math.sin(pose[2])) > 0.99     # either end toward +y


@pytest.mark.parametrize('name', ('keeper_pushers', 'chasers_fast', 'chasers_defender'))
@pytest.mark.parametrize('by', (0.5, -0.5, 0.08))
def test_keeper_holds_its_line_between_the_posts_at_the_balls_y(name, by):
    p = load_policy(name)(ctx())
    lim = FIELD.goal_width / 2.0

    def watch(poses):
        x, y, _ = poses[0]
        assert abs(y) < lim and abs(x - KEEPER_X) < 0.02 + 1e-6 + 0.03 * (name != 'keeper_pushers')

    start = [(KEEPER_X, 0.0, math.pi / 2), (0.0, 0.4, math.pi), (0.0, -0.4, math.pi)]
    x, y, th = run(p, start, (0.3, by), 3.0, watch)[0]
    want = max(-lim + 0.03, min(lim - 0.03, by))
    assert abs(y - want) < 0.03
    assert abs(math.sin(th)) > 0.95                 # parallel to its line, ready to slide


def test_keeper_moves_toward_the_balls_y_at_once():
    p = load_policy('keeper_pushers')(ctx())
    ws = p.wheels(view([(KEEPER_X, 0.0, math.pi / 2), (0, 0.5, 0), (0, -0.5, 0)], (0.2, 0.15)))
    assert ws[0][0] > 0.1 and ws[0][1] > 0.1        # forwards = +y
    ws = p.wheels(view([(KEEPER_X, 0.0, math.pi / 2), (0, 0.5, 0), (0, -0.5, 0)], (0.2, -0.15)))
    assert ws[0][0] < -0.1 and ws[0][1] < -0.1      # backwards, no turning on the spot


@pytest.mark.parametrize('name', ('keeper_pushers', 'all_chase'))
def test_a_pusher_behind_the_ball_drives_it_toward_our_goal(name):
    p = load_policy(name)(ctx())
    # Robot 1 behind the ball as yellow sees it (yellow attacks -x), facing -x.
    own = [(KEEPER_X, 0.0, math.pi / 2), (0.25, 0.0, math.pi), (0.6, 0.5, 0.0)]
    left, right = p.wheels(view(own, (0.15, 0.0)))[1]
    v = (left + right) / 2.0
    assert v > 0.3 and abs(right - left) < 0.05     # straight ahead (-x), near full speed
    x, y, _ = run(p, own, (0.15, 0.0), 0.1)[1]   # (until it would touch the still ball)
    assert x < 0.25 - 0.03 and abs(y) < 0.01


@pytest.mark.parametrize('name', ('keeper_pushers', 'all_chase'))
def test_a_pusher_ahead_of_the_ball_goes_round_it_to_get_behind(name):
    p = load_policy(name)(ctx())
    ball = (0.0, 0.0)
    seen_behind = []

    def watch(poses):
        x, y, _ = poses[1]
        if any(seen_behind):
            return                  # behind it: now it pushes (through the still ball)
        assert math.hypot(x - ball[0], y - ball[1]) > RR + BALL.radius - 0.005  # round, not into
        seen_behind.append(x > ball[0] + RR and abs(y) < 0.04)

    # Robot 1 starts between the ball and our goal (at -x): it must come round to +x.
    run(p, [(KEEPER_X, 0.0, math.pi / 2), (-0.2, 0.02, 0.0), (0.7, 0.6, 0.0)], ball, 4.0, watch)
    assert any(seen_behind)


def test_all_chase_sends_all_three_at_the_ball():
    p = load_policy('all_chase')(ctx())
    start = [(0.8, 0.0, math.pi), (0.5, 0.5, math.pi), (0.5, -0.5, math.pi)]
    ball = (-0.1, 0.0)
    end = run(p, start, ball, 2.0)
    for (x0, y0, _), (x1, y1, _) in zip(start, end):
        assert math.hypot(x1 - ball[0], y1 - ball[1]) < math.hypot(x0 - ball[0], y0 - ball[1]) - 0.3


def test_chasers_defender_stands_between_the_ball_and_its_goal():
    p = load_policy('chasers_defender')(ctx())
    ball = (-0.3, 0.3)
    end = run(p, [(KEEPER_X, 0.0, math.pi / 2), (0.0, -0.4, math.pi), (0.2, -0.3, math.pi)],
              ball, 3.0)
    x, y, _ = end[2]
    gx = FIELD.half_length
    # On the segment from its goal's centre to the ball, DEFEND_DEPTH out.
    ux, uy = (ball[0] - gx), ball[1]
    n = math.hypot(ux, uy)
    along = ((x - gx) * ux + y * uy) / n
    off = abs((x - gx) * uy - y * ux) / n
    assert off < 0.03 and abs(along - panel.DEFEND_DEPTH) < 0.04


def test_chasers_defender_clears_a_ball_near_its_goal():
    p = load_policy('chasers_defender')(ctx())
    own = [(KEEPER_X, 0.0, math.pi / 2), (-0.5, 0.0, 0.0), (0.62, 0.05, math.pi)]
    ball = (0.5, 0.05)
    x, _, _ = run(p, own, ball, 0.1)[2]
    assert x < 0.62 - 0.03                           # it drives at the ball, toward -x


def test_only_chasers_fast_ignores_the_opponent_speed():
    for name in ('chasers_defender', 'keeper_pushers', 'all_chase'):
        p = load_policy(name)(ctx(max_speed=0.2))
        own = [(KEEPER_X, 0.3, math.pi / 2), (0.6, 0.3, math.pi), (0.6, -0.3, math.pi)]
        ws = p.wheels(view(own, (-0.3, -0.1)))
        assert max(abs(w) for lr in ws for w in lr) <= 0.2 + 1e-9, name


def test_chasers_fast_is_chasers_at_our_top_speed():
    slow, fast = Chasers(ctx(1)), load_policy('chasers_fast')(ctx(1))
    own = [(KEEPER_X, 0.0, math.pi / 2), (0.6, 0.3, math.pi), (0.6, -0.3, math.pi)]
    a = slow.wheels(view(own, (0.0, 0.0)))
    b = fast.wheels(view(own, (0.0, 0.0)))
    assert max(abs(w) for lr in a for w in lr) <= 0.36 + 1e-9
    assert max(abs(w) for lr in b for w in lr) > 0.36 + 0.1


def test_reset_forgets_the_hesitation():
    p = load_policy('keeper_pushers')(ctx())
    own = [(KEEPER_X, 0.0, math.pi / 2), (0.6, 0.3, math.pi), (0.6, -0.3, math.pi)]
    p.wheels(view(own, (0.0, 0.0), t=5.0))
    p.reset()
    assert p._until == [0.0, 0.0, 0.0]
