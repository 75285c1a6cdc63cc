"""The strategy core (no rclpy): one world snapshot in, a command per seen home robot out.

    s = Strategy()
    out = s.update(world, paths, now)   # out.commands, out.goals, out.status
    s.on_stop(True)

Safety first (3.3.3, INTERFACES.md): /soccer/stop, a snapshot older than max_age, or a ball
lost or seen twice (NaN) make every seen robot Stop; a robot not seen gets no command.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum

from soccer_msgs_py.geometry import FIELD, NUM_HOME_ROBOTS
from soccer_msgs_py.types import STOP_COMMAND, Command, WorldSnapshot

from . import behaviours as B
from . import constants as C
from . import regions as R
from . import roles as Ro
from .behaviours import Behaviour
from .director import Label, Team, decide
from .movement import flipped
from .roles import Role
from .world_model import Point, RobotModel, WorldModel, WorldTracker, dist


class State(StrEnum):
    """The team's state on /strategy/status: playing, or why every robot is stopped."""
    PLAY = 'play'
    STOPPED = 'stopped'
    STALE = 'stale'
    BALL_LOST = 'ball_lost'



@dataclass
class RobotStatus:
    label: Label | str = ''         # '' while not seen (and for a player with no label)
    role: Role | str = ''
    behaviour: Behaviour | str = ''
    region: int | None = None
    active: bool = False
    stalls: int = 0


@dataclass
class Status:
    state: State = State.PLAY
    ball_region: int | None = None
    score: tuple[int, int] = (0, 0)
    robots: dict[int, RobotStatus] = field(default_factory=dict)


@dataclass
class StrategyOutput:
    commands: dict[int, Command]
    goals: dict[int, tuple[float, float] | None]
    status: Status


class Strategy:
    """The three levels for one team. `lead` (seconds, None: CONTROL_LEAD) is how far our
    robots' poses are extrapolated before their commands are chosen (see WorldTracker)."""

    def __init__(self, keeper_id: int = 0, max_age: float = C.MAX_AGE,
                 robots: int = NUM_HOME_ROBOTS, lead: float | None = None) -> None:
        self.keeper_id = keeper_id
        self.max_age = max_age
        self.n = robots
        self.stopped = False
        self.tracker = WorldTracker(C.CONTROL_LEAD if lead is None else lead)
        self.behaviours = [B.BehaviourManager() for _ in range(robots)]
        self.roles = [Ro.RoleManager() for _ in range(robots)]
        self.score = [0, 0]            # match score subroutine (5.3): [home, opponent]
        self._in_goal = False
        self._flipped = [False] * robots   # robot i drives with its back as its front
        self._last_ball: Point | None = None
        self._labels: dict[int, Label] = {}
        self._role_fns = {
            Role.FORWARD: Ro.role_forward, Role.DEFEND: Ro.role_defend, Role.KEEPER: Ro.role_keeper,
            Role.TAKE_CORNER: Ro.role_take_corner, Role.FORMATION: Ro.make_formation(keeper_id),
            Role.TAKE_ENEMY: Ro.role_take_enemy, Role.WAIT_BALL: Ro.role_wait_ball,
            Role.WAIT_SHOOT: Ro.role_wait_shoot, Role.WAIT: Ro.role_wait,
        }

    def _front(self, i: int, robot: RobotModel, model: WorldModel, now: float) -> bool:
        """Whether robot i drives with its back as its front (ours: round robots push with
        either end). The end nearer to facing the ball is the front; it changes only between
        behaviours and past FRONT_HYSTERESIS, and never for the keeper (Keeper Path and its
        Do Angle take either end already)."""
        flip = self._flipped[i]
        if not C.EITHER_END or i == self.keeper_id:
            return False
        bm = self.behaviours[i]
        if bm.current is not None and bm.current.locked(now):
            return flip
        eff = robot.flipped() if flip else robot
        if abs(eff.relative(model.ball.centre)) > math.pi / 2 + C.FRONT_HYSTERESIS:
            flip = not flip
            bm.current = None      # its behaviour was for the other end
        self._flipped[i] = flip
        return flip

    def on_stop(self, flag: bool) -> None:
        self.stopped = bool(flag)

    # -------------------------------------------------------------------------------------
    def update(self, world: WorldSnapshot, paths: Mapping[int, Sequence[tuple[float, float]]],
               now: float) -> StrategyOutput:
        status = Status(score=(self.score[0], self.score[1]))
        active = [i for i, r in enumerate(world.home[:self.n]) if r.active]
        if self.stopped or now - world.stamp > self.max_age:
            status.state = State.STOPPED if self.stopped else State.STALE
            return self._all_stop(active, status)
        model = self.tracker.update(world)
        status.ball_region = model.ball.region
        if not model.ball.active:
            status.state = State.BALL_LOST
            self._last_ball = None
            return self._all_stop(active, status)
        self._watch_goals(model, now)
        decision = decide(model, self.keeper_id, self._labels)
        self._labels = decision.labels
        commands: dict[int, Command] = {}
        goals: dict[int, tuple[float, float] | None] = dict.fromkeys(range(self.n))
        for i in range(self.n):
            robot = model.robots[i] if i < len(model.robots) else None
            rs = RobotStatus()
            status.robots[i] = rs
            if robot is None or not robot.active:
                self.behaviours[i].current = None  # it starts afresh when seen again
                continue
            rs.active, rs.region = True, robot.region
            rs.label = decision.labels.get(i, '')
            bm = self.behaviours[i]
            flip = self._front(i, robot, model, now)
            if flip:
                robot = robot.flipped()
            wanted = decision.roles.get(i, Role.WAIT)
            if bm.stalled:
                self.roles[i].release()  # no progress: let the director choose afresh
            locked = C.SKIP_ROLES_WHEN_LOCKED and bm.current is not None and \
                bm.current.locked(now) and wanted != Role.WAIT
            if locked and self.roles[i].role is not None:
                # Figure 5.10: while the behaviour is locked the role is not chosen again.
                role = self.roles[i].role
                run = bm.current
            else:
                role = self.roles[i].assign(wanted, now, force=wanted == Role.FORMATION and
                                            self.roles[i].role != Role.WAIT)
                req = self._role_fns[role](robot, model, self.roles[i].memory)
                if role != Ro.Role.KEEPER:
                    req = Ro.crease_guard(robot, req)
                run = bm.select(req, robot, model, now, Ro.OFFERED[role])
            cmd = bm.command(robot, model, paths.get(i), now)
            commands[i] = flipped(cmd) if flip else cmd
            run = bm.current or run
            rs.role, rs.behaviour, rs.stalls = role, run.kind, bm.stalls
            if run.kind == Behaviour.GO_TO and run.request.target is not None:
                goals[i] = run.request.target
        status.score = (self.score[0], self.score[1])
        return StrategyOutput(commands, goals, status)

    # -------------------------------------------------------------------------------------
    def _all_stop(self, active: list[int], status: Status) -> StrategyOutput:
        for i in range(self.n):
            status.robots[i] = RobotStatus(behaviour=Behaviour.STOP if i in active else '',
                                           active=i in active)
            self.behaviours[i].current = None
        return StrategyOutput(
            dict.fromkeys(active, STOP_COMMAND), dict.fromkeys(range(self.n)), status
        )

    def _watch_goals(self, model: WorldModel, now: float) -> None:
        """Match score (5.3) and Wait (5.2.2.10): a ball entering a goal, or one that jumps
        from a goal mouth to the centre spot (a simulator or referee putting it back), is a
        goal; every robot then waits 200 ms."""
        ball = model.ball.centre
        team = None
        in_goal = model.ball.region in (R.GOAL_HOME, R.GOAL_OPPONENT)
        if in_goal and not self._in_goal:
            team = Team.HOME if ball[0] > 0 else Team.OPPONENT
        elif not in_goal and self._last_ball is not None and not self._in_goal:
            lb = self._last_ball
            if (
                dist(lb, ball) > C.GOAL_JUMP
                and math.hypot(*ball) < 0.05
                and abs(lb[0]) > FIELD.half_length - 0.10
                and abs(lb[1]) < FIELD.goal_width / 2 + 0.03
            ):
                team = Team.HOME if lb[0] > 0 else Team.OPPONENT
        self._in_goal = in_goal
        self._last_ball = ball
        if team is None:
            return
        self.score[0 if team == Team.HOME else 1] += 1
        for rm, bm in zip(self.roles, self.behaviours):
            rm.assign(Role.WAIT, now, force=True)
            bm.current = None  # "all robots are stopped": running behaviours end too
