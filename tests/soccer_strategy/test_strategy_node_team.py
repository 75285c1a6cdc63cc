"""soccer-strategy for the yellow team: a real process in the namespace /yellow, `team:=yellow`.

It plays the field turned by pi (it attacks -x) and publishes its goals in `field`; with no
yellow robot in view it says so in /yellow/strategy/status and drives nothing."""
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
from std_msgs.msg import UInt8MultiArray

from soccer_msgs_py import convert, topics
from soccer_msgs_py.qos import RELIABLE, SENSOR_PUB
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot
from soccer_strategy.mirror import mirror_snapshot

TIMEOUT = 30.0
NS = '/yellow'


class Harness:
    """Vision's topics in the namespace, the strategy's outputs taken from it."""

    def __init__(self, ctx) -> None:
        self.node = n = Node('strategy_team_harness', namespace=NS, context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(n)
        self.pubs = (n.create_publisher(PointStamped, topics.VISION_BALL, SENSOR_PUB),
                     n.create_publisher(PoseArray, topics.VISION_OPPONENTS, SENSOR_PUB),
                     n.create_publisher(PoseArray, topics.VISION_HOME, SENSOR_PUB))
        self.commands: dict[int, list[tuple[int, int]]] = {i: [] for i in topics.ROBOT_IDS}
        self.goals: dict[int, list] = {i: [] for i in topics.ROBOT_IDS}
        self.status: list[DiagnosticArray] = []
        for i in topics.ROBOT_IDS:
            n.create_subscription(UInt8MultiArray, topics.robot_command(i),
                                  lambda m, i=i: self.commands[i].append(tuple(bytes(m.data))),
                                  RELIABLE)
            n.create_subscription(PointStamped, topics.robot_goal(i),
                                  lambda m, i=i: self.goals[i].append(convert.msg_to_point(m)),
                                  RELIABLE)
        n.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS, self.status.append,
                              RELIABLE)

    def feed_until(self, make_world, cond, timeout: float = TIMEOUT) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            world = make_world(self.node.get_clock().now().nanoseconds * 1e-9)
            h, o, b = convert.world_to_msgs(world)
            for pub, msg in zip(self.pubs, (b, o, h)):
                pub.publish(msg)
            if spin_until(self.ex, cond, timeout=0.04):
                return True
        return cond()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


def own_frame_world(t: float) -> WorldSnapshot:
    """A world as the team sees it attacking +x: the ball in the opponents' half (region 6)."""
    home = (RobotPose(-0.83, 0.0, math.pi / 2), RobotPose(-0.1, -0.3, 0.0),
            RobotPose(-0.2, 0.3, 0.0))
    return WorldSnapshot(stamp=t, home=home, opponents=((0.8, 0.0),), ball=Ball(0.4, -0.3))


def status_of(arr: DiagnosticArray) -> dict[str, dict[str, str]]:
    return {s.name: {kv.key: kv.value for kv in s.values} for s in arr.status}


def messages_of(arr: DiagnosticArray) -> dict[str, str]:
    return {s.name: s.message for s in arr.status}


@pytest.fixture
def yellow_strategy(ros_domain):
    p = start_node('soccer-strategy', ros_domain, '-r', f'__ns:={NS}', '-p', 'team:=yellow')
    yield p
    rc, _out, err = stop_node(p, signal.SIGINT)
    assert rc == 0, err
    assert 'Traceback' not in err


def test_yellow_strategy_plays_the_turned_field_and_answers_in_field(yellow_strategy,
                                                                    ros_context):
    h = Harness(ros_context)
    try:
        # The yellow robots where the blue ones are in the blue node's test, turned by pi.
        def field_world(t: float) -> WorldSnapshot:
            return mirror_snapshot(own_frame_world(t))
        assert h.feed_until(field_world, lambda: h.commands[1] and h.goals[1] and h.status), \
            'no command/goal/status from the yellow soccer-strategy'
        st = status_of(h.status[-1])
        assert st['strategy']['team'] == 'yellow'
        assert st['strategy']['ball_region'] == '6'        # regions are the team's own
        assert st['strategy/robot_1']['label'] == 'N1'
        assert st['strategy/robot_1']['role'] == 'Forward'
        goal = next(g for g in reversed(h.goals[1]) if g is not None)
        # Behind the ball (-0.4, 0.3) from yellow's side: toward +x in `field`.
        assert goal[0] > -0.4
    finally:
        h.close()


def test_yellow_strategy_with_no_yellow_robot_in_view_says_so_and_drives_nothing(
        yellow_strategy, ros_context):
    h = Harness(ros_context)
    try:
        def nobody(t: float) -> WorldSnapshot:
            return WorldSnapshot(stamp=t, opponents=((0.5, 0.1), (-0.2, 0.3)),
                                 ball=Ball(0.1, 0.1))
        assert h.feed_until(nobody, lambda: len(h.status) >= 20), 'no status'
        msg = messages_of(h.status[-1])
        assert status_of(h.status[-1])['strategy']['state'] == 'no_robots'
        assert msg['strategy'] == 'no yellow robot in view'
        assert not any(h.commands.values()), h.commands
        assert all(g is None for gs in h.goals.values() for g in gs)
    finally:
        h.close()
