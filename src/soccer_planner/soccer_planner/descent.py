"""The path (thesis 4.3, Figures 4.7 and 4.8): walk down the potential from the robot's cell.

At each cell the robot steps to its lowest Moore neighbour among the cells the wave reached
(cells it never reached, the thesis's left-over 0s, are not candidates). Among equally low
neighbours it takes the one whose direction is closest to the direction of the goal cell seen
from the current cell (Figure 4.8: with the target at t = 20 degrees, box C at 0 degrees is
20 degrees off, box B at 45 degrees 25, box A at 90 degrees 70: C is chosen).
Every reached cell but the goal has a strictly lower reached neighbour, so the walk ends at
the goal in at most (robot's value - 1) steps: no loop is possible.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

# Moore neighbourhood (thesis 4.2.1) as (di, dj); the order only settles exact ties of angle.
MOORE: tuple[tuple[int, int], ...] = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1),
                                      (0, -1), (1, -1))


def step_angle(di: int, dj: int, dx: float, dy: float) -> float:
    """Direction of a step of (di, dj) cells on the field, cells dx by dy metres."""
    return math.atan2(dj * dy, di * dx)


def closest_to_target(cur: tuple[int, int], candidates: Sequence[tuple[int, int]],
                      goal: tuple[int, int], dx: float = 1.0, dy: float = 1.0) -> tuple[int, int]:
    """Figure 4.8's rule: the candidate cell whose direction from `cur` is closest to the goal's."""
    t = math.atan2((goal[1] - cur[1]) * dy, (goal[0] - cur[0]) * dx)
    best, best_err = candidates[0], math.inf
    for c in candidates:
        a = step_angle(c[0] - cur[0], c[1] - cur[1], dx, dy)
        err = abs(math.remainder(a - t, math.tau))
        if err < best_err - 1e-12:
            best, best_err = c, err
    return best



def _towards(ties: list[tuple], tx: float, ty: float) -> tuple:
    """Among equal lowest moves, the one closest in direction to the target (Figure 4.8).

    A move's (m[3], m[4]) is its unit direction in metres, so the dot product with the
    vector to the target orders the moves by the cosine of their angle to it; the first
    move wins an exact tie.
    """
    m = ties[0]
    score = m[3] * tx + m[4] * ty
    for c in ties[1:]:
        sc = c[3] * tx + c[4] * ty
        if sc > score + 1e-12:
            m, score = c, sc
    return m

class Descent:
    """Walks a potential stored as a flat list with one padding row above and below and a
    padding column (value 0 = not reached), width W.

    The tie-break compares cosines instead of angles: for angles in [0, pi] the closest
    direction has the largest cosine, so no atan2 is needed per candidate.
    """

    def __init__(self, width: int, dx: float, dy: float) -> None:
        self.width = width
        self.dx, self.dy = dx, dy
        self.moves = [(dj * width + di, di, dj, di * dx / math.hypot(di * dx, dj * dy),
                       dj * dy / math.hypot(di * dx, dj * dy)) for di, dj in MOORE]
        self._table: list[tuple] | None = None

    def walk(self, flat: list[int], start: tuple[int, int],
             goal: tuple[int, int]) -> list[tuple[int, int]]:
        w = self.width
        dx, dy = self.dx, self.dy
        i, j = start
        gi, gj = goal
        p = (j + 1) * w + i
        goal_p = (gj + 1) * w + gi
        v = flat[p]
        if v <= 0:
            return []
        cells = [start]
        moves = self.moves
        while p != goal_p:
            best = 0
            ties: list = []
            for m in moves:
                u = flat[p + m[0]]
                if u:
                    if u < best or not best:
                        best, ties = u, [m]
                    elif u == best:
                        ties.append(m)
            if not ties or best >= v:  # cannot happen for a reached cell (see module doc)
                raise RuntimeError(f'potential has no descent at cell {(i, j)}')
            m = ties[0] if len(ties) == 1 else _towards(ties, (gi - i) * dx, (gj - j) * dy)
            i += m[1]
            j += m[2]
            p += m[0]
            v = best
            cells.append((i, j))
        return cells

    def _neighbour_table(self) -> list[tuple]:
        """For each 9-bit 3x3 neighbourhood code (bit (dj + 1) * 3 + di + 1), the moves into its
        set cells, in MOORE order (the order walk() meets ties in)."""
        table = []
        for code in range(512):
            table.append(tuple(m for m in self.moves
                               if code >> ((m[2] + 1) * 3 + m[1] + 1) & 1))
        return table

    def walk_layers(self, layers: Sequence[int], start: tuple[int, int],
                    goal: tuple[int, int], value: int = 0) -> list[tuple[int, int]]:
        """walk() on a plain breadth-first wave given as layers (layers[v - 1]: the bit-board,
        bit j * W + i, of the cells of value v), without building the potential.

        In such a wave a reached neighbour of a cell of value v has a value >= v - 1 (else the
        cell would have been reached earlier), and the cell was reached from one of value
        v - 1: so the lowest reached neighbours are exactly the cell's neighbours in layer
        v - 2, and the walk and its tie-break are walk()'s. Not for approach/escape waves,
        whose later waves start next to cells of much lower value.
        """
        w = self.width
        dx, dy = self.dx, self.dy
        i, j = start
        gi, gj = goal
        p = j * w + i
        rbit = 1 << p
        v = value  # the start's value, when the caller knows it (else found here)
        if not v:
            for k, layer in enumerate(layers):
                if layer & rbit:
                    v = k + 1
                    break
        elif not layers[v - 1] & rbit:
            raise ValueError(f'cell {start} does not have value {v}')
        if not v:
            return []
        table = self._table
        if table is None:
            table = self._table = self._neighbour_table()
        mask = 7 | 7 << w | 7 << 2 * w
        s1, s2 = w - 3, 2 * w - 6
        cells = [start]
        while v > 1:
            layer = layers[v - 2]
            o = p - w - 1
            x = (layer >> o if o >= 0 else layer << -o) & mask
            ties = table[(x & 7) | (x >> s1 & 0x38) | (x >> s2 & 0x1C0)]
            if not ties:  # cannot happen in a breadth-first wave (see above)
                raise RuntimeError(f'potential has no descent at cell {(i, j)}')
            m = ties[0] if len(ties) == 1 else _towards(ties, (gi - i) * dx, (gj - j) * dy)
            i += m[1]
            j += m[2]
            p += m[0]
            v -= 1
            cells.append((i, j))
        if (i, j) != (gi, gj):
            raise RuntimeError(f'descent ended at {(i, j)}, not at the goal cell {goal}')
        return cells
