"""Phase three of the automaton (thesis 4.2.3, Figures 4.4 and 4.6): the wave from the goal.

The goal cell gets 1; every cell still at 0 next to (Moore neighbourhood) a cell of value k gets
k + 1; this repeats until no new cell is reached. Done cell by cell in Python this is a loop of
~1200 cells per step; here the whole grid is one Python integer (a bit-board: bit j*W + i is
cell (i, j), W = columns + 1 with a zero padding column so sideways shifts never wrap), and one
wave step for all cells at once is a handful of shifts, ORs and ANDs on that integer.

Each wave step's new cells are kept as one integer (layers[v - 1]: the cells of value v), so
the wave loop only appends; numpy turns the layers into an array only when someone asks for
`values` (the descent reads the layers directly, see descent.py).

Cases the thesis leaves open (documented in docs/planner.md). `near` cells are those closer
than obstacles.CLEARANCE (0.05 m) to another robot's or the ball's centre; the robot's and the
goal's own cells never count as near.
- Approach: when the goal cell lies in an obstacle band, the wave may leave it only "downhill"
  (into cells of lower obstacle value, then free cells) and never through a near cell, so the
  robot
  comes through free space and climbs into the band only at the end, straight towards the
  goal. With the goal on a free cell this is exactly the thesis's wave through the 0 cells.
- Escape: when the wave did not reach the robot (it starts inside a band, or a band wall shuts
  it in), further waves run from every reached cell through cells of obstacle value <= 45,
  then <= 50, 55, 60 (never through the 100 wall) that are not near; only then the same
  thresholds again with the near cells. Each stops as soon as the robot's cell is reached and
  starts above every value set before, so going down the potential always leads out of the
  band by the nearest way, and closer than 0.05 m to an obstacle (or into its centre) only
  when no other way exists.
"""
from __future__ import annotations

from collections.abc import Sequence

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

    def layers_to_array(self, layers: Sequence[int]) -> np.ndarray:
        """Cell value v where bit set in layers[v - 1], else 0, as an int32 `rows x W` array."""
        if not layers:
            return np.zeros((self.rows, self.width), dtype=np.int32)
        if len(layers) * self.size > 1 << 16:
            # Many layers (big grids): unpack the values' bit-planes instead, ~log2 as many.
            nbits = len(layers).bit_length()
            planes = [0] * nbits
            for v, layer in enumerate(layers, 1):
                for b in range(nbits):
                    if v >> b & 1:
                        planes[b] |= layer
            return self._weighted(planes, [1 << b for b in range(nbits)])
        return self._weighted(layers, range(1, len(layers) + 1))

    def _weighted(self, boards: Sequence[int], weights) -> np.ndarray:
        """sum(weights[k] * bit of boards[k]) per cell, as an int32 `rows x W` array."""
        nb = self.nbytes
        raw = b''.join(p.to_bytes(nb, 'little') for p in boards)
        bits = np.unpackbits(np.frombuffer(raw, dtype=np.uint8), bitorder='little')
        bits = bits.reshape(len(boards), nb * 8)[:, :self.size]
        # Each cell's sum is exact in float64 (< 2**53), and float @ (BLAS) beats numpy's int @
        # by ~3x; float32 is exact too below 2**24.
        ftype = np.float32 if self.size < 1 << 23 else np.float64
        values = np.asarray(weights, dtype=ftype) @ bits.astype(ftype)
        return values.astype(np.int32).reshape(self.rows, self.width)


class WaveResult:
    """The wave's outcome; `values` (rows x W int32, the potential of every reached cell, 0
    elsewhere) is built from the layers on first use only."""

    __slots__ = ('layers', 'robot_reached', 'stage', '_board', '_values')

    def __init__(self, board: BitBoard, layers: list[int], robot_reached: bool,
                 stage: str) -> None:
        self.layers = layers            # layers[v - 1]: bit-board of the cells of value v
        self.robot_reached = robot_reached
        self.stage = stage              # 'wave', 'approach', 'escape<=T' (the last that ran)
        self._board = board
        self._values: np.ndarray | None = None

    @property
    def values(self) -> np.ndarray:
        if self._values is None:
            self._values = self._board.layers_to_array(self.layers)
        return self._values


def free_wave(width: int, free: int, goal: int, layers: list[int],
              stop: int = 0) -> tuple[int, int]:
    """The thesis's wave from the goal (bit index) through the `free` cells (bit-board, the
    cells at 0): appends each step's new cells to `layers` (which holds the goal's cell).

    With `stop` (a bit-board) it pauses after the step that reaches one of its cells (at once
    if the goal is one). Returns (allow, frontier): the free cells not reached yet and the last
    step's cells; frontier is 0 when the wave is finished, else continue_wave() finishes it.
    """
    gbit = 1 << goal
    if gbit & stop:
        return free & ~gbit, gbit
    return continue_wave(width, free & ~gbit, gbit, layers, stop)


def continue_wave(width: int, allow: int, frontier: int, layers: list[int],
                  stop: int = 0) -> tuple[int, int]:
    """free_wave()'s loop from a paused state (see there)."""
    w = width
    add = layers.append
    while True:  # the grow step inlined: the hot loop
        h = frontier | (frontier << 1) | (frontier >> 1)
        new = (h | (h << w) | (h >> w)) & allow
        if not new:
            return allow, 0
        allow ^= new
        add(new)
        frontier = new
        if new & stop:
            return allow, frontier


def spread(board: BitBoard, levels: np.ndarray, goal: int, robot: int,
           escape_thresholds: Sequence[int], wall: int, near: int = 0) -> WaveResult:
    """Runs the wave on `levels` (rows x W obstacle values, the robot's cell already 0).

    goal, robot: bit indices (j * W + i). escape_thresholds: ascending obstacle values the
    escape waves may pass, each below `wall`. near: bit-board of the cells closer than the
    clearance to an obstacle, avoided while any other way exists.
    """
    w = board.width
    gbit, rbit = 1 << goal, 1 << robot
    near &= ~(gbit | rbit)
    layers = [gbit]  # the goal cell gets 1
    add = layers.append
    reached = frontier = gbit
    goal_level = int(levels.flat[goal])
    stage = 'wave'
    if goal_level == 0:
        free = board.pack(levels == 0) & ~near
        reached = (free & ~free_wave(w, free, goal, layers)[0]) | gbit
    else:
        # Approach: from a band cell of obstacle value L the wave enters cells of value < L
        # only, and free cells from anywhere: it runs down out of the band into free space
        # (followed backwards, the robot climbs straight in at the end), never along a band.
        stage = 'approach'
        classes = sorted(int(v) for v in np.unique(levels) if v <= goal_level and v < wall)
        eq = [(board.pack(levels > c) if c else -1, board.pack(levels == c)) for c in classes]
        unreached = board.pack((levels <= goal_level) & (levels < wall)) & ~gbit & ~near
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
            add(new)
            frontier = new
    if not reached & rbit:
        # First every threshold keeping clear of the near cells, then every one with them.
        stages = [(t, ~near, f'escape<={t}') for t in escape_thresholds]
        if near:
            stages += [(t, -1, f'close<={t}') for t in escape_thresholds]
        for t, keep, name in stages:
            stage = name
            allow = board.pack(levels <= t) & ~reached & keep
            frontier = reached
            while True:
                h = frontier | (frontier << 1) | (frontier >> 1)
                new = (h | (h << w) | (h >> w)) & allow
                if not new:
                    break
                allow ^= new
                reached |= new
                add(new)
                frontier = new
                if new & rbit:
                    break
            if reached & rbit:
                break
    return WaveResult(board, layers, bool(reached & rbit), stage)
