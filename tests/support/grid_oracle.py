"""Brute-force references for the planner's grid: breadth-first search on the Moore
neighbourhood."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from soccer_msgs_py.geometry import GRID

COLS, ROWS = GRID.columns, GRID.rows
MOORE = [(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1) if (a, b) != (0, 0)]
Cell = tuple[int, int]


def bfs(passable: Callable[[Cell], bool], start: Cell, goal: Cell) -> int | None:
    """Moore-neighbourhood breadth-first search: steps from start to goal, or None."""
    dist = {start: 0}
    q = deque([start])
    while q:
        c = q.popleft()
        if c == goal:
            return dist[c]
        for a, b in MOORE:
            n = (c[0] + a, c[1] + b)
            if 0 <= n[0] < COLS and 0 <= n[1] < ROWS and n not in dist and passable(n):
                dist[n] = dist[c] + 1
                q.append(n)
    return None
