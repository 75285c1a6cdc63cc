"""`opponent:=radio` (INTERFACES.md, "Two teams"): the yellow robots obey the RF byte stream of
their own port, decoded as for the blue team; a frame on one team's port never moves the other
team's robots."""
from __future__ import annotations

import math

import pytest
import serial
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosutil import spin_until

from soccer_msgs_py import rf_protocol, topics
from soccer_msgs_py.convert import pose_to_robot
from soccer_sim.world import HOME, OPPONENT, RADIO, SimConfig, SimWorld

CFG = SimConfig(seed=1, opponent=RADIO, kickoff_jitter=0.0)
V = CFG.top_speed


def poses(w: SimWorld) -> dict[str, list[tuple[float, float, float]]]:
    return {HOME: [(p.x, p.y, p.theta) for p in w.home_poses()],
            OPPONENT: [(p.x, p.y, p.theta) for p in w.opponent_poses()]}


def _moved(before: dict, after: dict) -> set[tuple[str, int]]:
    """The robots (team, index) whose position or heading changed between two poses()."""
    return {(team, k) for team in (HOME, OPPONENT) for k in range(3)
            if math.dist(before[team][k][:2], after[team][k][:2]) > 1e-6
            or abs(math.remainder(before[team][k][2] - after[team][k][2], 2 * math.pi)) > 1e-6}


def test_radio_yellow_robots_stand_still_without_frames():
    w = SimWorld(CFG)
    before = poses(w)
    w.step(1.0)
    assert _moved(before, poses(w)) == set()


def test_a_yellow_frame_drives_that_yellow_robot_as_a_blue_one_is_driven_then_times_out():
    w = SimWorld(CFG)
    blue, yellow = SimWorld(CFG), w
    start = poses(w)
    blue.receive_frame(1, 8, 10)
    yellow.receive_frame(1, 8, 10, team=OPPONENT)
    assert yellow.command_active(1, team=OPPONENT) and not yellow.command_active(1)
    for x in (blue, yellow):
        x.step(1.0)
    # the same motor model, 100 ms timeout: yellow robot 1 faces -x (kickoff), so it went -x
    # as far as blue robot 1 went +x
    moved_blue = blue.home_poses()[1].x - start[HOME][1][0]
    moved_yellow = yellow.opponent_poses()[1].x - start[OPPONENT][1][0]
    assert moved_blue == pytest.approx(V * rf_protocol.TIMEOUT_S, rel=0.05)
    assert moved_yellow == pytest.approx(-moved_blue, abs=1e-9)
    assert not yellow.command_active(1, team=OPPONENT)
    # nothing else moved: no blue robot obeys a yellow frame
    assert _moved(start, poses(yellow)) == {(OPPONENT, 1)}


def test_frames_for_either_team_are_checked_as_the_firmware_checks_them():
    w = SimWorld(CFG)
    with pytest.raises(ValueError):
        w.receive_frame(0, 5, 11, team=OPPONENT)
    with pytest.raises(ValueError):
        w.receive_frame(3, 8, 10, team=OPPONENT)
    with pytest.raises(ValueError):
        w.receive_frame(0, 8, 10, team='blue')


def test_without_radio_yellow_frames_are_refused():
    w = SimWorld(SimConfig(seed=1, opponent='idle'))
    with pytest.raises(ValueError):
        w.receive_frame(0, 8, 10, team=OPPONENT)


def test_ground_truth_has_the_opponents_true_headings():
    w = SimWorld(CFG)
    w.place_robot(OPPONENT, 2, 0.3, -0.2, 1.25)
    w.receive_frame(0, 4, 10, team=OPPONENT)    # turn left on the spot
    w.step(0.2)
    truth = w.opponent_poses()
    assert truth[2].theta == pytest.approx(1.25, abs=1e-9)
    assert abs(math.remainder(truth[0].theta - math.pi, 2 * math.pi)) > 0.3   # it turned


# --- the node: one port per team ------------------------------------------------------------
@pytest.fixture
def radio_sim(ros_context):
    from soccer_sim.node import SimNode
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('lockstep', value=True), Parameter('rf_port', value=0),
        Parameter('rf_port_opponent', value=0), Parameter('noise', value=0.0),
        Parameter('opponent', value=RADIO), Parameter('kickoff_jitter', value=0.0)])
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(sim)
    yield sim, ex
    ex.remove_node(sim)
    sim.destroy_node()
    ex.shutdown()


def _send_and_step(sim, ex, port: int, frame: bytes, server, frames: int = 10) -> None:
    """Writes bytes to the port, waits until the simulator's socket has them, then steps
    `frames` camera frames with the link still connected (a receiver drops the unsent bytes
    of a client that has gone)."""
    link = serial.serial_for_url(f'socket://127.0.0.1:{port}', timeout=5)
    try:
        want = server.bytes_total + len(frame)
        link.write(frame)
        link.flush()

        def arrived() -> bool:
            server.poll(sim.world.time)
            return server.bytes_total >= want
        assert spin_until(ex, arrived, 20.0)
        for _ in range(frames):
            sim.step_frame()
    finally:
        link.close()


def test_node_frames_on_the_yellow_port_move_only_yellow_robots(radio_sim):
    sim, ex = radio_sim
    assert sim.rf_port_opponent not in (0, sim.rf_port)
    before = poses(sim.world)
    _send_and_step(sim, ex, sim.rf_port_opponent, rf_protocol.encode(0, 8, 10), sim.rf_opponent)
    after = poses(sim.world)
    assert _moved(before, after) == {(OPPONENT, 0)}
    # yellow robot 0 faces -x at kickoff: forward is toward the blue goal
    assert after[OPPONENT][0][0] - before[OPPONENT][0][0] == pytest.approx(
        -V * rf_protocol.TIMEOUT_S, rel=0.05)
    assert sim.rf_opponent.frames_total == 1 and sim.rf.frames_total == 0


def test_node_a_blue_robot_never_obeys_the_yellow_port_and_the_reverse(radio_sim):
    sim, ex = radio_sim
    before = poses(sim.world)
    # every blue address on the yellow port: only yellow robots move
    _send_and_step(sim, ex, sim.rf_port_opponent,
                   b''.join(rf_protocol.encode(n, 4, 10) for n in range(3)), sim.rf_opponent)
    mid = poses(sim.world)
    assert _moved(before, mid) == {(OPPONENT, n) for n in range(3)}
    # and frames on the blue port move only blue robots (the yellow ones still coast to rest)
    _send_and_step(sim, ex, sim.rf_port, rf_protocol.encode(2, 8, 10), sim.rf)
    assert {m for m in _moved(mid, poses(sim.world)) if m[0] == HOME} == {(HOME, 2)}
    assert sim.rf.frames_total == 1 and sim.rf_opponent.frames_total == 3


def test_node_without_radio_opens_no_yellow_port(ros_context):
    from soccer_sim.node import SimNode
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('lockstep', value=True), Parameter('rf_port', value=0),
        Parameter('opponent', value='idle')])
    try:
        assert sim.rf_opponent is None
    finally:
        sim.destroy_node()


def test_node_ground_truth_carries_the_yellow_headings(radio_sim, ros_context):
    from geometry_msgs.msg import PoseArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    sim, ex = radio_sim
    got: list = []
    probe = Node('probe', context=ros_context)
    probe.create_subscription(PoseArray, topics.SIM_GROUND_TRUTH, got.append,
                              QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    ex.add_node(probe)
    try:
        assert spin_until(ex, lambda: probe.count_publishers(topics.SIM_GROUND_TRUTH) > 0, 20.0)
        sim.world.place_robot(OPPONENT, 1, 0.2, 0.3, -2.0)
        assert spin_until(ex, lambda: (sim.step_frame(), len(got) > 0)[1], 20.0)
        truth = [pose_to_robot(p) for p in got[-1].poses[4:7]]
        assert truth[1].theta == pytest.approx(-2.0, abs=1e-6)
        assert abs(math.remainder(truth[0].theta - math.pi, 2 * math.pi)) < 1e-6   # kickoff
    finally:
        ex.remove_node(probe)
        probe.destroy_node()


def test_node_one_port_for_both_teams_is_refused_in_one_line(ros_context):
    import socket

    from soccer_msgs_py.node_runner import StartupError
    from soccer_sim.node import SimNode
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    with pytest.raises(StartupError, match="yellow team's RF"):
        SimNode(context=ros_context, parameter_overrides=[
            Parameter('lockstep', value=True), Parameter('rf_port', value=port),
            Parameter('rf_port_opponent', value=port), Parameter('opponent', value=RADIO)])
    # the blue port was closed again: it can be taken at once
    with socket.socket() as s:
        s.bind(('127.0.0.1', port))
