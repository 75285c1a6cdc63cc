"""The planner core (soccer_planner.automaton) against the thesis and brute-force oracles."""
from __future__ import annotations

import math
import random

import numpy as np
import pytest
from grid_oracle import MOORE, bfs

from soccer_msgs_py.geometry import GRID, GridGeometry
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot
from soccer_planner.automaton import Planner
from soccer_planner.descent import closest_to_target
from soccer_planner.obstacles import default_band_widths, make_template

COLS, ROWS = GRID.columns, GRID.rows
DX, DY = 1.80 / COLS, 1.40 / ROWS  # INTERFACES.md, Planner: cell sizes


# --- independent helpers (INTERFACES.md formulas, brute force) ---------------------------------
def centre(i, j):
    return (-0.90 + (i + 0.5) * DX, -0.70 + (j + 0.5) * DY)


def cell(x, y):
    return (min(max(int(math.floor((x + 0.9) / DX)), 0), COLS - 1),
            min(max(int(math.floor((y + 0.7) / DY)), 0), ROWS - 1))


def brute_obstacles(obstacle_cells, values=(60, 55, 50, 45)):
    """Thesis 4.2.3 by loops: ring 100, then each obstacle's 7x7 template, max where overlapping."""
    g = np.zeros((ROWS, COLS), dtype=int)
    for j in range(ROWS):
        for i in range(COLS):
            if i in (0, COLS - 1) or j in (0, ROWS - 1):
                g[j, i] = 100
            for oi, oj in obstacle_cells:
                d = max(abs(i - oi), abs(j - oj))
                if d < len(values):
                    g[j, i] = max(g[j, i], values[d])
    return g


def world(robot_xy, others=(), opponents=(), ball=None, robot=0):
    home = [RobotPose()] * 3
    home[robot] = RobotPose(*robot_xy, 0.0)
    others = list(others)
    for n in range(3):
        if n != robot and others:
            home[n] = RobotPose(*others.pop(0), 0.0)
    return WorldSnapshot(0.0, home=tuple(home), opponents=tuple(opponents),
                         ball=Ball(*ball) if ball else Ball())


def random_world(rng):
    pt = lambda: (rng.uniform(-0.85, 0.85), rng.uniform(-0.65, 0.65))
    n_opp = rng.randint(0, 3)
    w = world(pt(), others=[pt(), pt()][:rng.randint(0, 2)], opponents=[pt() for _ in range(n_opp)],
              ball=pt() if rng.random() < 0.8 else None)
    return w, pt()


def obstacle_cells_of(w, robot=0):
    cells = [cell(r.x, r.y) for n, r in enumerate(w.home) if n != robot and r.active]
    cells += [cell(x, y) for x, y in w.opponents]
    if w.ball.active:
        cells.append(cell(w.ball.x, w.ball.y))
    return cells


@pytest.fixture(scope='module')
def planner():
    return Planner()


# --- phases one and two ---------------------------------------------------------------------
def test_template_is_thesis_7x7_on_the_default_grid():
    assert default_band_widths(GRID) == (1, 1, 1)  # 3 cells of 0.045 m >= 0.10 m robot
    t = make_template((60, 55, 50, 45), (1, 1, 1))
    assert t.shape == (7, 7) and t[3, 3] == 60 and t[3, 2] == 55 and t[1, 5] == 50
    assert (t[0] == 45).all() and (t[:, 6] == 45).all()
    # finer grids keep the same size in metres
    assert sum(default_band_widths(GridGeometry(columns=80, rows=60))) * 0.0225 >= 0.10


def test_obstacle_grid_matches_brute_force(planner):
    rng = random.Random(3)
    for _ in range(40):
        w, _goal = random_world(rng)
        expected = brute_obstacles(obstacle_cells_of(w))
        assert np.array_equal(planner.obstacles(w, 0), expected)


def test_planning_robot_is_not_an_obstacle(planner):
    w = world((0.0, 0.0))
    g = planner.obstacles(w, 0)
    assert (g[1:-1, 1:-1] == 0).all()
    # ...but it is one for its team mates
    assert (
        planner.obstacles(
            WorldSnapshot(0.0, home=(RobotPose(0, 0, 0), RobotPose(0.5, 0, 0), RobotPose())), 1
        )[cell(0, 0)[1], cell(0, 0)[0]]
        == 60
    )


# --- phase three: Figure 4.4 ----------------------------------------------------------------
@pytest.mark.parametrize('goal', [(0.0, 0.0), (0.6, -0.5), (-0.85, 0.65)])
def test_wave_values_are_figure_4_4(planner, goal):
    """Free field: goal 1, its Moore neighbours 2, the next ring 3, ... (Chebyshev + 1)."""
    r = planner.plan(world((-0.4, 0.3)), 0, goal)
    gi, gj = r.goal_cell
    assert r.potential.shape == (ROWS, COLS)
    for j in range(ROWS):
        for i in range(COLS):
            if i in (0, COLS - 1) or j in (0, ROWS - 1):
                assert r.potential[j, i] == 100
            else:
                assert r.potential[j, i] == max(abs(i - gi), abs(j - gj)) + 1


def test_wave_equals_bfs_through_free_cells(planner):
    rng = random.Random(11)
    for _ in range(15):
        w, goal = random_world(rng)
        r = planner.plan(w, 0, goal)
        g = brute_obstacles(obstacle_cells_of(w))
        if g[r.goal_cell[1], r.goal_cell[0]] != 0:
            continue
        free = lambda c, g=g, r=r: g[c[1], c[0]] == 0 or c == r.robot_cell
        for j in range(1, ROWS - 1, 3):
            for i in range(1, COLS - 1, 3):
                if g[j, i] == 0 and (i, j) != r.robot_cell:
                    d = bfs(free, r.goal_cell, (i, j))
                    assert r.potential[j, i] == (0 if d is None else d + 1), (i, j)


# --- the descent: Figure 4.8 ----------------------------------------------------------------
def test_figure_4_8_tie_break_picks_box_c():
    cur = (5, 5)
    a, b, c = (5, 6), (6, 6), (6, 5)  # 90, 45 and 0 degrees
    t = math.radians(20)
    goal = (5 + round(200 * math.cos(t)), 5 + round(200 * math.sin(t)))
    assert closest_to_target(cur, [a, b, c], goal) == c
    assert closest_to_target(cur, [a, c, b], goal) == c
    for deg, want in ((70, a), (40, b), (-10, c)):
        t = math.radians(deg)
        goal = (5 + round(200 * math.cos(t)), 5 + round(200 * math.sin(t)))
        assert closest_to_target(cur, [a, b, c], goal) == want, deg


def check_path(r, w, goal, strict_steps=True):
    """The issue's properties of a path, each against an independent computation."""
    rc = cell(w.home[0].x, w.home[0].y)
    gc = cell(*goal)
    gc = (min(max(gc[0], 1), COLS - 2), min(max(gc[1], 1), ROWS - 2))
    assert r.cells[0] == rc and r.cells[-1] == gc
    assert len(set(r.cells)) == len(r.cells)
    pot = r.potential
    for (i0, j0), (i1, j1) in zip(r.cells, r.cells[1:]):
        assert max(abs(i1 - i0), abs(j1 - j0)) == 1  # Moore neighbours
        assert pot[j1, i1] < pot[j0, i0]  # potentials fall at every step
        # the thesis's rule: the lowest neighbour among the reached ones ...
        reached = [(i0 + a, j0 + b) for a, b in MOORE
                   if 0 <= i0 + a < COLS and 0 <= j0 + b < ROWS]
        vals = {n: pot[n[1], n[0]] for n in reached}
        lowest = min(v for v in vals.values() if 0 < v < pot[j0, i0])
        assert pot[j1, i1] == lowest
        # ... and among equal lowest, the one closest in angle to the goal (Figure 4.8)
        t = math.atan2((gc[1] - j0) * DY, (gc[0] - i0) * DX)
        def err(n, i0=i0, j0=j0, t=t):
            return abs(math.remainder(math.atan2((n[1] - j0) * DY, (n[0] - i0) * DX) - t,
                                      math.tau))
        best = min(err(n) for n, v in vals.items() if v == lowest)
        assert err((i1, j1)) <= best + 1e-9
    assert r.points == [pytest.approx(centre(i, j)) for i, j in r.cells]


def test_random_worlds_properties(planner):
    rng = random.Random(2024)
    checked_bfs = checked_centre = 0
    for _ in range(300):
        w, goal = random_world(rng)
        r = planner.plan(w, 0, goal)
        assert r.cells, r.status
        check_path(r, w, goal)
        g = brute_obstacles(obstacle_cells_of(w))
        rc, gc = r.cells[0], r.cells[-1]
        # never into an obstacle centre when another way exists
        centres = set(obstacle_cells_of(w))
        inner = [c for c in r.cells[1:-1] if c in centres]
        if inner:
            no_centre = lambda c, g=g, centres=centres: c not in centres and g[c[1], c[0]] < 100
            assert bfs(no_centre, rc, gc) is None
        else:
            checked_centre += 1
        # with no band in the way, the path is as short as breadth-first search's
        if g[rc[1], rc[0]] == 0 and g[gc[1], gc[0]] == 0:
            d = bfs(lambda c, g=g: g[c[1], c[0]] == 0, rc, gc)
            if d is not None:
                assert len(r.cells) - 1 == d
                checked_bfs += 1
    assert checked_bfs > 150 and checked_centre > 250


# --- the cases the thesis leaves open ------------------------------------------------------
RING = [(4, 0), (-4, 0), (0, 4), (0, -4), (4, 4), (4, -4), (-4, 4), (-4, -4)]


def ring_world(c, robot_xy):
    opp = [centre(c[0] + a, c[1] + b) for a, b in RING]
    return world(robot_xy, others=opp[:2], opponents=opp[2:5], ball=opp[5]), opp[6:]


def test_unreached_free_cell_stays_zero_and_is_never_entered():
    c = (20, 15)
    w, extra = ring_world(c, centre(5, 5))
    w = WorldSnapshot(0.0, home=w.home, opponents=w.opponents + tuple(extra), ball=w.ball)
    p = Planner()
    r = p.plan(w, 0, centre(34, 25))
    assert p.obstacles(w, 0)[c[1], c[0]] == 0  # a free pocket ...
    assert r.potential[c[1], c[0]] == 0  # ... the wave never reached
    check_path(r, w, centre(34, 25))
    # a robot next to the pocket walks out through the band, not into the pocket
    w2 = WorldSnapshot(0.0, home=(RobotPose(*centre(c[0] + 1, c[1]), 0.0),) + w.home[1:],
                       opponents=w.opponents, ball=w.ball)
    r2 = p.plan(w2, 0, centre(34, 25))
    assert c not in r2.cells and r2.cells[-1] == (34, 25)
    check_path(r2, w2, centre(34, 25))


def test_robot_shut_in_walks_out_and_goal_shut_in_is_reached():
    c = (20, 15)
    w, extra = ring_world(c, centre(*c))
    w = WorldSnapshot(0.0, home=w.home, opponents=w.opponents + tuple(extra), ball=w.ball)
    p = Planner()
    r = p.plan(w, 0, centre(34, 25))
    assert r.cells[0] == c and r.cells[-1] == (34, 25) and 'bands' in r.status
    check_path(r, w, centre(34, 25))
    # no obstacle centre on the way out: there is a way between them
    centres = {(c[0] + a, c[1] + b) for a, b in RING}
    assert not centres & set(r.cells)
    w_out = WorldSnapshot(0.0, home=(RobotPose(*centre(34, 25), 0.0),) + w.home[1:],
                          opponents=w.opponents, ball=w.ball)
    r = p.plan(w_out, 0, centre(*c))
    assert r.cells[-1] == c and not centres & set(r.cells)
    check_path(r, w_out, centre(*c))


@pytest.mark.parametrize('d', [0, 1, 2, 3])
def test_goal_inside_a_band_is_approached_from_free_space(planner, d):
    ball = centre(25, 15)
    goal = centre(25 - d, 15)
    w = world(centre(5, 20), ball=ball)
    r = planner.plan(w, 0, goal)
    assert r.cells[-1] == (25 - d, 15), r.status
    check_path(r, w, goal)
    g = planner.obstacles(w, 0)
    vals = [g[j, i] for i, j in r.cells]
    # free until it enters the band, then only climbing towards the goal
    first = next(k for k, v in enumerate(vals) if v)
    assert all(v == 0 for v in vals[:first])
    assert vals[first:] == sorted(vals[first:]) and len(vals) - first == 4 - d


@pytest.mark.parametrize('d', [0, 1, 2, 3])
def test_robot_inside_a_band_walks_out_the_nearest_way(planner, d):
    opp = centre(20, 15)
    w = world(centre(20 + d, 15), opponents=[opp])
    goal = centre(35, 15)
    r = planner.plan(w, 0, goal)
    check_path(r, w, goal)
    g = planner.obstacles(w, 0)
    vals = [g[j, i] for i, j in r.cells]
    first_free = next(k for k, v in enumerate(vals) if v == 0)
    assert first_free == 4 - d  # ring d of the template is 4 - d cells from free space
    assert all(v == 0 for v in vals[first_free:])
    if d:  # it was not started on the obstacle itself
        assert (20, 15) not in r.cells


def test_unreachable_goal_gives_empty_path_and_status():
    walls = Planner(obstacle_values=(100,), band_widths=())  # single-cell impassable obstacles
    w = world(centre(1, 1), opponents=[centre(2, 1), centre(1, 2), centre(2, 2)])
    r = walls.plan(w, 0, centre(30, 20))
    assert r.cells == [] and r.points == [] and r.status.startswith('unreachable')
    w = world(centre(30, 20), opponents=[centre(2, 1), centre(1, 2), centre(2, 2)])
    r = walls.plan(w, 0, centre(1, 1))
    assert r.cells == [] and r.status.startswith('unreachable')


def test_goal_outside_the_field_or_on_the_wall_ring_is_moved_in(planner):
    w = world((0.0, 0.0))
    for goal, want in (((5.0, 5.0), (COLS - 2, ROWS - 2)), ((0.89, 0.0), (COLS - 2, cell(0, 0)[1])),
                       ((-3.0, -0.69), (1, 1))):
        r = planner.plan(w, 0, goal)
        assert r.cells[-1] == want and 'moved' in r.status
        check_path(r, w, goal)
    r = planner.plan(w, 0, (0.3, 0.2))
    assert 'moved' not in r.status


def test_no_goal_robot_not_seen_and_at_goal(planner):
    w = world((0.1, 0.1))
    assert planner.plan(w, 0, None).cells == []
    assert planner.plan(w, 0, (math.nan, 0.0)).status == 'no goal'
    lost = WorldSnapshot(0.0)
    r = planner.plan(lost, 0, (0.0, 0.0))
    assert r.cells == [] and 'not seen' in r.status
    r = planner.plan(w, 0, (0.1, 0.1))
    assert r.cells == [cell(0.1, 0.1)] and r.status == 'at goal'


def test_robot_on_the_wall_ring_walks_in(planner):
    w = world((0.89, 0.69))
    r = planner.plan(w, 0, (0.0, 0.0))
    assert r.cells[0] == (COLS - 1, ROWS - 1)
    check_path(r, w, (0.0, 0.0))


def test_at_goal_inside_an_obstacle_band(planner):
    # Robot and goal in the same cell, on an opponent's outer band next to free cells: the
    # path is that one cell (its own cell never blocks the robot, so the wave is the plain one).
    rc = (20, 15)
    w = world(centre(*rc), opponents=[centre(rc[0] + 3, rc[1])])
    r = planner.plan(w, 0, centre(*rc))
    assert r.cells == [rc] and r.status.startswith('at goal')
    assert 'goal on obstacle value 45' in r.status
    assert r.potential[rc[1], rc[0]] == 1


def test_paths_plans_every_seen_robot_with_a_goal_and_nothing_else():
    planner = Planner()
    w = world((-0.4, 0.3), others=[(0.0, 0.0)])            # robot 1 seen, robot 2 not
    assert w.home[1].active and not w.home[2].active
    goals = {0: (0.5, -0.2), 1: None, 2: (0.3, 0.3)}
    out = planner.paths(w, goals)
    assert set(out) == {0}
    assert out[0] == list(planner.plan(w, 0, goals[0]).points)


# --- clearance (issue 17): 5 cm from every other robot's and the ball's centre -------------------
CLEAR = 0.05  # the issue's figure: half a 0.10 m robot body


def obstacle_points_of(w, robot=0):
    pts = [(r.x, r.y) for n, r in enumerate(w.home) if n != robot and r.active]
    return pts + list(w.opponents) + ([(w.ball.x, w.ball.y)] if w.ball.active else [])


def near_of(pts):
    """Cells whose centre is closer than CLEAR to one of the points, by brute force."""
    return {(i, j) for i in range(COLS) for j in range(ROWS)
            if any(math.dist(centre(i, j), p) < CLEAR for p in pts)}


def test_issue_17_line_of_robots_is_gone_round_not_through(planner):
    home = (RobotPose(0.057, -0.501, 0.0), RobotPose(0.1945, -0.65, 0.0),
            RobotPose(0.1914, -0.558, 0.0))
    w = WorldSnapshot(0.0, home=home, opponents=((0.1948, -0.466), (0.1891, -0.374),
                                                 (0.1889, -0.282)), ball=Ball(0.386, -0.012))
    goal = (0.266, -0.492)
    r = planner.plan(w, 0, goal)
    check_path(r, w, goal)
    pts = obstacle_points_of(w)
    # no cell of the path within 5 cm of a centre (the old path passed 2.5 cm from one)
    assert min(math.dist(c, p) for c in r.points for p in pts) >= CLEAR
    # approached from free space: free cells, then only climbing into the goal's band
    g = brute_obstacles(obstacle_cells_of(w))
    vals = [g[j, i] for i, j in r.cells[1:]]
    first = next(k for k, v in enumerate(vals) if v)
    assert all(v == 0 for v in vals[:first]) and vals[first:] == sorted(set(vals[first:]))
    # and as short as that allows: BFS through free cells to the foot of the climb
    foot = r.cells[1 + first - 1]
    assert first == bfs(lambda c: g[c[1], c[0]] == 0, r.cells[1], foot) + 1


def crowded_world(rng):
    """Robots in lines and clumps (covers a few mm apart) around the robot and the goal."""
    pt = lambda: (rng.uniform(-0.85, 0.85), rng.uniform(-0.65, 0.65))
    me, goal = pt(), pt()
    obstacles = []
    while len(obstacles) < 6:
        if rng.random() < 0.5:  # a line of touching robots across the way
            a = rng.uniform(0.2, 0.8)
            x, y = me[0] + a * (goal[0] - me[0]), me[1] + a * (goal[1] - me[1])
            ang = rng.uniform(0, math.pi)
            for k in range(rng.randint(2, 4)):
                s = (k - 1.5) * rng.uniform(0.09, 0.11)
                obstacles.append((x + s * math.cos(ang), y + s * math.sin(ang)))
        else:  # something near the goal (the goal in a band) or anywhere
            c = goal if rng.random() < 0.5 else pt()
            obstacles.append((c[0] + rng.uniform(-0.12, 0.12), c[1] + rng.uniform(-0.12, 0.12)))
    obstacles = [(min(max(x, -0.88), 0.88), min(max(y, -0.68), 0.68)) for x, y in obstacles]
    w = world(me, others=obstacles[:2], opponents=obstacles[2:5], ball=obstacles[5])
    return w, goal


def test_path_keeps_5_cm_clear_whenever_a_clear_way_exists(planner):
    """Oracle: BFS through cells off the wall ring and 5 cm clear of every centre (the robot's
    and the goal's own cells excepted). When it finds a way, the plan's inner cells are clear;
    when the robot starts in free space and the goal is in a band, the plan is free cells then
    a straight climb, whenever BFS finds such a way."""
    rng = random.Random(17)
    clear_cases = forced = climbs = 0
    for _ in range(300):
        w, goal = crowded_world(rng)
        r = planner.plan(w, 0, goal)
        assert r.cells, r.status
        check_path(r, w, goal)
        rc, gc = r.cells[0], r.cells[-1]
        near = near_of(obstacle_points_of(w))
        g = brute_obstacles(obstacle_cells_of(w))
        clear = lambda c, g=g, near=near, gc=gc: c == gc or (g[c[1], c[0]] < 100 and c not in near)
        inner_near = [c for c in r.cells[1:-1] if c in near]
        if bfs(clear, rc, gc) is not None:
            clear_cases += 1
            assert not inner_near, (w, goal, r.cells)
        elif inner_near:
            forced += 1
        if g[rc[1], rc[0]] == 0 and g[gc[1], gc[0]] > 0:
            # the cells from which the goal is reached by a strict climb through clear cells
            foot = {gc}
            grew = True
            while grew:
                grew = False
                for i in range(COLS):
                    for j in range(ROWS):
                        c = (i, j)
                        if c in foot or c in near or g[j, i] >= 100:
                            continue
                        if any((i + a, j + b) in foot and g[j + b, i + a] > g[j, i]
                               for a, b in MOORE):
                            foot.add(c)
                            grew = True
            starts = {c for c in foot if g[c[1], c[0]] == 0}
            free = lambda c, g=g, rc=rc: g[c[1], c[0]] == 0 or c == rc
            if any(bfs(free, rc, s) is not None for s in starts):
                climbs += 1
                vals = [g[j, i] for i, j in r.cells[1:]]
                first = next(k for k, v in enumerate(vals) if v)
                assert all(v == 0 for v in vals[:first]), (w, goal, r.cells)
                assert vals[first:] == sorted(set(vals[first:])), (w, goal, r.cells)
    assert clear_cases > 200 and forced > 0 and climbs > 30, (clear_cases, forced, climbs)
