"""The simulator node: topics, stamps, lockstep stepping, RF through its socket, start and stop."""
from __future__ import annotations

import math
import signal
import socket

import numpy as np
import pytest
import serial
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rosutil import spin_until, start_node, stop_node
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import UInt8MultiArray

from soccer_msgs_py import rf_protocol, topics
from soccer_msgs_py.colors import ID_PATTERN, TABLE_3_2, ColorId
from soccer_msgs_py.convert import info_to_camera, msg_to_image, pose_to_robot, stamp_to_ns
from soccer_msgs_py.geometry import COVER
from soccer_msgs_py.qos import LATCHED

ALL = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)  # keep every message

V = 0.6   # the node's default top_speed (SimConfig)


class Probe:
    """A node that keeps everything the simulator publishes."""

    def __init__(self, context):
        self.node = Node('probe', context=context)
        self.got = {k: [] for k in ('clock', 'image', 'info', 'truth', 'score', 'pose')}
        subs = (('clock', Clock, topics.CLOCK, ALL), ('image', Image, topics.CAMERA_IMAGE, ALL),
                ('info', CameraInfo, topics.CAMERA_INFO, ALL),
                ('truth', PoseArray, topics.SIM_GROUND_TRUTH, ALL),
                ('score', UInt8MultiArray, topics.GAME_SCORE, LATCHED),
                ('pose', PoseStamped, topics.CAMERA_POSE, LATCHED))
        for key, typ, topic, qos in subs:
            self.node.create_subscription(typ, topic, lambda m, k=key: self.got[k].append(m), qos)


@pytest.fixture
def lockstep(ros_context):
    from soccer_sim.node import SimNode
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('lockstep', value=True), Parameter('rf_port', value=0),
        Parameter('noise', value=0.0), Parameter('opponent', value='idle'),
        Parameter('kickoff_jitter', value=0.0)])
    probe = Probe(ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(sim)
    ex.add_node(probe.node)
    assert spin_until(ex, lambda: sim.count_subscribers(topics.CAMERA_IMAGE) > 0
                      and probe.node.count_publishers(topics.SIM_GROUND_TRUTH) > 0, 20.0)
    yield sim, probe, ex
    ex.remove_node(sim)
    ex.remove_node(probe.node)
    sim.destroy_node()
    probe.node.destroy_node()
    ex.shutdown()


def step(sim, probe, ex, n: int = 1) -> None:
    """Steps n frames, waiting (generously) for each frame's ground truth to arrive."""
    for _ in range(n):
        want = len(probe.got['truth']) + 1
        sim.step_frame()
        assert spin_until(ex, lambda want=want: len(probe.got['truth']) >= want, 30.0)


def test_lockstep_frames_clock_and_stamps(lockstep):
    sim, probe, ex = lockstep
    step(sim, probe, ex, 5)
    assert spin_until(ex, lambda: len(probe.got['image']) >= 5 and len(probe.got['info']) >= 5
                      and len(probe.got['clock']) >= 40, 30.0)
    g = probe.got
    # Images at 25 Hz of sim time; camera_info and ground truth with each image's stamp.
    stamps = [stamp_to_ns(m.header.stamp) for m in g['image']]
    assert stamps == [40_000_000 * k for k in range(1, 6)]
    assert [stamp_to_ns(m.header.stamp) for m in g['info']] == stamps
    assert [stamp_to_ns(m.header.stamp) for m in g['truth']] == stamps
    # /clock every 5 ms of sim time, never backwards, up to the last image.
    clocks = [stamp_to_ns(m.clock) for m in g['clock']]
    assert clocks == sorted(clocks) and clocks[-1] == stamps[-1]
    assert set(np.diff(clocks[-40:])) == {5_000_000}
    assert all(m.encoding == 'rgb8' and (m.width, m.height) == (320, 240) for m in g['image'])
    assert g['info'][0].header.frame_id == 'camera_optical'
    assert g['truth'][0].header.frame_id == 'field'
    assert len(g['truth'][-1].poses) == 7
    assert spin_until(ex, lambda: len(g['score']) > 0 and len(g['pose']) > 0, 10.0)
    assert list(g['score'][-1].data) == [0, 0]


def test_published_image_matches_published_camera_model_and_truth(lockstep):
    sim, probe, ex = lockstep
    step(sim, probe, ex, 2)
    assert spin_until(
        ex, lambda: probe.got['image'] and probe.got['info'] and probe.got['pose'], 20.0)
    img = msg_to_image(probe.got['image'][-1])
    truth = probe.got['truth'][-1]
    cam = info_to_camera(probe.got['info'][-1], probe.got['pose'][-1])
    assert cam.position == pytest.approx((0.0, 0.0, 1.5))
    refs = {r.color: np.array(r.rgb, float) for r in TABLE_3_2}
    for rid in range(3):
        r = pose_to_robot(truth.poses[1 + rid])
        c, s = math.cos(r.theta), math.sin(r.theta)
        pts = [(r.x, r.y)] + [(r.x + c * fx - s * fy, r.y + s * fx + c * fy)
                              for fx, fy in (COVER.left_front, COVER.right_front)]
        colors = (ColorId.BLUE,) + ID_PATTERN[rid]
        uv = cam.project(np.array([(x, y, COVER.top_height) for x, y in pts]))
        for (u, v), color in zip(np.round(uv).astype(int), colors):
            nearest = min(refs, key=lambda k: np.linalg.norm(img[v, u] - refs[k]))
            assert nearest == color, (rid, color, img[v, u])


def test_rf_frames_on_the_socket_move_that_robot_and_time_out(lockstep):
    sim, probe, ex = lockstep
    port = serial.serial_for_url(f'socket://127.0.0.1:{sim.rf_port}', timeout=5)
    try:
        step(sim, probe, ex, 1)
        start = [pose_to_robot(p) for p in probe.got['truth'][-1].poses[1:4]]
        port.write(rf_protocol.encode(1, 8, 10))
        port.flush()
        # Wait for the bytes to reach the simulator's socket before simulating on.
        def received_a_frame() -> bool:
            sim.rf.poll(sim.world.time)
            return sim.rf.bytes_total >= 6
        assert spin_until(ex, received_a_frame, 20.0)
        step(sim, probe, ex, 1)
        # The frame takes 6 bytes at 2400 baud (25 ms) to arrive: in the 40 ms step the robot
        # drove at most 15 ms (a start at once would have gone ~4 mm).
        moved = pose_to_robot(probe.got['truth'][-1].poses[2]).x - start[1].x
        assert 0.0 < moved < 0.002
        step(sim, probe, ex, 15)
        end = [pose_to_robot(p) for p in probe.got['truth'][-1].poses[1:4]]
        # 100 ms of drive then the timeout: a first-order motor covers V * 0.1 s in all.
        assert end[1].x - start[1].x == pytest.approx(V * rf_protocol.TIMEOUT_S, rel=0.05)
        assert abs(end[1].y - start[1].y) < 1e-6
        for k in (0, 2):   # the others did not move
            assert (end[k].x, end[k].y) == pytest.approx((start[k].x, start[k].y), abs=1e-9)
        assert sim.frames_applied == 1
    finally:
        port.close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_soccer_sim_runs_on_its_own_and_drives_robot_0(ros_domain, ros_context):
    port = free_port()
    p = start_node('soccer-sim', ros_domain, '-p', f'rf_port:={port}', '-p', 'opponent:=idle',
                   '-p', 'real_time_factor:=2.0')
    probe = Probe(ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(probe.node)
    try:
        g = probe.got
        assert spin_until(
            ex, lambda: len(g['image']) >= 10 and len(g['truth']) >= 10, 60.0), p.poll()
        stamps = [stamp_to_ns(m.header.stamp) for m in g['image']]
        # 25 Hz of sim time (a loaded machine may make this subscriber miss one, never more).
        gaps = np.diff(stamps)
        assert np.median(gaps) == 40_000_000 and all(d % 40_000_000 == 0 and d > 0 for d in gaps)
        info = {stamp_to_ns(m.header.stamp) for m in g['info']}
        assert info <= set(stamps) | {stamps[-1] + 40_000_000 * k for k in range(1, 4)}
        assert len(info & set(stamps)) >= 0.8 * len(stamps)
        assert spin_until(ex, lambda: g['score'] and g['pose'], 20.0)
        x0 = pose_to_robot(g['truth'][-1].poses[1]).x
        rf = None
        for _ in range(100):
            try:
                rf = serial.serial_for_url(f'socket://127.0.0.1:{port}', timeout=5)
                break
            except serial.SerialException:
                spin_until(ex, lambda: False, 0.1)
        assert rf is not None
        # 8 frames, 0.2 s of air: what the receiver holds at once (a UART and a radio hold no
        # more), so none is dropped; robot 0 then drives 0.2 s plus its 100 ms timeout.
        rf.write(rf_protocol.encode(0, 8, 10) * 8)
        rf.flush()
        n = len(g['truth'])
        assert spin_until(ex, lambda: len(g['truth']) > n + 40, 60.0)   # > 1.6 s of sim later
        x1 = pose_to_robot(g['truth'][-1].poses[1]).x
        assert x1 - x0 > 0.08   # ~0.3 s at up to 0.6 m/s, the motors' 0.1 s spin-up taken off
        rf.close()
    finally:
        rc, out, err = stop_node(p, signal.SIGINT)
        ex.remove_node(probe.node)
        probe.node.destroy_node()
        ex.shutdown()
    assert rc == 0, err
    assert 'Traceback' not in err


def test_soccer_sim_ends_cleanly_on_sigterm(ros_domain, ros_context):
    p = start_node('soccer-sim', ros_domain, '-p', f'rf_port:={free_port()}')
    probe = Probe(ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(probe.node)
    try:
        assert spin_until(ex, lambda: len(probe.got['clock']) > 0, 60.0), p.poll()
    finally:
        rc, out, err = stop_node(p, signal.SIGTERM)
        ex.remove_node(probe.node)
        probe.node.destroy_node()
        ex.shutdown()
    assert rc == 0 and 'Traceback' not in err, err


@pytest.mark.parametrize('args, what', [
    (['-p', 'opponent:=robots'], 'opponent'),
    (['-p', 'width:=0'], 'size'),
    (['-p', 'free_ball_after:=-1.0'], 'free_ball_after'),
    (None, 'listen'),
])
def test_soccer_sim_that_cannot_start_says_why_in_one_line(ros_domain, args, what):
    blocker = None
    if args is None:
        blocker = socket.socket()
        blocker.bind(('127.0.0.1', 0))
        blocker.listen(1)
        args = ['-p', f'rf_port:={blocker.getsockname()[1]}']
    else:
        args = args + ['-p', f'rf_port:={free_port()}']
    try:
        p = start_node('soccer-sim', ros_domain, *args)
        rc = p.wait(timeout=60)
        out, err = p.communicate()
    finally:
        if blocker is not None:
            blocker.close()
    assert rc != 0
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and 'cannot start' in lines[0] and what in lines[0], err


def test_advance_to_ns_slices_a_frame_and_publishes_frames_it_reaches(lockstep):
    sim, probe, ex = lockstep
    sim.advance_to_ns(10_000_000)            # a slice: clock only
    sim.advance_to_ns(30_000_000)
    assert sim.world.time_ns == 30_000_000 and sim.frames == 0
    sim.step_frame()                         # the rest of the frame, then the image
    assert sim.world.time_ns == 40_000_000 and sim.frames == 1
    sim.advance_to_ns(125_000_000)           # passes two frame times: both images published
    assert sim.frames == 3 and sim.world.time_ns == 125_000_000
    assert spin_until(
        ex, lambda: len(probe.got['truth']) >= 3 and len(probe.got['clock']) >= 25, 30.0)
    stamps = [stamp_to_ns(m.header.stamp) for m in probe.got['truth']]
    assert stamps == [40_000_000, 80_000_000, 120_000_000]
    clocks = [stamp_to_ns(m.clock) for m in probe.got['clock']]
    assert clocks == sorted(clocks) and clocks[-1] == 125_000_000


def test_publish_now_repeats_the_current_frame_without_time_passing(lockstep):
    """A runner's handshake: the kick-off frame (time 0) goes out as often as asked, with its
    /clock, time does not move, it is not counted, and the first real frame comes on time."""
    sim, probe, ex = lockstep
    sim.publish_now()
    sim.publish_now()
    assert spin_until(ex, lambda: len(probe.got['truth']) >= 2 and len(probe.got['image']) >= 2
                      and len(probe.got['clock']) >= 2, 30.0)
    assert sim.world.time_ns == 0 and sim.frames == 0
    step(sim, probe, ex)
    assert spin_until(ex, lambda: len(probe.got['image']) >= 3, 30.0)
    assert [stamp_to_ns(m.header.stamp) for m in probe.got['truth']] == [0, 0, 40_000_000]
    assert [stamp_to_ns(m.header.stamp) for m in probe.got['image']] == [0, 0, 40_000_000]
    assert [stamp_to_ns(m.clock) for m in probe.got['clock']][:2] == [0, 0]
    assert sim.frames == 1


def test_time_starts_only_once_the_image_has_its_readers(ros_context):
    """start_image_subscribers: no simulated time passes (no frame is lost) until that many
    readers of the image are matched; then it runs on the wall clock."""
    from soccer_sim.node import SimNode
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('rf_port', value=0), Parameter('noise', value=0.0),
        Parameter('opponent', value='idle'), Parameter('start_image_subscribers', value=1)])
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(sim)
    try:
        assert not spin_until(ex, lambda: sim.world.time_ns > 0, 0.6)
        assert sim.frames == 0
        probe = Probe(ros_context)
        ex.add_node(probe.node)
        assert spin_until(ex, lambda: len(probe.got['image']) >= 3, 20.0)
        # The first image it published is the first the reader got: nothing went unread.
        assert stamp_to_ns(probe.got['image'][0].header.stamp) == sim._frame_ns
        ex.remove_node(probe.node)
        probe.node.destroy_node()
    finally:
        ex.remove_node(sim)
        sim.destroy_node()
        ex.shutdown()


def test_time_starts_anyway_after_start_timeout(ros_context):
    from soccer_sim.node import SimNode
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('rf_port', value=0), Parameter('noise', value=0.0),
        Parameter('opponent', value='idle'),
        Parameter('start_clock_subscribers', value=3), Parameter('start_timeout', value=0.3)])
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(sim)
    try:
        assert spin_until(ex, lambda: sim.world.time_ns > int(0.2e9), 10.0)
    finally:
        ex.remove_node(sim)
        sim.destroy_node()
        ex.shutdown()
