"""Planner speed: the cellular automaton against pathfinding's A* and networkx, same grids.

    .venv/bin/python bench/bench_planner.py [--quick]

For each grid size (30x40, the thesis's; 60x80; 120x160) random worlds are drawn (two team
mates, three opponents, the ball; seeded), each with a robot and a goal on free cells. Every
method solves the same problems on the same obstacle grid (the automaton's phase-two grid:
any cell of value > 0 is blocked for the references):
- automaton: `Planner.plan(world, robot, goal)`, everything from the world snapshot to the path
  (phases one to three and the descent); the potential array is built only when `.potential`
  is read, so it is timed separately ("+ potential": plan and `.potential`, what the node
  does for the one robot whose potentials it publishes);
- pathfinding A*: `AStarFinder(diagonal_movement=always).find_path`, timed twice: with the
  `Grid` built from the obstacle grid in the timing (what a new world per image costs it, as
  the automaton's time includes its own grid), and on a `Grid` built beforehand (only
  `cleanup()` and the search timed);
- networkx: `nx.shortest_path` (bidirectional BFS) on a prebuilt 8-connected graph of free cells.
Times are medians over the problems, per plan. ratio = reference time / automaton time (how
many times faster the automaton is); for the scaling rows, ratio = time growth / cell growth
(<= 1 means cost grows no faster than the number of cells).
"""
from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / 'src' / 'soccer_planner'))
sys.path.insert(0, str(ROOT / 'src' / 'soccer_msgs_py'))

import networkx as nx  # noqa: E402
from pathfinding.core.diagonal_movement import DiagonalMovement  # noqa: E402
from pathfinding.core.grid import Grid  # noqa: E402
from pathfinding.finder.a_star import AStarFinder  # noqa: E402

from soccer_msgs_py.geometry import FieldGeometry, GridGeometry  # noqa: E402
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot  # noqa: E402
from soccer_planner.automaton import Planner  # noqa: E402

THESIS_MS = 5.0  # thesis 4.3.2: 5 ms per plan on a 1.4 GHz Pentium 4
SIZES = ((40, 30), (80, 60), (160, 120))


def problems(planner: Planner, n: int, seed: int):
    """n (world, goal, obstacle grid, robot cell, goal cell) with both cells free and joined."""
    rng = random.Random(seed)
    pt = lambda: (rng.uniform(-0.85, 0.85), rng.uniform(-0.65, 0.65))  # noqa: E731
    out = []
    while len(out) < n:
        home = (RobotPose(*pt(), 0.0), RobotPose(*pt(), 0.0), RobotPose(*pt(), 0.0))
        w = WorldSnapshot(0.0, home=home, opponents=(pt(), pt(), pt()), ball=Ball(*pt()))
        goal = pt()
        g = planner.obstacles(w, 0)
        rc = planner.grid.cell_of(w.home[0].x, w.home[0].y)
        gc, _ = planner.goal_cell(goal)
        if g[rc[1], rc[0]] or g[gc[1], gc[0]] or rc == gc:
            continue
        r = planner.plan(w, 0, goal)
        if not r.cells or 'bands' in r.status:
            continue  # joined through free cells only, so every method solves the same problem
        out.append((w, goal, g, rc, gc))
    return out


def free_graph(g) -> nx.Graph:
    rows, cols = g.shape
    G = nx.Graph()
    for j in range(rows):
        for i in range(cols):
            if g[j, i]:
                continue
            G.add_node((i, j))
            for a, b in ((1, 0), (0, 1), (1, 1), (-1, 1)):
                n = (i + a, j + b)
                if 0 <= n[0] < cols and 0 <= n[1] < rows and not g[n[1], n[0]]:
                    G.add_edge((i, j), n)
    return G


def median_time(fn, items) -> float:
    times = []
    for it in items:
        t0 = time.perf_counter()
        fn(it)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def measure(cols: int, rows: int, n: int, seed: int = 1) -> dict:
    grid = GridGeometry(columns=cols, rows=rows, field=FieldGeometry())
    planner = Planner(grid)
    probs = problems(planner, n, seed)
    for w, goal, *_ in probs[:5]:  # warm caches (bit tables, numpy)
        planner.plan(w, 0, goal)
    t_ca = median_time(lambda p: planner.plan(p[0], 0, p[1]), probs)
    t_ca_pot = median_time(lambda p: planner.plan(p[0], 0, p[1]).potential, probs)
    lengths = [len(planner.plan(p[0], 0, p[1]).cells) for p in probs]

    finder = AStarFinder(diagonal_movement=DiagonalMovement.always)
    grids = [Grid(matrix=(p[2] == 0).astype(int).tolist()) for p in probs]

    def astar(k):
        gr = grids[k]
        gr.cleanup()
        _, _, _, rc, gc = probs[k]
        path, _ = finder.find_path(gr.node(*rc), gr.node(*gc), gr)
        assert path, 'A* found no path'

    t_astar = median_time(astar, range(len(probs)))

    def astar_built(k):
        w, goal, g, rc, gc = probs[k]
        gr = Grid(matrix=(g == 0).astype(int).tolist())
        path, _ = finder.find_path(gr.node(*rc), gr.node(*gc), gr)
        assert path, 'A* found no path'

    t_astar_built = median_time(astar_built, range(len(probs)))
    graphs = [free_graph(p[2]) for p in probs]

    def bfs(k):
        _, _, _, rc, gc = probs[k]
        path = nx.shortest_path(graphs[k], rc, gc)
        assert len(path) == lengths[k], 'networkx and the automaton disagree on length'

    t_nx = median_time(bfs, range(len(probs)))
    return dict(cols=cols, rows=rows, n=len(probs), ca=t_ca, ca_pot=t_ca_pot, astar=t_astar,
                nx=t_nx, astar_built=t_astar_built, path=statistics.mean(lengths))


def run(quick: bool = False) -> list[dict]:
    counts = (40, 12, 4) if quick else (200, 50, 12)
    results = [measure(c, r, n) for (c, r), n in zip(SIZES, counts)]
    rows = []
    for m in results:
        size = f"{m['rows']}x{m['cols']}"
        ms = m['ca'] * 1e3
        rows.append(dict(benchmark='planner', figure=f'automaton vs A* + its grid build {size}',
                         value=ms, unit='ms', reference=m['astar_built'] * 1e3,
                         ratio=m['astar_built'] / m['ca']))
        rows.append(dict(benchmark='planner', figure=f'  + potential vs A* + its grid build {size}',
                         value=m['ca_pot'] * 1e3, unit='ms', reference=m['astar_built'] * 1e3,
                         ratio=m['astar_built'] / m['ca_pot']))
        rows.append(dict(benchmark='planner', figure=f'  vs A* search only {size}', value=ms,
                         unit='ms', reference=m['astar'] * 1e3, ratio=m['astar'] / m['ca']))
        rows.append(dict(benchmark='planner', figure=f'  vs networkx shortest_path {size}',
                         value=ms, unit='ms', reference=m['nx'] * 1e3, ratio=m['nx'] / m['ca']))
    base = results[0]
    rows.append(dict(benchmark='planner', figure='automaton vs thesis 5 ms (P4 1.4 GHz) 30x40',
                     value=base['ca'] * 1e3, unit='ms', reference=THESIS_MS,
                     ratio=THESIS_MS / (base['ca'] * 1e3)))
    rows.append(dict(benchmark='planner', figure='three robots per image 30x40',
                     value=3 * base['ca'] * 1e3, unit='ms', reference=1.0,
                     ratio=1.0 / (3 * base['ca'] * 1e3)))
    for m in results[1:]:
        cells = (m['cols'] * m['rows']) / (base['cols'] * base['rows'])
        growth = m['ca'] / base['ca']
        rows.append(dict(benchmark='planner',
                         figure=f"time growth 30x40 -> {m['rows']}x{m['cols']}", value=growth,
                         unit='x', reference=cells, ratio=growth / cells))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true')
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = run(args.quick)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import print_rows
    print_rows(rows, f'{time.perf_counter() - t0:.0f} s, quick={args.quick}')


if __name__ == '__main__':
    main()
