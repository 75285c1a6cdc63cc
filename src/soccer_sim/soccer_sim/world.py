"""The simulated field: a pymunk world of walls, goals, six differential-drive robots and the ball.

Pure Python (no rclpy), deterministic: the same config (seed) and the same calls give the same
run. Time only moves in `step(dt)`, in fixed physics substeps.

    w = SimWorld(SimConfig(seed=1, opponent='chasers'))
    w.receive_frame(0, 8, 10)     # a good RF frame for robot 0 completed now: runs 100 ms
    w.step(0.04)
    snap = w.ground_truth()       # WorldSnapshot(stamp=w.time, ...)
    w.score, w.goals

Frames follow INTERFACES.md (field frame, home team attacks +x). The home robots obey (way,
power) through the shared table of soccer_msgs_py.rf_protocol; opponents are driven by a
policy plug-in (soccer_sim.policies: `idle`, `chasers`, the panel of soccer_sim.panel, or any
`module:Class`) that reads the simulator's own state.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from soccer_msgs_py import rf_protocol
from soccer_msgs_py.geometry import (
    BALL,
    COVER,
    FIELD,
    NUM_HOME_ROBOTS,
    NUM_OPPONENTS,
    BallGeometry,
    CoverGeometry,
    FieldGeometry,
    normalize_angle,
)
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot

from .policies import OpponentPolicy, PolicyContext, RobotView, TeamView, load_policy, policy_names

# Reserved (issue 15): the yellow robots obey RF frames on a port of their own; no policy
# drives them (SimWorld.opponent_policy is None).
RADIO = 'radio'
# The names known when this module was imported; SimConfig also takes `module:Class`.
OPPONENT_POLICIES = (*policy_names(), RADIO)
HOME, OPPONENT = 'home', 'opponent'


@dataclass(frozen=True)
class SimConfig:
    seed: int = 0
    opponent: str = 'chasers'
    field: FieldGeometry = FIELD
    cover: CoverGeometry = COVER
    ball: BallGeometry = BALL
    # Fixed physics step: 5 ms keeps a 0.6 m/s robot to 3 mm per step (walls are solid).
    physics_dt: float = 1.0 / 200.0
    # Top wheel (ground) speed at power 10. Thesis 2.1.1: Tamiya twin-motor gearbox at 58:1,
    # ~212 rpm no-load at 3 V; on 56 mm tyres that is 0.62 m/s, a little less under load.
    top_speed: float = 0.6
    # Distance between the two wheels of a 10 cm robot (thesis 3.2).
    track: float = 0.08
    # First-order motor/gearbox response (small DC motors spin up in about a tenth of a second).
    motor_tau: float = 0.1
    # A 10 cm robot with a gearbox, PCB, a 9 V and a Li-ion cell (thesis 2.1): ~0.3 kg.
    robot_mass: float = 0.3
    # A golf-ball sized ball (46 g), slowed by rolling friction on the carpet.
    ball_mass: float = 0.046
    ball_rolling_decel: float = 0.3   # m/s^2, a rolling-resistance coefficient of ~0.03
    ball_elasticity: float = 0.8      # against the walls (x1.0) and robots (x0.5)
    # Goals: the ball goes back to the centre spot this long after a goal (thesis's restart).
    restart_delay: float = 1.0
    # Opponents' top wheel speed as a fraction of top_speed (a moderate opponent).
    opponent_speed: float = 0.6
    # Random offsets of the kickoff placement (metres), drawn from the seed; 0 = exact.
    kickoff_jitter: float = 0.01
    # Free ball (ours, as the small-size leagues' referees do): a ball that has stayed within
    # free_ball_radius of one spot for free_ball_after seconds (two robots pinning it in a
    # corner, which round robots cannot break) is put on the free-ball spot of its quarter,
    # robots staying where they are. 0 turns the rule off.
    free_ball_after: float = 10.0
    free_ball_radius: float = 0.05
    # The blue team driven by a policy plug-in too, at the opponents' speed, instead of by its
    # radio: a match between two scripted teams, the reference for any figure of the panel
    # (a policy against itself is an even match). '' = the radio.
    home_policy: str = ''

    def __post_init__(self) -> None:
        if self.opponent != RADIO:
            load_policy(self.opponent)   # a ValueError that names the known ones
        if self.home_policy:
            load_policy(self.home_policy)
        for name in ('physics_dt', 'top_speed', 'track', 'motor_tau', 'robot_mass', 'ball_mass'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be positive, got {getattr(self, name)}')
        if self.restart_delay < 0 or self.ball_rolling_decel < 0:
            raise ValueError('restart_delay and ball_rolling_decel must be >= 0')
        if self.free_ball_after < 0 or not self.free_ball_radius > 0:
            raise ValueError('free_ball_after must be >= 0 and free_ball_radius positive')
        if not 0.0 <= self.opponent_speed <= 1.0:
            raise ValueError(f'opponent_speed must be in 0..1, got {self.opponent_speed}')


# Kickoff formation (our choice): robot 0, the thesis's keeper NK (5.3), on the goal line and
# two forwards in the own half, facing the opponent; opponents mirrored, so opponent 0 keeps
# their goal. (x, y, heading) for the home team.
KICKOFF_HOME = ((-0.78, 0.0, 0.0), (-0.30, 0.20, 0.0), (-0.30, -0.20, 0.0))


def free_ball_spots(f: FieldGeometry = FIELD) -> tuple[tuple[float, float], ...]:
    """The four free-ball spots (ours): the centres of the field's quarters."""
    return tuple((sx * f.half_length / 2.0, sy * f.half_width / 2.0)
                 for sx in (-1.0, 1.0) for sy in (-1.0, 1.0))


# Walls are 2 cm thick (our choice), standing just outside the field lines so their inner faces
# are on them.
WALL_HALF_THICKNESS = 0.01


def wall_segments(f: FieldGeometry = FIELD, t: float = WALL_HALF_THICKNESS
                  ) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Centre lines of the walls: the field's, and each goal's sides and back (opening at the
    mouth)."""
    hl, hw, gw, gd = f.half_length, f.half_width, f.goal_width / 2.0, f.goal_depth
    segs = []
    for s in (-1.0, 1.0):
        yw = s * (hw + t)
        segs.append(((-hl - t, yw), (hl + t, yw)))                      # long walls
        xw = s * (hl + t)
        segs.append(((xw, gw + t), (xw, hw + t)))                       # short walls beside
        segs.append(((xw, -hw - t), (xw, -gw - t)))                     # ... the goal mouth
        xb = s * (hl + gd + t)
        segs.append(((s * hl, gw + t), (xb, gw + t)))                   # goal side walls
        segs.append(((s * hl, -gw - t), (xb, -gw - t)))
        segs.append(((xb, -gw - t), (xb, gw + t)))                      # goal back wall
    return segs


@dataclass
class _Robot:
    team: str
    index: int
    body: pymunk.Body
    shape: pymunk.Shape
    target: tuple[float, float] = (0.0, 0.0)   # wheel ground speeds wanted (left, right), m/s
    command: tuple[int, int] = (rf_protocol.STOP_WAY, 0)
    expiry_ns: int = -1                         # sim time (ns) at which the last good frame ends
    drive_dir: float = 0.0                      # direction the body was last driven along

    def pose(self) -> RobotPose:
        x, y = self.body.position
        return RobotPose(float(x), float(y), normalize_angle(float(self.body.angle)))


class SimWorld:
    def __init__(self, config: SimConfig = SimConfig()) -> None:
        self.config = c = config
        self._rng = np.random.default_rng(c.seed)
        self._steps = 0            # physics substeps done
        # Sim time asked for through step(), in integer nanoseconds so that stamps do not drift;
        # physics lags it by less than one substep.
        self._time_ns = 0
        self._pdt_ns = int(round(c.physics_dt * 1e9))
        self._score = [0, 0]
        self.goals: list[dict] = []
        self._restart_at: float | None = None   # a goal is pending restart at this time
        self.free_balls: list[dict] = []         # {'time', 'from', 'to'} of each free ball
        self._still_since: tuple[float, float, float] | None = None  # (t, x, y) ball anchor
        self._space = pymunk.Space()
        self._space.gravity = (0.0, 0.0)
        self._space.iterations = 20
        # pymunk's defaults are for pixels; in metres allow only 0.2 mm of overlap.
        self._space.collision_slop = 0.0002
        # Push overlaps apart quickly (20 % per 5 ms step) so a robot driving at a wall stays
        # within one step's travel of it.
        self._space.collision_bias = 0.8 ** (1.0 / c.physics_dt)
        self._add_walls()
        r = c.cover.body_size / 2.0
        self._robot_radius = r
        moment = pymunk.moment_for_circle(c.robot_mass, 0.0, r)
        self.home: list[_Robot] = []
        self.opponents: list[_Robot] = []
        teams = ((HOME, NUM_HOME_ROBOTS, self.home), (OPPONENT, NUM_OPPONENTS, self.opponents))
        for team, n, out in teams:
            for i in range(n):
                body = pymunk.Body(c.robot_mass, moment)
                shape = pymunk.Circle(body, r)
                shape.elasticity, shape.friction = 0.5, 0.3
                self._space.add(body, shape)
                out.append(_Robot(team, i, body, shape))
        br = c.ball.radius
        self._ball = pymunk.Body(c.ball_mass, pymunk.moment_for_circle(c.ball_mass, 0.0, br))
        ball_shape = pymunk.Circle(self._ball, br)
        ball_shape.elasticity, ball_shape.friction = c.ball_elasticity, 0.1
        self._space.add(self._ball, ball_shape)
        # The policies (yellow's, and blue's with home_policy) share the world's generator,
        # drawn after the kickoff jitter.
        self.opponent_policy: OpponentPolicy | None = None
        self.home_policy: OpponentPolicy | None = None
        ctx = PolicyContext(top_speed=c.top_speed, max_speed=c.top_speed * c.opponent_speed,
                            track=c.track, robot_radius=r, ball_radius=br, rng=self._rng)
        if c.opponent != RADIO:
            self.opponent_policy = load_policy(c.opponent)(ctx)
        if c.home_policy:
            self.home_policy = load_policy(c.home_policy)(ctx)
        self.kickoff()

    # --- building -------------------------------------------------------------------------
    def _add_walls(self) -> None:
        t = WALL_HALF_THICKNESS
        for a, b in wall_segments(self.config.field):
            seg = pymunk.Segment(self._space.static_body, a, b, t)
            seg.elasticity, seg.friction = 1.0, 0.3
            self._space.add(seg)

    # --- placement --------------------------------------------------------------------------
    def kickoff(self) -> None:
        """Both teams in kickoff formation, ball at rest on the centre spot."""
        j = self.config.kickoff_jitter
        for i, (x, y, th) in enumerate(KICKOFF_HOME):
            dx, dy = self._rng.uniform(-j, j, 2) if j > 0 else (0.0, 0.0)
            self.place_robot(HOME, i, x + dx, y + dy, th)
            dx, dy = self._rng.uniform(-j, j, 2) if j > 0 else (0.0, 0.0)
            mx, my, _ = KICKOFF_HOME[i]
            self.place_robot(OPPONENT, i, -mx + dx, -my + dy, math.pi)
        self.place_ball(0.0, 0.0)
        self._still_since = None
        self._restart_at = None
        for policy in (self.opponent_policy, self.home_policy):
            if policy is not None:
                policy.reset()

    def put_ball(self, x: float, y: float) -> tuple[float, float]:
        """A person puts the ball at rest at (x, y), moved onto the field if outside it; a
        pending restart is cancelled and the free-ball count starts again. Returns the spot."""
        f, r = self.config.field, self.config.ball.radius
        x = max(-f.half_length + r, min(f.half_length - r, float(x)))
        y = max(-f.half_width + r, min(f.half_width - r, float(y)))
        self.place_ball(x, y)
        self._restart_at = None
        self._still_since = None
        return (x, y)

    def _team(self, team: str) -> list[_Robot]:
        if team == HOME:
            return self.home
        if team == OPPONENT:
            return self.opponents
        raise ValueError(f'team must be {HOME!r} or {OPPONENT!r}, got {team!r}')

    def place_robot(self, team: str, index: int, x: float, y: float, theta: float) -> None:
        r = self._team(team)[index]
        r.body.position = (x, y)
        r.body.angle = theta
        r.body.velocity = (0.0, 0.0)
        r.body.angular_velocity = 0.0
        r.drive_dir = theta
        self._space.reindex_shapes_for_body(r.body)

    def place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        self._ball.position = (x, y)
        self._ball.velocity = (vx, vy)
        self._ball.angular_velocity = 0.0
        self._space.reindex_shapes_for_body(self._ball)

    # --- inputs ---------------------------------------------------------------------------
    def receive_frame(self, robot: int, way: int, power: int, team: str = HOME) -> None:
        """A good RF frame for robot `robot` of `team` completed now: it runs for 100 ms.
        The opponents obey frames only with `opponent='radio'` (their own radio)."""
        robots = self._team(team)
        if team == OPPONENT and self.config.opponent != RADIO:
            raise ValueError(f'the opponents obey frames only with opponent={RADIO!r}')
        if not 0 <= robot < len(robots):
            raise ValueError(f'robot must be 0..{len(robots) - 1}, got {robot}')
        rf_protocol.wheels(way, power)  # raises for anything a robot would reject
        r = robots[robot]
        r.command = (way, power)
        # Thesis 2.2 / INTERFACES.md: a good frame runs for 100 ms, then the robot stops.
        r.expiry_ns = self._time_ns + int(round(rf_protocol.TIMEOUT_S * 1e9))

    # --- state ----------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time_ns / 1e9

    @property
    def time_ns(self) -> int:
        return self._time_ns

    @property
    def physics_time(self) -> float:
        return self._steps * self._pdt_ns / 1e9

    @property
    def score(self) -> tuple[int, int]:
        return (self._score[0], self._score[1])

    @property
    def ball_position(self) -> tuple[float, float]:
        x, y = self._ball.position
        return (float(x), float(y))

    @property
    def ball_velocity(self) -> tuple[float, float]:
        vx, vy = self._ball.velocity
        return (float(vx), float(vy))

    def home_poses(self) -> list[RobotPose]:
        return [r.pose() for r in self.home]

    def opponent_poses(self) -> list[RobotPose]:
        return [r.pose() for r in self.opponents]

    def robot_velocity(self, team: str, index: int) -> tuple[float, float, float]:
        """(forward speed m/s, sideways speed m/s, yaw rate rad/s) of a robot."""
        b = self._team(team)[index].body
        c, s = math.cos(b.angle), math.sin(b.angle)
        vx, vy = b.velocity
        return (vx * c + vy * s, -vx * s + vy * c, float(b.angular_velocity))

    def command_active(self, robot: int, team: str = HOME) -> bool:
        """Whether robot `robot` of `team` is still running its last good frame."""
        return self._steps * self._pdt_ns < self._team(team)[robot].expiry_ns

    def ground_truth(self) -> WorldSnapshot:
        x, y = self.ball_position
        return WorldSnapshot(stamp=self.time, home=tuple(self.home_poses()),
                             opponents=tuple((p.x, p.y) for p in self.opponent_poses()),
                             ball=Ball(x, y))

    # --- time -----------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        """Advances sim time by dt seconds, running every fixed physics substep that ends in it."""
        if dt < 0:
            raise ValueError(f'dt must be >= 0, got {dt}')
        self.advance_to_ns(self._time_ns + int(round(dt * 1e9)))

    def advance_to_ns(self, time_ns: int) -> None:
        """Advances sim time to `time_ns` (integer nanoseconds; never backwards)."""
        self._time_ns = max(self._time_ns, int(time_ns))
        while (self._steps + 1) * self._pdt_ns <= self._time_ns:
            self._substep()

    def _substep(self) -> None:
        dt = self._pdt_ns / 1e9
        start_ns = self._steps * self._pdt_ns  # start of this substep
        now = start_ns / 1e9
        # the robots on a radio (those of a team without a policy) run their last good frame
        # for 100 ms, through the same table and motor model
        k = self.config.top_speed / rf_protocol.MAX_POWER
        for team, robots, policy in ((HOME, self.home, self.home_policy),
                                     (OPPONENT, self.opponents, self.opponent_policy)):
            if policy is not None:
                for r, (left, right) in zip(robots, policy.wheels(self._team_view(now, team))):
                    r.target = (float(left), float(right))
                continue
            for r in robots:
                if start_ns < r.expiry_ns:
                    left, right = rf_protocol.wheels(*r.command)
                else:
                    left, right = 0, 0
                r.target = (left * k, right * k)
        alpha = 1.0 - math.exp(-dt / self.config.motor_tau)
        for r in self.home + self.opponents:
            self._drive(r, alpha)
        self._space.step(dt)
        self._roll_ball(dt)
        self._steps += 1
        self._referee(self.physics_time)

    def _drive(self, r: _Robot, alpha: float) -> None:
        """Differential drive: wheel speeds approach their targets first-order; no sideways slip."""
        b = r.body
        half = self.config.track / 2.0
        vx, vy = b.velocity
        # The speed it has now along the way it was driven (collisions may have changed it).
        v = vx * math.cos(r.drive_dir) + vy * math.sin(r.drive_dir)
        w = b.angular_velocity
        vl, vr = v - w * half, v + w * half
        vl += (r.target[0] - vl) * alpha
        vr += (r.target[1] - vr) * alpha
        v, w = (vl + vr) / 2.0, (vr - vl) / (2.0 * half)
        # No sideways slip: the body moves along its heading; over a step that turns by w*dt
        # the chord of the arc points half way through the turn.
        r.drive_dir = b.angle + 0.5 * w * self.config.physics_dt
        b.velocity = (v * math.cos(r.drive_dir), v * math.sin(r.drive_dir))
        b.angular_velocity = w

    def _roll_ball(self, dt: float) -> None:
        b = self._ball
        vx, vy = b.velocity
        speed = math.hypot(vx, vy)
        if speed > 0.0:
            k = max(0.0, speed - self.config.ball_rolling_decel * dt) / speed
            b.velocity = (vx * k, vy * k)
        b.angular_velocity = 0.0  # spin is not modelled (seen from above it does not matter)

    def _referee(self, now: float) -> None:
        f = self.config.field
        x, y = self.ball_position
        if self._restart_at is not None:
            if now >= self._restart_at - 1e-9:
                self._restart_at = None
                self.place_ball(0.0, 0.0)  # thesis restart: ball to the centre, robots stay
                self._still_since = None
            return
        self._watch_free_ball(now, x, y)
        r = self.config.ball.radius
        inside_mouth = abs(y) < f.goal_width / 2.0
        if inside_mouth and x - r > f.half_length:
            team = HOME       # wholly inside the opponent's goal (+x): the home team scores
        elif inside_mouth and x + r < -f.half_length:
            team = OPPONENT
        else:
            return
        self._score[0 if team == HOME else 1] += 1
        self.goals.append({'team': team, 'time': now})
        self._restart_at = now + self.config.restart_delay

    def _watch_free_ball(self, now: float, x: float, y: float) -> None:
        c = self.config
        if c.free_ball_after <= 0:
            return
        a = self._still_since
        if a is None or math.hypot(x - a[1], y - a[2]) > c.free_ball_radius:
            self._still_since = (now, x, y)
            return
        if now - a[0] < c.free_ball_after - 1e-9:
            return
        spot = self._free_ball_spot(x, y)
        self.free_balls.append({'time': now, 'from': (x, y), 'to': spot})
        self.place_ball(*spot)
        self._still_since = (now, spot[0], spot[1])

    def _free_ball_spot(self, x: float, y: float) -> tuple[float, float]:
        """The spot of the ball's quarter, else the nearest one no robot stands on, those in
        the ball's half first (a free ball does not change ends)."""
        clear = self._robot_radius + self.config.ball.radius + 0.01
        robots = [r.body.position for r in self.home + self.opponents]
        spots = sorted(free_ball_spots(self.config.field),
                       key=lambda s: ((s[0] > 0) != (x >= 0), math.hypot(s[0] - x, s[1] - y)))
        for s in spots:
            if all(math.hypot(s[0] - p[0], s[1] - p[1]) >= clear for p in robots):
                return s
        return spots[0]

    # --- opponents ------------------------------------------------------------------------
    def _team_view(self, now: float, team: str = OPPONENT) -> TeamView:
        """What a team's policy sees: the true state, that team's robots as own (headings
        unwrapped, as the built-in policies always had them); the blue team attacks +x."""
        def view(r: _Robot) -> RobotView:
            b = r.body
            x, y = b.position
            vx, vy = b.velocity
            return RobotView(float(x), float(y), float(b.angle), float(vx),
                             float(vy), float(b.angular_velocity))
        own, others = self._team(team), self.home if team == OPPONENT else self.opponents
        return TeamView(time=now, own=tuple(view(r) for r in own),
                        others=tuple(view(r) for r in others), ball=self.ball_position,
                        ball_velocity=self.ball_velocity, field=self.config.field,
                        attack_sign=1.0 if team == HOME else -1.0)
