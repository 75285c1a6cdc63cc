"""Level 1: the nine simple behaviours of thesis 5.2.1 and the behaviour manager (Figure 5.2).

A role asks for a behaviour every image; the manager starts it, or keeps the running one while
its lock holds (each behaviour's time of 5.2.1), then gives the (way, power) of the running one.
A behaviour may end before its time only by reaching its aim (Go to Destination arrived, Do
Angle aligned) or by making no progress (5.2.1.1: the robot has not moved for STALL_TIME while
commanded to); a stalled robot backs off for BACK_OFF_TIME (ours) before the next behaviour.

Applicability and reward (5.2.1.1, APPLICABILITY): every behaviour has a test of its
preconditions (`applies`) and a number for what it is worth now (`reward`). The role's choice
comes first; when it does not apply, the manager starts the applicable behaviour with the
highest reward among those the role offers (roles.OFFERED), none worth less than Stop, and
the role's choice when there is none.
"""
from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from enum import StrEnum

from soccer_msgs_py.geometry import normalize_angle
from soccer_msgs_py.types import STOP_COMMAND, Command

from . import constants as C
from .movement import (
    arc_power,
    fast_power,
    flipped,
    go_to,
    hold_line,
    power_for_angle,
    turn_on_spot,
)
from .world_model import ENEMY_GOAL, Point, RobotModel, WorldModel, angle_to, dist, unit_to


class Behaviour(StrEnum):
    """The nine behaviours of 5.2.1 and the manager's own; the values go out on /strategy/status."""
    SHOOT = 'Shoot'
    GO_TO = 'GoToDestination'
    DO_ANGLE = 'DoAngle'
    TURN = 'Turn'
    FORWARD_TURN = 'ForwardTurn'
    OPPONENT_TURN = 'OpponentTurn'
    FORWARD_OPPONENT_TURN = 'ForwardOpponentTurn'
    STOP = 'Stop'
    KEEPER_PATH = 'KeeperPath'
    BACK_OFF = 'BackOff'   # ours: what the manager does with a stalled robot


LOCK: dict[Behaviour, float] = {
    Behaviour.SHOOT: C.SHOOT_TIME, Behaviour.GO_TO: C.GOTO_TIME,
    Behaviour.DO_ANGLE: C.DO_ANGLE_TIME, Behaviour.TURN: C.TURN_TIME,
    Behaviour.FORWARD_TURN: C.FORWARD_TURN_TIME, Behaviour.OPPONENT_TURN: C.OPPONENT_TURN_TIME,
    Behaviour.FORWARD_OPPONENT_TURN: C.FORWARD_OPP_TURN_TIME, Behaviour.STOP: C.STOP_TIME,
    Behaviour.KEEPER_PATH: C.KEEPER_PATH_TIME, Behaviour.BACK_OFF: 0.3,
}

# Behaviours that go on unchanged when asked for again with the same request.
_CONTINUOUS = (Behaviour.GO_TO, Behaviour.STOP, Behaviour.KEEPER_PATH, Behaviour.DO_ANGLE)

LEFT, RIGHT = +1, -1


class Face(StrEnum):
    """What Do Angle turns to when it is given no heading."""
    BALL = 'ball'
    GOAL = 'enemy_goal'


@dataclass(frozen=True)
class Request:
    """What a role asks for: a behaviour and its argument."""
    kind: Behaviour
    target: Point | None = None          # Go to Destination, Keeper Path
    face: Face | float | None = None     # Do Angle: what to face, or a heading
    side: int | None = None              # Turn, Forward Turn: LEFT or RIGHT
    direct: bool = False                 # Go to Destination straight, not round the ball
    arrive: float = C.ARRIVE_DISTANCE    # Go to Destination is done this near its target
    tolerance: float | None = None       # Do Angle is done this near its heading (None: default)
    power: int | None = None             # Keeper Path at this power (None: 5.2.1.10's by h)
    hold: bool = False                   # a press against the ball: no progress is not a stall
    shove: bool = False                  # Go to Destination held on its line (SHOVE)


def opponent_turn_region(robot: RobotModel, ball: Point) -> str:
    """Figure 5.8 (missing from the text), in the robot's frame: A in front, B behind;
    1 on its left, 2 on its right. These make 5.2.1.7's turns sweep the robot's front (A) or
    back (B) into the ball."""
    rel = robot.relative(ball)
    front = abs(rel) <= math.pi / 2
    left = rel > 0
    return ('A' if front else 'B') + ('1' if left else '2')


# 5.2.1.7 and 5.2.1.8: A2 -> right (6) / forward right (9), B2 -> left (4) / 7,
# A1 -> left (4) / 7, B1 -> right (6) / 9.
OPPONENT_TURN_WAY = {'A1': 4, 'A2': 6, 'B1': 6, 'B2': 4}
FORWARD_OPPONENT_TURN_WAY = {'A1': 7, 'A2': 9, 'B1': 9, 'B2': 7}


def keeper_path_command(robot: RobotModel, target: Point, power: int | None = None,
                        shove: bool = False) -> Command:
    """5.2.1.10: 8 when the target is ahead along the robot's heading, else 2; power 3 near.
    Ours: a keeper knocked off its line steers back onto it on the way (7/9 forwards, 3/1
    backwards) toward a point on the line KEEPER_STEER_AHEAD beyond it, and turns on the spot
    only when more than KEEPER_TURN_ANGLE off. A `shove` (a press, KEEPER_PRESS_PARALLEL)
    is held parallel to the goal line toward the target, at full power, forwards or back."""
    x, y = robot.centre
    dx, dy = target[0] - x, target[1] - y
    if shove and C.KEEPER_PRESS_PARALLEL:
        bearing = math.copysign(math.pi / 2, dy)
        back = abs(normalize_angle(robot.heading - bearing)) > math.pi / 2
        cmd = hold_line(normalize_angle(robot.heading + (math.pi if back else 0.0)), bearing)
        return flipped(cmd) if back else cmd
    ahead = dx * math.cos(robot.heading) + dy * math.sin(robot.heading)
    h = abs(ahead)
    if power is None:
        power = C.KEEPER_SLOW_POWER if h < C.KEEPER_NEAR else C.KEEPER_FAST_POWER
    if not C.KEEPER_STEER:
        return Command(8 if ahead > 0 else 2, power)
    back = ahead < 0
    drive = normalize_angle(robot.heading + (math.pi if back else 0.0))
    s = math.copysign(1.0, math.sin(drive))
    aim = (target[0], y + s * max(abs(dy), C.KEEPER_STEER_AHEAD))
    c = normalize_angle(math.atan2(aim[1] - y, aim[0] - x) - drive)
    if abs(c) < C.FORWARD_ANGLE:
        cmd = Command(8, power)
    elif abs(c) < C.KEEPER_TURN_ANGLE:
        cmd = Command(7 if c > 0 else 9, arc_power(c) if C.ARC_STEERING else fast_power(c))
    else:
        cmd = Command(4 if c > 0 else 6, power_for_angle(c))
    return flipped(cmd) if back else cmd


@dataclass
class Running:
    kind: Behaviour
    request: Request
    start: float
    lock: float
    region: str | None = None     # Opponent Turn's region, fixed when it starts
    way: int | None = None        # fixed ways (turns, back off)
    finished: bool = False

    def locked(self, now: float) -> bool:
        return not self.finished and now - self.start < self.lock - 1e-9


@dataclass
class BehaviourManager:
    """One robot's behaviour manager."""
    current: Running | None = None
    stalled: bool = False   # the last behaviour was ended for lack of progress
    stalls: int = 0
    substituted: int = 0    # requests replaced by the applicability and reward choice
    _anchor: tuple[float, Point, float] | None = field(default=None, repr=False)

    def select(self, req: Request, robot: RobotModel, world: WorldModel, now: float,
               offers: Collection[Behaviour] | None = None) -> Running:
        """The behaviour for this image: the running one while locked, else `req` (or, with
        APPLICABILITY and the role's `offers`, the best applicable one when `req` does not
        apply)."""
        cur = self.current
        if cur is not None and cur.locked(now):
            return cur
        if C.APPLICABILITY and offers:
            choice = choose(req, robot, world, offers)
            if choice is not req:
                self.substituted += 1
            req = choice
        if cur is not None and cur.kind == req.kind and cur.request == req and \
                cur.kind in _CONTINUOUS and not cur.finished:
            # The same continuous behaviour again: it simply goes on (new lock period).
            cur.start = now
            return cur
        self.current = self._start(req, robot, world, now)
        return self.current

    def _start(self, req: Request, robot: RobotModel, world: WorldModel, now: float) -> Running:
        run = Running(req.kind, req, now, LOCK[req.kind])
        if req.kind in (Behaviour.OPPONENT_TURN, Behaviour.FORWARD_OPPONENT_TURN):
            ball = world.ball.centre if world.ball.active else robot.centre
            run.region = opponent_turn_region(robot, ball)
            table = (OPPONENT_TURN_WAY if req.kind == Behaviour.OPPONENT_TURN
                     else FORWARD_OPPONENT_TURN_WAY)
            run.way = table[run.region]
        elif req.kind == Behaviour.TURN:
            run.way = 4 if (req.side or LEFT) == LEFT else 6
        elif req.kind == Behaviour.FORWARD_TURN:
            run.way = 7 if (req.side or LEFT) == LEFT else 9
        return run

    def command(self, robot: RobotModel, world: WorldModel, path: Sequence[Point] | None,
                now: float) -> Command:
        """The running behaviour's command for this image (and the progress bookkeeping)."""
        run = self.current
        if run is None:
            return STOP_COMMAND
        cmd = self._execute(run, robot, world, path)
        self._watch_progress(run, robot, cmd, now)
        return cmd

    def _execute(self, run: Running, robot: RobotModel, world: WorldModel,
                 path: Sequence[Point] | None) -> Command:
        k, req = run.kind, run.request
        if k == Behaviour.SHOOT:
            return Command(C.SHOOT_WAY, C.SHOOT_POWER)
        if k == Behaviour.GO_TO:
            assert req.target is not None
            if dist(robot.centre, req.target) < req.arrive:
                run.finished = True
                return STOP_COMMAND
            # The planner routes round the ball; dragging it (Defend) must go through it.
            return go_to(robot, world, None if req.direct else path, req.target, req.arrive,
                         shove=req.shove)
        if k == Behaviour.DO_ANGLE:
            bearing = self._bearing(req.face, robot, world)
            cmd = turn_on_spot(robot.heading, bearing,
                               C.DO_ANGLE_TOLERANCE if req.tolerance is None else req.tolerance)
            if cmd == STOP_COMMAND:
                run.finished = True
            return cmd
        if k in (Behaviour.TURN, Behaviour.OPPONENT_TURN):
            return Command(run.way or 4, C.TURN_POWER)
        if k in (Behaviour.FORWARD_TURN, Behaviour.FORWARD_OPPONENT_TURN):
            return Command(run.way or 7, C.FORWARD_TURN_POWER)
        if k == Behaviour.KEEPER_PATH:
            assert req.target is not None
            return keeper_path_command(robot, req.target, req.power, req.shove)
        if k == Behaviour.BACK_OFF:
            return Command(run.way or 2, C.FULL_POWER)
        return STOP_COMMAND

    @staticmethod
    def _bearing(face: Face | float | None, robot: RobotModel, world: WorldModel) -> float:
        if face == Face.BALL and world.ball.active:
            return angle_to(robot.centre, world.ball.centre)
        if face is None or face in (Face.GOAL, Face.BALL):
            return angle_to(robot.centre, ENEMY_GOAL)
        return float(face)

    def _watch_progress(self, run: Running, robot: RobotModel, cmd: Command, now: float) -> None:
        self.stalled = False
        if cmd.way == 5 or cmd.power == 0 or run.kind == Behaviour.BACK_OFF or run.request.hold:
            self._anchor = None
            return
        a = self._anchor
        if a is None or dist(a[1], robot.centre) > C.STALL_DISTANCE or \
                abs(normalize_angle(robot.heading - a[2])) > C.STALL_ANGLE:
            self._anchor = (now, robot.centre, robot.heading)
            return
        if now - a[0] >= C.STALL_TIME:
            # No progress: end it and back away from whatever holds the robot.
            self.stalled = True
            self.stalls += 1
            self._anchor = None
            back = 2 if cmd.way in (7, 8, 9) else 8
            back_off = Behaviour.BACK_OFF
            self.current = Running(back_off, Request(back_off), now, LOCK[back_off], way=back)


# --- applicability and reward (5.2.1.1) ------------------------------------------------------
# The text names them and gives no formula: these are ours. Applicability is each behaviour's
# precondition on robot, ball and target (what its section says it is for); the reward is what
# doing it now is worth, on one scale for all: 1 is a shot straight at the enemy goal, 0 is
# standing still (Stop), a negative number moves the ball toward our own goal.

def _toward_goal(ball: Point, push: Point) -> float:
    """How well a push of the ball along the unit vector `push` heads for the enemy goal:
    the cosine between it and the ball's direction to the goal's centre (-1 to 1)."""
    g = unit_to(ball, ENEMY_GOAL)
    return push[0] * g[0] + push[1] * g[1]


def spin_push(robot: RobotModel, ball: Point, way: int) -> Point:
    """Which way a robot spinning on the spot (4 left, counter-clockwise; 6 right) knocks a
    ball it touches: along its rim, square to the line from its centre to the ball."""
    r = unit_to(robot.centre, ball)
    return (-r[1], r[0]) if way == 4 else (r[1], -r[0])


def opponent_near_ball(world: WorldModel) -> bool:
    """Opponent Turn's precondition (5.2.1.7: "intercepting the opponent team members"): an
    opponent within APPLY_OPPONENT_AT_BALL of the ball (centres)."""
    _, d = world.nearest_opponent_to_ball()
    return d < C.APPLY_OPPONENT_AT_BALL


def _ball_in_front(robot: RobotModel, ball: Point, reach: float, align: float) -> bool:
    return dist(robot.centre, ball) < reach and abs(robot.relative(ball)) < align


def _ball_coming(robot: RobotModel, world: WorldModel) -> bool:
    """Wait Shoot's shot (5.2.2.9): the running ball and the shooting robot meet ahead."""
    from .roles import hit_running_ball  # roles imports this module: a late import
    return hit_running_ball(robot, world)[0]


def applies(req: Request, robot: RobotModel, world: WorldModel) -> bool:
    """Whether the behaviour `req` asks for can do what it is for, now (5.2.1.1)."""
    k = req.kind
    ball = world.ball.centre if world.ball.active else None
    if k == Behaviour.STOP:
        return True
    if k in (Behaviour.GO_TO, Behaviour.KEEPER_PATH):
        # A target not yet reached (Keeper Path: not yet within the keeper's dead band).
        near = req.arrive if k == Behaviour.GO_TO else C.KEEPER_DEADBAND
        return req.target is not None and dist(robot.centre, req.target) >= near
    if k == Behaviour.DO_ANGLE:
        # A heading not yet at its angle.
        tol = C.DO_ANGLE_TOLERANCE if req.tolerance is None else req.tolerance
        bearing = BehaviourManager._bearing(req.face, robot, world)
        return abs(normalize_angle(bearing - robot.heading)) > tol
    if ball is None:
        return False
    if k == Behaviour.SHOOT:
        # The ball in front and in range (the panic shot's cone, the wider of the Forward's
        # two), or a running ball that will be there (Hit Running Ball).
        return _ball_in_front(robot, ball, C.APPLY_SHOOT_RANGE, C.APPLY_SHOOT_ALIGN) or \
            _ball_coming(robot, world)
    if k == Behaviour.TURN:
        # A ball the spinning robot touches.
        return dist(robot.centre, ball) < C.TURN_REACH
    if k == Behaviour.FORWARD_TURN:
        # A ball within reach of the circle it drives (ahead, about a robot wide).
        return _ball_in_front(robot, ball, C.APPLY_FORWARD_TURN_REACH, math.pi / 2)
    if k == Behaviour.OPPONENT_TURN:
        return opponent_near_ball(world) and dist(robot.centre, ball) < C.TURN_REACH
    if k == Behaviour.FORWARD_OPPONENT_TURN:
        return opponent_near_ball(world) and \
            _ball_in_front(robot, ball, C.APPLY_FORWARD_TURN_REACH, math.pi / 2)
    return False


def reward(req: Request, robot: RobotModel, world: WorldModel) -> float:
    """What the behaviour `req` is worth now (ours; see the scale above). Ball-moving
    behaviours are worth their weight times how well they push the ball toward the enemy
    goal: Shoot along the robot's heading, a spin along its rim at the ball (the turn's way),
    a forward turn into the ball. Placing behaviours (Go to Destination, Do Angle, Keeper
    Path) are worth a fixed weight: they prepare a push and move no ball."""
    k = req.kind
    if k == Behaviour.STOP:
        return C.REWARD_STOP
    if k == Behaviour.GO_TO:
        return C.REWARD_GO_TO
    if k == Behaviour.DO_ANGLE:
        return C.REWARD_DO_ANGLE
    if k == Behaviour.KEEPER_PATH:
        return C.REWARD_KEEPER_PATH
    if not world.ball.active:
        return C.REWARD_STOP
    ball = world.ball.centre
    if k == Behaviour.SHOOT:
        h = (math.cos(robot.heading), math.sin(robot.heading))
        return C.REWARD_SHOOT * _toward_goal(ball, h)
    if k in (Behaviour.TURN, Behaviour.OPPONENT_TURN):
        way = _turn_way(req, robot, world)
        return C.REWARD_TURN * _toward_goal(ball, spin_push(robot, ball, way))
    if k in (Behaviour.FORWARD_TURN, Behaviour.FORWARD_OPPONENT_TURN):
        return C.REWARD_FORWARD_TURN * _toward_goal(ball, unit_to(robot.centre, ball))
    return C.REWARD_STOP


def _turn_way(req: Request, robot: RobotModel, world: WorldModel) -> int:
    if req.kind == Behaviour.OPPONENT_TURN:
        ball = world.ball.centre if world.ball.active else robot.centre
        return OPPONENT_TURN_WAY[opponent_turn_region(robot, ball)]
    return 4 if (req.side or LEFT) == LEFT else 6


def candidates(kind: Behaviour, req: Request, robot: RobotModel,
               world: WorldModel) -> list[Request]:
    """The requests the manager can make of `kind` itself when the role asked for `req`:
    its arguments from the asked one (a target, a face) or from the ball (a turn's side:
    both). Go to Destination and Keeper Path need the asked request's target."""
    if kind in (Behaviour.GO_TO, Behaviour.KEEPER_PATH):
        return [] if req.target is None else [Request(kind, target=req.target)]
    if kind == Behaviour.DO_ANGLE:
        return [Request(kind, face=Face.BALL if req.face is None else req.face)]
    if kind in (Behaviour.TURN, Behaviour.FORWARD_TURN):
        return [Request(kind, side=LEFT), Request(kind, side=RIGHT)]
    return [Request(kind)]


def choose(req: Request, robot: RobotModel, world: WorldModel,
           offers: Collection[Behaviour]) -> Request:
    """The behaviour manager's choice (5.2.1.1): the role's request when it applies; else the
    applicable offered behaviour with the highest reward not below Stop's (one that would push
    the ball toward our goal is not worth doing); else the role's request. With
    REWARD_OVERRIDE, an applicable offer worth REWARD_OVERRIDE_MARGIN more than the role's
    applicable choice replaces it too."""
    asked = applies(req, robot, world)
    if asked and not C.REWARD_OVERRIDE:
        return req
    best, best_reward = req, -math.inf
    for kind in offers:
        if kind == req.kind and kind not in (Behaviour.TURN, Behaviour.FORWARD_TURN):
            continue  # the asked one, with the same arguments: it does not apply
        for alt in candidates(kind, req, robot, world):
            if alt == req or not applies(alt, robot, world):
                continue
            r = reward(alt, robot, world)
            if r >= C.REWARD_STOP and r > best_reward:
                best, best_reward = alt, r
    if asked and best_reward <= reward(req, robot, world) + C.REWARD_OVERRIDE_MARGIN:
        return req
    return best
