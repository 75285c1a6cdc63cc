"""World model (5.4), regions (Figure 5.26 as defined) and movement (4.3.2) of the strategy."""
from __future__ import annotations

import math
import random

import pytest

from soccer_msgs_py import rf_protocol
from soccer_msgs_py.geometry import FIELD, GRID, normalize_angle
from soccer_msgs_py.types import Ball, Command, RobotPose, WorldSnapshot
from soccer_strategy import constants as C
from soccer_strategy import regions as R
from soccer_strategy.movement import (
    arc_power,
    fast_power,
    power_for_angle,
    run_fast,
    steer_point,
    turn_on_spot,
    way_for,
)
from soccer_strategy.world_model import BallTracker, Line, WorldTracker, intersection

D = math.radians


def snap(t=0.0, home=None, opponents=(), ball=(0.3, 0.2)):
    home = home or [(-0.8, 0.0, math.pi / 2), (-0.2, -0.3, 0.0), (-0.2, 0.3, 0.0)]
    return WorldSnapshot(stamp=t, home=tuple(RobotPose(*h) if h else RobotPose() for h in home),
                         opponents=tuple(opponents), ball=Ball(*ball) if ball else Ball())


# --- lines (5.4.2) ---------------------------------------------------------------------------
def test_line_through_and_intersection_against_brute_force():
    rng = random.Random(4)
    for _ in range(200):
        p, q, r, s = [(rng.uniform(-1, 1), rng.uniform(-1, 1)) for _ in range(4)]
        l1, l2 = Line.through(p, q), Line.through(r, s)
        assert l1.distance(p) < 1e-9 and l1.distance(q) < 1e-9
        x = intersection(l1, l2)
        # Independent: solve p + t(q-p) = r + u(s-r) by Cramer's rule.
        a, b = q[0] - p[0], -(s[0] - r[0])
        c, d = q[1] - p[1], -(s[1] - r[1])
        det = a * d - b * c
        if abs(det) < 1e-6:
            continue
        t = ((r[0] - p[0]) * d - b * (r[1] - p[1])) / det
        expect = (p[0] + t * a, p[1] + t * c)
        assert x == pytest.approx(expect, abs=1e-6)


def test_parallel_lines_do_not_meet():
    assert intersection(Line.through((0, 0), (1, 1)), Line.through((0, 1), (1, 2))) is None


# --- ball structure (Figure 5.30) ------------------------------------------------------------
def test_ball_velocity_prediction_and_direction():
    bt = BallTracker()
    v = (0.3, -0.1)
    for k in range(20):
        t = k * 0.04
        st = bt.update(t, (-0.2 + v[0] * t, 0.1 + v[1] * t))
    assert st.velocity == pytest.approx(v, abs=1e-6)
    assert st.angle == pytest.approx(math.atan2(v[1], v[0]))
    assert st.predicted == pytest.approx((st.centre[0] + v[0], st.centre[1] + v[1]))
    assert st.line is not None and st.line.distance((-0.2, 0.1)) < 1e-6
    assert not st.stuck


def test_ball_stuck_after_two_seconds_not_before():
    bt = BallTracker()
    t = 0.0
    while t < C.BALL_STUCK_TIME - 0.05:
        assert not bt.update(t, (0.5, 0.5)).stuck
        t += 0.04
    t = C.BALL_STUCK_TIME + 0.01
    assert bt.update(t, (0.5, 0.5)).stuck
    # It moves: no longer stuck.
    assert not bt.update(t + 0.04, (0.55, 0.5)).stuck


def test_lost_ball_is_inactive_and_forgets_motion():
    bt = BallTracker()
    bt.update(0.0, (0.0, 0.0))
    assert not bt.update(0.04, None).active
    st = bt.update(0.08, (0.3, 0.0))
    assert st.speed == 0.0  # no velocity from before the loss


def test_robot_structure_angles_cell_region():
    wt = WorldTracker()
    m = wt.update(snap(home=[(-0.5, 0.2, 0.0), None, (0.4, -0.3, math.pi)], ball=(0.0, 0.2)))
    r0 = m.robots[0]
    assert r0.active and r0.cell == GRID.cell_of(-0.5, 0.2) and r0.region == R.HOME_UP
    assert r0.ball_angle == pytest.approx(0.0)                      # ball straight ahead
    assert r0.goal_angle == pytest.approx(-math.atan2(-0.2, 1.4))    # heading minus goal bearing
    assert not m.robots[1].active
    from soccer_msgs_py.geometry import normalize_angle
    assert m.robots[2].ball_angle == pytest.approx(normalize_angle(math.pi - math.atan2(0.5, -0.4)))


def test_opponent_keeper_is_the_one_nearest_their_goal():
    m = WorldTracker().update(snap(opponents=[(0.2, 0.0), (0.8, 0.15), (0.5, -0.4)]))
    assert m.opponent_keeper == (0.8, 0.15)


# --- regions ---------------------------------------------------------------------------------
def test_every_point_of_the_field_has_one_of_nine_regions_and_all_nine_exist():
    seen = set()
    for i in range(-100, 101):
        for j in range(-80, 81):
            x, y = i * (FIELD.half_length + FIELD.goal_depth) / 100, j * FIELD.half_width / 80
            if abs(x) > FIELD.half_length and abs(y) >= FIELD.goal_width / 2:
                continue  # behind the end walls: not on the field
            seen.add(R.region_of(x, y))
    assert seen == set(R.ALL)


@pytest.mark.parametrize('x,y,region', [
    (-0.95, 0.0, R.GOAL_HOME), (0.95, 0.1, R.GOAL_OPPONENT),        # 1/2: a goal (5.3)
    (-0.4, 0.3, R.HOME_UP), (-0.4, -0.3, R.HOME_DOWN),             # 3/4: our half, Defend
    (0.4, 0.3, R.OPP_UP), (0.4, -0.3, R.OPP_DOWN),                 # 5/6: their half, Forward
    (-0.8, 0.1, R.KEEP_AREA),                                       # 7: keep area
    (-0.5, 0.68, R.WALL_HOME), (-0.87, -0.65, R.WALL_HOME),         # 8: walls/corners, ours
    (0.5, -0.68, R.WALL_OPPONENT), (0.87, 0.5, R.WALL_OPPONENT),    # 9: walls/corners, theirs
    (0.87, 0.0, R.OPP_UP),                                          # in front of their goal
])
def test_region_examples(x, y, region):
    assert R.region_of(x, y) == region


def test_up_regions_are_positive_y_and_halves_split_at_centre_line():
    for x in (-0.5, -0.05, 0.05, 0.5):
        for y in (0.05, 0.4):
            assert R.region_of(x, y) in ((R.HOME_UP,) if x < 0 else (R.OPP_UP,))
            assert R.region_of(x, -y) in ((R.HOME_DOWN,) if x < 0 else (R.OPP_DOWN,))


def test_ascii_map_has_all_regions():
    art = R.REGIONS.ascii()
    assert set(art.replace('\n', '').replace(' ', '')) == {str(r) for r in R.ALL}


# --- movement (4.3.2) ------------------------------------------------------------------------
@pytest.fixture
def thesis_steering(monkeypatch):
    """4.3.2 as written: no arcs near the ball, walls or robots."""
    monkeypatch.setattr(C, 'ARC_STEERING', False)


def test_forward_and_backward_at_full_power():
    assert way_for(0.0, D(10), fast=False) == Command(8, 10)
    assert way_for(0.0, D(-14), fast=True) == Command(8, 10)
    assert way_for(0.0, D(170), fast=False) == Command(2, 10)
    assert way_for(D(90), D(-95), fast=True) == Command(2, 10)   # 175 deg behind


def test_turning_side_and_power_figure_4_14(thesis_steering):
    # 90..120 deg gives power 4 (the text's example), on the spot when not running fast.
    assert way_for(0.0, D(100), fast=False) == Command(4, 4)     # target on the left
    assert way_for(0.0, D(-100), fast=False) == Command(6, 4)    # on the right
    assert power_for_angle(D(20)) < power_for_angle(D(100))      # "like a linear equation"
    # Power never decreases with the angle.
    powers = [power_for_angle(D(a)) for a in range(15, 166)]
    assert powers == sorted(powers)


def test_run_fast_uses_7_and_9_with_power_the_other_way_round(thesis_steering):
    c = way_for(0.0, D(40), fast=True)
    assert c.way == 7 and c.power == 10 - power_for_angle(D(40))
    c = way_for(0.0, D(-40), fast=True)
    assert c.way == 9
    # A sharper turn gives a lower 7/9 power (a tighter curve), unlike 4/6.
    assert fast_power(D(70)) <= fast_power(D(20))


def drive(target: tuple[float, float], steps: int = 400, dt: float = 0.01,
          top: float = 0.6, track: float = 0.08) -> tuple[float, int, int]:
    """A differential-drive robot at the origin facing +x, steered by way_for (not fast)
    every dt toward `target`: (time to within 3 cm or None, turns on the spot, commands)."""
    x = y = h = 0.0
    spins = 0
    for k in range(steps):
        if math.hypot(target[0] - x, target[1] - y) < 0.03:
            return k * dt, spins, k
        cmd = way_for(h, math.atan2(target[1] - y, target[0] - x), fast=False)
        spins += cmd.way in (4, 6)
        scale = top / rf_protocol.MAX_POWER
        left, right = (v * scale for v in rf_protocol.wheels(cmd.way, cmd.power))
        v, w = (left + right) / 2.0, (right - left) / track
        x, y, h = x + v * math.cos(h) * dt, y + v * math.sin(h) * dt, h + w * dt
    return math.inf, spins, steps


@pytest.mark.parametrize('angle', [25, 40, 55, -25, -40, -55])
def test_arc_steering_reaches_a_target_off_the_heading_without_stopping(angle, monkeypatch):
    target = (0.4 * math.cos(D(angle)), 0.4 * math.sin(D(angle)))
    monkeypatch.setattr(C, 'ARC_STEERING', True)
    t_arc, spins_arc, _ = drive(target)
    monkeypatch.setattr(C, 'ARC_STEERING', False)
    t_thesis, spins_thesis, _ = drive(target)
    assert spins_arc == 0 and spins_thesis > 0
    assert t_arc < t_thesis < math.inf


def test_arc_power_falls_from_straight_on_to_a_pivot(monkeypatch):
    monkeypatch.setattr(C, 'ARC_STEERING', True)
    assert arc_power(C.FORWARD_ANGLE) == C.FULL_POWER
    assert arc_power(C.ARC_MAX_ANGLE) == 0
    powers = [arc_power(D(a)) for a in range(15, 61)]
    assert powers == sorted(powers, reverse=True)
    # The sign picks the side: 7 (left wheel slow) turns left, 9 right.
    assert way_for(0.0, D(40), fast=False).way == 7
    assert way_for(0.0, D(-40), fast=False).way == 9
    assert way_for(0.0, D(80), fast=False).way == 4   # beyond the arcs: on the spot


def test_run_fast_switch_off_near_ball_wall_and_robots():
    wt = WorldTracker()
    free = wt.update(snap(home=[(-0.8, 0, 0), (-0.2, -0.3, 0), (-0.2, 0.3, 0)], ball=(0.5, 0.0)))
    assert run_fast(free.robots[1], free)
    near_ball = WorldTracker().update(snap(ball=(-0.1, -0.3)))
    assert not run_fast(near_ball.robots[1], near_ball)
    wall = WorldTracker().update(
        snap(home=[(-0.8, 0, 0), (-0.2, -0.64, 0), (-0.2, 0.3, 0)], ball=(0.5, 0))
    )
    assert not run_fast(wall.robots[1], wall)
    opp = WorldTracker().update(snap(opponents=[(-0.1, -0.25)], ball=(0.5, 0)))
    assert not run_fast(opp.robots[1], opp)


def test_do_angle_turns_toward_target_and_stops_when_aligned():
    assert turn_on_spot(0.0, D(60)).way == 4
    assert turn_on_spot(0.0, D(-60)).way == 6
    assert turn_on_spot(0.0, D(5)) == Command(5, 0)


def test_steer_point_follows_path_only_when_it_ends_at_goal():
    wt = WorldTracker()
    m = wt.update(snap(home=[(-0.8, 0, 0), (0.0, 0.0, 0.0), (-0.2, 0.3, 0)]))
    r = m.robots[1]
    path = [(0.0, 0.0), (0.045, 0.0), (0.09, 0.045), (0.135, 0.09), (0.2, 0.2)]
    assert steer_point(r, path, (0.2, 0.2)) == (0.09, 0.045)   # first point >= lookahead
    assert steer_point(r, path, (-0.5, 0.5)) == (-0.5, 0.5)    # an old path: straight to goal
    assert steer_point(r, [], (0.3, 0.0)) == (0.3, 0.0)


def test_poses_lead_by_the_latency_from_the_tracking_filter():
    """Our robots are predicted `lead` ahead by their alpha-beta filters (in place of the
    two-image extrapolation): on a constant-velocity track, exactly where they will be."""
    wt = WorldTracker(lead=0.08)
    m = None
    for k in range(20):
        t = 0.04 * k
        m = wt.update(snap(t=t, home=[(-0.8, 0, 0), (0.5 * t, -0.25 * t, 0.1 + 2.0 * t),
                                      (-0.2, 0.3, 0)]))
    r = m.robots[1]
    t = 0.04 * 19 + 0.08
    # 0.5 m/s along x, -0.25 m/s along y, 2 rad/s: 80 ms further on.
    assert r.centre == pytest.approx((0.5 * t, -0.25 * t), abs=1e-3)
    assert r.heading == pytest.approx(normalize_angle(0.1 + 2.0 * t), abs=1e-3)
    assert m.robots[0].centre == pytest.approx((-0.8, 0.0))   # standing still stays put
    # No lead: the poses as seen.
    wt = WorldTracker(lead=0.0)
    wt.update(snap(t=0.0, home=[(-0.8, 0, 0), (0.0, 0.0, 0.1), (-0.2, 0.3, 0)]))
    m = wt.update(snap(t=0.04, home=[(-0.8, 0, 0), (0.02, -0.01, 0.18), (-0.2, 0.3, 0)]))
    assert m.robots[1].centre == pytest.approx((0.02, -0.01))
    assert m.robots[1].heading == pytest.approx(0.18)


def test_the_ball_velocity_comes_from_its_tracking_filter():
    bt = BallTracker()
    s = None
    for k in range(15):
        t = 0.04 * k
        s = bt.update(t, (0.4 - 0.3 * t, 0.1 + 0.2 * t))
    assert s.velocity == pytest.approx((-0.3, 0.2), abs=2e-3)
    assert s.line is not None and s.line.distance((0.4, 0.1)) < 1e-3


def test_lead_is_dropped_after_a_robot_was_lost():
    wt = WorldTracker(lead=0.08)
    wt.update(snap(t=0.0, home=[(-0.8, 0, 0), (0.0, 0.0, 0.0), (-0.2, 0.3, 0)]))
    wt.update(snap(t=0.04, home=[(-0.8, 0, 0), None, (-0.2, 0.3, 0)]))
    m = wt.update(snap(t=0.08, home=[(-0.8, 0, 0), (0.3, 0.0, 0.0), (-0.2, 0.3, 0)]))
    assert m.robots[1].centre == pytest.approx((0.3, 0.0))   # no velocity across the loss
