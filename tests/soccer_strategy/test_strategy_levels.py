"""Behaviours (5.2.1), roles (5.2.2), director (5.3) and safety of the strategy core, on
scripted worlds with a fake clock."""
from __future__ import annotations

import math

import pytest

from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_msgs_py.geometry import BALL, COVER, FIELD
from soccer_msgs_py.types import STOP_COMMAND, Ball, Command, RobotPose, WorldSnapshot
from soccer_strategy import behaviours as B
from soccer_strategy import constants as C
from soccer_strategy import director as Dr
from soccer_strategy import regions as R
from soccer_strategy import roles as Ro
from soccer_strategy.behaviours import Behaviour, Face
from soccer_strategy.director import Label
from soccer_strategy.roles import Role
from soccer_strategy.strategy import Strategy
from soccer_strategy.world_model import WorldTracker, dist

DT = FRAME_PERIOD_S


def snap(t=0.0, home=None, opponents=(), ball=(0.3, 0.2)):
    home = (
        home
        if home is not None
        else [(-0.83, 0.0, math.pi / 2), (-0.2, -0.3, 0.0), (-0.2, 0.3, 0.0)]
    )
    return WorldSnapshot(stamp=t, home=tuple(RobotPose(*h) if h else RobotPose() for h in home),
                         opponents=tuple(opponents), ball=Ball(*ball) if ball else Ball())


def model(**kw):
    return WorldTracker().update(snap(**kw))


# --- behaviour manager: locks ------------------------------------------------------------------
LOCKED = [
    (B.Request(Behaviour.SHOOT), C.SHOOT_TIME, Command(8, 10)),
    (B.Request(Behaviour.TURN, side=B.LEFT), C.TURN_TIME, Command(4, 10)),
    (B.Request(Behaviour.TURN, side=B.RIGHT), C.TURN_TIME, Command(6, 10)),
    (B.Request(Behaviour.FORWARD_TURN, side=B.LEFT), C.FORWARD_TURN_TIME, Command(7, 1)),
    (B.Request(Behaviour.FORWARD_TURN, side=B.RIGHT), C.FORWARD_TURN_TIME, Command(9, 1)),
    (B.Request(Behaviour.DO_ANGLE, face=math.pi), C.DO_ANGLE_TIME, None),
    (B.Request(Behaviour.GO_TO, target=(0.6, -0.5)), C.GOTO_TIME, None),
]


@pytest.mark.parametrize('req,lock,cmd', LOCKED, ids=lambda v: getattr(v, 'kind', ''))
def test_behaviour_holds_for_its_time_and_not_longer(req, lock, cmd):
    bm = B.BehaviourManager()
    # A robot that does not move (the fake world does not change) but within the stall time.
    m = model(home=[(-0.83, 0, math.pi / 2), (0.0, 0.0, 0.0), (-0.2, 0.3, 0)], ball=(-0.5, -0.5))
    r = m.robots[1]
    bm.select(req, r, m, 0.0)
    got = bm.command(r, m, None, 0.0)
    if cmd is not None:
        assert got == cmd
    t = 0.0
    while t + DT < lock - 1e-9:
        t += DT
        assert bm.select(B.Request(Behaviour.STOP), r, m, t).kind == req.kind, t
    assert bm.select(B.Request(Behaviour.STOP), r, m, lock).kind == Behaviour.STOP
    assert bm.command(r, m, None, lock) == STOP_COMMAND


def test_do_angle_ends_when_aligned_and_turns_the_short_way():
    bm = B.BehaviourManager()
    m = model(home=[(-0.83, 0, 0), (0.0, 0.0, 0.0), (-0.2, 0.3, 0)], ball=(0.0, 0.4))
    r = m.robots[1]
    bm.select(B.Request(Behaviour.DO_ANGLE, face=Face.BALL), r, m, 0.0)
    assert bm.command(r, m, None, 0.0).way == 4           # ball on the left: turn left
    m2 = model(home=[(-0.83, 0, 0), (0.0, 0.0, math.pi / 2), (-0.2, 0.3, 0)], ball=(0.0, 0.4))
    assert bm.command(m2.robots[1], m2, None, 0.1) == STOP_COMMAND  # aligned: done
    assert bm.select(B.Request(Behaviour.SHOOT), m2.robots[1], m2, 0.12).kind == Behaviour.SHOOT


@pytest.mark.parametrize('ball,region,turn,fwd', [
    ((0.1, 0.05), 'A1', 4, 7), ((0.1, -0.05), 'A2', 6, 9),
    ((-0.1, 0.05), 'B1', 6, 9), ((-0.1, -0.05), 'B2', 4, 7)])
def test_opponent_turns_by_region_of_figure_5_8(ball, region, turn, fwd):
    m = model(home=[(-0.83, 0, 0), (0.0, 0.0, 0.0), (-0.2, 0.3, 0)], ball=ball)
    r = m.robots[1]
    assert B.opponent_turn_region(r, ball) == region
    bm = B.BehaviourManager()
    bm.select(B.Request(Behaviour.OPPONENT_TURN), r, m, 0.0)
    assert bm.command(r, m, None, 0.0) == Command(turn, 10)
    bm = B.BehaviourManager()
    bm.select(B.Request(Behaviour.FORWARD_OPPONENT_TURN), r, m, 0.0)
    assert bm.command(r, m, None, 0.0) == Command(fwd, C.FORWARD_TURN_POWER)
    # The side is chosen when it starts and kept while it runs, wherever the ball goes.
    m2 = model(home=[(-0.83, 0, 0), (0.0, 0.0, 0.0), (-0.2, 0.3, 0)], ball=(-ball[0], -ball[1]))
    assert bm.command(m2.robots[1], m2, None, 0.2).way == fwd


def test_keeper_path_way_and_power():
    m = model(home=[(-0.83, 0.0, math.pi / 2), (0, 0, 0), (0, 0.3, 0)])
    k = m.robots[0]
    assert B.keeper_path_command(k, (-0.83, 0.05)) == Command(8, C.KEEPER_SLOW_POWER)
    assert B.keeper_path_command(k, (-0.83, 0.18)) == Command(8, C.KEEPER_FAST_POWER)
    assert B.keeper_path_command(k, (-0.83, -0.05)) == Command(2, C.KEEPER_SLOW_POWER)
    assert pytest.approx(16 * 1.80 / 320) == C.KEEPER_NEAR   # 16 px of the thesis


def test_manager_ends_a_behaviour_that_makes_no_progress():
    bm = B.BehaviourManager()
    m = model(home=[(-0.83, 0, 0), (0.0, 0.0, 0.0), (-0.2, 0.3, 0)], ball=(-0.5, -0.5))
    r = m.robots[1]
    t = 0.0
    while t < C.STALL_TIME - DT:
        bm.select(B.Request(Behaviour.GO_TO, target=(0.5, 0.0)), r, m, t)
        assert bm.command(r, m, None, t) == Command(8, 10)
        assert not bm.stalled
        t += DT
    t += 2 * DT
    bm.select(B.Request(Behaviour.GO_TO, target=(0.5, 0.0)), r, m, t)
    bm.command(r, m, None, t)
    assert bm.stalled and bm.current.kind == Behaviour.BACK_OFF
    assert bm.command(r, m, None, t + DT) == Command(2, 10)   # backs away from what holds it


def test_a_moving_robot_is_not_stalled():
    bm = B.BehaviourManager()
    for k in range(60):
        t = k * DT
        m = model(
            home=[(-0.83, 0, 0), (-0.5 + 0.02 * k, 0.0, 0.0), (-0.2, 0.3, 0)], ball=(-0.5, -0.5)
        )
        bm.select(B.Request(Behaviour.GO_TO, target=(0.9, 0.0)), m.robots[1], m, t)
        bm.command(m.robots[1], m, None, t)
        assert not bm.stalled


# --- roles ---------------------------------------------------------------------------------
def test_forward_goes_behind_ball_then_faces_then_shoots():
    ball = (0.5, 0.0)
    aim = Ro.take_score_aim(model(ball=ball))
    behind = Ro.behind_ball(ball, aim)
    assert behind[0] < ball[0] and dist(behind, ball) == pytest.approx(C.BEHIND_BALL)
    far = model(home=[(-0.83, 0, 0), (0.0, -0.4, 0.0), (-0.2, 0.3, 0)], ball=ball)
    req = Ro.role_forward(far.robots[1], far, {})
    assert req.kind == Behaviour.GO_TO and req.target == pytest.approx(behind)
    side = model(
        home=[(-0.83, 0, 0), (behind[0], behind[1], math.pi / 2), (-0.2, 0.3, 0)], ball=ball
    )
    want = B.Request(Behaviour.DO_ANGLE, face=Face.BALL)
    assert Ro.role_forward(side.robots[1], side, {}) == want
    facing = model(home=[(-0.83, 0, 0), (behind[0], behind[1], 0.0), (-0.2, 0.3, 0)], ball=ball)
    assert Ro.role_forward(facing.robots[1], facing, {}).kind == Behaviour.SHOOT


def test_forward_aims_at_the_goal_corner_away_from_their_keeper():
    m = model(opponents=[(0.85, 0.1)], ball=(0.4, 0.0))
    assert Ro.take_score_aim(m) == (FIELD.opponent_goal_x, -C.GOAL_AIM_OFFSET)
    m = model(opponents=[(0.85, -0.1)], ball=(0.4, 0.0))
    assert Ro.take_score_aim(m) == (FIELD.opponent_goal_x, C.GOAL_AIM_OFFSET)


def test_forward_panic_shoot_when_ball_between_robot_and_goal():
    m = model(home=[(-0.83, 0, 0), (0.5, 0.02, 0.05), (-0.2, 0.3, 0)], ball=(0.62, 0.01))
    assert Ro.role_forward(m.robots[1], m, {}).kind == Behaviour.SHOOT
    # The same ball behind the robot: no shot.
    m = model(home=[(-0.83, 0, 0), (0.7, 0.02, 0.0), (-0.2, 0.3, 0)], ball=(0.62, 0.01))
    assert Ro.role_forward(m.robots[1], m, {}).kind != Behaviour.SHOOT


def test_forward_goes_round_a_ball_it_is_in_front_of():
    ball = (0.3, 0.0)
    m = model(home=[(-0.83, 0, 0), (0.45, 0.0, math.pi), (-0.2, 0.3, 0)], ball=ball)
    req = Ro.role_forward(m.robots[1], m, {})
    # beside the ball, not through it
    assert req.kind == Behaviour.GO_TO and abs(req.target[1] - ball[1]) > 0.1


def test_defend_heads_for_where_a_pushed_ball_will_be():
    """A ball rolling toward our goal: Defend aims behind where the ball will be when the robot
    gets there (distance at full speed, at most BALL_LEAD_MAX), not behind where it is now."""
    wt = WorldTracker()
    robot = (-0.5, -0.4, 0.0)
    m = _running_ball(wt, robot, (0.1, 0.2), (-0.3, 0.0))
    ball = m.ball.centre
    t = min(C.BALL_LEAD_MAX, dist(m.robots[2].centre, ball) / C.ROBOT_SHOOT_SPEED)
    lead = (ball[0] - 0.3 * t, ball[1])
    assert C.BALL_LEAD_MAX > 0 and Ro.lead_ball(m.robots[2], m) == pytest.approx(lead, abs=1e-3)
    req = Ro.role_defend(m.robots[2], m, {})
    aim = Ro.take_score_aim(m)
    expect = Ro.approach_point(m.robots[2], lead, Ro.behind_ball(lead, aim), aim)
    assert req.kind == Behaviour.GO_TO and req.target == pytest.approx(expect, abs=2e-3)
    # A ball at rest is approached where it lies.
    still = model(home=[(-0.83, 0, 0), (0.0, -0.3, 0.0), robot], ball=ball)
    assert Ro.lead_ball(still.robots[2], still) == ball


def test_defend_drags_the_ball_upfield():
    ball = (-0.4, 0.1)
    aim = Ro.take_score_aim(model(ball=ball))
    behind = Ro.behind_ball(ball, aim)
    heading = math.atan2(ball[1] - behind[1], ball[0] - behind[0])
    m = model(home=[(-0.83, 0, 0), (behind[0], behind[1], heading), (-0.2, 0.3, 0)], ball=ball)
    req = Ro.role_defend(m.robots[1], m, {})
    assert req.kind == Behaviour.GO_TO and req.target[0] > ball[0] + 0.2
    m = model(
        home=[(-0.83, 0, 0), (behind[0], behind[1], heading + 1.5), (-0.2, 0.3, 0)], ball=ball
    )
    assert Ro.role_defend(m.robots[1], m, {}).kind == Behaviour.DO_ANGLE


def test_keeper_role_three_conditions():
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    out = model(home=[(-0.5, 0.3, 0.0), (0, -0.3, 0), (0, 0.3, 0)], ball=(0.0, 0.0))
    assert Ro.role_keeper(out.robots[0], out, {}).kind == Behaviour.GO_TO
    # More than KEEPER_TURN_ANGLE off parallel: turn; less, Keeper Path steers on the way.
    skew = model(home=[(kx, 0.0, 0.2), (0, -0.3, 0), (0, 0.3, 0)], ball=(0.0, 0.0))
    req = Ro.role_keeper(skew.robots[0], skew, {})
    assert req.kind == Behaviour.DO_ANGLE and req.face == math.pi / 2
    there = model(home=[(kx, 0.0, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)], ball=(0.0, 0.0))
    assert Ro.role_keeper(there.robots[0], there, {}).kind == Behaviour.STOP
    # Ball up the field on the left: the point between goal centre and ball (line equations).
    ball = (-0.3, 0.3)
    m = model(home=[(kx, 0.0, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)], ball=ball)
    req = Ro.role_keeper(m.robots[0], m, {})
    expect_y = 0.3 * (kx - FIELD.home_goal_x) / (ball[0] - FIELD.home_goal_x)
    assert req.kind == Behaviour.KEEPER_PATH and req.target == pytest.approx((kx, expect_y))
    # A target beyond the goal mouth is held at the post.
    m = model(home=[(kx, 0.0, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)], ball=(-0.70, -0.6))
    assert Ro.role_keeper(m.robots[0], m, {}).target[1] == pytest.approx(-FIELD.goal_width / 2)
    # A ball wide of the mouth near our end wall: the near post, closing the gap to it.
    m = model(home=[(kx, 0.0, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)], ball=(-0.8, -0.6))
    assert Ro.role_keeper(m.robots[0], m, {}).target == pytest.approx((kx, -C.KEEPER_POST_Y))


def test_keeper_clears_a_ball_lying_behind_its_line_from_inside_the_goal():
    """A ball on our goal line in the mouth: the keeper passes it on the goal-centre side,
    gets behind it (inside the goal) and drives it out up the field."""
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    ball = (FIELD.home_goal_x + 0.01, 0.17)
    inner = model(home=[(kx, 0.09, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)], ball=ball)
    req = Ro.role_keeper(inner.robots[0], inner, {})
    assert req.kind == Behaviour.GO_TO and req.direct
    tx, ty = req.target
    assert tx < ball[0] - 0.05                      # into the goal, deeper than the ball
    assert ty < ball[1] - 0.059                     # beside it, clear (robot + ball radii)
    assert abs(ty) < FIELD.goal_width / 2           # and inside the mouth
    deep = model(home=[(tx, ty, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)], ball=ball)
    req = Ro.role_keeper(deep.robots[0], deep, {})
    assert req.kind == Behaviour.GO_TO and req.target[0] < ball[0] and req.target[1] > ty
    behind = model(home=[(req.target[0], req.target[1], 0.0), (0, -0.3, 0), (0, 0.3, 0)], ball=ball)
    req = Ro.role_keeper(behind.robots[0], behind, {})
    assert req.kind == Behaviour.GO_TO and req.direct and req.target[0] > ball[0] + 0.2
    # A ball in front of the keeper's line is the usual Keeper Place.
    m = model(home=[(kx, 0.09, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)], ball=(kx + 0.05, 0.17))
    assert Ro.role_keeper(m.robots[0], m, {}).kind in (Behaviour.KEEPER_PATH, Behaviour.STOP)


def test_keeper_presses_a_ball_at_its_post_side_and_is_never_backed_off(monkeypatch):
    """A ball on our end wall against the keeper's post side, an opponent pushing it: the
    keeper drives along its line at full power toward the post, and standing still pressed
    against it is not a stall."""
    monkeypatch.setattr(C, 'KEEPER_PRESS', True)
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    at_post = dict(home=[(kx, 0.15, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)],
                   ball=(FIELD.home_goal_x + 0.04, 0.21), opponents=[(-0.80, 0.29)])
    m = model(**at_post)
    req = Ro.role_keeper(m.robots[0], m, {})
    assert req.kind == Behaviour.KEEPER_PATH and req.hold and req.power == C.FULL_POWER
    assert req.target == pytest.approx((kx, C.KEEPER_PRESS_Y_MAX))   # clamped at the post
    assert B.keeper_path_command(m.robots[0], req.target, req.power) == Command(8, 10)
    # Mirrored: the other post, driven backwards (the keeper faces +y).
    low = model(home=[(kx, -0.10, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)],
                ball=(FIELD.home_goal_x + 0.04, -0.16), opponents=[(-0.80, -0.24)])
    req = Ro.role_keeper(low.robots[0], low, {})
    assert req.hold and req.target == pytest.approx((kx, -0.16 - C.KEEPER_PRESS_BEYOND))
    assert B.keeper_path_command(low.robots[0], req.target, req.power) == Command(2, 10)
    # Not a press: the ball on the keeper's centre side, up the field, or not touching.
    gx = FIELD.home_goal_x
    for ball in ((gx + 0.04, 0.08), (kx + 0.2, 0.2), (gx + 0.04, 0.3)):
        m2 = model(home=at_post['home'], ball=ball, opponents=[(-0.5, 0.5)])
        assert not Ro.role_keeper(m2.robots[0], m2, {}).hold
    # Held for three stall times without moving: never backed off.
    bm = B.BehaviourManager()
    t = 0.0
    while t < 3 * C.STALL_TIME:
        bm.select(Ro.role_keeper(m.robots[0], m, {}), m.robots[0], m, t)
        assert bm.command(m.robots[0], m, None, t) == Command(8, 10)
        assert not bm.stalled and bm.current.kind == Behaviour.KEEPER_PATH
        t += DT
    # Off, the keeper is at Keeper Path's own power there.
    monkeypatch.setattr(C, 'KEEPER_PRESS', False)
    assert not Ro.role_keeper(m.robots[0], m, {}).hold


def test_the_keepers_press_is_held_parallel_to_its_line(monkeypatch):
    """KEEPER_PRESS_PARALLEL: the press asks for the shove law, which keeps the keeper's
    heading on the goal line (+-90 deg) toward the post rather than steering it back onto its
    line: nose turned up the field by 15 deg, the wheel on the field side slows; facing the
    other way, the same backwards; off, 5.2.1.10's law as before."""
    monkeypatch.setattr(C, 'KEEPER_PRESS', True)
    monkeypatch.setattr(C, 'KEEPER_PRESS_PARALLEL', True)
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    gx = FIELD.home_goal_x
    target = (kx, C.KEEPER_PRESS_Y_MAX)

    def keeper(x, heading_deg):
        return model(home=[(x, 0.15, math.radians(heading_deg)), (0, -0.3, 0), (0, 0.3, 0)],
                     ball=(gx + 0.04, 0.21), opponents=[(-0.80, 0.29)]).robots[0]

    m = model(home=[(kx, 0.15, math.pi / 2), (0, -0.3, 0), (0, 0.3, 0)],
              ball=(gx + 0.04, 0.21), opponents=[(-0.80, 0.29)])
    assert Ro.role_keeper(m.robots[0], m, {}).shove
    assert B.keeper_path_command(keeper(gx + 0.05, 90), target, 10, shove=True) == Command(8, 10)
    # Turned 15 deg up the field: 5.2.1.10's steering toward its line drives straight on.
    assert B.keeper_path_command(keeper(gx + 0.05, 75), target, 10) == Command(8, 10)
    turned = B.keeper_path_command(keeper(gx + 0.05, 75), target, 10, shove=True)
    assert turned.way == 7 and 0 < turned.power < 10        # left, back toward +90 deg
    assert B.keeper_path_command(keeper(gx + 0.05, -90), target, 10, shove=True) == Command(2, 10)
    back = B.keeper_path_command(keeper(gx + 0.05, -105), target, 10, shove=True)
    assert back.way in (1, 3) and back.power < 10
    # The mirror image: toward the other post, 15 deg up the field the other way.
    low = (kx, -C.KEEPER_PRESS_Y_MAX)
    assert B.keeper_path_command(keeper(gx + 0.05, -75), low, 10, shove=True).way == 9
    monkeypatch.setattr(C, 'KEEPER_PRESS_PARALLEL', False)
    assert B.keeper_path_command(keeper(gx + 0.05, 75), target, 10, shove=True) == \
        B.keeper_path_command(keeper(gx + 0.05, 75), target, 10)



def test_n1_comes_to_the_back_of_a_pressing_keeper_and_pushes_it(monkeypatch):
    """KEEPER_ASSIST: the keeper presses a ball at our end wall against an opponent; N1
    (Defend or Take Enemy) goes to the keeper's goal-mouth side, touching it, and from there
    drives into it along the goal line, never backed off. Not without an opponent at the
    ball, not when the keeper is on the ball's post side, not when off."""
    monkeypatch.setattr(C, 'KEEPER_PRESS', True)
    monkeypatch.setattr(C, 'KEEPER_ASSIST', True)
    # As measured (seventh round): KEEPER_ROOM, later, leaves this ball (at the post, partly
    # in the mouth) to the keeper alone.
    monkeypatch.setattr(C, 'KEEPER_ROOM', False)
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    gx = FIELD.home_goal_x
    keeper = (kx, 0.15, math.pi / 2)
    ball, opp = (gx + 0.03, 0.21), (-0.80, 0.29)
    back_y = 0.15 - 2 * C.ROBOT_RADIUS - C.ASSIST_GAP
    for role in (Ro.role_defend, Ro.role_take_enemy):
        far = model(home=[keeper, (-0.55, 0.25, 0.0), (0, -0.3, 0)], ball=ball,
                    opponents=[opp])
        req = role(far.robots[1], far, {})
        assert req.kind == Behaviour.GO_TO and not req.direct
        assert req.target == pytest.approx((kx, back_y))
        there = model(home=[keeper, (kx + 0.01, back_y, math.pi / 2), (0, -0.3, 0)], ball=ball,
                      opponents=[opp])
        req = role(there.robots[1], there, {})
        assert req.kind == Behaviour.GO_TO and req.direct and req.shove and req.hold
        assert req.target[0] == pytest.approx(kx) and req.target[1] > 0.15 + 0.2
    # The mirror image: the other post, pushed toward -y.
    low = model(home=[(kx, -0.15, -math.pi / 2), (kx, -back_y, -math.pi / 2), (0, 0.3, 0)],
                ball=(gx + 0.03, -0.21), opponents=[(-0.80, -0.29)])
    req = Ro.role_defend(low.robots[1], low, {})
    assert req.direct and req.target[1] < -0.15 - 0.2
    # Only the nearer of the two field players goes.
    both = model(home=[keeper, (-0.55, 0.25, 0.0), (-0.70, 0.0, 0.0)], ball=ball,
                 opponents=[opp])
    assert Ro.row_assist(both.robots[1], both) is None
    assert Ro.row_assist(both.robots[2], both).target == pytest.approx((kx, back_y))
    # No assist: no opponent at the ball, the keeper on the ball's post side, the player
    # touching the ball itself, or switched off.
    for kw in (dict(home=[keeper, (-0.55, 0.25, 0.0), (0, -0.3, 0)], ball=ball,
                    opponents=[(0.5, 0.5)]),
               dict(home=[(kx, 0.27, math.pi / 2), (-0.55, 0.25, 0.0), (0, -0.3, 0)],
                    ball=ball, opponents=[(-0.80, 0.12)]),
               dict(home=[keeper, (-0.79, 0.23, 0.0), (0, -0.3, 0)], ball=ball,
                    opponents=[opp])):
        m = model(**kw)
        assert Ro.row_assist(m.robots[1], m) is None
    m = model(home=[keeper, (-0.55, 0.25, 0.0), (0, -0.3, 0)], ball=ball, opponents=[opp])
    assert Ro.row_assist(m.robots[0], m) is None          # the keeper does not assist itself
    monkeypatch.setattr(C, 'KEEPER_ASSIST', False)
    assert Ro.row_assist(m.robots[1], m) is None


def test_n2_comes_to_the_back_of_a_team_mate_shoving_along_a_side_wall(monkeypatch):
    """ROW_ASSIST: N1 shoves a ball along the +y side wall into an opponent; N2 (Wait Ball)
    goes behind N1 along the wall, in line, and drives into it; the keeper does not go."""
    monkeypatch.setattr(C, 'ROW_ASSIST', True)
    monkeypatch.setattr(C, 'FOLLOW_UP', True)
    wall_y = FIELD.half_width
    ball = (0.3, wall_y - 0.025)
    n1 = (0.3 - 0.07, wall_y - 0.055, 0.0)
    opp = [(0.3 + 0.07, wall_y - 0.055)]
    row = 2 * C.ROBOT_RADIUS + C.ASSIST_GAP
    m = model(home=[(FIELD.home_goal_x + C.KEEPER_LINE, 0.0, math.pi / 2), n1, (-0.1, 0.1, 0.0)],
              ball=ball, opponents=opp)
    req = Ro.role_wait_ball(m.robots[2], m, {})
    assert req.kind == Behaviour.GO_TO and req.target == pytest.approx((n1[0] - row, n1[1]))
    there = model(home=[m.robots[0].centre + (math.pi / 2,), n1,
                        (n1[0] - row + 0.005, n1[1] - 0.01, 0.1)], ball=ball, opponents=opp)
    req = Ro.role_wait_ball(there.robots[2], there, {})
    assert req.direct and req.shove and req.hold and req.target[0] > n1[0] + 0.2
    assert Ro.row_assist(m.robots[0], m) is None     # the keeper
    # Off the wall: no assist.
    off = model(home=[m.robots[0].centre + (math.pi / 2,), (n1[0], n1[1] - 0.08, 0.0),
                      (-0.1, 0.1, 0.0)], ball=(ball[0], ball[1] - 0.08),
                opponents=[(opp[0][0], opp[0][1] - 0.08)])
    assert Ro.row_assist(off.robots[2], off) is None
    monkeypatch.setattr(C, 'ROW_ASSIST', False)
    assert Ro.row_assist(m.robots[2], m) is None


@pytest.mark.parametrize('ball,push', [
    ((-0.6, 0.66), (1.0, 0.0)),      # our side wall: up the field
    ((0.3, -0.66), (1.0, 0.0)),      # their half, far from their corner: up the field
    ((0.75, 0.66), (-1.0, 0.0)),     # near their corner: back out of it
    ((0.87, 0.45), (0.0, -1.0)),     # their end wall: along it toward the goal mouth
    ((-0.87, -0.45), (0.0, -1.0)),   # our end wall: away from our goal
])
def test_ball_in_corner_push_direction(ball, push):
    m = model(ball=ball)
    assert m.ball.region in (R.WALL_HOME, R.WALL_OPPONENT)
    assert Ro.corner_push(m) == pytest.approx(push)


def test_take_corner_goes_behind_faces_and_drives_along_the_wall():
    ball = (-0.6, 0.66)
    far = model(home=[(-0.83, 0, 0), (0.0, 0.0, 0.0), (0, 0.3, 0)], ball=ball)
    req = Ro.role_take_corner(far.robots[1], far, {})
    assert req.kind == Behaviour.GO_TO and req.target[0] < ball[0]            # behind it (our side)
    assert abs(req.target[1]) <= FIELD.half_width - C.CORNER_WALL_MARGIN + 1e-9
    behind = (ball[0] - C.CORNER_BEHIND, FIELD.half_width - C.CORNER_WALL_MARGIN)
    side = model(home=[(-0.83, 0, 0), (behind[0], behind[1], -1.5), (0, 0.3, 0)], ball=ball)
    assert Ro.role_take_corner(side.robots[1], side, {}).kind == Behaviour.DO_ANGLE
    h = math.atan2(ball[1] - behind[1], ball[0] - behind[0])
    facing = model(home=[(-0.83, 0, 0), (behind[0], behind[1], h), (0, 0.3, 0)], ball=ball)
    req = Ro.role_take_corner(facing.robots[1], facing, {})
    assert req.kind == Behaviour.GO_TO and req.direct and req.target[0] > ball[0] + 0.2


def test_take_corner_turn_when_touching_then_forward_turn_when_stuck(monkeypatch):
    """5.2.2.5 as written (our default gives way instead: CORNER_GIVE_WAY, tested beside it)."""
    monkeypatch.setattr(C, 'CORNER_GIVE_WAY', False)
    ball = (-0.6, 0.66)
    wt = WorldTracker()
    # Touching the ball from the far side (+x): Turn, sweeping it along +x.
    m = wt.update(snap(home=[(-0.83, 0, 0), (-0.53, 0.63, 0.0), (0, 0.3, 0)], ball=ball))
    mem: dict = {}
    req = Ro.role_take_corner(m.robots[1], m, mem)
    assert req.kind == Behaviour.TURN
    rel = (ball[0] - (-0.53), ball[1] - 0.63)
    tang = (-rel[1], rel[0]) if req.side == B.LEFT else (rel[1], -rel[0])
    assert tang[0] > 0
    # Ball not moved for 2 s: face the ball, then Forward Turn toward its side.
    m = wt.update(
        snap(
            t=C.BALL_STUCK_TIME + 0.1,
            home=[(-0.83, 0, 0), (-0.53, 0.63, -1.0), (0, 0.3, 0)],
            ball=ball,
        )
    )
    assert m.ball.stuck
    assert Ro.role_take_corner(m.robots[1], m, mem).kind == Behaviour.DO_ANGLE
    face = math.atan2(ball[1] - 0.63, ball[0] + 0.53)
    m = wt.update(
        snap(
            t=C.BALL_STUCK_TIME + 0.2,
            home=[(-0.83, 0, 0), (-0.53, 0.63, face), (0, 0.3, 0)],
            ball=ball,
        )
    )
    assert Ro.role_take_corner(m.robots[1], m, mem).kind == Behaviour.FORWARD_TURN


def test_take_enemy_target_clear_of_opponent_then_opponent_turn():
    ball, opp = (-0.2, 0.0), (-0.1, 0.0)
    m = model(home=[(-0.83, 0, 0), (-0.6, -0.3, 0.0), (0, 0.3, 0)], opponents=[opp], ball=ball)
    req = Ro.role_take_enemy(m.robots[1], m, {})
    assert req.kind == Behaviour.GO_TO
    assert dist(req.target, opp) > dist(ball, opp) and req.target[0] < ball[0]
    m = model(home=[(-0.83, 0, 0), (-0.3, 0.0, 0.0), (0, 0.3, 0)], opponents=[opp], ball=ball)
    assert Ro.role_take_enemy(m.robots[1], m, {}).kind == Behaviour.OPPONENT_TURN


def test_wait_ball_covers_the_line_to_our_goal_when_the_ball_is_in_our_third():
    """Near our goal N2 stands between the ball and our goal's centre (ours: the chasers push
    the ball along that line), in front of the keeper, not upfield of the ball."""
    home = [(-0.83, 0, 0), (-0.2, -0.3, 0), (0.0, 0.35, 0.0)]
    ball = (C.WAIT_COVER_X - 0.2, 0.3)
    m = model(home=home, ball=ball)
    t = Ro.wait_ball_target(m.robots[2], ball)
    goal = (FIELD.home_goal_x, 0.0)
    # On the segment ball -> goal centre (cross product ~ 0), nearer the goal than the ball.
    cross = (goal[0] - ball[0]) * (t[1] - ball[1]) - (goal[1] - ball[1]) * (t[0] - ball[0])
    assert abs(cross) < 1e-9 and dist(t, goal) < dist(ball, goal)
    assert dist(t, ball) == pytest.approx(C.WAIT_COVER_D)
    # A ball deep in our half: the point stays clear of the keeper's line.
    deep = (FIELD.home_goal_x + 0.12, 0.25)
    t = Ro.wait_ball_target(m.robots[2], deep)
    assert t[0] >= FIELD.home_goal_x + C.KEEPER_LINE + C.WAIT_COVER_KEEPER_GAP - 1e-9
    # Upfield of WAIT_COVER_X the thesis's point h1 ahead of the ball holds.
    up = (C.WAIT_COVER_X + 0.05, -0.1)
    assert Ro.wait_ball_target(m.robots[2], up) == pytest.approx((up[0] + C.WAIT_H1, 0.35))


def test_wait_ball_point_ahead_in_our_half_behind_in_theirs_and_stable():
    bx = max(-0.4, C.WAIT_COVER_X + 0.01)   # upfield of the cover zone
    m = model(home=[(-0.83, 0, 0), (-0.2, -0.3, 0), (0.0, 0.35, 0.0)], ball=(bx, -0.1))
    t = Ro.wait_ball_target(m.robots[2], (bx, -0.1))
    assert t == pytest.approx((bx + C.WAIT_H1, 0.35))
    t = Ro.wait_ball_target(m.robots[2], (0.5, -0.1))
    assert t == pytest.approx((0.5 - C.WAIT_H2, 0.35))
    mem: dict = {}
    r1 = Ro.role_wait_ball(m.robots[2], m, mem)
    first = mem['target']
    m2 = model(home=[(-0.83, 0, 0), (-0.2, -0.3, 0), (0.0, 0.35, 0.0)], ball=(bx + 0.05, -0.05))
    Ro.role_wait_ball(m2.robots[2], m2, mem)
    assert mem['target'] == first                  # ball still in the safe area
    m3 = model(home=[(-0.83, 0, 0), (-0.2, -0.3, 0), (0.0, 0.35, 0.0)], ball=(bx - 0.17, -0.05))
    Ro.role_wait_ball(m3.robots[2], m3, mem)
    assert mem['target'] != first                  # out of it: a new point
    assert r1.kind == Behaviour.GO_TO
    # At the point: face their goal, then stop.
    tgt = mem['target']
    far = (bx - 0.17, -0.05)
    m4 = model(home=[(-0.83, 0, 0), (-0.2, -0.3, 0), (tgt[0], tgt[1], 2.0)], ball=far)
    assert Ro.role_wait_ball(m4.robots[2], m4, mem).kind == Behaviour.DO_ANGLE
    h = math.atan2(-tgt[1], FIELD.opponent_goal_x - tgt[0])
    m5 = model(home=[(-0.83, 0, 0), (-0.2, -0.3, 0), (tgt[0], tgt[1], h)], ball=far)
    assert Ro.role_wait_ball(m5.robots[2], m5, mem).kind == Behaviour.STOP


def _running_ball(wt, robot, start, v, t0=0.0, n=15):
    m = None
    for k in range(n):
        t = t0 + k * DT
        m = wt.update(snap(t=t, home=[(-0.83, 0, 0), (0.0, -0.3, 0.0), robot],
                           ball=(start[0] + v[0] * t, start[1] + v[1] * t)))
    return m


def test_hit_running_ball_confirms_when_times_agree_within_500ms():
    # Robot at (0.3, 0) facing +y; ball rolling along y = 0.3 toward -x at 0.5 m/s.
    robot = (0.3, 0.0, math.pi / 2)
    # Crossing at (0.3, 0.3): robot needs 0.3/0.6 = 0.5 s. Ball from x = 0.3 + 0.25 + v*t...
    wt = WorldTracker()
    m = _running_ball(wt, robot, (0.6 + 0.1, 0.3), (-0.5, 0.0))
    ok, p, tb, tr = Ro.hit_running_ball(m.robots[2], m)
    assert p == pytest.approx((0.3, 0.3), abs=1e-6)
    assert tr == pytest.approx(0.3 / C.ROBOT_SHOOT_SPEED)
    assert tb == pytest.approx((m.ball.centre[0] - 0.3) / 0.5, rel=1e-3)
    assert ok == (abs(tb - tr) <= C.HIT_TOLERANCE)
    assert ok
    assert Ro.role_wait_shoot(m.robots[2], m, {}).kind == Behaviour.SHOOT
    # A ball far away (the times differ by more than 500 ms): wait.
    wt = WorldTracker()
    m = _running_ball(wt, robot, (0.9, 0.3), (-0.15, 0.0))
    ok, _, tb, tr = Ro.hit_running_ball(m.robots[2], m)
    assert not ok and tb - tr > C.HIT_TOLERANCE
    assert Ro.role_wait_shoot(m.robots[2], m, {}).kind == Behaviour.STOP
    # A ball moving away from the crossing: never.
    wt = WorldTracker()
    m = _running_ball(wt, robot, (0.1, 0.3), (-0.5, 0.0))
    assert not Ro.hit_running_ball(m.robots[2], m)[0]


def test_role_manager_holds_roles_for_their_time():
    rm = Ro.RoleManager()
    assert rm.assign(Role.FORWARD, 0.0) == Role.FORWARD
    assert rm.assign(Role.DEFEND, C.FORWARD_ROLE_TIME - 0.01) == Role.FORWARD
    assert rm.assign(Role.DEFEND, C.FORWARD_ROLE_TIME) == Role.DEFEND
    assert rm.assign(Role.WAIT_BALL, C.FORWARD_ROLE_TIME + C.ROLE_TIME - 0.01) == Role.DEFEND
    assert rm.assign(Role.WAIT, C.FORWARD_ROLE_TIME + 0.01, force=True) == Role.WAIT


# --- director (5.3) --------------------------------------------------------------------------
@pytest.mark.parametrize(
    'ball,n1', [((-0.4, 0.3), 2), ((0.4, 0.3), 2), ((-0.4, -0.3), 1), ((0.4, -0.3), 1)]
)
def test_labels_by_side_in_regions_3_to_6(ball, n1):
    # Robot 1 is nearer the upper ball and robot 2 nearer the lower: the side rule wins.
    m = model(home=[(-0.83, 0, 0), (ball[0], 0.2, 0.0), (ball[0], -0.2, 0.0)], ball=ball)
    labels = Dr.label_robots(m)
    assert labels[0] == Label.NK and labels[n1] == Label.N1 and labels[3 - n1] == Label.N2


@pytest.mark.parametrize('ball', [(-0.5, 0.67), (0.6, -0.67), (0.87, 0.5)])
def test_labels_nearest_in_regions_8_and_9(ball):
    for near in (1, 2):
        home = [(-0.83, 0, 0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
        home[near] = (ball[0], ball[1] - math.copysign(0.1, ball[1]), 0.0)
        m = model(home=home, ball=ball)
        assert m.ball.region in (R.WALL_HOME, R.WALL_OPPONENT)
        labels = Dr.label_robots(m)
        assert labels[near] == Label.N1 and labels[3 - near] == Label.N2


@pytest.mark.parametrize('ball,opps,r1,r2', [
    ((-0.4, 0.3), [], Role.DEFEND, Role.WAIT_BALL),                 # 3
    ((-0.4, -0.3), [], Role.DEFEND, Role.WAIT_BALL),                # 4
    ((0.4, 0.3), [], Role.FORWARD, Role.WAIT_BALL),                 # 5
    ((0.4, -0.3), [], Role.FORWARD, Role.WAIT_BALL),                # 6
    ((-0.5, 0.67), [], Role.TAKE_CORNER, Role.WAIT_BALL),           # 8
    ((0.5, 0.67), [], Role.TAKE_CORNER, Role.WAIT_BALL),            # 9
])
def test_director_roles_by_region(ball, opps, r1, r2):
    m = model(
        home=[(-0.83, 0, math.pi / 2), (0.0, -0.2, 0.0), (0.0, 0.2, 0.0)], opponents=opps, ball=ball
    )
    d = Dr.decide(m)
    by = {lab: i for i, lab in d.labels.items()}
    assert d.roles[by[Label.NK]] == Role.KEEPER
    assert d.roles[by[Label.N1]] == r1 and d.roles[by[Label.N2]] == r2


@pytest.mark.parametrize('ball,opp', [((0.4, 0.3), (0.46, 0.3)), ((-0.4, -0.3), (-0.46, -0.3)),
                                      ((0.5, 0.67), (0.56, 0.64))])
def test_director_take_enemy_when_an_opponent_holds_the_ball(ball, opp):
    home = [(-0.83, 0, math.pi / 2), (0.0, -0.2, 0.0), (0.0, 0.2, 0.0)]
    wt = WorldTracker()
    t = 0.0
    m = wt.update(snap(t=t, home=home, opponents=[opp], ball=ball))
    # Not yet: an opponent at a ball that has not been held for BALL_STUCK_TIME (ours, 5.4.1).
    d = Dr.decide(m)
    by = {lab: i for i, lab in d.labels.items()}
    assert d.roles[by[Label.N1]] != Role.TAKE_ENEMY
    while t < C.BALL_STUCK_TIME + 0.05:
        t += DT
        m = wt.update(snap(t=t, home=home, opponents=[opp], ball=ball))
    assert m.ball.stuck
    d = Dr.decide(m)
    by = {lab: i for i, lab in d.labels.items()}
    assert d.roles[by[Label.N1]] == Role.TAKE_ENEMY and d.roles[by[Label.N2]] == Role.WAIT_BALL
    assert d.roles[by[Label.NK]] == Role.KEEPER
    # An opponent farther than OPPONENT_NEAR, or farther than one of ours, does not count.
    far = (ball[0] + C.OPPONENT_NEAR + 0.02, ball[1])
    m2 = wt.update(snap(t=t + DT, home=home, opponents=[far], ball=ball))
    assert not Dr.opponent_at_ball(m2)
    home2 = [home[0], (ball[0] - 0.05, ball[1], 0.0), home[2]]
    m3 = wt.update(snap(t=t + 2 * DT, home=home2, opponents=[opp], ball=ball))
    assert not Dr.opponent_at_ball(m3)


@pytest.mark.parametrize('ball,team', [((-0.95, 0.0), 'opponent'), ((0.95, 0.05), 'home')])
def test_director_regions_1_and_2_formation_for_all(ball, team):
    m = model(ball=ball)
    d = Dr.decide(m)
    assert d.goal == team and set(d.roles.values()) == {Role.FORMATION} and len(d.roles) == 3


def test_director_wait_shoot_when_ball_comes_back_to_n2():
    # Ball in region 6 rolling back (from their keeper) toward N2's front line.
    wt = WorldTracker()
    m = None
    for k in range(6):
        t = k * DT
        m = wt.update(
            snap(
                t=t,
                home=[(-0.83, 0, 0), (0.55, -0.3, math.pi / 2), (0.3, -0.45, math.pi / 2)],
                ball=(0.7 - 0.5 * t, -0.2),
            )
        )
    labels = Dr.label_robots(m)
    assert m.ball.region == R.OPP_DOWN and labels[2] == Label.N2
    d = Dr.decide(m)
    assert d.roles[2] == Role.WAIT_SHOOT and d.roles[1] == Role.WAIT_BALL


# --- the Strategy core: goals, Wait, Formation, safety ------------------------------------------
def run(s, worlds, paths=None):
    return [s.update(w, paths or {}, w.stamp) for w in worlds]


@pytest.mark.parametrize('ready', [False, True])
@pytest.mark.parametrize('side', [1.0, -1.0], ids=['ours', 'theirs'])
def test_goal_counts_score_waits_200ms_then_formation(side, ready, monkeypatch):
    monkeypatch.setattr(C, 'KICKOFF_READY', ready)
    s = Strategy()
    t = 0.0
    home = [(-0.6, 0.2, 0.0), (0.3, -0.3, 0.0), (0.3, 0.3, 0.0)]
    s.update(snap(t=t, home=home, ball=(0.85 * side, 0.0)), {}, t)
    outs = []
    for k in range(1, 20):
        t = k * DT
        outs.append((t, s.update(snap(t=t, home=home, ball=(0.95 * side, 0.0)), {}, t)))
    assert s.score == ([1, 0] if side > 0 else [0, 1])
    t_goal = outs[0][0]
    for t, o in outs:
        roles = {r.role for r in o.status.robots.values()}
        if t - t_goal < C.WAIT_ROLE_TIME - 1e-9:
            assert roles == {Role.WAIT} and all(c == STOP_COMMAND for c in o.commands.values())
        else:
            assert roles == {Role.FORMATION}
    # Formation: the keeper heads for our goal centre, the others for midfield; after a goal
    # against us with KICKOFF_READY robot 1 (as near the centre as robot 2, the lower id)
    # waits behind the centre spot instead.
    last = outs[-1][1]
    assert last.goals[0] == pytest.approx((FIELD.home_goal_x + C.KEEPER_LINE, 0.0))
    assert last.goals[2] == pytest.approx((C.FORMATION_MID_X, C.FORMATION_MID_Y))
    kickoff = ready and side < 0
    lower = (-C.KICKOFF_BEHIND, 0.0) if kickoff else (C.FORMATION_MID_X, -C.FORMATION_MID_Y)
    assert last.goals[1] == pytest.approx(lower)
    assert last.status.score == tuple(s.score)


def test_kickoff_taker_is_the_field_player_nearest_the_spot_and_waits_facing_their_goal(
        monkeypatch):
    monkeypatch.setattr(C, 'KICKOFF_READY', True)
    spot = (-C.KICKOFF_BEHIND, 0.0)
    # The ball is in our goal; robot 2 is the nearer to the spot, the keeper nearer still.
    home = [(-0.05, 0.05, 0.0), (0.7, -0.4, 0.0), (0.3, 0.5, 0.0)]
    m = model(home=home, ball=(-0.95, 0.0))
    assert Ro.kickoff_taker(0, m) == 2
    assert Ro.formation_point(2, 0, m, kickoff=True) == pytest.approx(spot)
    assert Ro.formation_point(2, 0, m) == pytest.approx((C.FORMATION_MID_X, C.FORMATION_MID_Y))
    assert Ro.formation_point(1, 0, m, kickoff=True) == pytest.approx(
        (C.FORMATION_MID_X, -C.FORMATION_MID_Y))
    # The spot leaves room for the ball the referee puts on the centre spot.
    assert COVER.body_size / 2 + BALL.radius < C.KICKOFF_BEHIND
    role = Ro.make_formation(0)
    far = model(home=[home[0], home[1], (0.3, 0.5, 0.0)], ball=(-0.95, 0.0))
    assert role(far.robots[2], far, {}) == B.Request(Behaviour.GO_TO, target=spot)
    there = model(home=[home[0], home[1], (spot[0], spot[1], 0.0)], ball=(-0.95, 0.0))
    assert role(there.robots[2], there, {}).kind == Behaviour.STOP
    turned = model(home=[home[0], home[1], (spot[0], spot[1], math.pi / 2)], ball=(-0.95, 0.0))
    assert role(turned.robots[2], turned, {}).kind == Behaviour.DO_ANGLE
    # The side is read when the role starts: the ball on the centre spot later keeps it.
    mem: dict = {}
    role(far.robots[2], far, mem)
    placed = model(home=[home[0], home[1], (0.3, 0.5, 0.0)], ball=(0.0, 0.0))
    assert role(placed.robots[2], placed, mem) == B.Request(Behaviour.GO_TO, target=spot)
    assert role(placed.robots[2], placed, {}).target != spot
    # A robot that is out (not seen) is never the taker.
    gone = model(home=[home[0], home[1], None], ball=(-0.95, 0.0))
    assert Ro.kickoff_taker(0, gone) == 1


@pytest.mark.parametrize('ball', [None, (math.nan, math.nan)])
def test_ball_lost_or_two_balls_stops_everyone_until_it_is_back(ball):
    s = Strategy()
    o = s.update(snap(t=0.0, ball=(0.4, 0.0)), {}, 0.0)
    assert any(c != STOP_COMMAND for c in o.commands.values())
    o = s.update(snap(t=0.04, ball=ball), {}, 0.04)
    assert (
        o.commands == {0: STOP_COMMAND, 1: STOP_COMMAND, 2: STOP_COMMAND}
        and o.status.state == 'ball_lost'
    )
    assert all(g is None for g in o.goals.values())
    o = s.update(snap(t=0.08, ball=(0.4, 0.0)), {}, 0.08)
    assert any(c != STOP_COMMAND for c in o.commands.values()) and o.status.state == 'play'


def test_robot_not_seen_gets_no_command():
    s = Strategy()
    o = s.update(snap(home=[(-0.83, 0, 0), None, (0.0, 0.3, 0.0)]), {}, 0.0)
    assert set(o.commands) == {0, 2}
    assert o.status.robots[1].active is False
    # The one player left is N1.
    assert o.status.robots[2].label == Label.N1


def test_stop_flag_and_stale_snapshots():
    s = Strategy(max_age=0.3)
    s.on_stop(True)
    o = s.update(snap(), {}, 0.0)
    assert (
        o.commands == {0: STOP_COMMAND, 1: STOP_COMMAND, 2: STOP_COMMAND}
        and o.status.state == 'stopped'
    )
    s.on_stop(False)
    o = s.update(snap(t=0.0), {}, 0.31)
    assert (
        o.commands == {0: STOP_COMMAND, 1: STOP_COMMAND, 2: STOP_COMMAND}
        and o.status.state == 'stale'
    )
    o = s.update(snap(t=0.3), {}, 0.31)
    assert o.status.state == 'play'


def test_go_to_destination_publishes_its_goal_and_follows_the_path():
    s = Strategy()
    w = snap(home=[(-0.83, 0, math.pi / 2), (0.0, -0.4, 0.0), (-0.5, 0.4, 0.0)], ball=(0.5, 0.0))
    o = s.update(w, {}, 0.0)
    goal = o.goals[2]
    assert o.status.robots[2].behaviour == Behaviour.GO_TO and goal is not None
    # A path that first goes straight down (-y) from the robot: the robot turns right to it.
    path = [(-0.5, 0.4), (-0.5, 0.35), (-0.5, 0.3), (-0.5, 0.25), (goal[0], goal[1])]
    o = s.update(snap(t=0.04, home=[(-0.83, 0, math.pi / 2), (0.0, -0.4, 0.0), (-0.5, 0.4, 0.0)],
                      ball=(0.5, 0.0)), {2: path}, 0.04)
    assert o.commands[2].way in (6, 9)


def test_locks_hold_inside_the_strategy_shoot_runs_500ms():
    s = Strategy()
    # Robot 1 right behind the ball facing it in their half (region 6): Forward shoots.
    home = [(-0.83, 0, math.pi / 2), (0.40, -0.2, 0.0), (-0.5, 0.4, 0.0)]
    o = s.update(snap(t=0.0, home=home, ball=(0.48, -0.2)), {}, 0.0)
    assert o.status.robots[1].behaviour == Behaviour.SHOOT and o.commands[1] == Command(8, 10)
    # The ball jumps far away: Shoot continues for its 500 ms anyway, then ends.
    t = DT
    while t < C.SHOOT_TIME - 1e-9:
        o = s.update(snap(t=t, home=home, ball=(-0.3, 0.5)), {}, t)
        assert o.status.robots[1].behaviour == Behaviour.SHOOT, t
        t += DT
    o = s.update(snap(t=C.SHOOT_TIME + 0.02, home=home, ball=(-0.3, 0.5)), {}, C.SHOOT_TIME + 0.02)
    assert o.status.robots[1].behaviour != Behaviour.SHOOT
