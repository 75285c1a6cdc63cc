"""Issue 16's play changes: either end as the front, reversing, the keeper's line and near post,
pinned balls driven through, N2's follow-up, and no role choice while a behaviour is locked."""
from __future__ import annotations

import math

import pytest

from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.geometry import FIELD
from soccer_msgs_py.types import Ball, Command, RobotPose, WorldSnapshot
from soccer_strategy import behaviours as B
from soccer_strategy import constants as C
from soccer_strategy import roles as Ro
from soccer_strategy.behaviours import Behaviour, keeper_path_command
from soccer_strategy.movement import flipped, go_to, way_for
from soccer_strategy.strategy import Strategy
from soccer_strategy.world_model import WorldTracker

KX = FIELD.home_goal_x + C.KEEPER_LINE


def snap(t=0.0, home=None, opponents=(), ball=(0.3, 0.2)):
    home = home or [(-0.8, 0.0, math.pi / 2), (-0.2, -0.3, 0.0), (-0.2, 0.3, 0.0)]
    return WorldSnapshot(stamp=t, home=tuple(RobotPose(*h) for h in home),
                         opponents=tuple(opponents), ball=Ball(*ball))


def model(**kw):
    return WorldTracker().update(snap(**kw))


def pinned(ball, home, opponents=(), seconds=1.2):
    """A model after the ball has lain still for `seconds`."""
    wt, m = WorldTracker(), None
    for k in range(int(seconds / 0.04) + 1):
        m = wt.update(snap(t=0.04 * k, home=home, opponents=opponents, ball=ball))
    return m


@pytest.mark.parametrize('way', range(1, 10))
@pytest.mark.parametrize('power', (0, 1, 4, 10))
def test_a_flipped_command_moves_the_swapped_robot_as_the_command_moves_the_robot(way, power):
    """With front and back swapped the left wheel is the right one, and forward is backward."""
    left, right = rf.wheels(way, power)
    f = flipped(Command(way, power))
    fl, fr = rf.wheels(f.way, f.power)
    assert (fl, fr) == (-right, -left)
    assert flipped(flipped(Command(way, power))) == Command(way, power)


def test_go_to_a_target_behind_drives_backwards_instead_of_turning_round():
    m = model(home=[(-0.8, 0, math.pi / 2), (0.0, 0.0, 0.0), (-0.2, 0.4, 0.0)], ball=(0.5, 0.5))
    r = m.robots[1]
    assert go_to(r, m, None, (-0.4, 0.0)).way == 2                 # straight behind
    assert go_to(r, m, None, (-0.4, -0.25)).way in (1, 3, 4, 6)    # behind, aside
    assert go_to(r, m, None, (-0.3, -0.35)).way in (1, 2, 3)        # 130 deg off: reverse
    assert go_to(r, m, None, (-0.3, -0.35), reverse=False).way in (4, 6)   # 4.3.2: turn
    assert go_to(r, m, None, (0.4, 0.0)).way == 8


def test_keeper_path_steers_a_knocked_keeper_back_onto_its_line_without_stopping():
    m = model(home=[(KX - 0.05, 0.0, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)])
    r = m.robots[0]
    # Target up the line: forwards, bending toward +x (right of a robot facing +y): 9.
    assert keeper_path_command(r, (KX, 0.15)).way == 9
    # Target down the line: backwards, bending toward +x as well: the back swings right.
    cmd = keeper_path_command(r, (KX, -0.15))
    assert cmd.way in (1, 3)
    left, right = rf.wheels(cmd.way, cmd.power)
    assert left < 0 and right < 0                                  # reversing along the line
    on_line = model(home=[(KX, 0.0, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)]).robots[0]
    assert keeper_path_command(on_line, (KX, 0.15)).way == 8


@pytest.mark.parametrize('by', (-0.6, -0.3, 0.0, 0.25, 0.6))
@pytest.mark.parametrize('bx', (-0.85, -0.75, -0.5, 0.0, 0.6))
def test_keeper_place_stays_between_the_posts_on_its_line(bx, by):
    t = Ro.keeper_place(model(ball=(bx, by)))
    assert abs(t[1]) <= FIELD.goal_width / 2 + 1e-9
    assert t[0] == pytest.approx(KX)


def test_keeper_closes_the_near_post_to_a_ball_coming_along_our_end_wall():
    for sy in (1.0, -1.0):
        t = Ro.keeper_place(model(ball=(-0.86, sy * 0.35)))
        assert t == pytest.approx((FIELD.home_goal_x + C.KEEPER_POST_DEPTH, sy * C.KEEPER_POST_Y))
        # The gap between the keeper's body and the post is narrower than the ball.
        post = (FIELD.home_goal_x, sy * FIELD.goal_width / 2)
        gap = math.dist(t, post) - 0.05        # the robot is 10 cm across
        assert 0.0 < gap < 2 * C.BALL_RADIUS


def test_keeper_leaves_a_ball_an_opponent_pushes_in_at_the_post_to_its_body():
    home = [(KX, 0.15, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)]
    m = model(home=home, ball=(FIELD.home_goal_x + 0.01, 0.19), opponents=[(-0.8, 0.3)])
    assert Ro.keeper_clearance(m.robots[0], m, KX) is None
    # No opponent near, well inside the mouth: the clearance as before.
    m = model(home=[(KX, 0.0, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)],
              ball=(FIELD.home_goal_x + 0.01, 0.08), opponents=[(0.5, 0.3)])
    assert Ro.keeper_clearance(m.robots[0], m, KX) is not None


@pytest.mark.parametrize('role', [Ro.role_defend, Ro.role_take_enemy, Ro.role_take_corner],
                         ids=lambda f: f.__name__)
def test_field_players_leave_the_ball_in_our_mouth_to_the_keeper(role, monkeypatch):
    """The ball lying just inside our goal line behind the keeper, an opponent beside it at the
    post: a field player's point behind that ball is in our goal, past the keeper. It waits
    in front of the keep area instead, level with the ball and clear of the keeper."""
    monkeypatch.setattr(C, 'KEEPER_ROOM', True)
    ball = (FIELD.home_goal_x + 0.004, -0.138)
    keeper = (KX + 0.03, -0.138, math.pi / 2)
    home = [keeper, (-0.72, -0.07, 2.5), (-0.3, 0.3, 0.0)]
    m = pinned(ball, home, opponents=[(-0.84, -0.22)], seconds=2.2)
    req = role(m.robots[1], m, {})
    assert req.kind == Behaviour.GO_TO
    assert req.target == pytest.approx((FIELD.home_goal_x + C.KEEPER_ROOM_X, ball[1]))
    assert math.dist(req.target, keeper[:2]) > 2 * C.ROBOT_RADIUS + 0.05
    assert Ro.keeper_ball(m.robots[1], m)
    # Off, the defender goes for the ball, into the keep area beside our keeper.
    monkeypatch.setattr(C, 'KEEPER_ROOM', False)
    if role is Ro.role_defend:
        old = role(m.robots[1], m, {})
        assert old.target[0] < FIELD.home_goal_x + C.KEEP_AREA_DEPTH


@pytest.mark.parametrize('ball,keeper', [
    ((FIELD.home_goal_x + 0.004, 0.30), (KX, 0.15)),      # beside the goal: not the mouth
    ((KX + 0.01, 0.05), (KX, 0.15)),                      # in front of the keeper's line
    ((FIELD.home_goal_x + 0.004, 0.05), (-0.4, 0.15)),    # no keeper in its area
])
def test_a_ball_the_keeper_cannot_hold_is_played_as_before(ball, keeper, monkeypatch):
    monkeypatch.setattr(C, 'KEEPER_ROOM', True)
    m = model(home=[(*keeper, math.pi / 2), (-0.6, -0.1, math.pi), (-0.3, 0.3, 0.0)], ball=ball)
    assert not Ro.keeper_ball(m.robots[1], m)
    assert Ro.keeper_room(m.robots[1], m) is None


def test_keeper_stands_in_front_of_a_ball_on_its_line_instead_of_on_it(monkeypatch):
    """A ball lying just over our goal line in the mouth with an opponent beside it (no
    clearance): the keeper's place on its line would overlap the ball, and getting there
    pushes the ball in. With KEEPER_SHIELD it is in front of the ball, clear of it, and a
    keeper standing there stops; the same ball rolling there (not pinned) is met on the
    line as before."""
    touch = C.ROBOT_RADIUS + C.BALL_RADIUS
    ball = (FIELD.home_goal_x + 0.004, -0.138)
    home = [(KX + 0.03, -0.138, math.pi / 2), (-0.63, -0.12, 0.0), (-0.3, 0.3, 0.0)]
    monkeypatch.setattr(C, 'KEEPER_SHIELD', True)
    rolling = model(home=home, ball=ball, opponents=[(-0.84, -0.22)])
    assert Ro.keeper_place(rolling) == pytest.approx((KX, ball[1]))
    m = pinned(ball, home, opponents=[(-0.84, -0.22)])
    monkeypatch.setattr(C, 'KEEPER_SHIELD', False)
    on_line = Ro.keeper_place(m)
    assert on_line == pytest.approx((KX, ball[1])) and math.dist(on_line, ball) < touch
    monkeypatch.setattr(C, 'KEEPER_SHIELD', True)
    place = Ro.keeper_place(m)
    assert place[1] == pytest.approx(ball[1])
    assert math.dist(place, ball) == pytest.approx(touch + C.KEEPER_SHIELD_GAP)
    assert Ro.in_keeper_area(place)
    there = pinned(ball, [(*place, math.pi / 2), *home[1:]], opponents=[(-0.84, -0.22)])
    assert Ro.role_keeper(there.robots[0], there, {}).kind == Behaviour.STOP
    # A ball in front of the line: the place is on the line as before.
    ahead = model(home=home, ball=(KX + 0.05, -0.1), opponents=[(0.5, 0.3)])
    assert Ro.keeper_place(ahead)[0] == pytest.approx(KX)
    # Deeper in the mouth with no opponent near, the clearance still comes first.
    free = model(home=home, ball=(FIELD.home_goal_x - 0.01, -0.05), opponents=[(0.5, 0.3)])
    assert Ro.role_keeper(free.robots[0], free, {}).direct


def test_a_pinned_ball_is_driven_through_not_circled():
    # Ball pinned at their side wall, our robot behind it toward midfield.
    ball = (0.6, FIELD.half_width - 0.03)
    home = [(-0.8, 0, math.pi / 2), (0.52, 0.62, 0.3), (-0.2, -0.3, 0)]
    m = pinned(ball, home, opponents=[(0.68, 0.64)])
    assert m.ball.pinned
    req = Ro.role_take_corner(m.robots[1], m, {})
    assert req.kind == Behaviour.GO_TO and req.direct
    assert req.target[0] > ball[0]                       # on through the ball
    # From the wrong side (ahead of it along the push) it does not shove.
    ahead = pinned((0.40, 0.62), home)
    assert Ro.push_through(ahead.robots[1], ahead, (1.0, 0.0)) is None


@pytest.mark.parametrize('slip', (False, True))
def test_a_ball_pinned_against_their_keeper_is_pushed_along_its_face(monkeypatch, slip):
    """The keeper on its line, the ball between it and our forward: pushing on toward the aim
    shoves the keeper, which cannot slide back; across its face the ball gets round it."""
    monkeypatch.setattr(C, 'SLIP_PAST', slip)
    ball = (0.76, 0.08)
    home = [(-0.8, 0, math.pi / 2), (0.68, 0.08, 0.0), (-0.2, -0.3, 0)]
    m = pinned(ball, home, opponents=[(0.84, 0.08)])
    aim = Ro.unit_to(ball, Ro.take_score_aim(m))
    assert aim[1] < 0                       # the emptiest part is the goal's -y side
    push = Ro.slip_past(m, aim)
    if slip:
        assert push == pytest.approx((0.0, -1.0))       # along the keeper's face, aim's side
    else:
        assert push == aim
    req = Ro.role_forward(m.robots[1], m, {})
    assert req.kind == Behaviour.GO_TO and req.direct
    # The shove is bent from straight on (robot -> ball, +x) halfway toward the push; its x is
    # cut at their end wall, its y is not.
    bend = math.atan2(push[1] + 0.0, push[0] + 1.0)
    assert req.target[1] - ball[1] == pytest.approx(C.DRAG_AHEAD * math.sin(bend), abs=0.01)


def test_slip_past_leaves_a_push_alone_without_an_opponent_ahead_and_breaks_ties_safely(
        monkeypatch):
    monkeypatch.setattr(C, 'SLIP_PAST', True)
    home = [(-0.8, 0, math.pi / 2), (0.2, 0.3, 0.0), (-0.2, -0.3, 0)]
    ball = (0.3, 0.3)
    # Opponent behind the ball (our side of it) or out of touch: the push as given.
    for opp in ((0.22, 0.3), (0.45, 0.3), (0.3, 0.45)):
        m = pinned(ball, home, opponents=[opp])
        assert Ro.slip_past(m, (1.0, 0.0)) == (1.0, 0.0)
    # Head on: neither side is nearer the push; the ball goes toward the middle (-y here).
    m = pinned(ball, home, opponents=[(0.38, 0.3)])
    assert Ro.slip_past(m, (1.0, 0.0)) == pytest.approx((0.0, -1.0))
    m = pinned((0.3, -0.3), home, opponents=[(0.38, -0.3)])
    assert Ro.slip_past(m, (1.0, 0.0)) == pytest.approx((0.0, 1.0))
    # Against a wall the push stays along it: nothing can get between the wall and the ball.
    m = pinned((0.3, FIELD.half_width - 0.03), home, opponents=[(0.38, FIELD.half_width - 0.04)])
    assert Ro.slip_past(m, (1.0, 0.0)) == (1.0, 0.0)
    # In our half a ball squeezed out toward the middle would be in front of our goal.
    m = pinned((-0.3, 0.3), home, opponents=[(-0.22, 0.3)])
    assert Ro.slip_past(m, (1.0, 0.0)) == pytest.approx((0.0, 1.0))


def test_n2_follows_up_behind_and_beside_the_ball_in_their_half():
    home = [(-0.8, 0, math.pi / 2), (0.0, -0.3, 0.0), (0.0, 0.3, 0.0)]
    m = model(home=home, ball=(0.4, 0.0))
    req = Ro.role_wait_ball(m.robots[2], m, {})
    assert req.kind == Behaviour.GO_TO
    tx, ty = req.target
    assert tx == pytest.approx(0.4 - C.FOLLOW_BEHIND, abs=0.02)
    assert ty == pytest.approx(C.FOLLOW_SIDE, abs=0.02)       # its own side (+y)
    # A ball that comes to it, the robot behind it: it plays it as the Forward does.
    m = model(home=[(-0.8, 0, math.pi / 2), (0.0, -0.3, 0.0), (0.3, 0.05, 0.0)], ball=(0.4, 0.05))
    assert Ro.role_wait_ball(m.robots[2], m, {}).kind in (Behaviour.SHOOT, Behaviour.DO_ANGLE)


@pytest.mark.parametrize('join', (False, True))
def test_n2_joins_a_pinned_ball_only_with_follow_join_pinned(monkeypatch, join):
    monkeypatch.setattr(C, 'FOLLOW_JOIN_PINNED', join)
    home = [(-0.8, 0, math.pi / 2), (0.0, -0.3, 0.0), (0.0, 0.3, 0.0)]
    m = pinned((0.5, 0.1), home, opponents=[(0.58, 0.1)])
    assert m.ball.pinned and not m.ball.stuck
    req = Ro.role_wait_ball(m.robots[2], m, {})
    forward = Ro.role_forward(m.robots[2], m, {})
    if join:
        assert (req.kind, req.target) == (forward.kind, forward.target)
    else:
        # Follows up: FOLLOW_BEHIND behind the ball, short of the Forward's point behind it.
        assert req.kind == Behaviour.GO_TO
        assert math.dist(req.target, (0.5, 0.1)) == pytest.approx(
            math.hypot(C.FOLLOW_BEHIND, C.FOLLOW_SIDE), abs=0.02)
        assert req.target != forward.target


def test_a_player_with_the_ball_behind_it_shoots_with_its_back():
    s = Strategy()
    # Robot 2 (N1 in the upper half) just in front of the ball, facing away from it and from
    # their goal: its back is lined up; it drives backwards into the ball (way 2).
    home = [(-0.8, 0, math.pi / 2), (-0.2, -0.3, 0.0), (0.30, 0.10, math.pi)]
    out = s.update(snap(home=home, ball=(0.40, 0.10)), {}, 0.0)
    assert out.status.robots[2].role == Ro.Role.FORWARD
    assert out.commands[2].way == 2


def test_no_role_is_chosen_while_the_behaviour_is_locked():
    s = Strategy()
    calls = []
    forward = s._role_fns[Ro.Role.FORWARD]

    def counting(robot, world, mem):
        calls.append(world.stamp)
        return forward(robot, world, mem)
    s._role_fns[Ro.Role.FORWARD] = counting
    home = [(-0.8, 0, math.pi / 2), (-0.2, -0.3, 0.0), (0.30, 0.10, 0.0)]
    for k in range(10):              # ball in front of robot 2: it shoots (locked 500 ms)
        s.update(snap(t=0.04 * k, home=home, ball=(0.40, 0.10)), {}, 0.04 * k)
    assert calls[0] == 0.0
    assert all(t >= C.SHOOT_TIME - 1e-9 for t in calls[1:])


@pytest.mark.parametrize('give_way', (False, True))
def test_a_robot_touching_a_wall_ball_from_the_wrong_side_steps_off_instead_of_spinning(
        monkeypatch, give_way):
    """At their end wall beside the goal Take Corner pushes the ball toward the mouth (-y
    here); our robot touches it from the mouth's side. With CORNER_GIVE_WAY it goes off the
    wall and back along that push (to come again from behind the ball), else it spins."""
    monkeypatch.setattr(C, 'CORNER_GIVE_WAY', give_way)
    ball = (FIELD.half_length - 0.03, 0.29)
    home = [(-0.8, 0, math.pi / 2), (ball[0] - 0.04, 0.23, -1.0), (-0.2, -0.3, 0)]
    m = model(home=home, ball=ball, opponents=[(ball[0] - 0.03, 0.37)])
    assert Ro.corner_push(m) == (0.0, -1.0)
    req = Ro.role_take_corner(m.robots[1], m, {})
    if not give_way:
        assert req.kind == Behaviour.TURN
        return
    assert req.kind == Behaviour.GO_TO and not req.direct
    tx, ty = req.target
    assert ball[0] - tx == pytest.approx(C.GIVE_WAY_OFF)       # off the end wall, into the field
    assert ty - ball[1] == pytest.approx(C.GIVE_WAY_BACK)      # back along the push
    # There it no longer gives way: it makes for the point behind the ball.
    there = model(home=[home[0], (tx, ty, 0.0), home[2]], ball=ball)
    again = Ro.role_take_corner(there.robots[1], there, {})
    assert again.kind == Behaviour.GO_TO and again.target != pytest.approx(req.target)


@pytest.mark.parametrize('p, n', [((0.3, FIELD.half_width - 0.02), (0.0, -1.0)),
                                  ((-0.4, -FIELD.half_width + 0.02), (0.0, 1.0)),
                                  ((FIELD.half_length - 0.02, 0.3), (-1.0, 0.0)),
                                  ((-FIELD.half_length + 0.02, -0.3), (1.0, 0.0))])
def test_wall_normal_points_into_the_field_from_the_nearest_wall(p, n):
    assert Ro.wall_normal(p) == n


@pytest.mark.parametrize('shove', (False, True))
def test_a_shove_is_held_on_its_line(monkeypatch, shove):
    """SHOVE: straight on only within SHOVE_DEADBAND, an arc slowing the inner wheel in
    proportion to the angle up to ARC_MAX_ANGLE; without it 4.3.2's 15-deg cone."""
    monkeypatch.setattr(C, 'SHOVE', shove)
    deg = math.radians
    assert way_for(0.0, deg(1), False, shove=True) == Command(8, C.FULL_POWER)
    left = way_for(0.0, deg(10), False, shove=True)       # target to the left: 7
    right = way_for(0.0, deg(-4), False, shove=True)
    if shove:
        assert left == Command(7, C.FULL_POWER - round(C.SHOVE_GAIN * 10))
        assert right == Command(9, C.FULL_POWER - round(C.SHOVE_GAIN * 4))
        assert way_for(0.0, deg(50), False, shove=True) == Command(7, C.SHOVE_MIN_POWER)
    else:
        assert left == right == Command(8, C.FULL_POWER)
    # Beyond the arcs it turns on the spot either way; not a shove: 4.3.2's cone.
    assert way_for(0.0, deg(70), False, shove=True).way == 4
    assert way_for(0.0, deg(10), False) == Command(8, C.FULL_POWER)


def test_a_wall_ball_is_shoved_parallel_to_the_wall_with_the_body_against_it(monkeypatch):
    monkeypatch.setattr(C, 'WALL_SHOVE', True)
    hw = FIELD.half_width
    ball = (0.3, hw - C.BALL_RADIUS - 0.001)
    wall_line = hw - C.ROBOT_RADIUS - C.WALL_SHOVE_GAP
    for robot in ((0.23, hw - 0.06, 0.3), (0.24, hw - 0.10, 0.8)):   # on the wall, off it
        m = pinned(ball, [(-0.8, 0, math.pi / 2), robot, (-0.2, -0.3, 0)])
        req = Ro.push_through(m.robots[1], m, (1.0, 0.0))
        assert req is not None and req.shove and req.direct
        assert req.target == pytest.approx((ball[0] + C.DRAG_AHEAD, wall_line))
    # Level with the ball (straight off the wall): the push's way; behind it against the
    # push: no shove.
    m = pinned(ball, [(-0.8, 0, math.pi / 2), (0.3, hw - 0.1, 1.5), (-0.2, -0.3, 0)])
    assert Ro.push_through(m.robots[1], m, (-1.0, 0.0)).target[0] < ball[0]
    m = pinned(ball, [(-0.8, 0, math.pi / 2), (0.37, hw - 0.06, 0.0), (-0.2, -0.3, 0)])
    assert Ro.push_through(m.robots[1], m, (1.0, 0.0)) is None
    # At an end wall the same along it.
    end = (FIELD.half_length - C.BALL_RADIUS - 0.001, -0.35)
    m = pinned(end, [(-0.8, 0, math.pi / 2), (end[0] - 0.03, -0.42, 1.5), (-0.2, -0.3, 0)])
    req = Ro.push_through(m.robots[1], m, (0.0, 1.0))
    line = FIELD.half_length - C.ROBOT_RADIUS - C.WALL_SHOVE_GAP
    assert req.target == pytest.approx((line, end[1] + C.DRAG_AHEAD))


CREASE_FRONT = FIELD.home_goal_x + C.CREASE_X


@pytest.mark.parametrize('pos,exit_', [
    ((-0.80, 0.05), (CREASE_FRONT + C.CREASE_MARGIN, 0.05)),                    # out the front
    ((-0.84, -0.22), (-0.84, -(C.CREASE_HALF_WIDTH + C.CREASE_MARGIN))),         # out the side
])
def test_a_field_player_in_our_crease_leaves_it_the_nearest_way(pos, exit_, monkeypatch):
    """With CREASE our field players keep out of the crease in front of our goal (no one
    beside or behind the keeper): one inside drives to the nearest point outside its edge,
    whatever its role asked for."""
    monkeypatch.setattr(C, 'CREASE', True)
    m = model(home=[(KX, 0.0, math.pi / 2), (*pos, 0.0), (-0.3, 0.3, 0.0)], ball=(-0.78, 0.0))
    r = m.robots[1]
    assert Ro.in_crease(r.centre)
    asked = Ro.role_defend(r, m, {})
    req = Ro.crease_guard(r, asked)
    assert req.kind == Behaviour.GO_TO and req.target == pytest.approx(exit_)
    assert not Ro.in_crease(req.target)
    # The exit is the nearest of the two edges' points (brute force over the edge).
    edge = [(CREASE_FRONT, y / 100) for y in range(-25, 26)] + \
           [(x / 1000, s * C.CREASE_HALF_WIDTH) for x in range(-900, int(CREASE_FRONT * 1000))
            for s in (-1, 1)]
    nearest = min(math.dist(pos, e) for e in edge)
    assert math.dist(pos, req.target) == pytest.approx(nearest + C.CREASE_MARGIN, abs=2e-3)
    monkeypatch.setattr(C, 'CREASE', False)
    assert Ro.crease_guard(r, asked) is asked


def test_a_target_in_our_crease_is_moved_to_its_edge_and_others_are_left(monkeypatch):
    monkeypatch.setattr(C, 'CREASE', True)
    m = model(home=[(KX, 0.0, math.pi / 2), (-0.5, 0.1, math.pi), (-0.3, 0.3, 0.0)],
              ball=(-0.8, 0.1))
    r = m.robots[1]
    push = Behaviour.GO_TO
    inside = B.Request(push, target=(-0.82, 0.1), direct=True, shove=True)
    moved = Ro.crease_guard(r, inside)
    assert moved.target == pytest.approx((CREASE_FRONT + C.CREASE_MARGIN, 0.1))
    assert (moved.direct, moved.shove) == (True, True)
    outside = B.Request(push, target=(-0.6, 0.1))
    assert Ro.crease_guard(r, outside) is outside
    turn = B.Request(Behaviour.DO_ANGLE, face=0.0)
    assert Ro.crease_guard(r, turn) is turn


def _field_targets(crease, monkeypatch):
    monkeypatch.setattr(C, 'CREASE', crease)
    s = Strategy()
    home = [(KX, 0.15, math.pi / 2), (-0.62, 0.0, math.pi), (-0.45, 0.25, math.pi)]
    targets, roles = [], set()
    for k in range(25):
        out = s.update(snap(t=0.04 * k, home=home, ball=(-0.80, -0.02),
                            opponents=[(-0.6, 0.3)]), {}, 0.04 * k)
        targets += [out.goals[i] for i in (1, 2) if out.goals.get(i) is not None]
        roles.add(out.status.robots[0].role)
    return targets, roles


def test_the_strategy_keeps_field_players_out_of_the_crease_but_not_the_keeper(monkeypatch):
    """A ball in our crease in front of the keeper: without CREASE the defender goes behind it
    and the second player covers it, both from inside the crease; with it no field player's
    Go to Destination target is inside, and the keeper still plays the ball."""
    off, _ = _field_targets(False, monkeypatch)
    assert any(Ro.in_crease(t) for t in off)
    on, roles = _field_targets(True, monkeypatch)
    assert on and not any(Ro.in_crease(t) for t in on)
    assert roles == {Ro.Role.KEEPER}
