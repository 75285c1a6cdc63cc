"""The simulator core against the differential-drive model, the RF table and the rules."""
from __future__ import annotations

import math

import pytest

from soccer_msgs_py import rf_protocol
from soccer_msgs_py.geometry import BALL, COVER, FIELD
from soccer_msgs_py.types import Command
from soccer_sim.world import SimConfig, SimWorld
from soccer_strategy.movement import hold_line, way_for

CFG = SimConfig(seed=1, opponent='idle', kickoff_jitter=0.0)
V = CFG.top_speed


def drive(w: SimWorld, robot: int, way: int, power: int, seconds: float, period: float = 0.025):
    """Sends (way, power) every `period` as the RF bridge does, stepping the world meanwhile."""
    n = int(round(seconds / period))
    for _ in range(n):
        w.receive_frame(robot, way, power)
        w.step(period)


def lone_robot(x=-0.5, y=0.3, th=0.0) -> SimWorld:
    """Robot 0 alone in a clear spot: the others and the ball are far away."""
    w = SimWorld(CFG)
    w.place_robot('home', 0, x, y, th)
    for i, (px, py) in ((1, (0.45, 0.5)), (2, (0.45, -0.5))):  # park the others far away
        w.place_robot('home', i, px, py, 0.0)
    return w


@pytest.mark.parametrize('power', [10, 5])
def test_way8_drives_straight_at_power_fraction_of_top_speed(power):
    w = lone_robot(-0.7, 0.45)
    drive(w, 0, 8, power, 0.6)          # six motor time constants: at speed
    p0 = w.home_poses()[0]
    drive(w, 0, 8, power, 0.4)
    p1 = w.home_poses()[0]
    speed = math.hypot(p1.x - p0.x, p1.y - p0.y) / 0.4
    assert speed == pytest.approx(V * power / 10, rel=0.01)
    assert abs(p1.y - 0.45) < 1e-6 and abs(p1.theta) < 1e-6   # straight along +x
    assert p1.x > p0.x


def test_way2_drives_backward():
    w = lone_robot(0.0, 0.45)
    drive(w, 0, 2, 10, 0.5)
    p = w.home_poses()[0]
    assert p.x < -0.2 and abs(p.y - 0.45) < 1e-6


def test_way4_turns_left_on_the_spot():
    w = lone_robot()
    drive(w, 0, 4, 10, 0.5)
    th0 = w.home_poses()[0].theta
    # The yaw rate of wheels at -V and +V on a track b is 2V/b; count it over 0.1 s.
    turned = 0.0
    prev = th0
    for _ in range(4):
        drive(w, 0, 4, 10, 0.025)
        th = w.home_poses()[0].theta
        turned += (th - prev + math.pi) % (2 * math.pi) - math.pi
        prev = th
    assert turned == pytest.approx(2 * V / CFG.track * 0.1, rel=0.01)
    p = w.home_poses()[0]
    assert math.hypot(p.x + 0.5, p.y - 0.3) < 1e-3   # did not leave its spot


def test_way7_curves_left_on_the_radius_of_its_wheel_speeds():
    w = lone_robot(-0.5, 0.0, 0.0)
    drive(w, 0, 7, 5, 0.6)
    # Way 7: left wheel at power 5, right full: v = 0.75 V, yaw rate 0.5 V / b, radius v / rate.
    vl, vr = 0.5 * V, V
    radius = (vl + vr) / 2 / ((vr - vl) / CFG.track)
    p = w.home_poses()[0]
    centre = (p.x - radius * math.sin(p.theta), p.y + radius * math.cos(p.theta))  # on its left
    fwd, side, rate = w.robot_velocity('home', 0)
    assert rate == pytest.approx((vr - vl) / CFG.track, rel=0.01)
    assert fwd == pytest.approx((vl + vr) / 2, rel=0.01)
    assert abs(side) <= abs(fwd * rate) * CFG.physics_dt  # moving along the arc's chord
    for _ in range(20):
        drive(w, 0, 7, 5, 0.025)
        q = w.home_poses()[0]
        assert math.hypot(q.x - centre[0], q.y - centre[1]) == pytest.approx(radius, abs=0.002)


def test_timeout_stops_the_robot_100ms_after_its_last_good_frame():
    w = lone_robot(-0.7, 0.45)
    w.receive_frame(0, 8, 10)
    w.step(0.05)
    w.receive_frame(1, 8, 10)          # a frame for another robot does not restart robot 0
    w.step(0.045)
    assert w.command_active(0)
    w.step(0.01)
    assert not w.command_active(0)
    w.step(1.0)
    p = w.home_poses()[0]
    assert abs(w.robot_velocity('home', 0)[0]) < 1e-3 * V
    # First-order motor driven for T = 0.1 s then released: it travels exactly V * T.
    assert p.x + 0.7 == pytest.approx(V * rf_protocol.TIMEOUT_S, rel=0.03)


def test_way5_stops_and_bad_frames_are_refused():
    w = lone_robot()
    drive(w, 0, 8, 10, 0.3)
    drive(w, 0, 5, 10, 1.0)             # ten motor time constants
    assert abs(w.robot_velocity('home', 0)[0]) < 1e-3
    with pytest.raises(ValueError):
        w.receive_frame(0, 5, 11)
    with pytest.raises(ValueError):
        w.receive_frame(3, 8, 10)


def test_robot_stays_inside_the_walls():
    w = lone_robot(0.0, 0.45, math.pi / 2)
    drive(w, 0, 8, 10, 1.5)
    p = w.home_poses()[0]
    # A discrete step may overlap the wall by at most one step's travel.
    assert p.y <= FIELD.half_width - CFG.cover.body_size / 2 + V * CFG.physics_dt


def test_ball_bounces_off_a_wall_and_slows_by_rolling_friction():
    w = SimWorld(CFG)
    w.place_ball(0.5, 0.3, 0.0, 1.0)
    y_wall = FIELD.half_width - BALL.radius
    decel = CFG.ball_rolling_decel
    t_hit = (1.0 - math.sqrt(1.0 - 2 * decel * (y_wall - 0.3))) / decel
    v_hit = 1.0 - CFG.ball_rolling_decel * t_hit
    w.step(0.5)
    vx, vy = w.ball_velocity
    # Bounced back with the wall's restitution, then rolling friction for the rest of 0.5 s.
    expected = CFG.ball_elasticity * v_hit - CFG.ball_rolling_decel * (0.5 - t_hit)
    assert vy < 0 and -vy == pytest.approx(expected, rel=0.05)
    assert abs(vx) < 1e-6
    assert w.ball_position[1] < y_wall
    w.step(5.0)
    assert w.ball_velocity == (0.0, 0.0)   # rolled to a stop


def test_ball_bounces_off_a_robot():
    w = SimWorld(CFG)
    w.place_robot('home', 0, 0.3, 0.4, 0.0)
    w.place_ball(0.0, 0.4, 1.0, 0.0)
    w.step(0.5)
    assert w.ball_velocity[0] < -0.1 and w.ball_position[0] < 0.25


def run_into_goal(w: SimWorld, x: float, vx: float) -> None:
    w.place_ball(x, 0.12, vx, 0.0)


def test_a_goal_counts_once_and_the_ball_returns_to_the_centre():
    w = SimWorld(CFG)
    robots = w.home_poses() + w.opponent_poses()
    run_into_goal(w, 0.7, 1.0)
    w.step(0.5)
    assert w.score == (1, 0)
    assert len(w.goals) == 1 and w.goals[0]['team'] == 'home'
    t_goal = w.goals[0]['time']
    assert 0.0 < t_goal < 0.5
    w.step(CFG.restart_delay - (0.5 - t_goal) - 0.02)
    assert math.hypot(*w.ball_position) > 0.3           # not back before the delay
    w.step(0.05)
    assert w.ball_position == pytest.approx((0.0, 0.0), abs=1e-9)
    w.step(2.0)
    assert w.score == (1, 0) and len(w.goals) == 1
    # The robots stayed where they were.
    for a, b in zip(robots, w.home_poses() + w.opponent_poses()):
        assert (a.x, a.y) == pytest.approx((b.x, b.y), abs=1e-6)


def test_a_goal_in_the_home_goal_counts_for_the_opponent():
    w = SimWorld(CFG)
    run_into_goal(w, -0.5, -1.0)
    w.step(1.0)
    assert w.score == (0, 1) and w.goals[0]['team'] == 'opponent'


def test_ball_on_the_goal_line_is_not_a_goal():
    w = SimWorld(CFG)
    w.place_ball(FIELD.half_length, 0.12)  # half in the mouth: not wholly inside
    w.step(1.0)
    assert w.score == (0, 0)


def test_substeps_do_not_depend_on_how_time_is_cut():
    a, b = SimWorld(SimConfig(seed=3)), SimWorld(SimConfig(seed=3))
    for _ in range(100):
        a.step(0.04)
    for _ in range(1000):
        b.step(0.004)
    assert a.time == b.time == pytest.approx(4.0)
    assert a.ground_truth() == b.ground_truth()


def test_same_seed_same_run_other_seed_other_run():
    def run(seed):
        w = SimWorld(SimConfig(seed=seed, opponent='chasers'))
        for i in range(250):
            w.receive_frame(i % 3, 8, 6)
            w.step(0.04)
        return w.ground_truth()
    assert run(7) == run(7)
    assert run(7) != run(8)


def test_kickoff_formation():
    w = SimWorld(SimConfig(seed=2))
    g = w.ground_truth()
    assert g.ball.x == 0.0 and g.ball.y == 0.0
    assert all(p.x < -0.2 for p in g.home) and all(x > 0.2 for x, _ in g.opponents)
    assert g.stamp == 0.0


def test_chaser_keeper_tracks_the_ball_on_its_goal_line():
    w = SimWorld(SimConfig(seed=1, opponent='chasers', kickoff_jitter=0.0))
    for by in (0.12, -0.1):
        for _ in range(300):
            w.place_ball(0.5, by)      # hold the ball still; the keeper follows its y
            w.step(0.01)
        keeper = w.opponent_poses()[0]
        assert keeper.y == pytest.approx(by, abs=0.01)
        assert keeper.x > FIELD.half_length - 0.1


def test_chasers_push_the_ball_into_the_home_goal():
    w = SimWorld(SimConfig(seed=1, opponent='chasers'))
    for i in range(3):                  # the home team stands aside by the wall
        w.place_robot('home', i, -0.3 + 0.3 * i, 0.62, 0.0)
    w.step(30.0)
    assert w.score[1] >= 2 and w.score[0] == 0
    assert all(g['team'] == 'opponent' for g in w.goals)


def test_idle_opponents_do_not_move():
    w = SimWorld(SimConfig(seed=1, opponent='idle'))
    before = w.opponent_poses()
    w.step(5.0)
    assert w.opponent_poses() == before


def test_bad_config_is_refused():
    with pytest.raises(ValueError):
        SimConfig(opponent='robots')
    with pytest.raises(ValueError):
        SimConfig(top_speed=0.0)


# --- free ball (SimConfig.free_ball_after) ------------------------------------------------------
def pin_ball(w: SimWorld, x: float, y: float) -> None:
    """The ball at rest at (x, y), every robot parked far from it and from the spots."""
    for team in ('home', 'opponent'):
        for i in range(3):
            w.place_robot(team, i, -0.1 + 0.1 * i, (0.62 if team == 'home' else -0.62), 0.0)
    w.place_ball(x, y)


def test_a_ball_that_stays_put_is_put_on_its_quarters_free_ball_spot():
    w = SimWorld(CFG)                       # idle opponents: nobody moves
    pin_ball(w, 0.80, -0.60)                # their corner, lower side
    w.step(CFG.free_ball_after - 0.1)
    assert w.ball_position == pytest.approx((0.80, -0.60), abs=1e-6) and not w.free_balls
    w.step(0.2)
    spot = (FIELD.half_length / 2, -FIELD.half_width / 2)
    assert w.ball_position == pytest.approx(spot, abs=1e-6)
    assert len(w.free_balls) == 1
    assert w.free_balls[0]['from'] == pytest.approx((0.80, -0.60), abs=1e-6)
    assert w.free_balls[0]['time'] == pytest.approx(CFG.free_ball_after, abs=0.01)
    assert w.score == (0, 0)
    # Its count starts again from the spot.
    w.step(CFG.free_ball_after - 0.3)
    assert len(w.free_balls) == 1


def test_a_ball_that_moves_is_never_a_free_ball():
    w = SimWorld(CFG)
    pin_ball(w, 0.0, 0.0)
    for k in range(30):                      # nudged by 6 cm every second for 30 s
        x, y = w.ball_position
        w.place_ball(x + (0.06 if k % 2 == 0 else -0.06), y)
        w.step(1.0)
    assert not w.free_balls


def test_the_free_ball_avoids_a_spot_a_robot_stands_on():
    w = SimWorld(CFG)
    pin_ball(w, -0.80, 0.60)                 # our corner, upper side
    w.place_robot('opponent', 0, -FIELD.half_length / 2, FIELD.half_width / 2, 0.0)
    w.step(CFG.free_ball_after + 0.1)
    # The other spot in the same half.
    spot = (-FIELD.half_length / 2, -FIELD.half_width / 2)
    assert w.ball_position == pytest.approx(spot, abs=1e-6)


def test_free_ball_can_be_turned_off_and_is_checked():
    w = SimWorld(SimConfig(seed=1, opponent='idle', kickoff_jitter=0.0, free_ball_after=0.0))
    pin_ball(w, 0.80, -0.60)
    w.step(30.0)
    assert w.ball_position == pytest.approx((0.80, -0.60), abs=1e-6) and not w.free_balls
    with pytest.raises(ValueError):
        SimConfig(free_ball_after=-1.0)


def wall_shove(heading_deg: float, steer: bool, opp_power: int = 6, seconds: float = 3.0) -> float:
    """A ball against the +y side wall between our robot 1 (its -x side) and their robot 1
    (its +x side, driving at it at `opp_power`), both robots against the wall; ours at
    power 10 from `heading_deg` (+: into the wall), held parallel to the wall when `steer`
    (the strategy's shove steering, movement.way_for with SHOVE). The ball's speed
    along the wall (m/s, + toward their side)."""
    w = SimWorld(SimConfig(seed=1, opponent='radio', kickoff_jitter=0.0, free_ball_after=0.0))
    br, rr = BALL.radius, COVER.body_size / 2.0
    by = FIELD.half_width - br - 0.0005
    ry = FIELD.half_width - rr - 0.0005
    w.place_ball(0.0, by)
    w.place_robot('home', 1, -(br + rr + 0.001), ry, math.radians(heading_deg))
    w.place_robot('opponent', 1, br + rr + 0.001, ry, math.pi)
    for team, sx in (('home', -1.0), ('opponent', 1.0)):
        w.place_robot(team, 0, sx * 0.8, 0.0, 0.0)
        w.place_robot(team, 2, sx * 0.5, -0.5, 0.0)
    x0, t = w.ball_position[0], 0.0
    while t < seconds - 1e-9:
        cmd = way_for(w.home_poses()[1].theta, 0.0, False, shove=True) if steer \
            else Command(8, 10)
        w.receive_frame(1, cmd.way, cmd.power)
        w.receive_frame(1, 8, opp_power, 'opponent')
        w.step(0.04)
        t += 0.04
    return (w.ball_position[0] - x0) / seconds


def test_a_wall_ball_is_shoved_along_the_wall_only_by_a_robot_parallel_to_it():
    """Why the strategy's WALL_SHOVE holds its robot parallel to the wall: the robots cannot
    slip sideways, so one driving 10 deg into the wall spends its push on the wall. Against a
    60 %-speed opponent, parallel and steered: well over the stuck meter's 2.5 cm/s; angled:
    under it. Against an equal opponent nothing moves it."""
    parallel = wall_shove(0.0, steer=True)
    assert parallel > 0.10
    assert wall_shove(10.0, steer=True) > 0.10               # steered back parallel
    assert abs(wall_shove(10.0, steer=False)) < 0.025       # held 10 deg into the wall
    assert abs(wall_shove(0.0, steer=True, opp_power=10)) < 0.025


def post_press(assist: bool, pushers: int, seconds: float = 8.0) -> float:
    """A ball on our end wall 5 cm beyond the +y post, between our keeper (its goal-mouth
    side, both against the wall, facing +y) and `pushers` opponents in a row (the other side,
    facing -y, at 60 % power); the keeper at power 10 held parallel to the wall (the
    strategy's press, movement.hold_line), with `assist` a team-mate at its back
    doing the same (KEEPER_ASSIST). The ball's travel along the wall (m, + away from the
    goal)."""
    w = SimWorld(SimConfig(seed=1, opponent='radio', kickoff_jitter=0.0, free_ball_after=0.0))
    br, rr = BALL.radius, COVER.body_size / 2.0
    gx = -FIELD.half_length
    bx, by = gx + br + 0.0005, FIELD.goal_width / 2.0 + 0.05
    x = gx + rr + 0.0005                          # a robot's centre touching the end wall
    contact = math.sqrt((br + rr + 0.001) ** 2 - (x - bx) ** 2)
    w.place_ball(bx, by)
    w.place_robot('home', 0, x, by - contact, math.pi / 2)
    if assist:
        w.place_robot('home', 1, x, by - contact - 2 * rr - 0.002, math.pi / 2)
    else:
        w.place_robot('home', 1, 0.3, 0.3, 0.0)
    w.place_robot('home', 2, 0.3, -0.3, 0.0)
    w.place_robot('opponent', 0, 0.8, 0.0, 0.0)
    for k in (1, 2):
        if k <= pushers:
            w.place_robot('opponent', k, x, by + contact + (k - 1) * (2 * rr + 0.002), -math.pi / 2)
        else:
            w.place_robot('opponent', k, 0.5, -0.5, 0.0)
    y0, t = w.ball_position[1], 0.0
    ours = (0, 1) if assist else (0,)
    while t < seconds - 1e-9:
        for i in ours:
            cmd = hold_line(w.home_poses()[i].theta, math.pi / 2)
            w.receive_frame(i, cmd.way, cmd.power)
        for k in range(1, pushers + 1):
            w.receive_frame(k, 8, 6, 'opponent')
        w.step(0.04)
        t += 0.04
    assert not w.goals
    return w.ball_position[1] - y0


def test_two_pushers_in_a_row_outpush_a_keeper_alone_but_not_one_with_a_mate_behind_it():
    """Why KEEPER_ASSIST: a keeper at full power holds one 60 % pusher at the post, but two
    in a row (1.2 robots' push against 1) drive it and the ball toward the mouth; a team-mate
    pushing the keeper's back turns that round."""
    assert post_press(assist=False, pushers=1) > 0.10
    assert post_press(assist=False, pushers=2) < -0.03
    assert post_press(assist=True, pushers=2) > 0.10
