"""The strategy's world model (thesis 5.4): robot and ball structures, lines and intersections.

Figure 5.28 (robot): centre, grid cell, field region, heading, ball angle, angle to the ball's
predicted position, goal angle, active. Figure 5.30 (ball): centre, cell, region, old centre,
velocity, direction line, angle, predicted position 1 s ahead, stuck, active.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

from soccer_msgs_py.geometry import FIELD, GRID, normalize_angle
from soccer_msgs_py.types import WorldSnapshot

from . import constants as C
from .regions import region_of
from .tracking import Gains, PlanarTrack

# Ours: the filters' gains (tracking.py); high, since vision's errors are well under a
# millimetre, with a velocity restart on a bounce or a knock.
BALL_GAINS = Gains(alpha=C.TRACK_ALPHA, beta=C.TRACK_BETA, jump=C.TRACK_JUMP, max_gap=0.2)
ROBOT_GAINS = Gains(alpha=C.TRACK_ALPHA, beta=C.TRACK_BETA, jump=C.TRACK_JUMP, max_gap=0.2)
HEADING_GAINS = Gains(alpha=C.TRACK_ALPHA, beta=C.TRACK_BETA, jump=math.radians(25),
                      max_gap=0.2)

Point = tuple[float, float]

HOME_GOAL: Point = (FIELD.home_goal_x, 0.0)
ENEMY_GOAL: Point = (FIELD.opponent_goal_x, 0.0)


# --- 5.4.2 line equations ----------------------------------------------------------------
@dataclass(frozen=True)
class Line:
    """a*x + b*y = c through two points, with the direction from the first to the second."""
    a: float
    b: float
    c: float
    origin: Point
    direction: Point  # unit vector

    @classmethod
    def through(cls, p: Point, q: Point) -> Line:
        dx, dy = q[0] - p[0], q[1] - p[1]
        n = math.hypot(dx, dy)
        if n == 0.0:
            raise ValueError('a line needs two different points')
        a, b = -dy / n, dx / n
        return cls(a, b, a * p[0] + b * p[1], p, (dx / n, dy / n))

    @classmethod
    def from_heading(cls, p: Point, heading: float) -> Line:
        return cls.through(p, (p[0] + math.cos(heading), p[1] + math.sin(heading)))

    def distance(self, p: Point) -> float:
        return abs(self.a * p[0] + self.b * p[1] - self.c)

    def along(self, p: Point) -> float:
        """Signed distance of p's projection from the origin, along the direction."""
        (ox, oy), (dx, dy) = self.origin, self.direction
        return (p[0] - ox) * dx + (p[1] - oy) * dy


def intersection(l1: Line, l2: Line) -> Point | None:
    """The crossing of two lines, None when they are parallel."""
    det = l1.a * l2.b - l2.a * l1.b
    if abs(det) < 1e-12:
        return None
    return ((l1.c * l2.b - l2.c * l1.b) / det, (l1.a * l2.c - l2.a * l1.c) / det)


def unit(v: Point) -> Point:
    """v scaled to length 1 ((1, 0) for a zero vector)."""
    n = math.hypot(*v)
    return (1.0, 0.0) if n < 1e-9 else (v[0] / n, v[1] / n)


def unit_to(a: Point, b: Point) -> Point:
    """The unit vector from a toward b ((1, 0) when they coincide)."""
    return unit((b[0] - a[0], b[1] - a[1]))


def dist(p: Point, q: Point) -> float:
    return math.hypot(q[0] - p[0], q[1] - p[1])


def angle_to(p: Point, q: Point) -> float:
    return math.atan2(q[1] - p[1], q[0] - p[0])


# --- structures ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotModel:
    """Figure 5.28 for one home robot."""
    id: int
    active: bool
    centre: Point
    heading: float
    cell: tuple[int, int] | None
    region: int | None
    ball_angle: float      # heading minus the angle to the ball, (-pi, pi]
    new_ball_angle: float  # same for the ball's predicted position
    goal_angle: float      # same for the enemy goal's centre

    def relative(self, p: Point) -> float:
        """Angle of p seen from the robot, relative to its heading (left positive)."""
        return normalize_angle(angle_to(self.centre, p) - self.heading)

    def flipped(self) -> RobotModel:
        """The same robot with its front and back swapped (ours: the robots are round and
        push with either end; movement.flipped maps its commands back)."""
        def f(a: float) -> float:
            return normalize_angle(a + math.pi)
        return replace(self, heading=f(self.heading), ball_angle=f(self.ball_angle),
                       new_ball_angle=f(self.new_ball_angle), goal_angle=f(self.goal_angle))


@dataclass(frozen=True)
class BallState:
    """Figure 5.30."""
    active: bool
    centre: Point
    cell: tuple[int, int] | None
    region: int | None
    old_centre: Point
    velocity: Point
    speed: float
    angle: float           # direction of motion
    line: Line | None      # through old centre and centre; None when not moving
    predicted: Point       # 1 s ahead, kept inside the field
    stuck: bool
    pinned: bool = False   # ours: held within PIN_DISTANCE for PIN_TIME (a shorter "stuck")


@dataclass(frozen=True)
class WorldModel:
    stamp: float
    robots: tuple[RobotModel, ...]
    opponents: tuple[Point, ...]
    ball: BallState

    @property
    def opponent_keeper(self) -> Point | None:
        """3.3.3: the opponent nearest to its own goal."""
        if not self.opponents:
            return None
        return min(self.opponents, key=lambda o: dist(o, ENEMY_GOAL))

    def nearest_opponent_to_ball(self) -> tuple[Point | None, float]:
        if not self.opponents or not self.ball.active:
            return None, math.inf
        o = min(self.opponents, key=lambda o: dist(o, self.ball.centre))
        return o, dist(o, self.ball.centre)


def _clamp_robot(p: Point) -> Point:
    """A robot's place on the field or inside a goal (in line with its mouth): the keeper
    clears a ball from inside our goal (roles.keeper_clearance)."""
    x, y = _clamp_field(p)
    if abs(p[1]) < FIELD.goal_width / 2.0:
        lim = FIELD.half_length + FIELD.goal_depth
        x = min(max(p[0], -lim), lim)
    return (x, y)


def _clamp_field(p: Point) -> Point:
    hl, hw = FIELD.half_length, FIELD.half_width
    return (min(max(p[0], -hl), hl), min(max(p[1], -hw), hw))


class BallTracker:
    """Keeps the ball's recent centres: velocity, direction line, prediction, stuck (5.4.1)."""

    def __init__(self) -> None:
        self._history: deque[tuple[float, Point]] = deque()
        self._still_since: float | None = None
        self._still_at: Point | None = None
        self._pin: tuple[float, Point] | None = None
        self._track = PlanarTrack(BALL_GAINS)

    def reset(self) -> None:
        self._history.clear()
        self._still_since = None
        self._still_at = None
        self._pin = None
        self._track.reset()

    def update(self, t: float, centre: Point | None) -> BallState:
        nan = (math.nan, math.nan)
        if centre is None:
            # The ball is lost: its history no longer describes its motion.
            self.reset()
            return BallState(False, nan, None, None, nan, (0.0, 0.0), 0.0, 0.0, None, nan, False)
        if self._history and t < self._history[-1][0]:
            self.reset()  # time went backwards (a replayed bag restarted)
        self._history.append((t, centre))
        while len(self._history) > 2 and t - self._history[1][0] >= C.BALL_VELOCITY_WINDOW:
            self._history.popleft()
        t0, old = self._history[0]
        dt = t - t0
        self._track.update(t, *centre)
        if C.TRACKING_FILTER:
            vel = self._track.velocity
            old = (centre[0] - vel[0] * dt, centre[1] - vel[1] * dt)
        elif dt > 1e-6:
            vel = ((centre[0] - old[0]) / dt, (centre[1] - old[1]) / dt)
        else:
            vel = (0.0, 0.0)
        speed = math.hypot(*vel)
        moving = speed >= C.BALL_MOVING_SPEED and dist(old, centre) > 1e-6
        line = Line.through(old, centre) if moving else None
        angle = math.atan2(vel[1], vel[0]) if moving else 0.0
        predicted = _clamp_field((centre[0] + vel[0] * C.BALL_PREDICT_TIME,
                                  centre[1] + vel[1] * C.BALL_PREDICT_TIME)) if moving else centre
        # Stuck: it has stayed within BALL_STUCK_DISTANCE of one point for BALL_STUCK_TIME.
        if self._still_at is None or dist(self._still_at, centre) > C.BALL_STUCK_DISTANCE:
            self._still_at, self._still_since = centre, t
        stuck = self._still_since is not None and t - self._still_since >= C.BALL_STUCK_TIME
        if self._pin is None or dist(self._pin[1], centre) > C.PIN_DISTANCE:
            self._pin = (t, centre)
        pinned = t - self._pin[0] >= C.PIN_TIME
        return BallState(True, centre, GRID.cell_of(*centre), region_of(*centre), old, vel, speed,
                         angle, line, predicted, stuck, pinned)


def robot_model(i: int, x: float, y: float, theta: float, active: bool,
                ball: BallState) -> RobotModel:
    if not active:
        nan = (math.nan, math.nan)
        return RobotModel(i, False, nan, 0.0, None, None, 0.0, 0.0, 0.0)
    c = (x, y)
    if ball.active:
        ba = normalize_angle(theta - angle_to(c, ball.centre))
        nba = normalize_angle(theta - angle_to(c, ball.predicted))
    else:
        ba = nba = 0.0
    ga = normalize_angle(theta - angle_to(c, ENEMY_GOAL))
    return RobotModel(i, True, c, theta, GRID.cell_of(x, y), region_of(x, y), ba, nba, ga)


class WorldTracker:
    """Turns snapshots into WorldModels, remembering what the ball did.

    `lead` (ours, seconds): our robots' poses are extrapolated this far ahead from their last
    two images, so that a command is chosen for where the robot will be when it runs (the
    image-to-air latency of the stack); 0 uses the poses as seen.
    """

    def __init__(self, lead: float = 0.0) -> None:
        self.ball_tracker = BallTracker()
        self.lead = lead
        self._last: dict[int, tuple[float, float, float, float]] = {}
        self._tracks: dict[int, PlanarTrack] = {}

    def _filtered_pose(self, i: int, t: float, x: float, y: float,
                       th: float) -> tuple[float, float, float]:
        """The pose predicted `lead` seconds ahead by the robot's tracking filter."""
        tr = self._tracks.setdefault(i, PlanarTrack(ROBOT_GAINS, HEADING_GAINS))
        tr.update(t, x, y, th)
        if self.lead <= 0:
            return x, y, th
        px, py = tr.position_at(t + self.lead)
        return px, py, tr.heading_at(t + self.lead)

    def _lead_pose(self, i: int, t: float, x: float, y: float,
                   th: float) -> tuple[float, float, float]:
        """The pose extrapolated `lead` seconds ahead from this image and the previous one."""
        prev = self._last.get(i)
        self._last[i] = (t, x, y, th)
        if self.lead <= 0 or prev is None:
            return x, y, th
        dt = t - prev[0]
        if not 1e-3 < dt <= 0.2:
            return x, y, th
        k = self.lead / dt
        return (x + (x - prev[1]) * k, y + (y - prev[2]) * k,
                normalize_angle(th + normalize_angle(th - prev[3]) * k))

    def update(self, world: WorldSnapshot) -> WorldModel:
        b = world.ball
        ball = self.ball_tracker.update(world.stamp, (b.x, b.y) if b.active else None)
        robots = []
        for i, r in enumerate(world.home):
            if r.active:
                pose = self._filtered_pose if C.TRACKING_FILTER else self._lead_pose
                x, y, th = pose(i, world.stamp, r.x, r.y, r.theta)
                x, y = _clamp_robot((x, y))
            else:
                self._last.pop(i, None)
                self._tracks.pop(i, None)
                x, y, th = r.x, r.y, r.theta
            robots.append(robot_model(i, x, y, th, r.active, ball))
        robots = tuple(robots)
        opps = tuple((float(x), float(y)) for x, y in world.opponents
                     if math.isfinite(x) and math.isfinite(y))
        return WorldModel(world.stamp, robots, opps, ball)
