"""An example opponent plug-in: a wall across the goal and one robot that chases the ball.

Robots 0 and 1 stand side by side on a line 12 cm in front of their goal, following the ball's
y so that together they cover the mouth; robot 2 drives at the ball from the side away from
our goal and pushes it. Run it with

    PYTHONPATH=examples .venv/bin/soccer-match --opponent wall_opponent:WallOpponent
    PYTHONPATH=examples .venv/bin/soccer-selfplay --opponent wall_opponent:WallOpponent

or register it under a short name from your own package (`@register('wall')`, or an entry
point in the group `soccer_sim.opponents`).
"""
from __future__ import annotations

import math

from soccer_sim.policies import OpponentPolicy, TeamView

WALL_DEPTH = 0.12      # metres in front of their own goal line
WALL_SPACING = 0.11    # between the two wall robots' centres (a robot is 0.09 m across)


class WallOpponent(OpponentPolicy):
    """Two robots wall off their goal, the third chases the ball."""

    pushing = False     # the chaser is lined up behind the ball and drives through it

    def reset(self) -> None:
        self.pushing = False

    def wheels(self, view: TeamView) -> list[tuple[float, float]]:
        f = view.field
        bx, by = view.ball
        x_wall = view.own_goal_x + view.attack_sign * WALL_DEPTH
        # The wall's centre follows the ball's y, but never leaves the mouth.
        reach = f.goal_width / 2.0 - WALL_SPACING / 2.0
        y_mid = max(-reach, min(reach, by))
        wall = [(x_wall, y_mid + WALL_SPACING / 2.0), (x_wall, y_mid - WALL_SPACING / 2.0)]
        out = [self.drive_to(view.own[k], x, y, face=math.pi / 2) for k, (x, y) in
               enumerate(wall)]
        # The chaser gets to a spot behind the ball (as seen from the goal it attacks), then
        # drives through it for as long as the ball stays in front of it.
        c = view.own[2]
        spot = (bx - view.attack_sign * 0.1, by)
        ahead = (bx - c.x) * view.attack_sign > 0.03 and abs(c.y - by) < 0.06
        if self.pushing:
            self.pushing = ahead
        else:
            self.pushing = math.hypot(c.x - spot[0], c.y - spot[1]) < 0.03
        target = (bx + view.attack_sign * 0.1, by) if self.pushing else spot
        out.append(self.drive_to(c, *target, tol=0.01))
        return out
