"""The cellular-automaton path planner of thesis chapter 4 (no rclpy).

    result = Planner(grid=GRID).plan(world, robot, goal)

Phase one and two (obstacles.py), phase three (wave.py), then the descent (descent.py).
`result.cells` runs from the robot's cell to the goal cell (empty if there is no path),
`result.points` are those cells' centres in metres, `result.potential` is the rows x cols
grid of potentials (row j along y, column i along x), `result.status` says what happened.

Potential conventions (what /planner/potential shows): the goal 1, every cell the wave
reached its value, obstacle cells it did not need their obstacle value (45..60), the wall
ring 100, free cells it never reached 0 (as the thesis leaves them).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from soccer_msgs_py.geometry import GRID, GridGeometry
from soccer_msgs_py.types import WorldSnapshot

from .descent import Descent
from .obstacles import (
    CLEARANCE,
    THESIS_OBSTACLE_VALUES,
    WALL,
    Stamper,
    base_grid,
    default_band_widths,
    make_template,
    obstacle_points,
)
from .wave import BitBoard, WaveResult, continue_wave, free_wave, spread

Cell = tuple[int, int]


class PlanResult:
    """One plan. `potential` is built on first access (most callers only need the path: the
    node publishes one robot's potentials per image), from `potential_fn` when given."""

    __slots__ = ('cells', 'points', 'status', 'robot_cell', 'goal_cell', '_potential',
                 '_potential_fn')

    def __init__(self, cells: list[Cell] | None = None,
                 points: list[tuple[float, float]] | None = None,
                 potential: np.ndarray | None = None, status: str = '',
                 robot_cell: Cell | None = None, goal_cell: Cell | None = None,
                 potential_fn: Callable[[], np.ndarray] | None = None) -> None:
        self.cells: list[Cell] = [] if cells is None else cells
        self.points: list[tuple[float, float]] = [] if points is None else points
        self.status = status
        self.robot_cell = robot_cell
        self.goal_cell = goal_cell
        self._potential = potential
        self._potential_fn = potential_fn

    @property
    def potential(self) -> np.ndarray:
        if self._potential is None:
            fn, self._potential_fn = self._potential_fn, None
            self._potential = (fn() if fn is not None
                               else np.zeros((0, 0), dtype=np.int32))
        return self._potential

    @property
    def ok(self) -> bool:
        return bool(self.cells)

    def __repr__(self) -> str:
        return (f'PlanResult(cells={self.cells!r}, status={self.status!r}, '
                f'robot_cell={self.robot_cell!r}, goal_cell={self.goal_cell!r})')


class Planner:
    """One planner per grid; plan() is re-entrant (no state kept between plans)."""

    def __init__(self, grid: GridGeometry = GRID,
                 obstacle_values: Sequence[int] = THESIS_OBSTACLE_VALUES,
                 band_widths: Sequence[int] | None = None,
                 ball_is_obstacle: bool = True) -> None:
        if grid.columns < 3 or grid.rows < 3:
            raise ValueError(f'grid must be at least 3x3 cells, got {grid.columns}x{grid.rows}')
        self.grid = grid
        if band_widths is None:
            band_widths = default_band_widths(grid, bands=len(obstacle_values) - 1)
        self.obstacle_values = tuple(int(v) for v in obstacle_values)
        self.band_widths = tuple(int(w) for w in band_widths)
        self.template = make_template(self.obstacle_values, self.band_widths)
        self.ball_is_obstacle = ball_is_obstacle
        self.width = grid.columns + 1  # one padding column (wave.py)
        self.board = BitBoard(grid.rows, self.width)
        self.base = base_grid(grid.rows, grid.columns)
        # Escape waves pass obstacle values in rising order; the wall (100) is never passed.
        self.escape_thresholds = sorted({v for v in self.obstacle_values if v < WALL})
        self.descent = Descent(self.width, grid.cell_dx, grid.cell_dy)
        self.stamper = Stamper(self.base, self.template, grid)
        self._pad = [0] * self.width
        # Free cells lie beyond the template; they can be near an obstacle (obstacles.CLEARANCE)
        # only when the template is narrower than the clearance (an obstacle sits anywhere in
        # its cell): then the common case must leave near cells out of its free cells too.
        radius = sum(self.band_widths)
        self._free_may_be_near = (radius + 0.5) * min(grid.cell_dx, grid.cell_dy) < CLEARANCE
        self._xs = [grid.cell_centre(i, 0)[0] for i in range(grid.columns)]
        self._ys = [grid.cell_centre(0, j)[1] for j in range(grid.rows)]

    # --- the cells of the robot and of the goal --------------------------------------------
    def goal_cell(self, goal: tuple[float, float]) -> tuple[Cell, bool]:
        """The goal's cell, moved onto the nearest inner cell when it is on the wall ring or off
        the field (INTERFACES.md); the flag says whether it was moved."""
        g = self.grid
        i, j = g.cell_of(goal[0], goal[1])
        ci, cj = min(max(i, 1), g.columns - 2), min(max(j, 1), g.rows - 2)
        outside = not g.field.inside(goal[0], goal[1])
        return (ci, cj), outside or (ci, cj) != (i, j)

    def obstacles(self, world: WorldSnapshot, robot: int) -> np.ndarray:
        """Phases one and two: rows x cols obstacle values for planning `robot`."""
        pts = obstacle_points(world, robot, self.ball_is_obstacle)
        return self.stamper.grid_with(pts)[:, :self.grid.columns]

    # --- the plan ---------------------------------------------------------------------------
    def paths(self, world: WorldSnapshot, goals: Mapping[int, tuple[float, float] | None]
              ) -> dict[int, list[tuple[float, float]]]:
        """The path (cell centres) to its goal of every seen robot that has one and can get
        there: what the strategy reads next image (self-play, benchmarks)."""
        out: dict[int, list[tuple[float, float]]] = {}
        for i, goal in goals.items():
            if goal is not None and 0 <= i < len(world.home) and world.home[i].active:
                res = self.plan(world, i, goal)
                if res.cells:
                    out[i] = list(res.points)
        return out

    def plan(self, world: WorldSnapshot, robot: int,
             goal: tuple[float, float] | None) -> PlanResult:
        g = self.grid
        if not 0 <= robot < len(world.home):
            raise ValueError(f'robot {robot} is not a home robot (0..{len(world.home) - 1})')
        stamper = self.stamper
        points = obstacle_points(world, robot, self.ball_is_obstacle)
        cols = g.columns
        me = world.home[robot]
        if goal is None or not (math.isfinite(goal[0]) and math.isfinite(goal[1])):
            return PlanResult(potential=stamper.grid_with(points)[:, :cols].astype(np.int32),
                              status='no goal')
        if not me.active:
            return PlanResult(potential=stamper.grid_with(points)[:, :cols].astype(np.int32),
                              status=f'robot {robot} not seen')
        gcell, moved = self.goal_cell(goal)
        rcell = stamper.cell_of(me.x, me.y)
        notes = []
        if moved:
            notes.append(f'goal moved into the field to cell {gcell}')
        rp = rcell[1] * self.width + rcell[0]
        gp = gcell[1] * self.width + gcell[0]
        ocells = [stamper.cell_of(x, y) for x, y in points]
        robot_level = stamper.level_at(ocells, *rcell)
        if robot_level and rcell != gcell:
            notes.append(f'robot starts on obstacle value {robot_level}')
        goal_level = stamper.level_at(ocells, *gcell)
        if goal_level:
            notes.append(f'goal on obstacle value {goal_level}')
        wave = None
        paused = None
        if goal_level == 0:
            # The common case, on bit-boards only: the free cells are the phase-one free cells
            # minus every obstacle's footprint, plus the robot's own cell (it never blocks its
            # wave). If this wave reaches the robot it is all spread() would do.
            blocked = 0
            footprint = stamper.footprint
            for oi, oj in ocells:
                blocked |= footprint(oi, oj)
            if self._free_may_be_near:
                blocked |= stamper.near(points)
            # The plan needs the wave only up to the robot's cell: it pauses there, and the
            # potential (if read) finishes it.
            layers = [1 << gp]
            allow, frontier = free_wave(self.width, (stamper.free_base & ~blocked) | (1 << rp),
                                        gp, layers, stop=1 << rp)
            if frontier:  # paused: the robot's cell was reached, in the last layer
                wave = WaveResult(self.board, layers, True, 'wave')
                paused = (allow, frontier)
        levels = None
        if wave is None:
            # Approach and escape waves need the obstacle values themselves.
            levels = stamper.grid_with(points)
            levels.flat[rp] = 0
            wave = spread(self.board, levels, gp, rp, self.escape_thresholds, WALL,
                          near=stamper.near(points))
            levels.flat[rp] = robot_level

        def potential() -> np.ndarray:
            lv = levels if levels is not None else stamper.grid_with(points)
            if paused is not None:
                continue_wave(self.width, paused[0], paused[1], wave.layers)
            values = wave.values
            return np.where(values > 0, values, lv)[:, :cols]

        result = PlanResult(robot_cell=rcell, goal_cell=gcell, potential_fn=potential)
        if not wave.robot_reached:
            result.status = '; '.join(['unreachable: no way to the goal cell'] + notes)
            return result
        if wave.stage == 'wave':
            # Paused at the robot: its value is the last layer's (else walk_layers finds it).
            cells = self.descent.walk_layers(wave.layers, rcell, gcell,
                                             len(wave.layers) if paused is not None else 0)
        else:
            flat = self._pad + wave.values.ravel().tolist() + self._pad
            cells = self.descent.walk(flat, rcell, gcell)
        result.cells = cells
        xs, ys = self._xs, self._ys
        result.points = [(xs[i], ys[j]) for i, j in cells]
        if wave.stage.startswith('escape'):
            notes.append(f'path crosses obstacle bands ({wave.stage})')
        elif wave.stage.startswith('close'):
            notes.append(f'path crosses obstacle bands closer than {CLEARANCE:g} m to an '
                         f'obstacle: no other way ({wave.stage})')
        result.status = '; '.join(['at goal' if len(cells) == 1 else 'ok'] + notes)
        return result
