"""soccer-planner as a process: vision + goals in, paths and potentials out, clean exits."""
from __future__ import annotations

import math
import signal

import pytest
from geometry_msgs.msg import PointStamped, PoseArray
from grid_oracle import bfs
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import spin_until, start_node, stop_node

from soccer_msgs_py import convert, qos, topics
from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot

DX, DY = 1.80 / 40, 1.40 / 30

FRAME_NS = round(FRAME_PERIOD_S * 1e9)  # one camera frame


def cell(x, y):
    return (min(max(int(math.floor((x + 0.9) / DX)), 0), 39),
            min(max(int(math.floor((y + 0.7) / DY)), 0), 29))


def centre(i, j):
    return (-0.90 + (i + 0.5) * DX, -0.70 + (j + 0.5) * DY)


class Harness:
    def __init__(self, ctx):
        self.node = Node('planner_test', context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        n = self.node
        self.home = n.create_publisher(PoseArray, topics.VISION_HOME, qos.SENSOR_PUB)
        self.opp = n.create_publisher(PoseArray, topics.VISION_OPPONENTS, qos.SENSOR_PUB)
        self.ball = n.create_publisher(PointStamped, topics.VISION_BALL, qos.SENSOR_PUB)
        self.goal = {r: n.create_publisher(PointStamped, topics.robot_goal(r), qos.RELIABLE)
                     for r in topics.ROBOT_IDS}
        self.paths = {r: [] for r in topics.ROBOT_IDS}
        for r in topics.ROBOT_IDS:
            n.create_subscription(Path, topics.robot_path(r),
                                  lambda m, r=r: self.paths[r].append(m), qos.RELIABLE)
        self.potentials = []
        n.create_subscription(OccupancyGrid, topics.PLANNER_POTENTIAL,
                              self.potentials.append, qos.SENSOR_SUB)

    def send_world(self, w: WorldSnapshot, stamp_ns: int):
        w = WorldSnapshot(stamp_ns * 1e-9, w.home, w.opponents, w.ball)
        h, o, b = convert.world_to_msgs(w)
        st = convert.ns_to_stamp(stamp_ns)
        for m in (h, o, b):
            m.header.stamp = st
        self.opp.publish(o)
        self.ball.publish(b)
        self.home.publish(h)

    def until(self, cond, resend=None, timeout=60.0):
        return spin_until(self.ex, cond, timeout, resend, resend_every=0.2)

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()


@pytest.fixture
def harness(ros_context):
    h = Harness(ros_context)
    yield h
    h.close()


def bfs_len(blocked, start, goal):
    """The core tests' breadth-first oracle, restricted to the inner cells."""
    return bfs(lambda n: 1 <= n[0] < 39 and 1 <= n[1] < 29 and not blocked(n), start, goal)


def test_goals_and_images_give_paths(ros_domain, harness):
    proc = start_node('soccer-planner', ros_domain)
    try:
        opp = (0.0, 0.05)
        w = WorldSnapshot(
            0.0,
            home=(RobotPose(-0.6, 0.0, 0.0), RobotPose(), RobotPose(0.4, 0.5, 1.0)),
            opponents=(opp,),
            ball=Ball(0.5, -0.4),
        )
        goal = (0.6, 0.0)
        stamp = [1_000_000_123]

        def resend():
            stamp[0] += FRAME_NS
            harness.goal[0].publish(convert.point_to_msg(goal, convert.ns_to_stamp(stamp[0])))
            harness.send_world(w, stamp[0])

        def got_image_path():
            sent = set(range(1_000_000_123, stamp[0] + 1, FRAME_NS))
            return any(convert.stamp_to_ns(m.header.stamp) in sent and m.poses
                       for m in harness.paths[0]) and harness.potentials

        assert harness.until(got_image_path, resend), 'no path from soccer-planner'
        m = next(m for m in harness.paths[0] if m.poses)
        assert m.header.frame_id == 'field'
        pts = convert.msg_to_path(m)
        cells = [cell(x, y) for x, y in pts]
        assert cells[0] == cell(-0.6, 0.0) and cells[-1] == cell(*goal)
        for (x, y), c in zip(pts, cells):
            assert (x, y) == pytest.approx(centre(*c))
        for a, b in zip(cells, cells[1:]):
            assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1
        # around the opponent's 7x7 template: as short as a BFS that avoids it and the ball's
        obst = [cell(*opp), cell(0.5, -0.4), cell(0.4, 0.5)]
        blocked = lambda c: any(max(abs(c[0] - o[0]), abs(c[1] - o[1])) <= 3 for o in obst)
        assert not any(blocked(c) for c in cells)
        assert len(cells) - 1 == bfs_len(blocked, cells[0], cells[-1])
        grid = harness.potentials[-1]
        assert (grid.info.width, grid.info.height) == (40, 30) and grid.header.frame_id == 'field'
        gi, gj = cell(*goal)
        assert grid.data[gj * 40 + gi] == 1 and grid.data[0] == 100
        assert grid.data[cell(*opp)[1] * 40 + cell(*opp)[0]] == 60
        # robots without a goal get no path
        assert not harness.paths[1] and not harness.paths[2]

        # the goal is withdrawn (NaN): an empty path
        n_before = len(harness.paths[0])

        def withdraw():
            harness.goal[0].publish(convert.point_to_msg(None, convert.ns_to_stamp(stamp[0])))

        assert harness.until(lambda: any(not p.poses for p in harness.paths[0][n_before:]),
                             withdraw)
    finally:
        rc, out, err = stop_node(proc, signal.SIGINT)
    assert rc == 0 and 'Traceback' not in err, err


def test_new_goal_replans_on_the_last_image(ros_domain, harness):
    proc = start_node('soccer-planner', ros_domain, '-p', 'robots:=[1]')
    try:
        w = WorldSnapshot(0.0, home=(RobotPose(), RobotPose(0.2, -0.3, 0.0), RobotPose()))
        stamp_ns = 7_000_000_000
        # images until the node has one (paths only come once it has a goal, so: goal first)
        harness.until(lambda: bool(harness.paths[1]),
                      lambda: (harness.goal[1].publish(convert.point_to_msg(
                          (-0.5, 0.5), convert.ns_to_stamp(0))), harness.send_world(w, stamp_ns)))
        assert harness.paths[1]
        goal2 = (0.7, -0.6)

        def new_goal():
            harness.goal[1].publish(convert.point_to_msg(goal2, convert.ns_to_stamp(0)))

        def has_goal2():
            return any(m.poses and cell(*convert.msg_to_path(m)[-1]) == cell(*goal2)
                       for m in harness.paths[1])

        assert harness.until(has_goal2, new_goal)
        m = next(
            m
            for m in harness.paths[1]
            if m.poses and cell(*convert.msg_to_path(m)[-1]) == cell(*goal2)
        )
        # planned on the last image: its stamp, the robot's cell first, Chebyshev-many steps
        assert convert.stamp_to_ns(m.header.stamp) == stamp_ns
        cells = [cell(x, y) for x, y in convert.msg_to_path(m)]
        assert cells[0] == cell(0.2, -0.3)
        a, b = cells[0], cells[-1]
        assert len(cells) - 1 == max(abs(a[0] - b[0]), abs(a[1] - b[1]))
    finally:
        rc, out, err = stop_node(proc, signal.SIGTERM)
    assert rc == 0 and 'Traceback' not in err, err


@pytest.mark.parametrize('args', [['-p', 'columns:=2'], ['-p', 'robots:=[0, 5]'],
                                  ['-p', 'obstacle_values:=[60, 55]']])
def test_bad_parameter_is_one_line_and_non_zero(ros_domain, args):
    proc = start_node('soccer-planner', ros_domain, *args)
    try:
        out, err = proc.communicate(timeout=60)
    except Exception:
        proc.kill()
        raise
    assert proc.returncode != 0
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'cannot start' in lines[0], err
