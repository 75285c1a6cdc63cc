"""The nine field regions of thesis Figure 5.26 (missing from the text, so defined here).

Every sentence of 5.3 must hold, which fixes most of the layout:
- regions 1 and 2 are where the ball is only after a goal ("match score subroutine is called"):
  1 is inside our goal (a goal against), 2 inside the opponent's (a goal for);
- 3 and 4 are our half (Defend), 5 and 6 the opponent's half (Forward); 3 and 5 are the
  "upside" (+y, the left looking along +x), 4 and 6 the lower side;
- 8 and 9 are where the labels go by "Robot Near Ball": the strips along the walls and into
  the corners where the ball needs Take Corner (5.2.2.5), 8 in our half ("a target safe for
  ball recovery") and 9 in theirs ("a target which will increase the chance of scoring");
- 7 is our keep area in front of our goal (5.2.2.4), where the keeper works and N1 clears.
The end-wall strips stop at the goal mouths: a ball in front of a goal is not in a corner.

Order of the tests: 1/2, then 7, then 8/9, then 3..6.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from soccer_msgs_py.geometry import BALL, FIELD, FieldGeometry

from . import constants as C

GOAL_HOME, GOAL_OPPONENT = 1, 2
HOME_UP, HOME_DOWN, OPP_UP, OPP_DOWN = 3, 4, 5, 6
KEEP_AREA = 7
WALL_HOME, WALL_OPPONENT = 8, 9
ALL = (1, 2, 3, 4, 5, 6, 7, 8, 9)


@dataclass(frozen=True)
class RegionMap:
    field: FieldGeometry = FIELD
    # Width of the strip along the walls (ours): a ball closer to a wall than a robot's
    # width plus the ball's radius cannot be got behind.
    wall_strip: float = 0.08
    keep_depth: float = C.KEEP_AREA_DEPTH
    keep_half_width: float = C.KEEP_AREA_HALF_WIDTH
    ball_radius: float = BALL.radius

    def region(self, x: float, y: float) -> int:
        f = self.field
        hl, hw, gw = f.half_length, f.half_width, f.goal_width / 2.0
        # A goal is the ball wholly over the line (as a referee counts it).
        if x < -hl - self.ball_radius:
            return GOAL_HOME
        if x > hl + self.ball_radius:
            return GOAL_OPPONENT
        if x < -hl + self.keep_depth and abs(y) < self.keep_half_width:
            return KEEP_AREA
        near_side = abs(y) > hw - self.wall_strip
        near_end = abs(x) > hl - self.wall_strip and abs(y) > gw
        if near_side or near_end:
            return WALL_HOME if x < 0 else WALL_OPPONENT
        if x < 0:
            return HOME_UP if y >= 0 else HOME_DOWN
        return OPP_UP if y >= 0 else OPP_DOWN

    def ascii(self, columns: int = 60, rows: int = 21) -> str:
        """The map drawn with one digit per sample point (for docs/strategy.md)."""
        f = self.field
        lines = []
        for r in range(rows):
            y = f.half_width - (r + 0.5) * f.width / rows
            row = []
            for c in range(columns + 4):
                # two columns each side show the goals' depth
                x = -f.half_length - 2 * f.length / columns + (c + 0.5) * f.length / columns
                if abs(x) > f.half_length:  # draw the goal columns as the goal they are
                    x = math.copysign(f.half_length + 2 * self.ball_radius, x)
                if abs(x) > f.half_length + self.ball_radius and abs(y) > f.goal_width / 2.0:
                    row.append(' ')
                else:
                    row.append(str(self.region(x, y)))
            lines.append(''.join(row))
        return '\n'.join(lines)


REGIONS = RegionMap()


def region_of(x: float, y: float) -> int:
    return REGIONS.region(x, y)
