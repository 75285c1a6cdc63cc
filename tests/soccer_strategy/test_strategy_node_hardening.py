"""soccer-strategy against hostile input (issue 17): implausible poses, stamps from the future,
a restarted simulator; the node goes on and acts only on what a camera could have seen."""
from __future__ import annotations

import math
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, PointStamped, Pose, PoseArray, Quaternion
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from rosutil import spin_until, start_node, stop_node
from std_msgs.msg import UInt8MultiArray

from soccer_msgs_py import convert, topics
from soccer_msgs_py.qos import RELIABLE, SENSOR_PUB
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot

TIMEOUT = 30.0
FRAME = 0.04


class Harness:
    def __init__(self, ctx):
        self.node = n = Node('strategy_hardening_harness', context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(n)
        self.home = n.create_publisher(PoseArray, topics.VISION_HOME, SENSOR_PUB)
        self.opp = n.create_publisher(PoseArray, topics.VISION_OPPONENTS, SENSOR_PUB)
        self.ball = n.create_publisher(PointStamped, topics.VISION_BALL, SENSOR_PUB)
        self.clock = n.create_publisher(Clock, topics.CLOCK, 10)
        self.commands: dict[int, list[tuple[int, int]]] = {i: [] for i in topics.ROBOT_IDS}
        self.status: list[DiagnosticArray] = []
        for i in topics.ROBOT_IDS:
            n.create_subscription(UInt8MultiArray, topics.robot_command(i),
                                  lambda m, i=i: self.commands[i].append(tuple(bytes(m.data))),
                                  RELIABLE)
        n.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS, self.status.append,
                              RELIABLE)

    def publish(self, w: WorldSnapshot, home: PoseArray | None = None) -> None:
        h, o, b = convert.world_to_msgs(w)
        self.ball.publish(b)
        self.opp.publish(o)
        self.home.publish(home if home is not None else h)

    def tick_clock(self, t: float) -> None:
        self.clock.publish(Clock(clock=convert.sec_to_stamp(t)))

    def wall(self) -> float:
        return time.time()

    def spin(self, cond, timeout: float = 0.04) -> bool:
        return spin_until(self.ex, cond, timeout=timeout)

    def status_stamps(self) -> list[float]:
        return [convert.stamp_to_sec(s.header.stamp) for s in self.status]

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


def world(t: float, ball=(0.4, -0.3), home=None) -> WorldSnapshot:
    home = home or (RobotPose(-0.83, 0.0, math.pi / 2), RobotPose(-0.1, -0.3, 0.0),
                    RobotPose(-0.2, 0.3, 0.0))
    return WorldSnapshot(stamp=t, home=home, opponents=((0.8, 0.0),), ball=Ball(*ball))


@pytest.fixture
def harness(ros_context):
    h = Harness(ros_context)
    yield h
    h.close()


def run_strategy(ros_domain, *args):
    return start_node('soccer-strategy', ros_domain, *args)


def finish(proc) -> str:
    rc, _out, err = stop_node(proc, signal.SIGINT)
    assert rc == 0 and 'Traceback' not in err, err
    return err


def feed(h: Harness, make, cond, timeout: float = TIMEOUT, sim_t: list | None = None) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if sim_t is not None:
            sim_t[0] += FRAME
            h.tick_clock(sim_t[0])
            t = sim_t[0]
        else:
            t = h.wall()
        make(t)
        if h.spin(cond):
            return True
    return cond()


def test_ball_and_robots_at_absurd_places_do_not_stop_the_node(ros_domain, harness):
    h = harness
    proc = run_strategy(ros_domain)
    try:
        assert feed(h, lambda t: h.publish(world(t)), lambda: h.commands[1]), 'no command'
        # A ball at 1e308 m (an OverflowError in cell_of before): not seen, robots stopped.
        for _ in range(5):
            h.publish(world(h.wall(), ball=(1e308, 1e308)))
            h.spin(lambda: False, 0.05)
        # Robots at 1e9 m and robots with NaN orientations are not seen: no motion for them.
        far = (RobotPose(1e9, 1e9, 0.0), RobotPose(-1e9, 3e9, 1.0), RobotPose(1e9, -1e9, 2.0))
        h.spin(lambda: False, 0.5)   # commands still on their way from the true images arrive
        for v in h.commands.values():
            v.clear()
        for _ in range(5):
            h.publish(world(h.wall(), home=far))
            h.spin(lambda: False, 0.05)
        nan_q = PoseArray(header=convert.header(convert.sec_to_stamp(h.wall())), poses=[
            Pose(position=Point(x=x, y=y, z=0.0),
                 orientation=Quaternion(x=0.0, y=0.0, z=math.nan, w=math.nan))
            for x, y in ((-0.83, 0.0), (-0.1, -0.3), (-0.2, 0.3))])
        for _ in range(5):
            t = h.wall()
            nan_q.header.stamp = convert.sec_to_stamp(t)
            h.publish(world(t), home=nan_q)
            h.spin(lambda: False, 0.05)
        moving = [c for cs in h.commands.values() for c in cs if c[1] != 0]
        assert not moving, f'robots nobody could see were driven: {moving[:5]}'
        # ... and the node still answers a true image
        n = len(h.commands[1])
        assert feed(h, lambda t: h.publish(world(t)),
                    lambda: any(c[1] for c in h.commands[1][n:])), 'node stopped answering'
    finally:
        finish(proc)


def test_a_stamp_from_the_future_is_refused_and_hides_nothing(ros_domain, harness):
    h = harness
    proc = run_strategy(ros_domain)
    try:
        assert feed(h, lambda t: h.publish(world(t)), lambda: h.status), 'no status'
        future = h.wall() + 3.0
        h.publish(world(future))
        h.spin(lambda: False, 0.1)
        h.status.clear()
        t_sent = h.wall()
        # the true images right after it are answered at once (not 3 s later)
        assert feed(h, lambda t: h.publish(world(t)),
                    lambda: any(s >= t_sent for s in h.status_stamps()), timeout=1.5)
        assert all(s < future - 1.0 for s in h.status_stamps())
    finally:
        err = finish(proc)
    assert 'refused' in err and 'ahead of the clock' in err, err


def test_a_restarted_simulator_is_answered_at_once(ros_domain, harness):
    h = harness
    proc = run_strategy(ros_domain, '-p', 'use_sim_time:=true')
    try:
        sim_t = [20.0]
        assert feed(h, lambda t: h.publish(world(t)), lambda: h.status, sim_t=sim_t)
        # The simulator restarts: its clock and its images begin again at 0.
        h.status.clear()
        sim_t[0] = 0.0
        assert feed(h, lambda t: h.publish(world(t)),
                    lambda: any(s < 5.0 for s in h.status_stamps()), timeout=3.0, sim_t=sim_t), \
            'the new simulator\'s images were not answered'
        first_new = min(s for s in h.status_stamps() if s < 5.0)
        assert first_new < 1.0   # within a few frames of the restart, not 20 s later
    finally:
        err = finish(proc)
    assert 'jumped back' in err
