"""Reference colours of the thesis (Tables 3.1 and 3.2) and the colour ids used everywhere."""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class ColorId(IntEnum):
    """Colour classes; 0 is background (unclassified)."""
    NONE = 0
    RED = 1      # ball (Table 3.1)
    BLUE = 2     # home team centre patch
    YELLOW = 3   # opponents' patch, and bit 0 of the home id
    MAGENTA = 4  # bit 1 of the home id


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
}

# Home robot ids from the two front patches (Table 3.4): yellow = 0, magenta = 1, read
# left-front then right-front.
ID_PATTERN: dict[int, tuple[ColorId, ColorId]] = {
    0: (ColorId.YELLOW, ColorId.YELLOW),
    1: (ColorId.YELLOW, ColorId.MAGENTA),
    2: (ColorId.MAGENTA, ColorId.YELLOW),
}
PATTERN_ID: dict[tuple[ColorId, ColorId], int] = {v: k for k, v in ID_PATTERN.items()}
