"""soccer-planner: the cellular-automaton planner as a ROS 2 node (thin: the core is automaton.py).

In:  /vision/home_robots, /vision/opponents, /vision/ball (SENSOR_SUB, assembled by stamp),
     /robot_N/goal (RELIABLE; NaN = no goal).
Out: /robot_N/path (RELIABLE; cell centres from the robot's cell to the goal cell, frame
     `field`, stamp of the image used; an empty path when there is none),
     /planner/potential (OccupancyGrid: one robot's potentials, see `potential_robot`),
     /planner/status (DiagnosticArray: per robot the plan's status, path length, time);
     these two only while someone listens (volatile, for people and recorders).
Replans every robot that has a goal on every new image, and one robot on its new goal.
Vision stamped more than `max_future` ahead of the clock is refused; vision stamped well before
the last image (a restarted simulator, a replay) starts the node afresh (soccer_msgs_py.assembly).
Inputs are taken and outputs published serialized (soccer_msgs_py.wire.cdr: the bytes rclpy would
make from the same messages): a path's 30 PoseStamped objects cost more than its plan.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseArray
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.node import Node

from soccer_msgs_py import convert, qos, topics
from soccer_msgs_py.assembly import MAX_FUTURE_S, Piece, WorldAssembler
from soccer_msgs_py.geometry import FieldGeometry, GridGeometry
from soccer_msgs_py.node_runner import StartupError, declare, run_node
from soccer_msgs_py.types import WorldSnapshot
from soccer_msgs_py.wire import cdr

from .automaton import Planner, PlanResult
from .obstacles import THESIS_OBSTACLE_VALUES, default_band_widths

# Ten times the thesis' grid per side: beyond it a plan costs seconds and gigabytes.
MAX_COLUMNS, MAX_ROWS = 400, 300


class PlannerNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(topics.NodeName.PLANNER.value, **kwargs)
        cols = declare(self, 'columns', 40, 'grid columns along x (thesis 4.2: 40)')
        rows = declare(self, 'rows', 30, 'grid rows along y (thesis 4.2: 30)')
        if not (3 <= cols <= MAX_COLUMNS and 3 <= rows <= MAX_ROWS):
            raise StartupError(f'columns must be 3..{MAX_COLUMNS} and rows 3..{MAX_ROWS}, '
                               f'got {cols}x{rows}')
        self.grid = GridGeometry(columns=cols, rows=rows, field=FieldGeometry())
        robots = list(declare(self, 'robots', list(topics.ROBOT_IDS),
                              'home robot ids to plan for'))
        bad = [r for r in robots if r not in topics.ROBOT_IDS]
        if bad or len(set(robots)) != len(robots):
            raise StartupError(f'robots must be distinct ids of {list(topics.ROBOT_IDS)}, '
                               f'got {robots}')
        values = list(declare(self, 'obstacle_values', list(THESIS_OBSTACLE_VALUES),
                              'obstacle centre value, then one value per protection band '
                              '(thesis 4.2.3: 60, 55, 50, 45)'))
        widths = list(declare(self, 'band_widths', list(default_band_widths(self.grid)),
                              'width in cells of each protection band (default from robot '
                              'and cell size: a 7x7 template on 30x40)'))
        ball = declare(self, 'ball_is_obstacle', True, 'the ball is an obstacle (thesis 4.2.3)')
        self.potential_robot = declare(self, 'potential_robot', -1,
                                       'robot whose potentials go to /planner/potential; '
                                       '-1: the lowest-numbered robot planned each time')
        if self.potential_robot != -1 and self.potential_robot not in robots:
            raise StartupError(f'potential_robot must be -1 or one of robots {robots}, '
                               f'got {self.potential_robot}')
        max_future = float(declare(self, 'max_future', MAX_FUTURE_S,
                                   'seconds: vision stamped further ahead of the clock is '
                                   'refused'))
        if not max_future > 0:
            raise StartupError(f'max_future must be positive, got {max_future}')
        try:
            self.planner = Planner(self.grid, obstacle_values=values, band_widths=widths,
                                   ball_is_obstacle=ball)
        except ValueError as e:
            raise StartupError(str(e)) from e
        self.robots = robots
        self.goals: dict[int, tuple[float, float] | None] = dict.fromkeys(robots)
        self.world: WorldSnapshot | None = None
        self.world_ns = 0
        self.assembler = WorldAssembler(max_future_s=max_future)
        self.plans = 0
        self.path_pubs = {r: self.create_publisher(
            Path, topics.robot_path(r), qos.RELIABLE) for r in robots}
        self.potential_pub = self.create_publisher(OccupancyGrid, topics.PLANNER_POTENTIAL,
                                                   qos.SENSOR_PUB)
        self.status_pub = self.create_publisher(DiagnosticArray, topics.PLANNER_STATUS,
                                                qos.RELIABLE)
        self.create_subscription(PoseArray, topics.VISION_HOME,
                                 lambda d: self._piece(Piece.HOME, *convert.cdr_to_home(d)),
                                 qos.SENSOR_SUB, raw=True)
        self.create_subscription(PoseArray, topics.VISION_OPPONENTS,
                                 lambda d: self._piece(Piece.OPPONENTS,
                                                       *convert.cdr_to_opponents(d)),
                                 qos.SENSOR_SUB, raw=True)
        self.create_subscription(PointStamped, topics.VISION_BALL,
                                 lambda d: self._piece(Piece.BALL, *convert.cdr_to_ball(d)),
                                 qos.SENSOR_SUB, raw=True)
        for r in robots:
            self.create_subscription(PointStamped, topics.robot_goal(r),
                                     lambda d, r=r: self._on_goal(r, convert.cdr_to_point(d)[1]),
                                     qos.RELIABLE, raw=True)
        self.get_logger().info(
            f'planning for robots {robots} on a {cols}x{rows} grid, obstacle values {values}, '
            f'band widths {widths}')

    # --- inputs ----------------------------------------------------------------------------
    def _piece(self, kind: Piece, ns: int, value) -> None:
        resets = self.assembler.resets
        world = self.assembler.add(kind, ns, value, self.get_clock().now().nanoseconds)
        if self.assembler.resets != resets:
            self.get_logger().warning('vision time jumped back: planning afresh')
            self.world = None   # no goal is planned on the old time's image any more
        if world is None:
            return
        self.world, self.world_ns = world, ns
        self._replan([r for r in self.robots if self.goals[r] is not None])

    def _on_goal(self, robot: int, goal: tuple[float, float] | None) -> None:
        if goal == self.goals[robot]:
            return  # not a new goal (strategies resend theirs): the next image replans it
        self.goals[robot] = goal
        if self.world is None:
            return  # nothing seen yet: the first image plans it
        self._replan([robot], clear_if_no_goal=True)

    # --- planning --------------------------------------------------------------------------
    def _replan(self, robots: list[int], clear_if_no_goal: bool = False) -> None:
        if self.world is None or not robots:
            return
        ns = self.world_ns
        statuses = []
        # Volatile debug topics cost nothing when nobody listens (the potentials are built
        # only when read: a tenth of a millisecond).
        shown = self.potential_pub.get_subscription_count() == 0
        for r in sorted(robots):
            goal = self.goals[r]
            if goal is None and not clear_if_no_goal:
                continue
            t0 = time.perf_counter()
            result = self.planner.plan(self.world, r, goal)
            dt = time.perf_counter() - t0
            self.plans += 1
            self.path_pubs[r].publish(convert.path_to_cdr(result.points, ns))
            statuses.append(self._status(r, result, dt))
            if not shown and self.potential_robot in (-1, r) and goal is not None:
                self.potential_pub.publish(self._potential_cdr(result, ns))
                shown = True
        if statuses and self.status_pub.get_subscription_count() > 0:
            self.status_pub.publish(cdr.encode_diagnostic_array(
                cdr.ns_to_stamp(ns), topics.FIELD_FRAME, statuses))

    def _status(self, robot: int, result: PlanResult, seconds: float) -> cdr.StatusFields:
        return cdr.StatusFields(level=_OK if result.ok else _WARN, name=f'planner/robot_{robot}',
                                message=result.status, hardware_id=f'robot_{robot}',
                                values=[('cells', str(len(result.cells))),
                                        ('plan_ms', f'{seconds * 1e3:.3f}')])

    def _potential_cdr(self, result: PlanResult, ns: int) -> bytes:
        g = self.grid
        stamp = cdr.ns_to_stamp(ns)
        # OccupancyGrid has square cells: x is exact, y is drawn at cell_dx (docs/planner.md).
        info = cdr.GridInfo(map_load_time=stamp, resolution=float(g.cell_dx), width=g.columns,
                            height=g.rows, origin=(-g.field.half_length, -g.field.half_width,
                                                   0.0, 0.0, 0.0, 0.0, 1.0))
        data = np.clip(result.potential, 0, 100).astype(np.int8)
        return cdr.encode_occupancy_grid(stamp, topics.FIELD_FRAME, info, data)


_OK, _WARN = DiagnosticStatus.OK[0], DiagnosticStatus.WARN[0]   # level is a byte


def main() -> None:
    sys.exit(run_node(PlannerNode))


if __name__ == '__main__':
    main()
