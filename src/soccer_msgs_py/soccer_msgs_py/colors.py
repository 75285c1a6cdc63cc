"""Reference colours of the thesis (Tables 3.1 and 3.2), the colour ids used everywhere and
each team's patches (INTERFACES.md, "Two teams")."""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from .types import Team


class ColorId(IntEnum):
    """Colour classes; 0 is background (unclassified)."""
    NONE = 0
    RED = 1      # ball (Table 3.1)
    BLUE = 2     # home team centre patch
    YELLOW = 3   # opponents' patch, and bit 0 of the home id
    MAGENTA = 4  # bit 1 of either team's id
    CYAN = 5     # bit 0 of the yellow team's id (ours)


@dataclass(frozen=True)
class ColorReference:
    color: ColorId
    rgb: tuple[int, int, int]
    radius: float  # RGB distance threshold (Table 3.2, "Threshold (R)")


# Table 3.2: RGB codes and their thresholds.
TABLE_3_2: tuple[ColorReference, ...] = (
    ColorReference(ColorId.RED, (255, 0, 0), 160.0),
    ColorReference(ColorId.BLUE, (0, 0, 255), 150.0),
    ColorReference(ColorId.YELLOW, (255, 255, 0), 170.0),
    ColorReference(ColorId.MAGENTA, (255, 0, 255), 160.0),
)
# Cyan is not in Table 3.2 (the thesis's team had no use for it): ours, a corner of the RGB
# cube as the others are. Its radius keeps the green-grey floor out under a cast toward cyan
# (the floor, max-scaled, then lies 141 from it; the painted patch within 50).
CYAN_REFERENCE = ColorReference(ColorId.CYAN, (0, 255, 255), 120.0)
REFERENCES: tuple[ColorReference, ...] = TABLE_3_2 + (CYAN_REFERENCE,)

# What things look like, for renderers (sRGB, 0..255). Floor and walls are our choice: a dark
# green-grey carpet and white walls, as on MiroSot fields.
PAINT = {
    'floor': (40, 70, 45),
    'wall': (225, 225, 225),
    # Goal floors as the camera sees them: the carpet, a little darker in the goal's shadow.
    # (Team-coloured goal floors read as a blue or yellow patch next to a robot at the line.)
    'goal_floor': (32, 56, 36),
    # Goal colours of the top-down drawings only (soccer-render): which side is whose.
    'goal_home': (60, 60, 150),
    'goal_opponent': (150, 140, 50),
    'cover': (15, 15, 15),
    'red': (230, 30, 25),
    'blue': (25, 50, 230),
    'yellow': (240, 220, 20),
    'magenta': (225, 30, 210),
    'cyan': (20, 205, 225),
}



@dataclass(frozen=True)
class TeamColours:
    """A team's cover patches: the centre disc and the two id colours of Table 3.4's code
    (bit 0 and bit 1), read left-front then right-front."""
    centre: ColorId
    zero: ColorId
    one: ColorId

    @property
    def pattern(self) -> dict[int, tuple[ColorId, ColorId]]:
        """Robot id -> (left-front, right-front) colour, Table 3.4's code."""
        z, o = self.zero, self.one
        return {0: (z, z), 1: (z, o), 2: (o, z)}

    @property
    def ids(self) -> dict[tuple[ColorId, ColorId], int]:
        return {v: k for k, v in self.pattern.items()}

    @property
    def front(self) -> tuple[ColorId, ColorId]:
        return (self.zero, self.one)


# Blue: Table 3.4 (yellow = 0, magenta = 1). Yellow (ours): cyan = 0, magenta = 1. Table 3.1
# lists magenta and cyan as RoboCup's orientation-mark colours; green, the other free one,
# is the field's ("hard to capture") and the thesis dropped its green id patch for magenta
# because of the light (3.3.2). Each id colour differs from its own team's centre (same
# colours would join into one blob across the 2.7 mm between the discs) and neither is blue
# (a blue front patch passes for a small blue centre). Every patch colour is a corner of the
# RGB cube 60 degrees of hue or more from the next (red, yellow, cyan, blue, magenta), as
# Table 3.2's four are, so a cast moves none of them over to another.
TEAM_COLOURS: dict[Team, TeamColours] = {
    Team.BLUE: TeamColours(ColorId.BLUE, ColorId.YELLOW, ColorId.MAGENTA),
    Team.YELLOW: TeamColours(ColorId.YELLOW, ColorId.CYAN, ColorId.MAGENTA),
}

# The home (blue) robot ids of Table 3.4, as the thesis's code reads them.
ID_PATTERN: dict[int, tuple[ColorId, ColorId]] = TEAM_COLOURS[Team.BLUE].pattern
PATTERN_ID: dict[tuple[ColorId, ColorId], int] = TEAM_COLOURS[Team.BLUE].ids
