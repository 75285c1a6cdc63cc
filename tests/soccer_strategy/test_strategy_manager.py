"""The behaviour manager's applicability and reward (thesis 5.2.1.1, APPLICABILITY): each
behaviour's precondition against hand-built geometry, the rewards' directions, and the
manager's choice among what a role offers."""
from __future__ import annotations

import math

import pytest

from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot
from soccer_strategy import behaviours as B
from soccer_strategy import constants as C
from soccer_strategy import roles as Ro
from soccer_strategy.behaviours import Behaviour, Face, Request
from soccer_strategy.roles import Role
from soccer_strategy.strategy import Strategy
from soccer_strategy.world_model import ENEMY_GOAL, WorldTracker, dist

DT = FRAME_PERIOD_S
KEEPER = (-0.83, 0.0, math.pi / 2)
MATE = (-0.2, 0.5, 0.0)


def snap(t, robot, ball, opponents=()):
    home = (RobotPose(*KEEPER), RobotPose(*robot), RobotPose(*MATE))
    return WorldSnapshot(stamp=t, home=home, opponents=tuple(opponents), ball=Ball(*ball))


def world(robot=(0.0, 0.0, 0.0), ball=(0.1, 0.0), opponents=()):
    """A still world: robot 1 at `robot` (x, y, heading), the ball and opponents."""
    m = WorldTracker().update(snap(0.0, robot, ball, opponents))
    return m.robots[1], m


def polar(r, deg, origin=(0.0, 0.0)):
    a = math.radians(deg)
    return (origin[0] + r * math.cos(a), origin[1] + r * math.sin(a))


def applies(req, robot=(0.0, 0.0, 0.0), ball=(0.1, 0.0), opponents=()):
    r, m = world(robot, ball, opponents)
    return B.applies(req, r, m)


# --- applicability ----------------------------------------------------------------------------
@pytest.mark.parametrize('r,deg,ok', [
    (0.10, 0, True),                                  # in front, in range
    (C.APPLY_SHOOT_RANGE - 0.01, 15, True),
    (C.APPLY_SHOOT_RANGE + 0.02, 0, False),            # out of range
    (0.10, math.degrees(C.APPLY_SHOOT_ALIGN) + 5, False),  # beside
    (0.10, 180, False),                               # behind
])
def test_shoot_needs_the_ball_in_front_and_in_range(r, deg, ok):
    assert applies(Request(Behaviour.SHOOT), ball=polar(r, deg)) is ok


def test_shoot_applies_to_a_running_ball_that_will_meet_the_robot():
    """Wait Shoot's shot: the ball is far and beside the robot now, but rolls across its line
    ahead so that both get to the crossing within Hit Running Ball's tolerance."""
    wt = WorldTracker()
    speed, start = 0.3, (0.3, 0.45)        # crossing at (0.3, 0): ball 1.5 s, robot 0.5 s
    for k in range(12):
        t = k * DT
        m = wt.update(snap(t, (0.0, 0.0, 0.0), (start[0], start[1] - speed * t)))
    r = m.robots[1]
    assert dist(r.centre, m.ball.centre) > C.APPLY_SHOOT_RANGE
    ok = Ro.hit_running_ball(r, m)[0]
    assert B.applies(Request(Behaviour.SHOOT), r, m) is ok
    # The same ball rolling away from the robot's line: no shot.
    wt = WorldTracker()
    for k in range(12):
        t = k * DT
        m = wt.update(snap(t, (0.0, 0.0, 0.0), (start[0], start[1] + speed * t)))
    assert not B.applies(Request(Behaviour.SHOOT), m.robots[1], m)


@pytest.mark.parametrize('target,ok', [
    ((C.ARRIVE_DISTANCE * 0.5, 0.0), False),          # reached
    ((0.3, 0.2), True),
    (None, False),                                    # nowhere to go
])
def test_go_to_needs_a_target_not_yet_reached(target, ok):
    assert applies(Request(Behaviour.GO_TO, target=target)) is ok


def test_go_to_uses_the_requests_own_arrival_distance():
    req = Request(Behaviour.GO_TO, target=(0.03, 0.0), arrive=C.ARRIVE_DISTANCE / 2)
    assert applies(req)
    assert not applies(Request(Behaviour.GO_TO, target=(0.03, 0.0)))


@pytest.mark.parametrize('face,heading,ok', [
    (Face.BALL, 0.0, False),                                  # already facing the ball
    (Face.BALL, math.radians(40), True),
    (Face.BALL, math.degrees(C.DO_ANGLE_TOLERANCE) * 0.5 * math.pi / 180, False),
    (Face.GOAL, math.pi, True),                               # back to the enemy goal
    (math.pi / 2, math.pi / 2 + 0.05, False),                 # a heading, within tolerance
    (math.pi / 2, 0.0, True),
])
def test_do_angle_needs_a_heading_not_yet_at_its_angle(face, heading, ok):
    assert applies(Request(Behaviour.DO_ANGLE, face=face), robot=(0, 0, heading),
                   ball=(0.3, 0.0)) is ok


def test_do_angle_uses_the_requests_tolerance():
    req = Request(Behaviour.DO_ANGLE, face=math.pi / 2, tolerance=math.radians(2))
    assert applies(req, robot=(0, 0, math.pi / 2 + math.radians(5)))


@pytest.mark.parametrize('r,deg,ok', [
    (C.TURN_REACH - 0.01, 90, True),      # beside: a spin hits it
    (C.TURN_REACH - 0.01, 180, True),     # behind too
    (C.TURN_REACH + 0.03, 0, False),      # out of the spin's reach
])
def test_turn_needs_a_ball_the_spin_touches(r, deg, ok):
    assert applies(Request(Behaviour.TURN, side=B.LEFT), ball=polar(r, deg)) is ok


@pytest.mark.parametrize('r,deg,ok', [
    (0.12, 0, True),
    (0.12, 60, True),
    (0.12, 150, False),                              # behind: the circle drives away
    (C.APPLY_FORWARD_TURN_REACH + 0.03, 0, False),   # beyond the circle
])
def test_forward_turn_needs_a_ball_within_reach_ahead(r, deg, ok):
    assert applies(Request(Behaviour.FORWARD_TURN, side=B.LEFT), ball=polar(r, deg)) is ok


@pytest.mark.parametrize('kind,ball', [
    (Behaviour.OPPONENT_TURN, (0.0, 0.10)), (Behaviour.FORWARD_OPPONENT_TURN, (0.10, 0.0))])
def test_opponent_turns_need_an_opponent_at_the_ball(kind, ball):
    near = polar(C.APPLY_OPPONENT_AT_BALL - 0.04, 45, ball)
    far = polar(C.APPLY_OPPONENT_AT_BALL + 0.10, 45, ball)
    assert applies(Request(kind), ball=ball, opponents=[near])
    assert not applies(Request(kind), ball=ball, opponents=[far])
    assert not applies(Request(kind), ball=ball)
    # And the ball within the robot's reach.
    assert not applies(Request(kind), ball=(0.5, 0.5), opponents=[polar(0.05, 0, (0.5, 0.5))])


def test_stop_always_applies_and_keeper_path_needs_a_target_off_its_dead_band():
    assert applies(Request(Behaviour.STOP), ball=(0.8, 0.6))
    kp = Request(Behaviour.KEEPER_PATH, target=(0.0, C.KEEPER_DEADBAND * 0.5))
    assert not applies(kp)
    assert applies(Request(Behaviour.KEEPER_PATH, target=(0.0, 0.1)))


# --- rewards ----------------------------------------------------------------------------------
def test_shoot_is_worth_most_straight_at_the_goal_and_negative_toward_ours():
    at_goal = B.reward(Request(Behaviour.SHOOT), *world((0.0, 0.0, 0.0), (0.1, 0.0)))
    askew = B.reward(Request(Behaviour.SHOOT), *world((0.0, 0.0, 0.7), polar(0.1, 40)))
    own = B.reward(Request(Behaviour.SHOOT), *world((0.0, 0.0, math.pi), (-0.1, 0.0)))
    assert at_goal == pytest.approx(C.REWARD_SHOOT, abs=0.01)
    assert C.REWARD_STOP < askew < at_goal
    assert own < C.REWARD_STOP


def test_a_spin_pushes_the_ball_along_its_rim():
    r, m = world((0.0, 0.0, 0.0), (0.0, 0.1))     # ball on the robot's left
    assert B.spin_push(r, (0.0, 0.1), 4) == pytest.approx((-1.0, 0.0))  # left: backwards
    assert B.spin_push(r, (0.0, 0.1), 6) == pytest.approx((1.0, 0.0))   # right: upfield
    right = B.reward(Request(Behaviour.TURN, side=B.RIGHT), r, m)
    left = B.reward(Request(Behaviour.TURN, side=B.LEFT), r, m)
    assert right > C.REWARD_STOP > left


def test_placing_is_worth_less_than_a_good_push_and_more_than_standing():
    r, m = world()
    go = B.reward(Request(Behaviour.GO_TO, target=(0.5, 0.0)), r, m)
    face = B.reward(Request(Behaviour.DO_ANGLE, face=Face.BALL), r, m)
    shot = B.reward(Request(Behaviour.SHOOT), r, m)
    assert face > C.REWARD_STOP and C.REWARD_STOP < go < shot


# --- the manager's choice ---------------------------------------------------------------------
@pytest.fixture
def on(monkeypatch):
    monkeypatch.setattr(C, 'APPLICABILITY', True)


def test_the_roles_choice_comes_first_when_it_applies(on):
    r, m = world((0.0, 0.0, 0.0), (0.1, 0.0))
    req = Request(Behaviour.DO_ANGLE, face=math.pi / 2)   # applies (a quarter turn away)
    assert B.choose(req, r, m, Ro.OFFERED[Role.FORWARD]) is req


def test_forward_at_its_point_shoots_a_ball_lined_up_with_the_goal(on):
    """The Forward asked to go where it already is, the ball in front toward the goal: the
    manager shoots (the off way: Go to Destination ends at once and the robot stops)."""
    r, m = world((0.3, 0.0, 0.0), (0.42, 0.0))
    req = Request(Behaviour.GO_TO, target=(0.31, 0.0))
    bm = B.BehaviourManager()
    assert bm.select(req, r, m, 0.0, Ro.OFFERED[Role.FORWARD]).kind == Behaviour.SHOOT
    assert bm.substituted == 1
    bm = B.BehaviourManager()
    assert bm.select(req, r, m, 0.0).kind == Behaviour.GO_TO     # no offers: as asked


def test_forward_at_its_point_facing_away_turns_to_the_ball(on):
    r, m = world((0.3, 0.0, math.pi / 2), (0.42, 0.0))
    req = Request(Behaviour.GO_TO, target=(0.31, 0.0))
    got = B.choose(req, r, m, Ro.OFFERED[Role.FORWARD])
    assert got == Request(Behaviour.DO_ANGLE, face=Face.BALL)


def test_off_the_manager_does_as_the_role_asks(monkeypatch):
    monkeypatch.setattr(C, 'APPLICABILITY', False)
    r, m = world((0.3, 0.0, 0.0), (0.42, 0.0))
    req = Request(Behaviour.GO_TO, target=(0.31, 0.0))
    bm = B.BehaviourManager()
    assert bm.select(req, r, m, 0.0, Ro.OFFERED[Role.FORWARD]).request is req
    assert bm.substituted == 0


def test_take_corner_spins_the_way_that_sends_the_ball_upfield(on):
    """Forward Turn asked with the ball beside and behind the robot (out of its circle): the
    spin applies, and of its two ways the one that knocks the ball toward their goal wins."""
    ball = (-0.05, 0.08)
    r, m = world((0.0, 0.0, 0.0), ball)
    req = Request(Behaviour.FORWARD_TURN, side=B.LEFT)
    assert not B.applies(req, r, m)
    got = B.choose(req, r, m, Ro.OFFERED[Role.TAKE_CORNER])
    assert got == Request(Behaviour.TURN, side=B.RIGHT)
    push = B.spin_push(r, ball, 6)
    to_goal = (ENEMY_GOAL[0] - ball[0], ENEMY_GOAL[1] - ball[1])
    assert push[0] * to_goal[0] + push[1] * to_goal[1] > 0


def test_formation_already_facing_the_goal_stops(on):
    facing = math.atan2(ENEMY_GOAL[1] - 0.35, ENEMY_GOAL[0] + 0.18)
    r, m = world((-0.18, 0.35, facing), (0.0, 0.0))
    req = Request(Behaviour.DO_ANGLE, face=Face.GOAL)
    assert B.choose(req, r, m, Ro.OFFERED[Role.FORMATION]) == Request(Behaviour.STOP)


def test_nothing_worth_doing_leaves_the_roles_choice(on):
    """Take Enemy's Opponent Turn with no opponent at the ball, the ball beside the robot and
    behind it pointing at our goal: the only applicable offer would be worth less than Stop
    or is the Do Angle, so the choice is Do Angle; with Do Angle not offered it stays."""
    r, m = world((0.0, 0.0, 0.0), (0.0, 0.3))
    req = Request(Behaviour.OPPONENT_TURN)
    assert not B.applies(req, r, m)
    assert B.choose(req, r, m, Ro.OFFERED[Role.TAKE_ENEMY]).kind == Behaviour.DO_ANGLE
    assert B.choose(req, r, m, {Behaviour.OPPONENT_TURN, Behaviour.GO_TO}) is req


def test_a_locked_behaviour_is_kept_whatever_applies(on):
    r, m = world((0.0, 0.0, 0.0), (0.1, 0.0))
    bm = B.BehaviourManager()
    bm.select(Request(Behaviour.SHOOT), r, m, 0.0, Ro.OFFERED[Role.FORWARD])
    r2, m2 = world((0.0, 0.0, 0.0), (-0.5, 0.5))            # the ball is gone
    assert bm.select(Request(Behaviour.SHOOT), r2, m2, C.SHOOT_TIME / 2,
                     Ro.OFFERED[Role.FORWARD]).kind == Behaviour.SHOOT


def test_every_role_offers_what_its_section_names():
    assert set(Ro.OFFERED) == set(Role)
    assert Ro.OFFERED[Role.FORWARD] >= {Behaviour.SHOOT, Behaviour.DO_ANGLE, Behaviour.GO_TO}
    assert Ro.OFFERED[Role.KEEPER] >= {Behaviour.KEEPER_PATH, Behaviour.STOP}
    assert Behaviour.OPPONENT_TURN in Ro.OFFERED[Role.TAKE_ENEMY]
    assert Behaviour.SHOOT not in Ro.OFFERED[Role.DEFEND]


def test_strategy_passes_the_roles_offers_to_the_manager(on, monkeypatch):
    seen = []
    real = B.choose

    def spy(req, robot, world, offers):
        seen.append(frozenset(offers))
        return real(req, robot, world, offers)

    monkeypatch.setattr(B, 'choose', spy)
    s = Strategy()
    home = (RobotPose(*KEEPER), RobotPose(0.0, 0.0, 0.0), RobotPose(*MATE))
    w = WorldSnapshot(stamp=0.0, home=home, opponents=(), ball=Ball(0.3, 0.1))
    s.update(w, {}, 0.0)
    assert seen and all(o in Ro.OFFERED.values() for o in seen)


def test_override_takes_a_shot_worth_more_than_the_roles_choice(on, monkeypatch):
    """REWARD_OVERRIDE: the Forward asked to go round a ball that is in front of it and
    lined up with the goal shoots instead; off, the role's applicable choice stands."""
    r, m = world((0.3, 0.0, 0.0), (0.42, 0.0))
    req = Request(Behaviour.GO_TO, target=(0.3, 0.3))
    assert B.choose(req, r, m, Ro.OFFERED[Role.FORWARD]) is req
    monkeypatch.setattr(C, 'REWARD_OVERRIDE', True)
    assert B.choose(req, r, m, Ro.OFFERED[Role.FORWARD]) == Request(Behaviour.SHOOT)
    # Not when the shot is worth too little more (the heading well off the goal).
    r2, m2 = world((0.3, 0.0, 1.2), polar(0.1, math.degrees(1.2), (0.3, 0.0)))
    assert B.reward(Request(Behaviour.SHOOT), r2, m2) < \
        C.REWARD_GO_TO + C.REWARD_OVERRIDE_MARGIN
    assert B.choose(req, r2, m2, Ro.OFFERED[Role.FORWARD]) is req
