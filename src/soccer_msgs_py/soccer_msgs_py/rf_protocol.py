"""The RF protocol (thesis 2.1.2, 2.3, 4.3.1): packets, the way/power table, a streaming decoder.

A packet is three or more preamble bytes 0x55 ('U') then one to PACKET_MAX_TRIPLES triples of
address (40 + robot), way (1..9) and power (0..10), at 2400 baud 8N1 (thesis 2.3: "preamble +
sencron + data1 + ... + dataX"; 2.1.2: three robots, 9 bytes). The thesis's frame `UUU addr way
power` (4.3.1) is the one-triple packet. The byte classes never overlap (an address is never a
way, a power or 0x55), so a receiver stays aligned: after a good triple an address byte starts
the next triple, anything else ends the packet. The decoder follows the firmware's rules
exactly: a bad byte drops its triple and the rest of the packet (the triples before it stand;
a bad 0x55 counts as the first byte of the next preamble), and a triple is only returned once
its last byte is in.
"""
from __future__ import annotations

import json
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from enum import Enum
from importlib import resources

_TABLE = json.loads(resources.files(__package__).joinpath('data/rf_table.json').read_text())

BAUD: int = _TABLE['baud']
PREAMBLE_BYTE: int = _TABLE['preamble_byte']
PREAMBLE_MIN: int = _TABLE['preamble_min']
ADDRESS_BASE: int = _TABLE['address_base']
MAX_ROBOTS: int = _TABLE['max_robots']
PACKET_MAX_TRIPLES: int = _TABLE['packet_max_triples']
MAX_POWER: int = _TABLE['max_power']
TIMEOUT_S: float = _TABLE['timeout_ms'] / 1000.0
TRIPLE_BYTES = 3
FRAME_BYTES = PREAMBLE_MIN + TRIPLE_BYTES
# 8N1: a start bit, 8 data bits, a stop bit.
BYTE_TIME_S = 10.0 / BAUD
FRAME_TIME_S = FRAME_BYTES * BYTE_TIME_S
TRIPLE_TIME_S = TRIPLE_BYTES * BYTE_TIME_S
WAYS: dict[int, dict] = {int(k): v for k, v in _TABLE['ways'].items()}
STOP_WAY = 5


class FrameFormat(Enum):
    """What the bridge puts on the air: one robot per preamble, or several."""
    THESIS = 'thesis'   # UUU + one triple (thesis 4.3.1): 6 bytes, 25 ms
    PACKED = 'packed'   # UUU + up to PACKET_MAX_TRIPLES triples (thesis 2.1.2, 2.3)

    @property
    def max_triples(self) -> int:
        return 1 if self is FrameFormat.THESIS else PACKET_MAX_TRIPLES


def packet_bytes(triples: int) -> int:
    return PREAMBLE_MIN + TRIPLE_BYTES * triples


def packet_time(triples: int) -> float:
    """Air time of a packet of `triples` triples (12 bytes, 50 ms, for three robots)."""
    return packet_bytes(triples) * BYTE_TIME_S


@dataclass(frozen=True)
class Frame:
    """One triple as a receiver takes it: robot, way, power."""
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
    return encode_packet([(robot, way, power)])


def encode_packet(triples: Sequence[tuple[int, int, int]]) -> bytes:
    """UUU + (address, way, power) for each (robot, way, power), in order. Raises ValueError for
    no triple, more than PACKET_MAX_TRIPLES, a robot named twice, or a value robots reject."""
    if not 1 <= len(triples) <= PACKET_MAX_TRIPLES:
        raise ValueError(f'a packet holds 1..{PACKET_MAX_TRIPLES} triples, got {len(triples)}')
    if len({t[0] for t in triples}) != len(triples):
        raise ValueError(f'a packet names each robot once, got {[t[0] for t in triples]}')
    out = [PREAMBLE_BYTE] * PREAMBLE_MIN
    for robot, way, power in triples:
        if not valid_robot(robot):
            raise ValueError(f'robot must be 0..{MAX_ROBOTS - 1}, got {robot}')
        if not valid_way(way):
            raise ValueError(f'way must be 1..9, got {way}')
        if not valid_power(power):
            raise ValueError(f'power must be 0..{MAX_POWER}, got {power}')
        out += [ADDRESS_BASE + robot, way, power]
    return bytes(out)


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
    """Finds triples in a byte stream exactly as the firmware's receive state machine does."""

    def __init__(self, max_robots: int = MAX_ROBOTS) -> None:
        self._max_robots = max_robots
        self._preamble = 0     # consecutive 0x55 seen while waiting for a packet
        self._state = 0        # 0 preamble, 1 want way, 2 want power, 3 after a good triple
        self._triples = 0      # good triples so far in this packet
        self._robot = 0
        self._way = 0

    def reset(self) -> None:
        self._preamble, self._state, self._triples = 0, 0, 0

    def _drop(self, b: int) -> None:
        # A bad byte ends the packet; a bad 0x55 is the start of the next preamble.
        self._state = 0
        self._preamble = 1 if b == PREAMBLE_BYTE else 0

    def feed_byte(self, b: int) -> Frame | None:
        if self._state == 3:
            robot = b - ADDRESS_BASE
            if 0 <= robot < self._max_robots:
                self._robot, self._state = robot, 1
                return None
            self._state = 0  # the packet has ended: this byte is read as between packets
        if self._state == 0:
            if b == PREAMBLE_BYTE:
                self._preamble += 1
                return None
            robot = b - ADDRESS_BASE
            if self._preamble >= PREAMBLE_MIN and 0 <= robot < self._max_robots:
                self._robot, self._state, self._triples = robot, 1, 0
            self._preamble = 0
            return None
        if self._state == 1:
            if valid_way(b):
                self._way, self._state = b, 2
            else:
                self._drop(b)
            return None
        if valid_power(b):
            self._triples += 1
            self._state = 3 if self._triples < PACKET_MAX_TRIPLES else 0
            self._preamble = 0
            return Frame(self._robot, self._way, b)
        self._drop(b)
        return None

    def feed(self, data: bytes | Iterable[int]) -> list[Frame]:
        return [f for f in (self.feed_byte(b) for b in data) if f is not None]

    def feed_indexed(self, data: bytes) -> Iterator[tuple[int, Frame]]:
        """(index of the triple's last byte in data, triple) for every triple completed."""
        for i, b in enumerate(data):
            f = self.feed_byte(b)
            if f is not None:
                yield i, f
