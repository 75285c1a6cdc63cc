"""The RF protocol (thesis 2.3, 4.3.1): frames, the way/power table and a streaming decoder.

A frame is three or more preamble bytes 0x55 ('U') then address (40 + robot), way (1..9) and
power (0..10), at 2400 baud 8N1. The decoder follows the firmware's rules exactly: a bad byte
drops the frame (a bad 0x55 counts as the first byte of the next preamble), and a frame is only
returned once its last byte is in.
"""
from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from importlib import resources

_TABLE = json.loads(resources.files(__package__).joinpath('data/rf_table.json').read_text())

BAUD: int = _TABLE['baud']
PREAMBLE_BYTE: int = _TABLE['preamble_byte']
PREAMBLE_MIN: int = _TABLE['preamble_min']
ADDRESS_BASE: int = _TABLE['address_base']
MAX_ROBOTS: int = _TABLE['max_robots']
MAX_POWER: int = _TABLE['max_power']
TIMEOUT_S: float = _TABLE['timeout_ms'] / 1000.0
FRAME_BYTES = PREAMBLE_MIN + 3
# 8N1: a start bit, 8 data bits, a stop bit.
BYTE_TIME_S = 10.0 / BAUD
FRAME_TIME_S = FRAME_BYTES * BYTE_TIME_S
WAYS: dict[int, dict] = {int(k): v for k, v in _TABLE['ways'].items()}
STOP_WAY = 5


@dataclass(frozen=True)
class Frame:
    robot: int
    way: int
    power: int


def valid_robot(robot: int, max_robots: int = MAX_ROBOTS) -> bool:
    return 0 <= robot < max_robots


def valid_way(way: int) -> bool:
    return way in WAYS


def valid_power(power: int) -> bool:
    return 0 <= power <= MAX_POWER


def encode(robot: int, way: int, power: int) -> bytes:
    """UUU + address + way + power. Raises ValueError for anything the robots would reject."""
    if not valid_robot(robot):
        raise ValueError(f'robot must be 0..{MAX_ROBOTS - 1}, got {robot}')
    if not valid_way(way):
        raise ValueError(f'way must be 1..9, got {way}')
    if not valid_power(power):
        raise ValueError(f'power must be 0..{MAX_POWER}, got {power}')
    return bytes([PREAMBLE_BYTE] * PREAMBLE_MIN + [ADDRESS_BASE + robot, way, power])


def wheels(way: int, power: int) -> tuple[int, int]:
    """Signed wheel commands (left, right) in -10..10 for a (way, power) pair."""
    if not valid_way(way) or not valid_power(power):
        raise ValueError(f'invalid way/power {way}/{power}')
    entry = WAYS[way]
    out = []
    for side in ('left', 'right'):
        direction, source = entry[side]
        out.append(direction * (MAX_POWER if source == 'full' else power))
    return out[0], out[1]


class StreamDecoder:
    """Finds frames in a byte stream exactly as the firmware's receive state machine does."""

    def __init__(self, max_robots: int = MAX_ROBOTS) -> None:
        self._max_robots = max_robots
        self._preamble = 0     # consecutive 0x55 seen while waiting for a frame
        self._state = 0        # 0 preamble, 1 want way, 2 want power
        self._robot = 0
        self._way = 0

    def reset(self) -> None:
        self._preamble, self._state = 0, 0

    def _drop(self, b: int) -> None:
        # A bad byte ends the frame; a bad 0x55 is the start of the next preamble.
        self._state = 0
        self._preamble = 1 if b == PREAMBLE_BYTE else 0

    def feed_byte(self, b: int) -> Frame | None:
        if self._state == 0:
            if b == PREAMBLE_BYTE:
                self._preamble += 1
                return None
            robot = b - ADDRESS_BASE
            if self._preamble >= PREAMBLE_MIN and 0 <= robot < self._max_robots:
                self._robot, self._state = robot, 1
            self._preamble = 0
            return None
        if self._state == 1:
            if valid_way(b):
                self._way, self._state = b, 2
            else:
                self._drop(b)
            return None
        if valid_power(b):
            self._state, self._preamble = 0, 0
            return Frame(self._robot, self._way, b)
        self._drop(b)
        return None

    def feed(self, data: bytes | Iterable[int]) -> list[Frame]:
        return [f for f in (self.feed_byte(b) for b in data) if f is not None]

    def feed_indexed(self, data: bytes) -> Iterator[tuple[int, Frame]]:
        """(index of the frame's last byte in data, frame) for every frame completed."""
        for i, b in enumerate(data):
            f = self.feed_byte(b)
            if f is not None:
                yield i, f
