"""soccer-planner against hostile input and parameters (issue 17)."""
from __future__ import annotations

import signal
import time

import pytest
from geometry_msgs.msg import PointStamped, PoseArray
from nav_msgs.msg import Path
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import spin_until, start_node, stop_node

from soccer_msgs_py import convert, qos, topics
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot

FRAME_NS = 40_000_000


class Harness:
    def __init__(self, ctx):
        self.node = n = Node('planner_hardening', context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(n)
        self.home = n.create_publisher(PoseArray, topics.VISION_HOME, qos.SENSOR_PUB)
        self.opp = n.create_publisher(PoseArray, topics.VISION_OPPONENTS, qos.SENSOR_PUB)
        self.ball = n.create_publisher(PointStamped, topics.VISION_BALL, qos.SENSOR_PUB)
        self.goal = n.create_publisher(PointStamped, topics.robot_goal(0), qos.RELIABLE)
        self.paths: list[Path] = []
        n.create_subscription(Path, topics.robot_path(0), self.paths.append, qos.RELIABLE)

    def send(self, ns: int, robot=(-0.6, 0.0), goal=(0.6, 0.0), frame='field', ball=(0.5, -0.4)):
        st = convert.ns_to_stamp(ns)
        w = WorldSnapshot(ns * 1e-9, home=(RobotPose(*robot, 0.0), RobotPose(), RobotPose()),
                          opponents=((0.0, 0.3),), ball=Ball(*ball))
        msgs = convert.world_to_msgs(w)
        for m in msgs:
            m.header.stamp, m.header.frame_id = st, frame
        g = convert.point_to_msg(goal, st)
        g.header.frame_id = frame
        self.goal.publish(g)
        for pub, m in zip((self.home, self.opp, self.ball), msgs):
            pub.publish(m)

    def until(self, cond, resend, timeout=30.0) -> bool:
        return spin_until(self.ex, cond, timeout, resend, spin_s=0.04)

    def path_stamps(self) -> list[int]:
        return [convert.stamp_to_ns(p.header.stamp) for p in self.paths if p.poses]

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()


@pytest.fixture
def harness(ros_context):
    h = Harness(ros_context)
    yield h
    h.close()


def wall_ns() -> int:
    return time.time_ns()


def finish(proc) -> str:
    rc, _out, err = stop_node(proc, signal.SIGINT)
    assert rc == 0 and 'Traceback' not in err, err
    return err


def test_absurd_goals_robots_frames_and_stamps_do_not_stop_it(ros_domain, harness):
    h = harness
    proc = start_node('soccer-planner', ros_domain)
    try:
        assert h.until(lambda: h.path_stamps(), lambda: h.send(wall_ns())), 'no path'
        # A goal and a robot at 1e308 m (OverflowError in cell_of before), a robot at 1e9 m:
        # not seen, no path from them; and the node goes on.
        for _ in range(5):
            h.send(wall_ns(), goal=(1e308, 1e308))
            h.send(wall_ns(), robot=(1e308, 1e308))
            h.ex.spin_once(timeout_sec=0.02)
        h.until(lambda: False, lambda: None, timeout=0.5)   # what is on its way arrives
        h.paths.clear()
        for _ in range(10):
            h.send(wall_ns(), robot=(1e9, 1e9))
            h.ex.spin_once(timeout_sec=0.02)
        assert not h.path_stamps(), 'planned from a robot at 1e9 m'
        # Vision and goals in the wrong frame are refused with a line.
        for frame in ('camera_optical', 'map'):
            for _ in range(5):
                h.send(wall_ns(), frame=frame, goal=(0.5, 0.5))
                h.ex.spin_once(timeout_sec=0.02)
        assert not h.path_stamps(), 'planned on messages in the wrong frame'
        # A stamp 2e9 s ahead is refused; true images right after it are planned at once.
        h.send(2_000_000_000 * 1_000_000_000)
        h.ex.spin_once(timeout_sec=0.05)
        t0 = wall_ns()
        assert h.until(lambda: any(s >= t0 for s in h.path_stamps()),
                       lambda: h.send(wall_ns()), timeout=5.0), 'planner stopped answering'
        assert max(h.path_stamps()) < t0 + 10 * 10**9
    finally:
        err = finish(proc)
    assert "frame_id 'camera_optical'" in err and "frame_id 'map'" in err, err
    assert 'ahead of the clock' in err, err


def test_time_jumping_back_is_planned_at_once(ros_domain, harness):
    h = harness
    proc = start_node('soccer-planner', ros_domain)
    try:
        ns = [wall_ns()]

        def step():
            ns[0] += FRAME_NS
            h.send(ns[0])

        assert h.until(lambda: h.path_stamps(), step)
        ns[0] -= 20 * 10**9   # a replay from 20 s before
        back = ns[0]
        assert h.until(lambda: any(back < s < back + 10**9 for s in h.path_stamps()), step,
                       timeout=3.0), 'images after the jump back were not planned'
    finally:
        err = finish(proc)
    assert 'jumped back' in err


@pytest.mark.parametrize('args', [['-p', 'columns:=100000'], ['-p', 'rows:=100000'],
                                  ['-p', 'potential_robot:=9'],
                                  ['-p', 'robots:=[1]', '-p', 'potential_robot:=0'],
                                  ['-p', 'max_future:=0.0']])
def test_bad_parameter_is_one_line_and_non_zero(ros_domain, args):
    proc = start_node('soccer-planner', ros_domain, *args)
    try:
        _out, err = proc.communicate(timeout=60)
    except Exception:
        proc.kill()
        raise
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert proc.returncode != 0 and len(lines) == 1 and 'cannot start' in lines[0], err
