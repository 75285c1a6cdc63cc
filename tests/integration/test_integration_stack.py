"""The whole stack, in-process: real node classes on one executor, the simulator in lockstep.

Each test has its own DDS domain (ros_context). Expectations come from the simulator's own
ground truth, never from the code under test.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

from soccer_bringup.config import MatchConfig
from soccer_bringup.lockstep import LockstepMatch
from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_msgs_py.topics import ROBOT_IDS, NodeName
from soccer_sim.world import free_ball_spots

pytestmark = pytest.mark.timeout(600)


def _stack(ros_context, **kw) -> LockstepMatch:
    kw.setdefault('frame_timeout', 20.0)
    return LockstepMatch(MatchConfig(**kw), context=ros_context)


class _Collector:
    """Vision outputs and ground truth per stamp, from a node of the test's own."""

    def __init__(self, context) -> None:
        from geometry_msgs.msg import PointStamped, PoseArray
        from rclpy.node import Node

        from soccer_msgs_py import convert, topics
        from soccer_msgs_py.qos import SENSOR_SUB
        self.node = Node('test_collector', context=context)
        self.truth: dict[int, list] = {}
        self.home: dict[int, tuple] = {}
        self.opp: dict[int, tuple] = {}
        self.ball: dict[int, object] = {}
        self.goals: dict[int, dict[int, tuple | None]] = {}
        ns = convert.stamp_to_ns

        def on_truth(m):
            self.truth[ns(m.header.stamp)] = [
                (p.position.x, p.position.y, convert.pose_to_robot(p).theta) for p in m.poses]
        self.node.create_subscription(PoseArray, topics.SIM_GROUND_TRUTH, on_truth, SENSOR_SUB)
        def keep(store: dict, decode):
            return lambda m: store.__setitem__(ns(m.header.stamp), decode(m))
        self.node.create_subscription(PoseArray, topics.VISION_HOME,
                                      keep(self.home, convert.msg_to_home), SENSOR_SUB)
        self.node.create_subscription(PoseArray, topics.VISION_OPPONENTS,
                                      keep(self.opp, convert.msg_to_opponents), SENSOR_SUB)
        self.node.create_subscription(PointStamped, topics.VISION_BALL,
                                      keep(self.ball, convert.msg_to_ball), SENSOR_SUB)


def _over_goal(x: float, y: float) -> bool:
    """A robot whose cover reaches over a goal's coloured floor (the home goal is painted
    blue like the robots' centre patches: a known limit of vision, reported; see docs/match.md)."""
    from soccer_msgs_py.geometry import COVER, FIELD
    r = COVER.cover_diameter / 2
    return abs(x) > FIELD.half_length - r - 0.01 and abs(y) < FIELD.goal_width / 2 + r


def test_vision_on_simulator_images_matches_ground_truth(ros_context):
    with _stack(ros_context, opponent='chasers', seed=3) as m:
        c = _Collector(ros_context)
        m.executor.add_node(c.node)
        for _ in range(75):  # 3 s of play, robots and ball moving
            assert m.step()
        m.spin_for(0.2)
        stamps = sorted(set(c.truth) & set(c.home) & set(c.ball) & set(c.opp))
        assert len(stamps) >= 70
        pos_err, head_err, ball_err, ball_found, lost = [], [], [], 0, []
        for s in stamps:
            truth = c.truth[s]  # ball, home 0..2, opponents 0..2
            for i, r in enumerate(c.home[s]):
                tx, ty, tth = truth[1 + i]
                if not r.active:
                    if not _over_goal(tx, ty):
                        lost.append((i, s * 1e-9, (tx, ty)))
                    continue
                pos_err.append(math.hypot(r.x - tx, r.y - ty))
                head_err.append(abs(math.remainder(r.theta - tth, 2 * math.pi)))
            b = c.ball[s]
            if b.active:
                ball_found += 1
                ball_err.append(math.hypot(b.x - truth[0][0], b.y - truth[0][1]))
            for ox, oy in c.opp[s]:  # never an opponent where there is none
                assert min(math.hypot(ox - t[0], oy - t[1]) for t in truth[4:7]) < 0.01
        # Found in nearly every image (vision's own target: ids right for >= 99.5 %).
        assert len(lost) <= 0.01 * 3 * len(stamps), f'robots lost: {lost}'
        # A wrong id puts a robot tens of cm from its true pose: the max bounds catch it.
        assert max(pos_err) < 0.01 and np.median(pos_err) < 0.003
        assert max(head_err) < math.radians(5) and np.median(head_err) < math.radians(2)
        assert ball_found >= 0.95 * len(stamps)
        assert max(ball_err) < 0.01 and np.median(ball_err) < 0.003


def _trace(m: LockstepMatch, frames: int) -> list[tuple]:
    out = []
    for _ in range(frames):
        assert m.step()
        w = m.sim_world()
        out.append((round(w.time, 6), tuple((round(p.x, 9), round(p.y, 9)) for p in w.home_poses()),
                    tuple(round(v, 9) for v in w.ball_position)))
    return out


def test_seeded_lockstep_runs_repeat(ros_domain):
    import rclpy
    from rclpy.context import Context
    traces = []
    for _ in range(2):
        ctx = Context()
        rclpy.init(context=ctx, domain_id=ros_domain)
        try:
            with _stack(ctx, opponent='chasers', seed=5) as m:
                traces.append(_trace(m, 100))
        finally:
            rclpy.try_shutdown(context=ctx)
    a, b = traces
    moved = max(math.hypot(p[0] - q[0], p[1] - q[1]) for p, q in zip(a[0][1], a[-1][1]))
    assert moved > 0.05  # the home robots did play
    assert a == b


def test_robot_goes_around_an_obstacle_to_its_goal(ros_context):
    """The ball behind an idle opponent: the robot that goes for it must drive round it. All
    three on y = -0.08, in the lower half, where the director makes robot 1 N1 (Figure 5.27:
    by side); on y = 0 robot 2 is N1 and robot 1 follows up, waiting beside the ball."""
    with _stack(ros_context, opponent='idle', seed=1) as m:
        w = m.sim_world()
        lane = -0.08
        obstacle = (-0.05, lane)
        w.place_ball(0.25, lane)
        w.place_robot('home', 0, -0.80, 0.0, 0.0)          # keeper at home
        w.place_robot('home', 1, -0.40, lane, 0.0)         # ball, obstacle, robot 1 in a line
        w.place_robot('home', 2, -0.40, 0.60, 0.0)
        w.place_robot('opponent', 0, *obstacle, math.pi)
        w.place_robot('opponent', 1, 0.60, -0.55, math.pi)
        w.place_robot('opponent', 2, 0.60, 0.55, math.pi)
        track, reached = [], None
        for k in range(250):  # up to 10 s
            assert m.step()
            p = w.home_poses()[1]
            track.append((p.x, p.y))
            bx, by = w.ball_position
            if math.hypot(p.x - bx, p.y - by) < 0.10:   # at the ball (touching is 0.06)
                reached = k
                break
        assert reached is not None, \
            f'robot 1 never reached the ball at {w.ball_position}; ended at {track[-1]}'
        ox, oy = obstacle
        # It did not bulldoze through: the obstacle (an idle, pushable robot) stayed put.
        moved = w.opponent_poses()[0]
        assert math.hypot(moved.x - ox, moved.y - oy) < 0.02, 'robot 1 pushed the obstacle away'
        # It went round: at the obstacle's x it was well off the straight line.
        side = [abs(y - oy) for x, y in track if abs(x - ox) < 0.03]
        assert side and max(side) > 0.08


def test_one_minute_against_idle_scores(ros_context):
    with _stack(ros_context, opponent='idle', seed=1, duration=60.0) as m:
        s = m.run().to_dict()
        w = m.sim_world()
    assert s['duration'] == pytest.approx(60.0, abs=0.05)
    assert s['score'][0] >= 1, s
    assert s['goals'][0]['team'] == 'home' and 0 < s['goals'][0]['time'] <= 60.0
    assert s['dropped']['unanswered'] == 0
    assert s['frames']['sim'] == 1500 and s['frames']['strategy'] >= 1490
    # The referee's free balls, as the simulator counted them (idle opponents: none pin it).
    assert len(s['free_balls']) == len(w.free_balls)
    assert all(fb['to'] in [list(p) for p in free_ball_spots()] for fb in s['free_balls'])


def _play_until_moving(m: LockstepMatch, max_frames: int = 125) -> None:
    for _ in range(max_frames):
        assert m.step()
        if not m.robots_stopped() and m.sim_time > 1.0:
            return
    raise AssertionError('no robot moving')


def _stop_delay_after_kill(m: LockstepMatch, name: NodeName, max_frames: int = 25) -> float:
    """Kills a node and returns the simulated time until every robot's wheels are stopped.

    Resolved to the physics substep: the world is watched after every substep.
    """
    w = m.sim_world()
    stopped_at: list[float] = []
    orig = w._substep

    def watched():
        orig()
        if not stopped_at and m.robots_stopped():
            stopped_at.append(w.physics_time)
    w._substep = watched
    t_kill = m.sim_time
    m.remove_node(name)
    try:
        for _ in range(max_frames):
            m.step(wait=False)
            if stopped_at:
                break
    finally:
        w._substep = orig
    assert stopped_at, f'robots still running {max_frames * FRAME_PERIOD_S:.1f} s after {name} died'
    return stopped_at[0] - t_kill


@pytest.mark.parametrize('victim', [NodeName.STRATEGY, NodeName.RF_BRIDGE, NodeName.VISION])
def test_killed_node_stops_every_robot_within_150_ms_and_the_stack_recovers(ros_context, victim):
    with _stack(ros_context, opponent='chasers', seed=2) as m:
        _play_until_moving(m)
        delay = _stop_delay_after_kill(m, victim)
        assert delay <= 0.150 + 1e-9, f'{victim} killed: robots stopped after {delay * 1000:.0f} ms'
        # Restart it: the robots play again.
        m.add_node(victim)
        m.spin_for(0.5)
        before = m.sim_world().home_poses()
        moving = False
        for _ in range(100):
            assert m.step()
            if not m.robots_stopped():
                moving = True
        after = m.sim_world().home_poses()
        assert moving
        assert max(math.hypot(a.x - b.x, a.y - b.y) for a, b in zip(before, after)) > 0.05


@pytest.mark.parametrize('fmt', ['packed', 'thesis'])
def test_bridge_ticks_on_its_own_grid_and_counts_match_the_messages(ros_context, fmt):
    """The runner drives the nodes' clocks and stops time where a timer is due: the bridge's
    timer (12.5 ms for packets, 25 ms for thesis frames) must fire once per period, on the
    clock's reading of each multiple of it (never twice, never late: the link the real node
    has), and the frames the summary counts for the planner and the bridge must be the paths
    and commands actually on the topics."""
    from nav_msgs.msg import Path
    from rclpy.node import Node
    from std_msgs.msg import UInt8MultiArray

    from soccer_msgs_py import topics
    from soccer_msgs_py.qos import RELIABLE
    with _stack(ros_context, opponent='chasers', seed=4,
                extra_parameters={NodeName.RF_BRIDGE: {'frame_format': fmt}}) as m:
        bridge = m.nodes[NodeName.RF_BRIDGE]
        assert not [s for n in m.nodes.values() for s in n.subscriptions
                    if s.topic_name == topics.CLOCK]  # the runner sets the clocks
        ticks: list[int] = []
        tm = bridge.timer
        inner = tm.callback
        tm.callback = lambda *a: (ticks.append(bridge.get_clock().now().nanoseconds), inner(*a))
        seen = {'paths': 0, 'commands': 0}
        probe = Node('test_counter', context=m.context)
        for i in ROBOT_IDS:
            probe.create_subscription(Path, topics.robot_path(i),
                                      lambda d: seen.__setitem__('paths', seen['paths'] + 1),
                                      RELIABLE, raw=True)
            probe.create_subscription(UInt8MultiArray, topics.robot_command(i),
                                      lambda d: seen.__setitem__('commands', seen['commands'] + 1),
                                      RELIABLE, raw=True)
        m.executor.add_node(probe)
        # Every probe reader matched before counting (discovery is slow on a loaded machine).
        end = time.monotonic() + 20.0
        while time.monotonic() < end and \
                not all(s.get_publisher_count() > 0 for s in probe.subscriptions):
            m.spin_for(0.05)
        m.spin_for(0.2)
        paths0, cmds0 = m.frames_of(NodeName.PLANNER), m.frames_of(NodeName.RF_BRIDGE)
        t0 = m.sim_world().time_ns
        for _ in range(50):
            assert m.step()
        t1 = m.sim_world().time_ns
        period = bridge.timer.timer_period_ns
        assert period == {'packed': 12_500_000, 'thesis': 25_000_000}[fmt]
        assert ticks == [k * period for k in range(t0 // period + 1, t1 // period + 1)]
        # each clock reads the simulator's time at the frame's end
        assert all(n.get_clock().now().nanoseconds == t1 for k, n in m.nodes.items()
                   if k != NodeName.SIM)
        m.spin_for(0.2)  # messages still on their way to the probe (no clock moves meanwhile)
        assert m.frames_of(NodeName.PLANNER) - paths0 == seen['paths'] > 0
        assert m.frames_of(NodeName.RF_BRIDGE) - cmds0 == seen['commands'] == 150
        probe.destroy_node()


def test_closing_a_match_leaves_the_bridge_its_radio_to_the_end(ros_context, capfd):
    # The bridge stops its robots as it closes; the simulator's receiver (its radio) must
    # still be there for that, or it reports a failed port and reopens it.
    with _stack(ros_context, opponent='idle', seed=1, duration=1.0) as m:
        m.run()
    err = capfd.readouterr().err
    assert 'reopening' not in err and 'failed' not in err, err
