"""The soccer-strategy node: real process, own DDS domain, vision topics in, commands out."""
from __future__ import annotations

import math
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import spin_until, start_node, stop_node
from std_msgs.msg import Bool, UInt8MultiArray

from soccer_msgs_py import convert, topics
from soccer_msgs_py.qos import LATCHED, RELIABLE, SENSOR_PUB
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot

TIMEOUT = 30.0  # generous: a loaded 2-core machine


class Harness:
    def __init__(self, ctx):
        self.node = Node('strategy_test_harness', context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        n = self.node
        self.home = n.create_publisher(PoseArray, topics.VISION_HOME, SENSOR_PUB)
        self.opp = n.create_publisher(PoseArray, topics.VISION_OPPONENTS, SENSOR_PUB)
        self.ball = n.create_publisher(PointStamped, topics.VISION_BALL, SENSOR_PUB)
        self.stop = n.create_publisher(Bool, topics.STOP, LATCHED)
        self.commands: dict[int, list[tuple[int, int]]] = {0: [], 1: [], 2: []}
        self.goals: dict[int, list] = {0: [], 1: [], 2: []}
        self.status: list[DiagnosticArray] = []
        for i in topics.ROBOT_IDS:
            n.create_subscription(
                UInt8MultiArray,
                topics.robot_command(i),
                lambda m, i=i: self.commands[i].append(tuple(bytes(m.data))),
                RELIABLE,
            )
            n.create_subscription(
                PointStamped,
                topics.robot_goal(i),
                lambda m, i=i: self.goals[i].append(convert.msg_to_point(m)),
                RELIABLE,
            )
        n.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS, self.status.append, RELIABLE)

    def publish(self, world: WorldSnapshot) -> None:
        h, o, b = convert.world_to_msgs(world)
        # Out of order on purpose: the node assembles by stamp.
        self.ball.publish(b)
        self.opp.publish(o)
        self.home.publish(h)

    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def clear(self) -> None:
        for v in self.commands.values():
            v.clear()
        for v in self.goals.values():
            v.clear()
        self.status.clear()

    def feed_until(self, make_world, cond, timeout: float = TIMEOUT) -> bool:
        """Publishes a fresh snapshot (stamped now) every 40 ms until cond() holds."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.publish(make_world(self.now()))
            if spin_until(self.ex, cond, timeout=0.04):
                return True
        return cond()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


def world_at(
    t: float, ball=(0.4, -0.3), robot1=(-0.1, -0.3, 0.0), robot1_seen=True
) -> WorldSnapshot:
    home = (RobotPose(-0.83, 0.0, math.pi / 2),
            RobotPose(*robot1) if robot1_seen else RobotPose(),
            RobotPose(-0.2, 0.3, 0.0))
    return WorldSnapshot(
        stamp=t, home=home, opponents=((0.8, 0.0),), ball=Ball(*ball) if ball else Ball()
    )


def status_of(arr: DiagnosticArray) -> dict[str, dict[str, str]]:
    return {s.name: {kv.key: kv.value for kv in s.values} for s in arr.status}


@pytest.fixture
def strategy_node(ros_domain):
    p = start_node('soccer-strategy', ros_domain)
    yield p
    rc, out, err = stop_node(p, signal.SIGINT)
    assert rc == 0, err
    assert 'Traceback' not in err


def test_node_drives_robots_publishes_goals_status_and_obeys_stop(strategy_node, ros_context):
    h = Harness(ros_context)
    try:
        # Ball in region 6: robot 1 (N1 there) takes Forward and heads behind the ball.
        assert h.feed_until(world_at, lambda: h.commands[1] and h.status and h.goals[1]), \
            'no command/status/goal from soccer-strategy'
        assert all(1 <= w <= 9 and 0 <= p <= 10 for w, p in h.commands[1])
        st = status_of(h.status[-1])
        assert st['strategy']['ball_region'] == '6'
        assert (
            st['strategy/robot_1']['label'] == 'N1' and st['strategy/robot_1']['role'] == 'Forward'
        )
        assert st['strategy/robot_0']['label'] == 'NK'
        goal = next(g for g in reversed(h.goals[1]) if g is not None)
        assert goal[0] < 0.4  # behind the ball (toward our side)
        # /soccer/stop true: Stop for everyone.
        h.stop.publish(Bool(data=True))
        stopped = lambda: h.status and status_of(h.status[-1])['strategy']['state'] == 'stopped'
        assert h.feed_until(world_at, stopped)
        # Only what the node sent after it reported the stop: commands of the tick before it
        # may still be in flight when the status arrives.
        h.clear()
        assert h.feed_until(
            world_at,
            lambda: len(h.status) >= 3 and all(len(h.commands[i]) >= 3 for i in topics.ROBOT_IDS),
        )
        assert all(c == (5, 0) for i in topics.ROBOT_IDS for c in h.commands[i][-2:])
        assert status_of(h.status[-1])['strategy']['state'] == 'stopped'
        h.stop.publish(Bool(data=False))
        h.clear()
        assert h.feed_until(
            world_at, lambda: h.status and status_of(h.status[-1])['strategy']['state'] == 'play'
        )
        # Ball lost: every seen robot stops; a robot not seen gets no command.
        lost = lambda t: world_at(t, ball=None, robot1_seen=False)
        assert h.feed_until(
            lost, lambda: h.status and status_of(h.status[-1])['strategy']['state'] == 'ball_lost'
        )
        h.clear()
        assert h.feed_until(lost, lambda: len(h.status) >= 3 and len(h.commands[0]) >= 3)
        assert status_of(h.status[-1])['strategy']['state'] == 'ball_lost'
        # Commands published while the ball was lost are all Stop, and none went to robot 1.
        assert all(c == (5, 0) for c in h.commands[0][-2:])
        assert status_of(h.status[-1])['strategy/robot_1']['role'] == ''
    finally:
        h.close()


def test_node_ignores_stale_snapshots(strategy_node, ros_context):
    h = Harness(ros_context)
    try:
        old = lambda t: world_at(t - 5.0)  # five seconds old
        assert h.feed_until(old, lambda: len(h.status) >= 3)
        assert status_of(h.status[-1])['strategy']['state'] == 'stale'
        assert all(c == (5, 0) for c in h.commands[1])
    finally:
        h.close()


def test_node_bad_parameter_says_why_and_fails(ros_domain):
    p = start_node('soccer-strategy', ros_domain, '-p', 'keeper_id:=7')
    try:
        out, err = p.communicate(timeout=60.0)   # it must exit by itself
    finally:
        if p.poll() is None:
            p.kill()
    rc = p.returncode
    assert rc != 0
    assert 'keeper_id' in err and 'Traceback' not in err
    assert len([line for line in err.strip().splitlines() if line.strip()]) == 1


def test_node_ends_cleanly_on_sigterm(ros_domain, ros_context):
    p = start_node('soccer-strategy', ros_domain)
    h = Harness(ros_context)
    try:
        assert h.feed_until(world_at, lambda: bool(h.status))   # it is up and working
    finally:
        h.close()
    rc, out, err = stop_node(p, signal.SIGTERM, timeout=30.0)
    assert rc == 0 and 'Traceback' not in err
