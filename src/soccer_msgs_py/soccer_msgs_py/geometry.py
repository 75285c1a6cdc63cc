"""Field, robot, ball and grid geometry: the one place for these numbers.

Frame `field` (REP 103): origin at the centre spot, +x towards the opponent's goal (the home
team attacks +x), +y to the left looking along +x. Metres and radians.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class FieldGeometry:
    # Thesis 3.2: a 1.80 m x 1.40 m field with walls all round.
    length: float = 1.80
    width: float = 1.40
    # A goal in each short wall. The thesis gives no goal size: 0.40 m x 0.15 m is ours
    # (INTERFACES.md, "Units and frames").
    goal_width: float = 0.40
    goal_depth: float = 0.15
    wall_height: float = 0.05

    @property
    def half_length(self) -> float:
        return self.length / 2.0

    @property
    def half_width(self) -> float:
        return self.width / 2.0

    @property
    def home_goal_x(self) -> float:
        """x of the goal line the home team defends."""
        return -self.half_length

    @property
    def opponent_goal_x(self) -> float:
        """x of the goal line the home team attacks."""
        return self.half_length

    def inside(self, x: float, y: float, margin: float = 0.0) -> bool:
        return (abs(x) <= self.half_length - margin) and (abs(y) <= self.half_width - margin)


@dataclass(frozen=True)
class CoverGeometry:
    """The robot's cover as seen from above (INTERFACES.md, "Robot cover geometry").

    Positions are in the robot's frame: +x its front, +y its left.
    """
    # Thesis 3.2: robots are about 10 cm across; the black cover disc is a bit smaller.
    cover_diameter: float = 0.090
    body_size: float = 0.100
    top_height: float = 0.050
    centre_patch_diameter: float = 0.035
    front_patch_diameter: float = 0.022
    left_front: tuple[float, float] = (0.024, 0.020)
    right_front: tuple[float, float] = (0.024, -0.020)
    opponent_patch_diameter: float = 0.035


@dataclass(frozen=True)
class BallGeometry:
    # INTERFACES.md: a red ball about 0.043 m across (a golf-ball sized orange ball in
    # MiroSot; the thesis paints it red, Table 3.1).
    diameter: float = 0.043

    @property
    def radius(self) -> float:
        return self.diameter / 2.0

    @property
    def centre_height(self) -> float:
        return self.diameter / 2.0


@dataclass(frozen=True)
class GridGeometry:
    """The planner's cell grid over the field (thesis 4.2: 30 rows x 40 columns)."""
    columns: int = 40
    rows: int = 30
    field: FieldGeometry = FieldGeometry()

    @property
    def cell_dx(self) -> float:
        return self.field.length / self.columns

    @property
    def cell_dy(self) -> float:
        return self.field.width / self.rows

    def cell_centre(self, i: int, j: int) -> tuple[float, float]:
        """Centre of cell (column i, row j) in metres (INTERFACES.md, Planner)."""
        return (-self.field.half_length + (i + 0.5) * self.cell_dx,
                -self.field.half_width + (j + 0.5) * self.cell_dy)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """The cell holding (x, y), clamped to the grid."""
        i = int(math.floor((x + self.field.half_length) / self.cell_dx))
        j = int(math.floor((y + self.field.half_width) / self.cell_dy))
        return (min(max(i, 0), self.columns - 1), min(max(j, 0), self.rows - 1))


FIELD = FieldGeometry()
COVER = CoverGeometry()
BALL = BallGeometry()
GRID = GridGeometry()

NUM_HOME_ROBOTS = 3
NUM_OPPONENTS = 3


def normalize_angle(a: float) -> float:
    """Angle in (-pi, pi]."""
    a = math.fmod(a, 2.0 * math.pi)
    if a <= -math.pi:
        a += 2.0 * math.pi
    elif a > math.pi:
        a -= 2.0 * math.pi
    return a


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by yaw about +z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def quaternion_to_yaw(x: float, y: float, z: float, w: float) -> float:
    return normalize_angle(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
