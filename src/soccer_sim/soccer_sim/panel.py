"""The opponent panel (issue 16): simple, sensible scripted teams to measure the strategy on.

`chasers_fast` drives at the blue team's top speed (`ctx.top_speed`: the same robots); the
others, as `chasers`, at `ctx.max_speed` (the simulator's `opponent_speed`, 60 % by default),
as in issue 16's measurements. All randomness comes from `ctx.rng` (the world's seeded
generator), so seeded matches repeat.

- `chasers_fast`: `chasers` at our top speed.
- `chasers_defender`: `chasers` with one attacker; robot 2 stands on the line from the ball to
  its own goal and clears a ball that comes near that goal.
- `keeper_pushers`: a beginner's team: a keeper on its line between the posts at the ball's
  y, two robots that get behind the ball and push it toward the other goal.
- `all_chase`: all three get behind the ball and push it toward the other goal.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

from .builtin import Chasers
from .policies import OpponentPolicy, PolicyContext, RobotView, TeamView, register

HESITATION_PERIOD = 0.5     # s between two draws of a robot's small target offset
HESITATION_SIGMA = 0.01     # m, the offset's standard deviation (as `chasers`)
KEEPER_OFF_LINE = 0.02      # m between the keeper's body and its goal line
POST_MARGIN = 0.03          # m: the keeper's centre stays this far inside the posts
PUSH_THROUGH = 0.15         # m beyond the ball a lined-up pusher drives to
DEFEND_DEPTH = 0.35         # m from its goal's centre the defender stands, on the ball's line
CLEAR_RANGE = 0.45          # m: a ball this near its goal is cleared by the defender


def clip_wheels(w: tuple[float, float], vmax: float) -> tuple[float, float]:
    """Scales (left, right) so that the faster wheel runs at most vmax."""
    m = max(abs(w[0]), abs(w[1]))
    return w if m <= vmax else (w[0] * vmax / m, w[1] * vmax / m)


@register('chasers_fast')
class ChasersFast(Chasers):
    """`chasers` at the blue team's top speed."""

    @property
    def vmax(self) -> float:
        return self.ctx.top_speed


@register('chasers_defender')
class ChasersDefender(Chasers):
    """Keeper (0) and attacker (1) as `chasers`; robot 2 covers its goal and clears."""

    def wheels(self, view: TeamView) -> list[tuple[float, float]]:
        out = [self._keeper(view, view.own[0])]
        out += self._attack(view, (1,))
        d = view.own[2]
        gx = view.own_goal_x
        bx, by = view.ball
        to_goal = math.hypot(bx - gx, by)
        # Goal side of the ball (nearer its own goal line than the ball is).
        goal_side = (d.x - bx) * (gx - bx) > 0.0
        if to_goal < CLEAR_RANGE and goal_side:
            out += self._attack(view, (2,))
        else:
            tx, ty = defend_point(view, self.ctx, DEFEND_DEPTH)
            face = math.atan2(by - d.y, bx - d.x)
            out.append(clip_wheels(self.drive_to(d, tx, ty, view, speed=self.vmax, face=face),
                                   self.vmax))
        return out


def defend_point(view: TeamView, ctx: PolicyContext, depth: float) -> tuple[float, float]:
    """On the line from its goal's centre to the ball, `depth` out (less if the ball is
    nearer), never closer to the goal line than a robot's diameter."""
    gx = view.own_goal_x
    bx, by = view.ball
    dx, dy = bx - gx, by
    n = max(1e-9, math.hypot(dx, dy))
    d = min(depth, max(0.0, n - 0.12))
    tx, ty = gx + dx / n * d, dy / n * d
    inner = gx + view.attack_sign * 2.0 * ctx.robot_radius
    tx = min(tx, inner) if view.attack_sign < 0 else max(tx, inner)
    return tx, ty


class _Pushers(OpponentPolicy):
    """Shared by the beginner's teams: keeper on its line, pushers behind the ball."""

    def __init__(self, ctx: PolicyContext) -> None:
        super().__init__(ctx)
        self._until = [0.0, 0.0, 0.0]
        self._offset = [(0.0, 0.0)] * 3

    def reset(self) -> None:
        self._until = [0.0, 0.0, 0.0]
        self._offset = [(0.0, 0.0)] * 3

    def keeper(self, view: TeamView, r: RobotView) -> tuple[float, float]:
        """On its line at the ball's y, between the posts; parallel to the line when there."""
        f, s = view.field, -view.attack_sign
        x = view.own_goal_x - s * (self.ctx.robot_radius + KEEPER_OFF_LINE)
        lim = f.goal_width / 2.0 - POST_MARGIN
        y = max(-lim, min(lim, view.ball[1]))
        v = self.ctx.max_speed
        return clip_wheels(self.drive_to(r, x, y, view, speed=v, face=math.pi / 2), v)

    def pusher(self, view: TeamView, k: int) -> tuple[float, float]:
        """Gets behind the ball (seen from the other goal's centre), then drives through it."""
        r, c = view.own[k], self.ctx
        if view.time >= self._until[k]:      # a little seeded hesitation
            self._until[k] = view.time + HESITATION_PERIOD
            self._offset[k] = tuple(float(v) for v in c.rng.normal(0.0, HESITATION_SIGMA, 2))
        bx, by = view.ball
        ux, uy = view.their_goal_x - bx, -by
        n = max(1e-9, math.hypot(ux, uy))
        ux, uy = ux / n, uy / n
        along = (r.x - bx) * ux + (r.y - by) * uy           # < 0: behind the ball
        lateral = (r.x - bx) * -uy + (r.y - by) * ux
        standoff = c.robot_radius + c.ball_radius + 0.01
        if along < -0.5 * c.robot_radius and abs(lateral) < 0.03:
            tx, ty = bx + ux * PUSH_THROUGH, by + uy * PUSH_THROUGH
        else:
            tx, ty = bx - ux * standoff, by - uy * standoff
            if along > -0.5 * c.robot_radius:               # beside or ahead: go round
                side = 1.0 if lateral >= 0 else -1.0
                tx, ty = tx - uy * side * 1.5 * standoff, ty + ux * side * 1.5 * standoff
            tx, ty = tx + self._offset[k][0], ty + self._offset[k][1]
        f = view.field
        ty = max(-f.half_width + c.robot_radius, min(f.half_width - c.robot_radius, ty))
        tx = max(-f.half_length - f.goal_depth, min(f.half_length + f.goal_depth, tx))
        return clip_wheels(self.drive_to(r, tx, ty, view, speed=c.max_speed), c.max_speed)


@register('keeper_pushers')
class KeeperPushers(_Pushers):
    """Keeper on its line; robots 1 and 2 both push the ball toward the other goal."""

    def wheels(self, view: TeamView) -> Sequence[tuple[float, float]]:
        return [self.keeper(view, view.own[0]), self.pusher(view, 1), self.pusher(view, 2)]


@register('all_chase')
class AllChase(_Pushers):
    """No keeper: all three push the ball toward the other goal."""

    def wheels(self, view: TeamView) -> Sequence[tuple[float, float]]:
        return [self.pusher(view, k) for k in range(len(view.own))]
