"""The simulator's own opponents as plug-ins: `idle` (they stand still) and `chasers`.

`chasers`: robot 0 keeps goal (tracks the ball's y on its goal line); 1 and 2 go for the ball:
the one nearer the spot behind the ball gets behind it and pushes it toward the other goal,
the other follows up beside it. Every 0.5 s each of the two draws a small target offset from
the world's generator (a little seeded hesitation, so seeds give different games).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from soccer_msgs_py.geometry import normalize_angle

from .policies import OpponentPolicy, PolicyContext, RobotView, TeamView, register


def wheel_targets(r: RobotView, tx: float, ty: float, vmax: float, track: float,
                  face: float | None = None, tol: float = 0.01) -> tuple[float, float]:
    """Wheel speeds that take robot r to (tx, ty), forwards or backwards, then turn to face
    (either end); the faster wheel at most vmax."""
    dx, dy = tx - r.x, ty - r.y
    dist = math.hypot(dx, dy)
    th = r.heading
    if dist > tol:
        e = normalize_angle(math.atan2(dy, dx) - th)
        sign = 1.0
        if abs(e) > math.pi / 2:          # closer to drive backwards
            e, sign = normalize_angle(e - math.pi), -1.0
        v = sign * min(vmax, 3.0 * dist) * max(0.0, math.cos(e)) ** 2
        w = 6.0 * e
    else:
        v = 0.0
        w = 0.0 if face is None else 4.0 * normalize_angle(face - th)
        if face is not None and math.pi / 2 < abs(normalize_angle(face - th)):
            w = 4.0 * normalize_angle(face + math.pi - th)   # either end will do
    half = track / 2.0
    vl, vr = v - w * half, v + w * half
    m = max(abs(vl), abs(vr))
    if m > vmax:
        vl, vr = vl * vmax / m, vr * vmax / m
    return (vl, vr)


@register('idle')
class Idle(OpponentPolicy):
    """They stand still."""

    def wheels(self, view: TeamView) -> list[tuple[float, float]]:
        return [(0.0, 0.0) for _ in view.own]


@dataclass
class _Chaser:
    until: float = 0.0                        # when to draw a new target offset
    offset: tuple[float, float] = (0.0, 0.0)
    pushing: bool = False


@register('chasers')
class Chasers(OpponentPolicy):
    """Keeper on the goal line, an attacker pushing the ball home, a follower beside it."""

    def __init__(self, ctx: PolicyContext) -> None:
        super().__init__(ctx)
        self._state = [_Chaser() for _ in range(3)]

    @property
    def vmax(self) -> float:
        return self.ctx.max_speed

    def reset(self) -> None:
        self._state = [_Chaser() for _ in range(3)]

    def wheels(self, view: TeamView) -> list[tuple[float, float]]:
        out = [self._keeper(view, view.own[0])]
        out += self._attack(view, (1, 2))
        return out

    def _keeper(self, view: TeamView, keeper: RobotView) -> tuple[float, float]:
        f, rr = view.field, self.ctx.robot_radius
        s = -view.attack_sign           # +1: its own goal is at +x
        by = view.ball[1]
        gy = max(-f.goal_width / 2.0 + 0.03, min(f.goal_width / 2.0 - 0.03, by))
        return wheel_targets(keeper, s * (f.half_length - rr - 0.02), gy, self.vmax,
                             self.ctx.track, face=math.pi / 2)

    def _attack(self, view: TeamView, ids: Sequence[int]) -> list[tuple[float, float]]:
        """The robots `ids` push the ball toward the other goal: the one nearer the spot behind
        the ball attacks, the others follow up beside it."""
        f, rr, br = view.field, self.ctx.robot_radius, self.ctx.ball_radius
        vmax, s = self.vmax, -view.attack_sign
        bx, by = view.ball
        # Come from behind the ball, around it if needed. (Plain floats: this runs every
        # physics step and small numpy arrays are slow.)
        gx = s * (-f.half_length - 0.05)
        dx, dy = gx - bx, -by
        n = max(1e-9, math.hypot(dx, dy))
        dx, dy = dx / n, dy / n
        nx, ny = -dy, dx                        # the push direction's left normal
        push_angle = math.atan2(dy, dx)
        standoff = rr + br + 0.02
        hx, hy = bx - dx * standoff, by - dy * standoff   # the spot behind the ball
        # Two robots aiming at one spot only block each other.
        dist = [math.hypot(view.own[k].x - hx, view.own[k].y - hy) for k in ids]
        attacker = ids[dist.index(min(dist))]
        out = []
        for k in ids:
            r = view.own[k]
            st = self._state[k]
            if view.time >= st.until:
                st.until = view.time + 0.5
                st.offset = tuple(float(v) for v in self.ctx.rng.normal(0.0, 0.01, 2))
            rx, ry = r.x - bx, r.y - by
            along = rx * dx + ry * dy               # < 0: robot is behind the ball
            lateral = rx * nx + ry * ny
            side = 1.0 if lateral >= 0 else -1.0
            aligned = abs(math.cos(r.heading - push_angle)) > 0.95  # either end on
            face = None
            # Push once lined up behind the ball; keep pushing while it stays in front.
            if k == attacker and st.pushing:
                st.pushing = along < -0.3 * rr and abs(lateral) < 0.05
            elif k == attacker:
                st.pushing = along < -0.5 * rr and abs(lateral) < 0.025 and aligned
            else:
                st.pushing = False
            if k != attacker:
                tx, ty = bx - dx * 0.25 + nx * side * 0.15, by - dy * 0.25 + ny * side * 0.15
            elif st.pushing:
                tx, ty = bx + dx * 0.15, by + dy * 0.15      # lined up: drive through the ball
            elif along > -rr:                                 # ahead of it: round on our side
                tx, ty = hx + nx * side * standoff, hy + ny * side * standoff
            else:
                tx, ty, face = hx, hy, push_angle             # get behind it, turn to push
            if not st.pushing:
                tx, ty = tx + st.offset[0], ty + st.offset[1]
            lim = rr + 0.005
            ty = max(-f.half_width + lim, min(f.half_width - lim, ty))
            # Targets stay on the field, or in a goal when in line with its mouth.
            xlim = f.half_length - lim + (f.goal_depth if abs(ty) < f.goal_width / 2 - lim
                                          else 0.0)
            tx = max(-xlim, min(xlim, tx))
            out.append(wheel_targets(r, tx, ty, vmax, self.ctx.track, face=face, tol=0.01))
        return out
