"""The team's own frame: the strategy core always attacks +x, whichever goal its team attacks.

The field frame is the camera's: blue attacks +x, yellow -x (INTERFACES.md, Two teams). For
yellow, the strategy node turns every input into the frame where yellow attacks +x, and every
goal back into `field`. That frame is the field's turned by pi about the centre spot:
(x, y) -> (-x, -y), heading + pi. A rotation, not a reflection: left stays left, so way/power
commands (relative to the robot) are the same in both frames and need no change. Velocities
follow from the mirrored positions (the core tracks them itself). No rclpy.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from soccer_msgs_py.geometry import normalize_angle
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot

Point = tuple[float, float]


def mirror_point(p: Sequence[float]) -> Point:
    return (-p[0], -p[1])


def mirror_heading(theta: float) -> float:
    return normalize_angle(theta + math.pi)


def mirror_pose(r: RobotPose) -> RobotPose:
    """A robot not seen (NaN) stays not seen; its heading is meaningless and kept."""
    if not r.active:
        return r
    return RobotPose(-r.x, -r.y, mirror_heading(r.theta))


def mirror_opponent(o: Sequence[float]) -> tuple[float, ...]:
    """An opponent (x, y) or (x, y, heading): any third value is a heading and turns too."""
    if len(o) < 3:
        return (-o[0], -o[1], *o[2:])
    heading = o[2]
    h = mirror_heading(heading) if math.isfinite(heading) else heading
    return (-o[0], -o[1], h, *o[3:])


def mirror_snapshot(w: WorldSnapshot) -> WorldSnapshot:
    ball = w.ball if not w.ball.active else Ball(-w.ball.x, -w.ball.y)
    return WorldSnapshot(stamp=w.stamp, home=tuple(mirror_pose(r) for r in w.home),
                         opponents=tuple(mirror_opponent(o) for o in w.opponents), ball=ball)


def mirror_paths(paths: Mapping[int, Sequence[Sequence[float]]]) -> dict[int, list[Point]]:
    return {i: [mirror_point(p) for p in path] for i, path in paths.items()}


def mirror_goals(goals: Mapping[int, Point | None]) -> dict[int, Point | None]:
    return {i: None if g is None else mirror_point(g) for i, g in goals.items()}


@dataclass(frozen=True)
class TeamFrame:
    """Between `field` and the frame the strategy core plays in (its team attacks +x)."""
    mirrored: bool = False      # True for the team that attacks -x in `field` (yellow)

    def world_in(self, w: WorldSnapshot) -> WorldSnapshot:
        return mirror_snapshot(w) if self.mirrored else w

    def paths_in(self, paths: Mapping[int, Sequence[Sequence[float]]]
                 ) -> Mapping[int, Sequence[Sequence[float]]]:
        return mirror_paths(paths) if self.mirrored else paths

    def goals_out(self, goals: Mapping[int, Point | None]) -> Mapping[int, Point | None]:
        return mirror_goals(goals) if self.mirrored else goals
