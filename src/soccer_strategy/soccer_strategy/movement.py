"""Moving a robot on a field (thesis 4.3.2, Figures 4.11 to 4.14): (way, power) from angles.

Part one is the run-fast switch, part two the way from the angle c between the heading a and
the direction b to the next path cell, part three the power from c. Ways are those of the RF
table (INTERFACES.md): 4 turn left, 6 turn right, 7 forward left (left wheel at power, right
full), 9 forward right; so for 7 and 9 a smaller power turns sharper ("the other way round").
"""
from __future__ import annotations

import math
from collections.abc import Sequence

from soccer_msgs_py.geometry import FIELD, normalize_angle
from soccer_msgs_py.types import STOP_COMMAND, Command

from . import constants as C
from .world_model import Point, RobotModel, WorldModel, angle_to, dist


def power_for_angle(c: float) -> int:
    """Figure 4.14: the turning power for 4/6 from |c| (radians)."""
    deg = math.degrees(abs(c))
    for upper, power in C.POWER_BY_ANGLE:
        if deg <= upper:
            return power
    return C.POWER_BY_ANGLE[-1][1]


def fast_power(c: float) -> int:
    """The power byte for 7/9: the wheel it drives is the inner one, so it is reversed."""
    return max(1, C.FULL_POWER - power_for_angle(c))


def arc_power(c: float) -> int:
    """The inner wheel's power for an arc toward a cell |c| off the heading: full at
    FORWARD_ANGLE (straight on), 0 at ARC_MAX_ANGLE (pivoting on the inner wheel)."""
    span = C.ARC_MAX_ANGLE - C.FORWARD_ANGLE
    share = 1.0 - (abs(c) - C.FORWARD_ANGLE) / span
    return max(0, min(C.FULL_POWER, round(C.FULL_POWER * share)))


# The same motion with the robot's ends swapped (ours: the robots are round and push with
# either end). Forward and backward swap; a turn on the spot is the same turn; forward left
# (7: left wheel at power, right full) becomes backward with the right wheel at power (3).
FLIPPED_WAY = {1: 9, 2: 8, 3: 7, 4: 4, 5: 5, 6: 6, 7: 3, 8: 2, 9: 1}


def flipped(cmd: Command) -> Command:
    """The command that moves a robot whose front and back are swapped as `cmd` moves it."""
    return Command(FLIPPED_WAY[cmd.way], cmd.power)


def wall_distance(p: Point) -> float:
    return min(FIELD.half_length - abs(p[0]), FIELD.half_width - abs(p[1]))


def run_fast(robot: RobotModel, world: WorldModel) -> bool:
    """Part one (Figure 4.11): fast only when no ball, wall, corner or robot is near."""
    c = robot.centre
    if world.ball.active and dist(c, world.ball.centre) < C.RUN_FAST_CLEAR_BALL:
        return False
    if wall_distance(c) < C.RUN_FAST_CLEAR_WALL:  # a corner is two walls: covered too
        return False
    others = list(world.opponents)
    others += [r.centre for r in world.robots if r.active and r.id != robot.id]
    return all(dist(c, o) >= C.RUN_FAST_CLEAR_ROBOT for o in others)


def shove_power(c: float) -> int:
    """Ours (SHOVE): the inner wheel's power for a shove |c| off the heading, proportional
    to it down to SHOVE_MIN_POWER."""
    return max(C.SHOVE_MIN_POWER, round(C.FULL_POWER - C.SHOVE_GAIN * math.degrees(c)))


def hold_line(heading: float, bearing: float) -> Command:
    """The shove law (ours): straight on within SHOVE_DEADBAND of `bearing`, else an arc whose
    inner wheel slows in proportion to the angle; beyond ARC_MAX_ANGLE, Figure 4.14's turn."""
    d = normalize_angle(bearing - heading)
    c = abs(d)
    if c < C.SHOVE_DEADBAND:
        return Command(8, C.FULL_POWER)
    if c <= C.ARC_MAX_ANGLE:
        return Command(7 if d > 0 else 9, shove_power(c))
    return Command(4 if d > 0 else 6, power_for_angle(c))


def way_for(heading: float, bearing: float, fast: bool, shove: bool = False) -> Command:
    """Parts two and three (Figures 4.12 to 4.14) for a target direction `bearing`. A `shove`
    (ours) is held on its line: within SHOVE_DEADBAND straight on, up to ARC_MAX_ANGLE on
    an arc whose inner wheel slows in proportion to the angle (4.3.2's 15-deg cone leaves
    a robot shoving a wall ball 10 deg into the wall, where its drive goes into the wall)."""
    d = normalize_angle(bearing - heading)  # > 0: the target is to the left
    c = abs(d)
    if shove and C.SHOVE and c <= C.ARC_MAX_ANGLE:
        return hold_line(heading, bearing)
    if c < C.FORWARD_ANGLE:
        return Command(8, C.FULL_POWER)
    if c >= C.BACKWARD_ANGLE:
        return Command(2, C.FULL_POWER)
    if C.ARC_STEERING and c <= C.ARC_MAX_ANGLE:
        return Command(7 if d > 0 else 9, arc_power(c))
    if fast and c <= C.RUN_FAST_MAX_ANGLE:
        return Command(7 if d > 0 else 9, fast_power(c))
    return Command(4 if d > 0 else 6, power_for_angle(c))


def turn_on_spot(
    heading: float, bearing: float, tolerance: float = C.DO_ANGLE_TOLERANCE
) -> Command:
    """Do Angle (Figure 5.5): 4 or 6 with the power of Figure 4.14; Stop once within tolerance."""
    d = normalize_angle(bearing - heading)
    if abs(d) < tolerance:
        return STOP_COMMAND
    return Command(4 if d > 0 else 6, power_for_angle(d))


def steer_point(robot: RobotModel, path: Sequence[Point] | None, goal: Point) -> Point:
    """Where to head: a point PATH_LOOKAHEAD along the planner's path, or the goal itself.

    The path is used only when it ends near the goal asked for (an old path is for an old goal).
    """
    if not path or dist(path[-1], goal) > C.PATH_GOAL_MATCH:
        return goal
    for p in path[1:]:
        if dist(robot.centre, p) >= C.PATH_LOOKAHEAD:
            return p
    return path[-1] if len(path) > 1 else goal


def go_to(robot: RobotModel, world: WorldModel, path: Sequence[Point] | None, goal: Point,
          arrive: float = C.ARRIVE_DISTANCE, reverse: bool = True,
          shove: bool = False) -> Command:
    """Go to Destination's command for this image. With `reverse` a target more than
    REVERSE_ANGLE off the heading is driven to backwards (ours: turning round first cost the
    robots a third of their commands); a `shove` is held on its line (way_for)."""
    if dist(robot.centre, goal) < arrive:
        return STOP_COMMAND
    p = steer_point(robot, path, goal)
    bearing = angle_to(robot.centre, p)
    fast = run_fast(robot, world)
    if reverse and abs(normalize_angle(bearing - robot.heading)) > C.REVERSE_ANGLE:
        return flipped(way_for(normalize_angle(robot.heading + math.pi), bearing, fast,
                               shove))
    return way_for(robot.heading, bearing, fast, shove)
