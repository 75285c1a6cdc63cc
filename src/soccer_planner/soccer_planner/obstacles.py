"""Phases one and two of the automaton (thesis 4.2.3): the grid of obstacle values.

Phase one: every cell 0, the outermost ring of cells 100 (Figure 4.2; INTERFACES.md: no robot
centre fits there). Phase two: every obstacle (other robots of both teams, the ball) stamps a
square template: its own cell gets the centre value, then protection bands of lower values
(Figure 4.3). Where templates overlap, the higher value wins.

The arrays here are `rows x (cols + 1)`: the extra last column is padding held at the wall
value, so the bit-board wave (wave.py) can shift rows sideways without wrapping.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from soccer_msgs_py.geometry import COVER, GridGeometry
from soccer_msgs_py.types import WorldSnapshot

# Thesis 4.2.3: "center with 60, first band with 55, second band with 50, third band with 45".
THESIS_OBSTACLE_VALUES: tuple[int, ...] = (60, 55, 50, 45)
# Thesis 4.2.3 / Figure 4.2: corners and outside of the field get 100, "which is maximum".
WALL = 100
# A path cell whose centre is closer than this to another robot's or the ball's centre puts
# the planning robot half a body (0.05 m) onto it: the planner goes there only when no other
# way exists (issue 17). The bands alone cannot say so: a band-1 cell is 0.02-0.09 m away.
CLEARANCE = COVER.body_size / 2


def default_band_widths(grid: GridGeometry, bands: int = 3,
                        contact: float = COVER.body_size) -> tuple[int, ...]:
    """Band widths in cells from robot and cell size (thesis 4.2.3: "about 7x7 cells").

    Two robots touch when their centres are one body size (0.10 m, thesis 3.2) apart, so the
    template reaches ceil(0.10 m / cell) cells from the obstacle's cell: 3 on the 30x40 grid
    (cells 0.045 x 0.047 m), a 7x7 template. That radius is shared out among the bands.
    """
    cell = min(grid.cell_dx, grid.cell_dy)
    radius = max(bands, math.ceil(contact / cell - 1e-9))
    return tuple(radius // bands + (1 if k < radius % bands else 0) for k in range(bands))


def make_template(values: Sequence[int], widths: Sequence[int]) -> np.ndarray:
    """The square stamp: values[0] at the centre, values[k + 1] over band k's Chebyshev rings."""
    if len(values) != len(widths) + 1:
        raise ValueError(f'need one obstacle value more than band widths, got {len(values)} '
                         f'values and {len(widths)} widths')
    if any(int(w) != w or w < 0 for w in widths):
        raise ValueError(f'band widths must be whole numbers of cells >= 0, got {list(widths)}')
    if any(int(v) != v or not (1 <= v <= WALL) for v in values):
        raise ValueError(f'obstacle values must be whole numbers 1..{WALL}, got {list(values)}')
    radius = int(sum(widths))
    ring_value = [int(values[0])]
    for k, w in enumerate(widths):
        ring_value += [int(values[k + 1])] * int(w)
    r = np.arange(-radius, radius + 1)
    ring = np.maximum(np.abs(r)[:, None], np.abs(r)[None, :])
    return np.asarray(ring_value, dtype=np.int16)[ring]


def base_grid(rows: int, cols: int) -> np.ndarray:
    """Phase one: 0 inside, WALL on the outermost ring and on the padding column."""
    g = np.zeros((rows, cols + 1), dtype=np.int16)
    g[0, :] = g[-1, :] = WALL
    g[:, 0] = g[:, cols - 1:] = WALL
    return g


class Stamper:
    """Phase two: stamps obstacle templates onto a copy of the phase-one grid.

    The grid is held inside a margin of the template's radius, so a template near the edge is
    stamped whole (no clipping arithmetic per obstacle) and the margin is cut off afterwards.
    """

    def __init__(self, base: np.ndarray, template: np.ndarray, grid: GridGeometry) -> None:
        self.r = r = template.shape[0] // 2
        rows, width = base.shape
        self.big = np.full((rows + 2 * r, width + 2 * r), WALL, dtype=np.int16)
        self.big[r:r + rows, r:r + width] = base
        self.template = template
        self.rows, self.width = rows, width
        self.grid = grid
        self.hx, self.hy = grid.field.half_length, grid.field.half_width
        self.dx, self.dy = grid.cell_dx, grid.cell_dy
        self.cols = grid.columns
        # The bit-board form (wave.py: bit j * W + i): the phase-one free cells, and per
        # obstacle cell the template's footprint (filled on first use), so the plain wave's
        # free cells are one OR per obstacle and no array is needed unless asked for.
        self.n = template.shape[0]
        self.free_base = int.from_bytes(
            np.packbits((base == 0).ravel(), bitorder='little').tobytes(), 'little')
        self._footprints: list[int | None] = [None] * (rows * width)
        self._base_rows = base.tolist()
        self._template_rows = template.tolist()
        # Cell centres (x along columns, y along rows) for near().
        self._centres = (
            np.array([grid.cell_centre(i, 0)[0] for i in range(self.cols)])[None, :],
            np.array([grid.cell_centre(0, j)[1] for j in range(rows)])[:, None])

    def footprint(self, i: int, j: int) -> int:
        """Bit-board of the cells the template of an obstacle in cell (i, j) covers."""
        p = j * self.width + i
        f = self._footprints[p]
        if f is None:
            r = self.r
            mask = np.zeros((self.rows, self.width), dtype=bool)
            mask[max(0, j - r):j + r + 1, max(0, i - r):i + r + 1] = True
            f = self._footprints[p] = int.from_bytes(
                np.packbits(mask.ravel(), bitorder='little').tobytes(), 'little')
        return f

    def level_at(self, obstacle_cells: Iterable[tuple[int, int]], i: int, j: int) -> int:
        """grid_with(...)[j, i] for obstacles in these cells, without building the grid."""
        v = self._base_rows[j][i]
        t = self._template_rows
        n, r = self.n, self.r
        for oi, oj in obstacle_cells:
            a, b = j - oj + r, i - oi + r
            if 0 <= a < n and 0 <= b < n and t[a][b] > v:
                v = t[a][b]
        return v

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """GridGeometry.cell_of (same arithmetic) without its property look-ups."""
        i = int(math.floor((x + self.hx) / self.dx))
        j = int(math.floor((y + self.hy) / self.dy))
        cols, rows = self.cols, self.rows
        return (0 if i < 0 else cols - 1 if i >= cols else i,
                0 if j < 0 else rows - 1 if j >= rows else j)

    def near(self, points: Iterable[tuple[float, float]],
             clearance: float = CLEARANCE) -> int:
        """Bit-board of the cells whose centre is closer than `clearance` to one of the points
        (the padding column never set)."""
        xs, ys = self._centres
        mask = np.zeros((self.rows, self.width), dtype=bool)
        c2 = clearance * clearance
        for x, y in points:
            mask[:, :self.cols] |= (xs - x) ** 2 + (ys - y) ** 2 < c2
        return int.from_bytes(np.packbits(mask.ravel(), bitorder='little').tobytes(), 'little')

    def grid_with(self, points: Iterable[tuple[float, float]]) -> np.ndarray:
        """rows x W obstacle values (a new contiguous array)."""
        g = self.big.copy()
        t = self.template
        n = t.shape[0]
        for x, y in points:
            i, j = self.cell_of(x, y)
            sub = g[j:j + n, i:i + n]
            np.maximum(sub, t, out=sub)
        r = self.r
        return np.ascontiguousarray(g[r:r + self.rows, r:r + self.width])


def obstacle_points(world: WorldSnapshot, robot: int,
                    ball_is_obstacle: bool = True) -> list[tuple[float, float]]:
    """Every other home robot seen, every opponent, the ball: not the planning robot itself."""
    pts = [(r.x, r.y) for n, r in enumerate(world.home) if n != robot and r.active]
    pts += [(x, y) for x, y in world.opponents if math.isfinite(x) and math.isfinite(y)]
    if ball_is_obstacle and world.ball.active:
        pts.append((world.ball.x, world.ball.y))
    return pts

