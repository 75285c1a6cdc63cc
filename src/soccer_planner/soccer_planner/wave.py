"""Phase three of the automaton (thesis 4.2.3, Figures 4.4 and 4.6): the wave from the goal.

The goal cell gets 1; every cell still at 0 next to (Moore neighbourhood) a cell of value k gets
k + 1; this repeats until no new cell is reached. Done cell by cell in Python this is a loop of
~1200 cells per step; here the whole grid is one Python integer (a bit-board: bit j*W + i is
cell (i, j), W = columns + 1 with a zero padding column so sideways shifts never wrap), and one
wave step for all cells at once is a handful of shifts, ORs and ANDs on that integer.

Values are kept as bit-planes (plane b holds bit b of every cell's value): each wave step ORs
its new cells into the planes of the step's value, and numpy turns the planes into an array
once at the end.

Cases the thesis leaves open (documented in docs/planner.md):
- Approach: when the goal cell lies in an obstacle band, the wave may leave it only "downhill"
  (into cells of equal or lower obstacle value), so the robot climbs into the band only at the
  end, straight towards the goal. With the goal on a free cell this is exactly the thesis's
  wave through the 0 cells.
- Escape: when the wave did not reach the robot (it starts inside a band, or a band wall shuts
  it in), further waves run from every reached cell through cells of obstacle value <= 45,
  then <= 50, 55, 60 (never through the 100 wall), stopping as soon as the robot's cell is
  reached. Each such wave starts above every value set before, so going down the potential
  always leads out of the band by the nearest way, and into an obstacle's centre only when
  no other way exists.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np


class BitBoard:
    """Conversion between `rows x W` boolean arrays and bit-board integers."""

    def __init__(self, rows: int, width: int) -> None:
        self.rows, self.width = rows, width
        self.size = rows * width
        self.nbytes = (self.size + 7) // 8

    def pack(self, mask: np.ndarray) -> int:
        return int.from_bytes(np.packbits(mask.ravel(), bitorder='little').tobytes(), 'little')

    def grow(self, f: int) -> int:
        """Moore dilation (3x3) of f; bits beyond the grid are removed by the caller's mask."""
        h = f | (f << 1) | (f >> 1)
        w = self.width
        return h | (h << w) | (h >> w)

    def planes_to_array(self, planes: Sequence[int]) -> np.ndarray:
        """Sum of plane b << b, as an int32 `rows x W` array."""
        if not planes:
            return np.zeros((self.rows, self.width), dtype=np.int32)
        nb = self.nbytes
        raw = b''.join(p.to_bytes(nb, 'little') for p in planes)
        bits = np.unpackbits(np.frombuffer(raw, dtype=np.uint8), bitorder='little')
        bits = bits.reshape(len(planes), nb * 8)[:, :self.size]
        weights = (1 << np.arange(len(planes), dtype=np.int32)).astype(np.int32)
        return (weights @ bits.astype(np.int32)).reshape(self.rows, self.width)


@dataclass
class WaveResult:
    values: np.ndarray      # rows x W, int32: the potential of every reached cell, 0 elsewhere
    robot_reached: bool
    stage: str              # 'wave', 'approach', 'escape<=T' (the last stage that ran)


class _Planes:
    """Values as bit-planes; every cell gets one value and never another, so OR is exact."""

    def __init__(self, max_value: int) -> None:
        self.planes = [0] * max(1, max_value.bit_length())
        # BITS[v]: the planes that value v sets (a table: this runs once per wave step).
        self.bits = _bits_table(max_value)


_BITS_CACHE: dict[int, list[tuple[int, ...]]] = {}


def _bits_table(max_value: int) -> list[tuple[int, ...]]:
    t = _BITS_CACHE.get(max_value)
    if t is None:
        t = [tuple(b for b in range(max_value.bit_length()) if v >> b & 1)
             for v in range(max_value + 1)]
        _BITS_CACHE[max_value] = t
    return t


def spread(board: BitBoard, levels: np.ndarray, goal: int, robot: int,
           escape_thresholds: Sequence[int], wall: int) -> WaveResult:
    """Runs the wave on `levels` (rows x W obstacle values, the robot's cell already 0).

    goal, robot: bit indices (j * W + i). escape_thresholds: ascending obstacle values the
    escape waves may pass, each below `wall`.
    """
    # A value never exceeds the number of cells + 1: each wave step reaches a new cell.
    pv = _Planes(board.size + 1)
    planes, bits = pv.planes, pv.bits
    w = board.width
    gbit, rbit = 1 << goal, 1 << robot
    planes[0] = gbit  # the goal cell gets 1
    value = 1
    reached = frontier = gbit
    goal_level = int(levels.flat[goal])
    stage = 'wave'
    if goal_level == 0:
        # The thesis's wave: through the cells still at 0 (the grow step inlined: hot loop).
        free = board.pack(levels == 0)
        allow = free & ~gbit
        while True:
            h = frontier | (frontier << 1) | (frontier >> 1)
            new = (h | (h << w) | (h >> w)) & allow
            if not new:
                break
            allow ^= new
            value += 1
            for b in bits[value]:
                planes[b] |= new
            frontier = new
        reached = (free & ~allow) | gbit
    else:
        # Approach: from a cell of obstacle value L the wave enters cells of value <= L only.
        stage = 'approach'
        classes = sorted(int(v) for v in np.unique(levels) if v <= goal_level and v < wall)
        eq = [(board.pack(levels >= c), board.pack(levels == c)) for c in classes]
        unreached = board.pack((levels <= goal_level) & (levels < wall)) & ~gbit
        grow = board.grow
        while True:
            new = 0
            for ge_c, eq_c in eq:
                src = frontier & ge_c
                if src:
                    new |= grow(src) & eq_c
            new &= unreached
            if not new:
                break
            unreached ^= new
            reached |= new
            value += 1
            for b in bits[value]:
                planes[b] |= new
            frontier = new
    if not reached & rbit:
        for t in escape_thresholds:
            stage = f'escape<={t}'
            allow = board.pack(levels <= t) & ~reached
            frontier = reached
            while True:
                h = frontier | (frontier << 1) | (frontier >> 1)
                new = (h | (h << w) | (h >> w)) & allow
                if not new:
                    break
                allow ^= new
                reached |= new
                value += 1
                for b in bits[value]:
                    planes[b] |= new
                frontier = new
                if new & rbit:
                    break
            if reached & rbit:
                break
    used = [p for p in planes]
    while len(used) > 1 and not used[-1]:
        used.pop()
    return WaveResult(board.planes_to_array(used), bool(reached & rbit), stage)
