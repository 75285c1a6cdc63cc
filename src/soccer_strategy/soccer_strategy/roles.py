"""Level 2: the nine roles of thesis 5.2.2 and the role manager (Figure 5.10).

Each role is a function of (robot, world, memory) giving the behaviour Request for this image;
`memory` is the role's own scratch dict, cleared when the role changes (waiting points, stages).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import StrEnum

from soccer_msgs_py.geometry import FIELD, normalize_angle

from . import behaviours as B
from . import constants as C
from .behaviours import Behaviour, Face
from .movement import wall_distance
from .world_model import (
    ENEMY_GOAL,
    HOME_GOAL,
    Line,
    Point,
    RobotModel,
    WorldModel,
    angle_to,
    dist,
    intersection,
    unit,
    unit_to,
)


class Role(StrEnum):
    """The nine roles of 5.2.2; the values go out on /strategy/status."""
    FORWARD = 'Forward'
    DEFEND = 'Defend'
    KEEPER = 'Keeper'
    TAKE_CORNER = 'TakeCorner'
    FORMATION = 'Formation'
    TAKE_ENEMY = 'TakeEnemy'
    WAIT_BALL = 'WaitBall'
    WAIT_SHOOT = 'WaitShoot'
    WAIT = 'Wait'


ROLE_LOCK: dict[Role, float] = {
    Role.FORWARD: C.FORWARD_ROLE_TIME, Role.WAIT: C.WAIT_ROLE_TIME, Role.DEFEND: C.ROLE_TIME,
    Role.KEEPER: C.ROLE_TIME, Role.TAKE_CORNER: C.ROLE_TIME, Role.FORMATION: C.ROLE_TIME,
    Role.TAKE_ENEMY: C.ROLE_TIME, Role.WAIT_BALL: C.ROLE_TIME, Role.WAIT_SHOOT: C.ROLE_TIME,
}

Memory = dict


# --- small geometry helpers ------------------------------------------------------------------
def clamp_inside(p: Point, margin: float = C.CORNER_WALL_MARGIN) -> Point:
    hl, hw = FIELD.half_length - margin, FIELD.half_width - margin
    return (min(max(p[0], -hl), hl), min(max(p[1], -hw), hw))


def faces(robot: RobotModel, p: Point, tol: float) -> bool:
    return abs(robot.relative(p)) < tol


# --- subroutines -----------------------------------------------------------------------------
def take_score_aim(world: WorldModel) -> Point:
    """Take Score (5.2.2.2): of G1, G2, G3 in the enemy goal, the one farthest from their keeper."""
    gx = FIELD.opponent_goal_x
    aims = [(gx, -C.GOAL_AIM_OFFSET), (gx, 0.0), (gx, C.GOAL_AIM_OFFSET)]
    keeper = world.opponent_keeper
    if keeper is None or dist(keeper, ENEMY_GOAL) > 0.35:
        return aims[1]
    return max(aims, key=lambda a: abs(a[1] - keeper[1]))


def behind_ball(ball: Point, toward: Point, d: float = C.BEHIND_BALL) -> Point:
    """The point d behind the ball on the line from `toward` through it."""
    u = unit_to(ball, toward)
    return clamp_inside((ball[0] - d * u[0], ball[1] - d * u[1]))


def approach_point(robot: RobotModel, ball: Point, behind: Point, toward: Point) -> Point:
    """Where to go first so as not to push the ball the wrong way on the way behind it:
    a point beside the ball when the robot is on the ball's far side (ours)."""
    u = unit_to(ball, toward)
    rel = (robot.centre[0] - ball[0], robot.centre[1] - ball[1])
    if rel[0] * u[0] + rel[1] * u[1] < -0.03:
        return behind  # already behind the ball
    seg = Line.through(robot.centre, behind) if dist(robot.centre, behind) > 1e-6 else None
    if seg is None or seg.distance(ball) > 0.09:
        return behind
    side = 1.0 if (-u[1]) * rel[0] + u[0] * rel[1] >= 0 else -1.0
    p = (ball[0] + side * 0.14 * -u[1] - 0.04 * u[0], ball[1] + side * 0.14 * u[0] - 0.04 * u[1])
    q = clamp_inside(p)
    if dist(q, p) > 0.02:  # the side is blocked by a wall: pass on the other side
        p = (
            ball[0] - side * 0.14 * -u[1] - 0.04 * u[0],
            ball[1] - side * 0.14 * u[0] - 0.04 * u[1],
        )
        q = clamp_inside(p)
    if dist(q, robot.centre) < 2 * C.ARRIVE_DISTANCE or dist(q, ball) < 0.09:
        return behind  # already there (or squeezed against a wall): go on behind the ball
    return q


def lead_ball(robot: RobotModel, world: WorldModel) -> Point:
    """Where a moving ball will be when the robot gets there (ours: going for where the ball
    is now, a robot runs after a ball the chasers push, never in front of it). The time is
    the robot's distance at full speed, at most BALL_LEAD_MAX; kept inside the field."""
    ball = world.ball
    if ball.line is None:
        return ball.centre
    t = min(C.BALL_LEAD_MAX, dist(robot.centre, ball.centre) / C.ROBOT_SHOOT_SPEED)
    return clamp_inside(
        (ball.centre[0] + ball.velocity[0] * t, ball.centre[1] + ball.velocity[1] * t),
        C.BALL_RADIUS,
    )


def is_behind(robot: RobotModel, ball: Point, toward: Point) -> bool:
    """The robot is in the cone behind the ball (toward `toward`), near enough to act."""
    u = unit_to(ball, toward)
    to_ball = (ball[0] - robot.centre[0], ball[1] - robot.centre[1])
    d = math.hypot(*to_ball)
    if d < 1e-6 or d > C.BEHIND_BALL + C.BEHIND_TOLERANCE * 1.5:
        return False
    cosang = (to_ball[0] * u[0] + to_ball[1] * u[1]) / d
    return cosang > math.cos(math.radians(30))


def hit_running_ball(robot: RobotModel,
                     world: WorldModel) -> tuple[bool, Point | None, float, float]:
    """Hit Running Ball (5.2.2.9): the crossing of the ball's line and the robot's line, and
    whether ball and robot (shooting now) get there within HIT_TOLERANCE of each other.
    Returns (confirmed, crossing, ball time, robot time)."""
    ball = world.ball
    if not ball.active or ball.line is None or ball.speed < C.BALL_MOVING_SPEED:
        return False, None, math.inf, math.inf
    p = intersection(ball.line, Line.from_heading(robot.centre, robot.heading))
    if p is None or not FIELD.inside(p[0], p[1]):
        return False, p, math.inf, math.inf
    # Distances ahead along the ball's and the robot's directions to the crossing.
    bx, by = ball.centre
    rx, ry = robot.centre
    h1 = (p[0] - bx) * math.cos(ball.angle) + (p[1] - by) * math.sin(ball.angle)
    h2 = (p[0] - rx) * math.cos(robot.heading) + (p[1] - ry) * math.sin(robot.heading)
    if h1 <= 0 or h2 <= 0:
        return False, p, math.inf, math.inf
    tb, tr = h1 / ball.speed, h2 / C.ROBOT_SHOOT_SPEED
    return abs(tb - tr) <= C.HIT_TOLERANCE and tb <= C.HIT_HORIZON, p, tb, tr


def ball_approaching(robot: RobotModel, world: WorldModel) -> bool:
    """Director's test for Wait Shoot (5.3): the ball, coming back (from their keeper), will
    cross the robot's front line near the robot within HIT_HORIZON."""
    ball = world.ball
    if not robot.active or ball.line is None or ball.velocity[0] >= 0:
        return False
    ok, p, tb, _ = hit_running_ball(robot, world)
    return p is not None and tb <= C.HIT_HORIZON and dist(p, robot.centre) < 0.35


def wait_ball_target(robot: RobotModel, ball: Point) -> Point:
    """Robot Wait Ball (5.2.2.8): h1 ahead of the ball in our half, h2 behind it in theirs,
    at the robot's own y; kept off the walls, the keep area and the ball. Ours: with the ball
    deep in our half (x < WAIT_COVER_X), on the line from the ball to our goal's centre."""
    if ball[0] < C.WAIT_COVER_X:
        # Ours: there the second player covers the line from the ball to our goal (the
        # chasers push along it) instead of waiting upfield for a clearance; in self-play
        # this halved the goals conceded (docs/strategy.md).
        u = unit_to(ball, HOME_GOAL)
        t = (ball[0] + C.WAIT_COVER_D * u[0], ball[1] + C.WAIT_COVER_D * u[1])
        t = (max(t[0], FIELD.home_goal_x + C.KEEPER_LINE + C.WAIT_COVER_KEEPER_GAP), t[1])
        return clamp_inside(t, 0.06)
    if ball[0] < 0:
        tx = ball[0] + C.WAIT_H1
    else:
        tx = ball[0] - C.WAIT_H2
    tx = max(tx, FIELD.home_goal_x + C.KEEP_AREA_DEPTH + 0.05)
    ty = robot.centre[1]
    t = clamp_inside((tx, ty), 0.09)
    if dist(t, ball) < C.WAIT_MIN_BALL_DISTANCE:
        side = 1.0 if t[1] >= ball[1] else -1.0
        ty2 = ball[1] + side * C.WAIT_MIN_BALL_DISTANCE
        if abs(ty2) > FIELD.half_width - 0.09:
            ty2 = ball[1] - side * C.WAIT_MIN_BALL_DISTANCE
        t = clamp_inside((t[0], ty2), 0.09)
    return t


def keeper_place(world: WorldModel) -> Point:
    """Keeper Place (5.2.2.4): on the keeper's line, between the goal centre and the ball (or
    where the ball's line crosses it when the ball comes toward our goal)."""
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    lim = FIELD.goal_width / 2.0
    ball = world.ball
    y = 0.0
    if ball.active:
        bx, by = ball.centre
        if C.KEEPER_NEAR_POST and bx < kx + C.NEAR_POST_X and abs(by) > C.KEEPER_POST_Y:
            # Ours: a ball wide of the mouth near our end wall is pushed in along the goal
            # line: the keeper stands in the mouth at the near post, closing the gap.
            return (FIELD.home_goal_x + C.KEEPER_POST_DEPTH, math.copysign(C.KEEPER_POST_Y, by))
        keeper_line = Line.through((kx, -1.0), (kx, 1.0))
        p = None
        if ball.line is not None and ball.velocity[0] < 0 and bx > kx:
            p = intersection(ball.line, keeper_line)
        if p is None:
            p = (
                intersection(Line.through(HOME_GOAL, ball.centre), keeper_line)
                if bx > kx + 0.01
                else (kx, by)
            )
        y = p[1] if p is not None else by
        if ball.pinned and shielded(ball.centre):
            # Ours: (kx, by) would be on the ball, and getting there pushes it in.
            front = bx + C.ROBOT_RADIUS + C.BALL_RADIUS + C.KEEPER_SHIELD_GAP
            return (max(kx, front), min(max(y, -lim), lim))
    return (kx, min(max(y, -lim), lim))


def shielded(ball: Point) -> bool:
    """Ours (KEEPER_SHIELD): a ball on or behind the keeper's line in the mouth, off the posts
    (Keeper Place's near post holds those). Lying there (pinned), the keeper stands in front
    of it rather than on its line (through the ball), and does not press it when it is
    behind its body."""
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    return C.KEEPER_SHIELD and ball[0] <= kx + 0.01 and abs(ball[1]) <= C.KEEPER_POST_Y


# --- the roles -------------------------------------------------------------------------------
def role_forward(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.2, Figure 5.12: behind the ball toward the emptiest part of the goal, face, shoot."""
    ball = world.ball.centre
    aim = take_score_aim(world)
    d = dist(robot.centre, ball)
    if C.PUSH_THROUGH and world.ball.pinned and d < C.PUSH_REACH:
        shove = push_through(robot, world, unit_to(ball, aim))
        if shove is not None:
            return shove
    # Panic shoot: the ball is between the robot and the goal, just in front of it.
    if (
        d < C.PANIC_RANGE
        and faces(robot, ball, C.PANIC_ALIGN)
        and robot.centre[0] < ball[0]
        and abs(normalize_angle(angle_to(robot.centre, ball) - angle_to(robot.centre, aim)))
        < C.PANIC_ALIGN
    ):
        return B.Request(Behaviour.SHOOT)
    behind = behind_ball(ball, aim)
    if is_behind(robot, ball, aim) or dist(robot.centre, behind) < C.BEHIND_TOLERANCE:
        if d < C.SHOOT_RANGE and faces(robot, ball, C.SHOOT_ALIGN):
            return B.Request(Behaviour.SHOOT)
        return B.Request(Behaviour.DO_ANGLE, face=Face.BALL)
    lead = lead_ball(robot, world)
    target = approach_point(robot, lead, behind_ball(lead, aim), aim)
    return B.Request(Behaviour.GO_TO, target=target)


def drive_through(ball: Point, aim: Point) -> B.Request:
    """Go to Destination straight through the ball to DRAG_AHEAD past it toward `aim`."""
    u = unit_to(ball, aim)
    drag = clamp_inside((ball[0] + C.DRAG_AHEAD * u[0], ball[1] + C.DRAG_AHEAD * u[1]))
    return B.Request(Behaviour.GO_TO, target=drag, direct=True)


def role_defend(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.3, Figure 5.13: behind the ball, face it, then drag it toward the enemy goal.
    Ours: the keeper's ball is left to it (keeper_room); a team-mate's shove at a wall is
    helped (row_assist)."""
    room = keeper_room(robot, world)
    if room is not None:
        return room
    assist = row_assist(robot, world)
    if assist is not None:
        return assist
    ball = world.ball.centre
    aim = take_score_aim(world)
    if C.PUSH_THROUGH and world.ball.pinned and dist(robot.centre, ball) < C.PUSH_REACH:
        shove = push_through(robot, world, unit_to(ball, aim))
        if shove is not None:
            return shove
    behind = behind_ball(ball, aim)
    if is_behind(robot, ball, aim) or dist(robot.centre, behind) < C.BEHIND_TOLERANCE:
        if faces(robot, ball, C.SHOOT_ALIGN * 1.5):
            return drive_through(ball, aim)
        return B.Request(Behaviour.DO_ANGLE, face=Face.BALL)
    lead = lead_ball(robot, world)
    target = approach_point(robot, lead, behind_ball(lead, aim), aim)
    return B.Request(Behaviour.GO_TO, target=target)


def keeper_clearance(robot: RobotModel, world: WorldModel, kx: float) -> B.Request | None:
    """Ours (5.2.2.4 gives the keeper no answer to it): a ball lying behind the keeper's line in
    the goal mouth cannot be reached from the field (the point behind it is in the goal) and
    is pushed in by the opponents. The keeper, on the inner side of it, goes into the goal
    past it, behind it, and drives it out straight up the field."""
    ball = world.ball
    if not ball.active or not behind_keeper_line(ball.centre, kx):
        return None
    bx, by = ball.centre
    half = FIELD.goal_width / 2.0
    if C.KEEPER_NEAR_POST and abs(by) > C.KEEPER_POST_Y:
        return None     # at the post: the keeper holds it (keeper_place) rather than go round
    _, d_opp = world.nearest_opponent_to_ball()
    if d_opp < C.KEEPER_CLEAR_OPPONENT:
        return None     # an opponent pushing it in: going round would open the goal
    x, y = robot.centre
    deep = min(bx - C.KEEPER_CLEAR_BEHIND, FIELD.home_goal_x - C.KEEPER_CLEAR_DEPTH_MIN)
    lim = half - C.KEEPER_CLEAR_SIDE_MARGIN
    by_c = min(max(by, -lim), lim)
    if x < bx - 0.03 and abs(y - by_c) < C.KEEPER_CLEAR_LATERAL:
        # Behind the ball: out through it.
        return B.Request(Behaviour.GO_TO, target=(bx + C.DRAG_AHEAD, by_c), direct=True)
    if x < bx - 0.03:
        return B.Request(Behaviour.GO_TO, target=(deep, by_c), direct=True,
                         arrive=C.ARRIVE_DISTANCE / 2)
    # Into the goal beside the ball, on the side toward the goal's centre.
    side = -1.0 if by >= 0 else 1.0
    beside = (deep, min(max(by + side * C.KEEPER_CLEAR_PASS, -lim), lim))
    return B.Request(Behaviour.GO_TO, target=beside, direct=True, arrive=C.ARRIVE_DISTANCE / 2)


def behind_keeper_line(ball: Point, kx: float) -> bool:
    """The ball in our goal mouth, KEEPER_CLEAR_BEHIND_LINE or more behind the keeper's line
    x = kx: where the point behind it is inside our goal."""
    return ball[0] <= kx - C.KEEPER_CLEAR_BEHIND_LINE and \
        abs(ball[1]) <= FIELD.goal_width / 2.0 + C.BALL_RADIUS


def keeper_ball(robot: RobotModel, world: WorldModel) -> bool:
    """Ours (KEEPER_ROOM): the ball lies in our goal mouth behind the keeper's line (where
    keeper_clearance looks) and a team-mate of `robot` keeps the goal: the keeper's ball."""
    if not C.KEEPER_ROOM or not world.ball.active:
        return False
    if not behind_keeper_line(world.ball.centre, FIELD.home_goal_x + C.KEEPER_LINE):
        return False
    return any(o.id != robot.id and o.active and in_keeper_area(o.centre) for o in world.robots)


def keeper_room(robot: RobotModel, world: WorldModel) -> B.Request | None:
    """Ours (KEEPER_ROOM): a field player leaves the keeper's ball to the keeper and waits in
    front of the keep area, level with the ball. Its point behind that ball is inside our
    goal, so chasing it pressed the keeper from behind, and the keeper, touching the ball,
    pushed it over the line (7 of 21 goals against on seeds 21-40 came after the ball had lain
    in the mouth for 3 to 6 s, our defender leaning on our keeper)."""
    if not keeper_ball(robot, world):
        return None
    half = FIELD.goal_width / 2.0
    by = world.ball.centre[1]
    return B.Request(Behaviour.GO_TO,
                     target=(FIELD.home_goal_x + C.KEEPER_ROOM_X, min(max(by, -half), half)))


def keeper_press(robot: RobotModel, world: WorldModel, kx: float) -> B.Request | None:
    """Ours (KEEPER_PRESS): a ball at our end wall against the keeper's post side is pushed
    away from the mouth along the line at full power, however long it takes."""
    if not C.KEEPER_PRESS or not world.ball.active:
        return None
    bx, by = world.ball.centre
    x, y = robot.centre
    if world.ball.pinned and shielded((bx, by)) and abs(by - y) < C.ROBOT_RADIUS:
        return None   # behind the keeper's body: moving along the line would push it in
    if bx > kx + C.KEEPER_PRESS_X or abs(x - kx) > C.KEEPER_HOLD_X:
        return None
    if dist(robot.centre, (bx, by)) > C.KEEPER_PRESS_REACH or abs(by) < abs(y):
        return None   # not touching, or on the keeper's centre side (Keeper Place's job)
    s = math.copysign(1.0, by)
    target = (kx, s * min(abs(by) + C.KEEPER_PRESS_BEYOND, C.KEEPER_PRESS_Y_MAX))
    return B.Request(Behaviour.KEEPER_PATH, target=target, power=C.FULL_POWER, hold=True,
                     shove=True)


def shoving_mate(robot: RobotModel, world: WorldModel) -> tuple[RobotModel, Point] | None:
    """A team-mate of `robot` shoving a wall ball along the wall into an opponent: touching the
    ball, itself against that wall, the opponent at the ball on its far side, the way Ball in
    Corner sends such a ball (corner_push; the keeper's press at our end wall is one). With
    the way it shoves; None when there is none, or when `robot` touches the ball itself."""
    if not world.ball.active:
        return None
    ball = world.ball.centre
    if wall_distance(ball) > C.WALL_SHOVE_BAND or dist(robot.centre, ball) <= C.ASSIST_REACH:
        return None
    opp, d_opp = world.nearest_opponent_to_ball()
    if opp is None or d_opp > C.ASSIST_OPPONENT:
        return None
    n = wall_normal(ball)
    reach = FIELD.half_length if n[0] else FIELD.half_width
    tangent = (-n[1], n[0])
    push = corner_push(world)
    for m in world.robots:
        if m.id == robot.id or not m.active or dist(m.centre, ball) > C.ASSIST_REACH:
            continue
        if m.centre[0] * n[0] + m.centre[1] * n[1] + reach > C.ROBOT_RADIUS + C.ASSIST_WALL_GAP:
            continue     # not against the ball's wall
        s = (ball[0] - m.centre[0]) * tangent[0] + (ball[1] - m.centre[1]) * tangent[1]
        along = tangent if s > 0 else (-tangent[0], -tangent[1])
        if (opp[0] - ball[0]) * along[0] + (opp[1] - ball[1]) * along[1] > 0 and \
                along[0] * push[0] + along[1] * push[1] > 0:
            return m, along
    return None


def in_crease(p: Point) -> bool:
    """Inside our crease (CREASE_X deep, CREASE_HALF_WIDTH either side of the goal's centre)."""
    return p[0] < FIELD.home_goal_x + C.CREASE_X and abs(p[1]) < C.CREASE_HALF_WIDTH


def crease_exit(p: Point) -> Point:
    """The nearest point to p just outside the crease: on its front or on its side."""
    front = (FIELD.home_goal_x + C.CREASE_X + C.CREASE_MARGIN, p[1])
    side = clamp_inside((p[0], math.copysign(C.CREASE_HALF_WIDTH + C.CREASE_MARGIN, p[1])),
                        C.ROBOT_RADIUS)
    return min((front, side), key=lambda q: dist(q, p))


def crease_guard(robot: RobotModel, req: B.Request) -> B.Request:
    """Ours (CREASE): a field player in our crease leaves it by the nearest way, and a target
    inside it is moved to its edge; the ball there is the keeper's."""
    if not C.CREASE:
        return req
    if in_crease(robot.centre):
        return B.Request(Behaviour.GO_TO, target=crease_exit(robot.centre))
    if req.kind == Behaviour.GO_TO and req.target is not None and in_crease(req.target):
        return replace(req, target=crease_exit(req.target))
    return req


def in_keeper_area(p: Point, hold: float = C.KEEPER_HOLD_X) -> bool:
    """Where role_keeper keeps to its line (within `hold` of it, off the posts)."""
    kx = FIELD.home_goal_x + C.KEEPER_LINE
    return abs(p[0] - kx) < hold and abs(p[1]) < FIELD.goal_width / 2.0 + 0.06


def row_assist(robot: RobotModel, world: WorldModel) -> B.Request | None:
    """Ours (KEEPER_ASSIST, ROW_ASSIST): to the back of a team-mate shoving a wall ball
    (shoving_mate), in line along the wall, then into it: two pushes against the opponent's.
    Only the player nearest that point goes (a keeper in its area never does)."""
    if not (C.KEEPER_ASSIST or C.ROW_ASSIST):
        return None     # it runs in three roles every cycle: nothing to look for
    found = shoving_mate(robot, world)
    if found is None:
        return None
    mate, along = found
    if not (C.KEEPER_ASSIST if in_keeper_area(mate.centre) else C.ROW_ASSIST):
        return None
    mx, my = mate.centre
    row = 2.0 * C.ROBOT_RADIUS + C.ASSIST_GAP
    back = clamp_inside((mx - row * along[0], my - row * along[1]), C.ROBOT_RADIUS)
    mine = dist(robot.centre, back)
    for o in world.robots:
        if o.id not in (robot.id, mate.id) and o.active and not in_keeper_area(o.centre) \
                and dist(o.centre, back) < mine:
            return None
    rel = (mx - robot.centre[0], my - robot.centre[1])
    ahead = rel[0] * along[0] + rel[1] * along[1]
    lateral = abs(rel[0] * along[1] - rel[1] * along[0])
    if ahead > 0 and dist(robot.centre, mate.centre) < row + C.ASSIST_GAP and \
            lateral < C.ASSIST_LATERAL:
        return B.Request(Behaviour.GO_TO, direct=True, shove=True, hold=True,
                         target=(mx + C.DRAG_AHEAD * along[0], my + C.DRAG_AHEAD * along[1]))
    return B.Request(Behaviour.GO_TO, target=back, arrive=C.ASSIST_LATERAL)


def role_keeper(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.4, Figures 5.14, 5.15: back to the keep area, parallel to the goal line, then to
    the Keeper Place point: Stop when there, Keeper Path when not."""
    target = keeper_place(world)
    kx = min(target[0], FIELD.home_goal_x + C.KEEPER_LINE)   # the line, not a shield's point
    x, y = robot.centre
    clear = keeper_clearance(robot, world, kx)
    if clear is not None:
        return clear
    press = keeper_press(robot, world, kx)
    if press is not None:
        return press
    # Ours: a keeper knocked off its line by up to KEEPER_HOLD_X slides back onto it along the
    # way (Keeper Path steers) instead of leaving it to turn up the field.
    hold = C.KEEPER_HOLD_X if C.KEEPER_STEER else 0.05
    if not in_keeper_area(robot.centre, hold):
        return B.Request(
            Behaviour.GO_TO, target=(kx, min(max(y, -FIELD.goal_width / 2), FIELD.goal_width / 2))
        )
    up = (
        math.pi / 2
        if abs(normalize_angle(robot.heading - math.pi / 2)) <= math.pi / 2
        else -math.pi / 2
    )
    parallel = C.KEEPER_TURN_ANGLE if C.KEEPER_STEER else C.KEEPER_PARALLEL
    if abs(normalize_angle(robot.heading - up)) > parallel:
        return B.Request(Behaviour.DO_ANGLE, face=up, tolerance=C.KEEPER_PARALLEL / 2)
    if abs(target[1] - y) < C.KEEPER_DEADBAND and \
            (not C.KEEPER_STEER or abs(x - target[0]) < 0.04):
        return B.Request(Behaviour.STOP)
    return B.Request(Behaviour.KEEPER_PATH, target=target)


def _stuck_sequence(robot: RobotModel, world: WorldModel, mem: Memory,
                    final: Behaviour) -> B.Request:
    """Ball stuck for 2 s (5.2.2.5, 5.2.2.7): Do Angle to face the ball, then `final`."""
    ball = world.ball.centre
    if not mem.get('faced') and not faces(robot, ball, C.DO_ANGLE_TOLERANCE * 1.5):
        return B.Request(Behaviour.DO_ANGLE, face=Face.BALL)
    mem['faced'] = True
    side = B.LEFT if robot.relative(ball) >= 0 else B.RIGHT
    return B.Request(final, side=side)


def wall_normal(p: Point) -> Point:
    """The unit normal into the field of the wall nearest p."""
    end_gap = FIELD.half_length - abs(p[0])
    side_gap = FIELD.half_width - abs(p[1])
    if end_gap < side_gap:
        return (-math.copysign(1.0, p[0]), 0.0)
    return (0.0, -math.copysign(1.0, p[1]))


def corner_push(world: WorldModel) -> Point:
    """Ball in Corner (5.2.2.5): which way to send a ball lying at a wall.

    A round robot cannot get between a wall and a ball touching it, so the ball can only be
    pushed along the wall (ours, from the geometry). Along an end wall: toward the goal mouth
    at their end (scoring), toward the side wall at ours (safe recovery). Along a side wall:
    up the field, unless it is near their corner, where it is pushed back toward midfield
    (a ball pushed into a square corner cannot be got out again)."""
    bx, by = world.ball.centre
    sy = math.copysign(1.0, by)
    if wall_normal((bx, by))[0] != 0.0:  # at an end wall
        if bx > 0:
            return (0.0, -sy)                    # along their end wall toward the goal
        return (0.0, sy)                          # along ours, away from our goal
    if bx > FIELD.half_length - C.CORNER_PUSH_BACK:
        return (-1.0, 0.0)
    return (1.0, 0.0)


def slip_past(world: WorldModel, push: Point) -> Point:
    """Ours (SLIP_PAST): a ball pinned against an opponent that stands where `push` sends it
    is pushed across the opponent's face instead (perpendicular to ball -> opponent, on the
    side nearer `push`; when neither is, toward the middle in their half and toward the side
    wall in ours): two robots shoving a ball head-on hold it still, one pushing it sideways
    lets it squirt out."""
    if not C.SLIP_PAST:
        return push
    ball = world.ball.centre
    opp, d = world.nearest_opponent_to_ball()
    if opp is None or d > C.SLIP_TOUCH:
        return push
    if min(FIELD.half_length - abs(ball[0]), FIELD.half_width - abs(ball[1])) < C.SLIP_WALL:
        return push    # at a wall: no robot gets between it and the ball to push it off
    a = unit_to(ball, opp)
    if a[0] * push[0] + a[1] * push[1] < C.SLIP_AHEAD_COS:
        return push
    n = (-a[1], a[0])
    along = n[0] * push[0] + n[1] * push[1]
    if abs(along) < C.SLIP_TIE:
        along = -n[1] * ball[1] if ball[0] > 0 else n[1] * ball[1]
    return n if along >= 0 else (-n[0], -n[1])


def push_through(robot: RobotModel, world: WorldModel, push: Point) -> B.Request | None:
    """Ours: a pinned ball (at a wall, a post, an opponent) is driven through: straight on from
    where the robot is, bent halfway toward `push` (across an opponent's face: slip_past), when
    the robot is not on the wrong side of it; a stall backs the robot off and the role comes
    again from a new angle."""
    ball = world.ball.centre
    push = slip_past(world, push)
    v = unit_to(robot.centre, ball)
    if v[0] * push[0] + v[1] * push[1] < -0.2:
        return None
    if C.WALL_SHOVE and wall_distance(ball) < C.WALL_SHOVE_BAND:
        return wall_shove(ball, push, v)
    u = unit((v[0] + push[0], v[1] + push[1]))
    t = (ball[0] + C.DRAG_AHEAD * u[0], ball[1] + C.DRAG_AHEAD * u[1])
    return B.Request(Behaviour.GO_TO, target=clamp_inside(t, C.BALL_RADIUS), direct=True,
                     shove=True)


def give_way_point(ball: Point, push: Point) -> Point:
    """Ours (CORNER_GIVE_WAY): where a robot touching a wall ball from the wrong side goes:
    off the wall and back along `push`, from where it comes again behind the ball."""
    n = wall_normal(ball)
    return clamp_inside((ball[0] + C.GIVE_WAY_OFF * n[0] - C.GIVE_WAY_BACK * push[0],
                         ball[1] + C.GIVE_WAY_OFF * n[1] - C.GIVE_WAY_BACK * push[1]))


def wall_shove(ball: Point, push: Point, v: Point) -> B.Request | None:
    """Ours (WALL_SHOVE): a ball at a wall is shoved along it, the robot driving parallel to
    the wall with its body against it, on from where it is (`v`, robot -> ball; push's way
    when it is level with the ball); None when that is against `push`."""
    n = wall_normal(ball)
    tangent = (-n[1], n[0])
    s = v[0] * tangent[0] + v[1] * tangent[1]
    if abs(s) < 0.3:
        s = push[0] * tangent[0] + push[1] * tangent[1]
    along = tangent if s >= 0 else (-tangent[0], -tangent[1])
    if along[0] * push[0] + along[1] * push[1] < -0.2:
        return None
    gap = wall_distance(ball)
    off = C.ROBOT_RADIUS + C.WALL_SHOVE_GAP - gap      # from the ball's line to the robot's
    t = (ball[0] + C.DRAG_AHEAD * along[0] + off * n[0],
         ball[1] + C.DRAG_AHEAD * along[1] + off * n[1])
    return B.Request(Behaviour.GO_TO, target=clamp_inside(t, C.ROBOT_RADIUS), direct=True,
                     shove=True)


def role_take_corner(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.5, Figures 5.16, 5.17: to the Ball in Corner point behind the ball, face it and
    drive it along the wall (Go to Destination through the ball); Turn when close to the ball
    but not placed; ball stuck for 2 s: Do Angle to face it, then Forward Turn. Ours: the
    keeper's ball is left to it (keeper_room)."""
    room = keeper_room(robot, world)
    if room is not None:
        return room
    ball = world.ball.centre
    d = dist(robot.centre, ball)
    push = corner_push(world)
    if C.PUSH_THROUGH and world.ball.pinned and d < C.PUSH_REACH:
        shove = push_through(robot, world, push)
        if shove is not None:
            return shove
    if world.ball.stuck and (mem.get('turned') or d < C.TURN_REACH):
        mem['turned'] = True
        return _stuck_sequence(robot, world, mem, Behaviour.FORWARD_TURN)
    mem.pop('faced', None)
    toward = (ball[0] + push[0], ball[1] + push[1])
    behind = clamp_inside(
        (ball[0] - C.CORNER_BEHIND * push[0], ball[1] - C.CORNER_BEHIND * push[1]),
        C.CORNER_WALL_MARGIN,
    )
    placed = dist(robot.centre, behind) < C.BEHIND_TOLERANCE
    if placed or is_behind(robot, ball, toward):
        if faces(robot, ball, C.SHOOT_ALIGN * 1.5):
            through = clamp_inside(
                (ball[0] + C.DRAG_AHEAD * push[0], ball[1] + C.DRAG_AHEAD * push[1]),
                C.CORNER_WALL_MARGIN,
            )
            return B.Request(Behaviour.GO_TO, target=through, direct=True)
        return B.Request(Behaviour.DO_ANGLE, face=Face.BALL)
    if d < C.TURN_REACH * 0.8:
        if C.CORNER_GIVE_WAY:
            return B.Request(Behaviour.GO_TO, target=give_way_point(ball, push))
        # Touching it from the wrong side: spin so the robot's side sweeps it along `push`.
        mem['turned'] = True
        rel = (ball[0] - robot.centre[0], ball[1] - robot.centre[1])
        tangential_left = (-rel[1], rel[0])
        side = (
            B.LEFT if tangential_left[0] * push[0] + tangential_left[1] * push[1] >= 0 else B.RIGHT
        )
        return B.Request(Behaviour.TURN, side=side)
    return B.Request(Behaviour.GO_TO, target=approach_point(robot, ball, behind, toward))


def role_take_enemy(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.7, Figures 5.19, 5.20: to the Take Ball point (behind the ball as seen from the
    opponent, clear of it), Opponent Turn; stuck: Do Angle then Forward Opponent Turn.
    Ours: the keeper's ball is left to it (keeper_room); a team-mate's shove at a wall is
    helped (row_assist)."""
    room = keeper_room(robot, world)
    if room is not None:
        return room
    assist = row_assist(robot, world)
    if assist is not None:
        return assist
    ball = world.ball.centre
    opp, _ = world.nearest_opponent_to_ball()
    if C.PUSH_THROUGH and world.ball.pinned and dist(robot.centre, ball) < C.PUSH_REACH:
        shove = push_through(robot, world, unit_to(ball, ENEMY_GOAL))
        if shove is not None:
            return shove
    if world.ball.stuck and (mem.get('turned') or dist(robot.centre, ball) < C.TURN_REACH):
        return _stuck_sequence(robot, world, mem, Behaviour.FORWARD_OPPONENT_TURN)
    mem.pop('faced', None)
    if opp is None:
        opp = ENEMY_GOAL
    u = unit_to(opp, ball)
    target = clamp_inside(
        (ball[0] + C.TAKE_ENEMY_BEHIND * u[0], ball[1] + C.TAKE_ENEMY_BEHIND * u[1])
    )
    if dist(robot.centre, ball) < C.TURN_REACH or dist(robot.centre, target) < C.BEHIND_TOLERANCE:
        mem['turned'] = True
        return B.Request(Behaviour.OPPONENT_TURN)
    return B.Request(Behaviour.GO_TO, target=target)


def follow_up(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """Ours: N2 in their half as a second attacker. It follows FOLLOW_BEHIND behind the ball
    and FOLLOW_SIDE to the side it is on (toward the aim), facing the ball; a ball that comes
    to it, or one held still (stuck; with FOLLOW_JOIN_PINNED already pinned), it plays as the
    Forward does."""
    ball = world.ball.centre
    aim = take_score_aim(world)
    joins = world.ball.stuck or (C.FOLLOW_JOIN_PINNED and world.ball.pinned)
    if joins or (dist(robot.centre, ball) < C.FOLLOW_TAKE and robot.centre[0] < ball[0]):
        return role_forward(robot, world, mem)
    u = unit_to(ball, aim)
    n = (-u[1], u[0])
    rel = (robot.centre[0] - ball[0], robot.centre[1] - ball[1])
    side = 1.0 if rel[0] * n[0] + rel[1] * n[1] >= 0 else -1.0
    t = (ball[0] - C.FOLLOW_BEHIND * u[0] + side * C.FOLLOW_SIDE * n[0],
         ball[1] - C.FOLLOW_BEHIND * u[1] + side * C.FOLLOW_SIDE * n[1])
    t = clamp_inside(t, 0.07)
    if dist(robot.centre, t) > C.ARRIVE_DISTANCE * 1.5:
        return B.Request(Behaviour.GO_TO, target=t)
    if not faces(robot, ball, C.DO_ANGLE_TOLERANCE * 2):
        return B.Request(Behaviour.DO_ANGLE, face=Face.BALL)
    return B.Request(Behaviour.STOP)


def role_wait_ball(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.8, Figures 5.21, 5.22: to the waiting point, face the enemy goal, stop. The point
    is kept while the ball stays in its safe area. Ours: in their half (ball beyond
    FOLLOW_UP_X) it follows up instead (follow_up); first, a team-mate's shove at a wall is
    helped (row_assist)."""
    assist = row_assist(robot, world)
    if assist is not None:
        return assist
    ball = world.ball.centre
    if C.FOLLOW_UP and ball[0] > C.FOLLOW_UP_X:
        return follow_up(robot, world, mem)
    t, at = mem.get('target'), mem.get('ball_at')
    if t is None or at is None or dist(ball, at) > C.WAIT_SAFE_AREA:
        t = wait_ball_target(robot, ball)
        mem['target'], mem['ball_at'] = t, ball
    if dist(robot.centre, t) > C.ARRIVE_DISTANCE * 1.5:
        return B.Request(Behaviour.GO_TO, target=t)
    if not faces(robot, ENEMY_GOAL, C.DO_ANGLE_TOLERANCE * 1.5):
        return B.Request(Behaviour.DO_ANGLE, face=Face.GOAL)
    return B.Request(Behaviour.STOP)


def role_wait_shoot(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.9, Figure 5.24: wait (Stop) until Hit Running Ball confirms, then shoot."""
    ok, _, _, _ = hit_running_ball(robot, world)
    return B.Request(Behaviour.SHOOT) if ok else B.Request(Behaviour.STOP)


def formation_point(robot_id: int, keeper_id: int, world: WorldModel,
                    kickoff: bool = False) -> Point:
    """Formation Points (5.2.2.6): the keeper to our goal line's centre, the other two to the
    middle of the field, robot 2 on the upper (+y) side as in the director's labels (5.3).
    With `kickoff` (ours) the field player nearest the kickoff spot waits there instead."""
    if robot_id == keeper_id:
        return (FIELD.home_goal_x + C.KEEPER_LINE, 0.0)
    others = sorted(r.id for r in world.robots if r.id != keeper_id)
    upper = others[-1] if others else robot_id
    if kickoff and robot_id == kickoff_taker(keeper_id, world):
        return kickoff_spot()
    return (C.FORMATION_MID_X, C.FORMATION_MID_Y if robot_id == upper else -C.FORMATION_MID_Y)


def kickoff_spot() -> Point:
    """Where the kickoff taker waits: behind the centre spot, on the line to the enemy goal."""
    return (-C.KICKOFF_BEHIND, 0.0)


def kickoff_taker(keeper_id: int, world: WorldModel) -> int | None:
    """The active field player nearest the kickoff spot (the lower id on a tie): it waits
    there for the restart. As it closes in and the other keeps away, the choice holds
    through the formation."""
    field_players = [r for r in world.robots if r.id != keeper_id and r.active]
    if not field_players:
        return None
    return min(field_players, key=lambda r: (dist(r.centre, kickoff_spot()), r.id)).id


def make_formation(keeper_id: int) -> Callable[[RobotModel, WorldModel, Memory], B.Request]:
    def role_formation(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
        """5.2.2.6, Figure 5.18: to the formation point, face the enemy goal, stop. With
        KICKOFF_READY, after a goal against us (the ball in our goal when the role starts)
        one field player waits behind the centre spot for the restart."""
        kickoff = mem.setdefault('kickoff', C.KICKOFF_READY and world.ball.active
                                 and world.ball.centre[0] < 0.0)
        t = formation_point(robot.id, keeper_id, world, kickoff)
        if dist(robot.centre, t) > C.ARRIVE_DISTANCE * 1.5:
            return B.Request(Behaviour.GO_TO, target=t)
        if not faces(robot, ENEMY_GOAL, C.DO_ANGLE_TOLERANCE * 1.5):
            return B.Request(Behaviour.DO_ANGLE, face=Face.GOAL)
        return B.Request(Behaviour.STOP)
    return role_formation


def role_wait(robot: RobotModel, world: WorldModel, mem: Memory) -> B.Request:
    """5.2.2.10: stop (for the role's 200 ms; the director then gives Formation)."""
    return B.Request(Behaviour.STOP)


# --- the role manager ------------------------------------------------------------------------
@dataclass
class RoleManager:
    """One robot's role manager: a role is held for its time (ROLE_LOCK) before another."""
    role: Role | None = None
    start: float = 0.0
    memory: Memory = field(default_factory=dict)

    def locked(self, now: float) -> bool:
        return self.role is not None and now - self.start < ROLE_LOCK[self.role] - 1e-9

    def assign(self, role: Role, now: float, force: bool = False) -> Role:
        if self.role == role:
            return role
        if self.locked(now) and not force:
            return self.role  # type: ignore[return-value]
        self.role, self.start, self.memory = role, now, {}
        return role

    def release(self) -> None:
        self.start = -math.inf


# --- behaviours each role offers the manager (5.2.1.1, APPLICABILITY) -----------------------
# From each role's section of 5.2.2 ("this role uses ... behaviours"); ours where noted. The
# role's own choice is always allowed; these are what the manager may pick instead when that
# choice does not apply (behaviours.choose).
OFFERED: dict[Role, frozenset[Behaviour]] = {
    Role.FORWARD: frozenset({Behaviour.SHOOT, Behaviour.DO_ANGLE, Behaviour.GO_TO}),
    Role.DEFEND: frozenset({Behaviour.GO_TO, Behaviour.DO_ANGLE}),
    Role.KEEPER: frozenset({Behaviour.GO_TO, Behaviour.DO_ANGLE, Behaviour.STOP,
                            Behaviour.KEEPER_PATH}),
    Role.TAKE_CORNER: frozenset({Behaviour.GO_TO, Behaviour.TURN, Behaviour.DO_ANGLE,
                                 Behaviour.FORWARD_TURN}),
    Role.FORMATION: frozenset({Behaviour.GO_TO, Behaviour.DO_ANGLE, Behaviour.STOP}),
    Role.TAKE_ENEMY: frozenset({Behaviour.GO_TO, Behaviour.DO_ANGLE, Behaviour.OPPONENT_TURN,
                                Behaviour.FORWARD_OPPONENT_TURN}),
    # Ours: Shoot too, since in their half the waiting robot follows up and plays the ball as
    # the Forward does (follow_up).
    Role.WAIT_BALL: frozenset({Behaviour.GO_TO, Behaviour.DO_ANGLE, Behaviour.STOP,
                               Behaviour.SHOOT}),
    Role.WAIT_SHOOT: frozenset({Behaviour.SHOOT, Behaviour.STOP}),
    Role.WAIT: frozenset({Behaviour.STOP}),
}
