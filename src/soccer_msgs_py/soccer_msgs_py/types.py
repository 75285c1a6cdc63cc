"""Domain types shared by the nodes: plain dataclasses, no rclpy.

NaN conventions (INTERFACES.md): a robot not seen has x = y = NaN (`active` False); a ball not
seen, or seen twice, has NaN x/y.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from .geometry import NUM_HOME_ROBOTS
from .rf_protocol import STOP_WAY

NAN = float('nan')


class Team(StrEnum):
    """The two teams by their centre colour (INTERFACES.md, "Two teams"): blue attacks +x of
    the field frame, yellow -x. A node's `team` parameter takes these values."""
    BLUE = 'blue'
    YELLOW = 'yellow'

    @property
    def other(self) -> Team:
        return Team.YELLOW if self is Team.BLUE else Team.BLUE

    @property
    def attack_sign(self) -> float:
        """+1 when the team attacks +x (blue), -1 (yellow)."""
        return 1.0 if self is Team.BLUE else -1.0


@dataclass(frozen=True)
class RobotPose:
    x: float = NAN
    y: float = NAN
    theta: float = 0.0

    @property
    def active(self) -> bool:
        return math.isfinite(self.x) and math.isfinite(self.y)

    @classmethod
    def lost(cls) -> RobotPose:
        return cls()


@dataclass(frozen=True)
class Ball:
    x: float = NAN
    y: float = NAN

    @property
    def active(self) -> bool:
        return math.isfinite(self.x) and math.isfinite(self.y)


@dataclass(frozen=True)
class WorldSnapshot:
    """Everything vision saw in one image."""
    stamp: float  # seconds, the image's stamp
    home: tuple[RobotPose, ...] = field(
        default_factory=lambda: tuple(RobotPose() for _ in range(NUM_HOME_ROBOTS)))
    opponents: tuple[tuple[float, float], ...] = ()
    ball: Ball = Ball()


@dataclass(frozen=True)
class Command:
    """A motion command for one robot (thesis 4.3.1): way 1..9 (keypad), power 0..10."""
    way: int = 5
    power: int = 0

    def __post_init__(self) -> None:
        if not (1 <= self.way <= 9):
            raise ValueError(f'way must be 1..9, got {self.way}')
        if not (0 <= self.power <= 10):
            raise ValueError(f'power must be 0..10, got {self.power}')


# Way 5 is stop (thesis Figure 4.10), power 0.
STOP_COMMAND = Command(STOP_WAY, 0)
