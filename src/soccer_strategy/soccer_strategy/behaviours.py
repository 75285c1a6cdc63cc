"""Level 1: the nine simple behaviours of thesis 5.2.1 and the behaviour manager (Figure 5.2).

A role asks for a behaviour every image; the manager starts it, or keeps the running one while
its lock holds (each behaviour's time of 5.2.1), then gives the (way, power) of the running one.
A behaviour may end before its time only by reaching its aim (Go to Destination arrived, Do
Angle aligned) or by making no progress (5.2.1.1: the robot has not moved for STALL_TIME while
commanded to); a stalled robot backs off for BACK_OFF_TIME (ours) before the next behaviour.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum

from soccer_msgs_py.geometry import normalize_angle
from soccer_msgs_py.types import STOP_COMMAND, Command

from . import constants as C
from .movement import go_to, turn_on_spot
from .world_model import ENEMY_GOAL, Point, RobotModel, WorldModel, angle_to, dist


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


def keeper_path_command(robot: RobotModel, target: Point) -> Command:
    """5.2.1.10: 8 when the target is ahead along the robot's heading, else 2; power 3 near."""
    dx, dy = target[0] - robot.centre[0], target[1] - robot.centre[1]
    ahead = dx * math.cos(robot.heading) + dy * math.sin(robot.heading)
    h = abs(ahead)
    power = C.KEEPER_SLOW_POWER if h < C.KEEPER_NEAR else C.KEEPER_FAST_POWER
    return Command(8 if ahead > 0 else 2, power)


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
    _anchor: tuple[float, Point, float] | None = field(default=None, repr=False)

    def select(self, req: Request, robot: RobotModel, world: WorldModel, now: float) -> Running:
        cur = self.current
        if cur is not None and cur.locked(now):
            return cur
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
            return go_to(robot, world, None if req.direct else path, req.target, req.arrive)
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
            return keeper_path_command(robot, req.target)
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
        if cmd.way == 5 or cmd.power == 0 or run.kind == Behaviour.BACK_OFF:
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
