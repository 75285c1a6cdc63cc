"""The soccer-rf-bridge node, run as its console script, through a real socket server and a pty.

The receiving side decodes with the shared StreamDecoder, as the simulator and the robots do.
Timing here is wall time on a possibly loaded machine, so the bounds on gaps carry a slack for
scheduling jitter; the exact bounds are tested on a virtual clock in test_rf_bridge_scheduler.
"""
from __future__ import annotations

import contextlib
import os
import select
import signal
import socket
import struct
import threading
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import start_node, stop_node
from std_msgs.msg import Bool, UInt8MultiArray

from soccer_msgs_py import qos, topics
from soccer_msgs_py.rf_protocol import StreamDecoder

SCRIPT = 'soccer-rf-bridge'
BYTE_RATE = 240.0          # 2400 baud, 8N1 (thesis 2.3)
JITTER = 0.1               # s: slack for a loaded machine's scheduling on wall-clock gaps
SO_TIMESTAMPNS = getattr(socket, 'SO_TIMESTAMPNS', 35)  # Linux asm-generic/socket.h
BACK_WITHIN = 1.0 + 1.5    # s: the "within a second", plus slack for a loaded machine
STOP = (5, 0)


def free_port() -> int:
    """A free port below the ephemeral range, as the simulator's 7424 is (a client retrying
    an ephemeral port can end up connected to itself)."""
    import random
    rng = random.Random()
    while True:
        port = rng.randint(20000, 32000)
        with socket.socket() as s:
            try:
                s.bind(('127.0.0.1', port))
            except OSError:
                continue
            return port


class Received:
    """Byte chunks as they arrived (monotonic time), decoded with the shared decoder."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.chunks: list[tuple[float, int, bytes]] = []  # (time, connection number, data)
        self._decoders: dict[int, StreamDecoder] = {}
        self.frames: list[tuple[float, int, int, int, int]] = []  # (t, conn, robot, way, power)

    def add(self, conn: int, data: bytes, t: float | None = None) -> None:
        t = time.monotonic() if t is None else t
        with self.lock:
            self.chunks.append((t, conn, data))
            dec = self._decoders.setdefault(conn, StreamDecoder())
            for f in dec.feed(data):
                self.frames.append((t, conn, f.robot, f.way, f.power))

    def snapshot(self) -> tuple[list, list]:
        with self.lock:
            return list(self.chunks), list(self.frames)

    def nbytes(self) -> int:
        with self.lock:
            return sum(len(c[2]) for c in self.chunks)


class FrameServer:
    """Listens on 127.0.0.1:port as the simulator does; one connection at a time."""

    def __init__(self, port: int | None = None, listen: bool = True) -> None:
        self.port = port or free_port()
        self.rx = Received()
        self.connections = 0
        self._srv: socket.socket | None = None
        self._conn: socket.socket | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if listen:
            self.listen()

    def listen(self) -> None:
        srv = socket.socket()
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind(('127.0.0.1', self.port))
        srv.listen(4)
        srv.settimeout(0.05)
        self._srv = srv
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        # Arrival times from the kernel (SO_TIMESTAMPNS), one segment at a time, so a stall of
        # this test process does not bunch frames together; converted to time.monotonic().
        offset = time.time() - time.monotonic()
        while not self._stop.is_set():
            try:
                conn, _ = self._srv.accept()
            except (TimeoutError, OSError):
                continue
            self.connections += 1
            n = self.connections
            # (without it the arrival time is when this thread read it)
            with contextlib.suppress(OSError):
                conn.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
            conn.settimeout(0.05)
            self._conn = conn
            while not self._stop.is_set() and self._conn is conn:
                try:
                    data, anc, _, _ = conn.recvmsg(6, socket.CMSG_SPACE(16))
                except TimeoutError:
                    continue
                except OSError:
                    break
                if not data:
                    break
                t = None
                for level, kind, payload in anc:
                    if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                        sec, ns = struct.unpack('qq', payload[:16])
                        t = sec + ns * 1e-9 - offset
                self.rx.add(n, data, t)
            with contextlib.suppress(OSError):
                conn.close()

    def drop(self) -> None:
        """Closes the current connection (the simulator restarting); keeps listening."""
        conn, self._conn = self._conn, None
        if conn is not None:
            with contextlib.suppress(OSError):
                conn.shutdown(socket.SHUT_RDWR)
            conn.close()

    def close(self) -> None:
        self._stop.set()
        self.drop()
        if self._thread is not None:
            self._thread.join(2.0)
        if self._srv is not None:
            self._srv.close()


class PtyReader:
    """A pty pair: the bridge opens `path` (the slave), we read the master."""

    def __init__(self) -> None:
        self.master, slave = os.openpty()
        self.path = os.ttyname(slave)
        os.close(slave)
        self.rx = Received()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                r, _, _ = select.select([self.master], [], [], 0.05)
                if r:
                    data = os.read(self.master, 4096)
                    if data:
                        self.rx.add(1, data)
            except OSError:
                # EIO while no one has the slave open: wait for the bridge.
                time.sleep(0.02)

    def pull(self) -> None:
        """As if the USB adapter were pulled out: the master goes away."""
        self._stop.set()
        self._thread.join(2.0)
        os.close(self.master)


def max_bytes_in_window(chunks: list[tuple[float, int, bytes]], w: float) -> int:
    """Most bytes that arrived within any closed window of w seconds (brute force)."""
    best = 0
    for i, (a, _, _) in enumerate(chunks):
        n = 0
        for b, _, d in chunks[i:]:
            if b > a + w:
                break
            n += len(d)
        best = max(best, n)
    return best


def gaps(times: list[float]) -> list[float]:
    return [b - a for a, b in zip(times, times[1:])]


def assert_only_packets(chunks, frames) -> None:
    """Every byte on the wire belongs to a packet: 3 preamble bytes per packet, 3 per triple."""
    raw = b''.join(c[2] for c in chunks)
    assert len(raw) == 3 * raw.count(b'UUU') + 3 * len(frames), (len(raw), len(frames))


class Commander:
    """The test's ROS side: command and stop publishers, /rf/status listener."""

    def __init__(self, ctx, robots=(0, 1, 2)) -> None:
        self.node = Node('rf_test_commander', context=ctx)
        self.pubs = {r: self.node.create_publisher(UInt8MultiArray, topics.robot_command(r),
                                                   qos.RELIABLE) for r in robots}
        self.stop_pub = self.node.create_publisher(Bool, topics.STOP, qos.LATCHED)
        self.status: list[DiagnosticArray] = []
        self.node.create_subscription(DiagnosticArray, topics.RF_STATUS, self.status.append,
                                      qos.RELIABLE)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)

    def send(self, robot: int, data) -> None:
        self.pubs[robot].publish(UInt8MultiArray(data=bytes(data)))

    def stop(self, flag: bool) -> None:
        self.stop_pub.publish(Bool(data=flag))

    def play(self, seconds: float, plan, until=None) -> float:
        """Publishes plan(t) -> {robot: [way, power]} at 25 Hz for `seconds` (or until())."""
        t0 = time.monotonic()
        k = 0
        while True:
            t = time.monotonic() - t0
            if t >= seconds or (until is not None and until()):
                return time.monotonic()
            if t >= k * 0.04:
                for r, data in plan(t).items():
                    self.send(r, data)
                k += 1
            self.ex.spin_once(timeout_sec=0.005)

    def idle(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


def wait_for(cond, timeout: float, step: float = 0.02) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(step)
    return cond()


def behaviour(t: float) -> dict[int, list[int]]:
    """Each robot holds a value ~300 ms (staggered), power 10 included (0x0A on the wire)."""
    ways = [8, 9, 7, 4, 6, 2]
    return {r: [ways[int(t / 0.3 + r) % len(ways)], (int(t / 0.3) * 3 + r) % 11] for r in range(3)}


def values_published(seconds: float) -> dict[int, set]:
    out: dict[int, set] = {r: set() for r in range(3)}
    t = 0.0
    while t <= seconds + 0.3:
        for r, v in behaviour(t).items():
            out[r].add(tuple(v))
        t += 0.01
    return out


@pytest.fixture
def server():
    s = FrameServer()
    yield s
    s.close()


def start_bridge(domain: int, port: str, *args: str):
    return start_node(SCRIPT, domain, '-p', f'port:={port}', *args)


def assert_clean_exit(p, sig=signal.SIGINT) -> str:
    rc, out, err = stop_node(p, sig)
    assert rc == 0, err[-2000:]
    assert 'Traceback' not in err and 'Traceback' not in out
    return err


# --- the main flow ---------------------------------------------------------------------------
@pytest.mark.parametrize('fmt', ['thesis', 'packed'])
def test_socket_exact_frames_paced_fresh_then_stop_frames(ros_context, ros_domain, server, fmt):
    cmd = Commander(ros_context)
    # max_age above this test process's publishing jitter on a loaded machine, so that its
    # late messages do not turn into stop frames in the middle (stale commands: other tests)
    p = start_bridge(ros_domain, f'socket://127.0.0.1:{server.port}', '-p',
                     f'frame_format:={fmt}', '-p', 'max_age:=0.15')
    try:
        assert wait_for(lambda: server.connections == 1, 20.0), 'bridge never connected'
        # Commands at 25 Hz until frames flow (DDS discovery), then 4 s more.
        cmd.play(30.0, behaviour, until=lambda: len(server.rx.snapshot()[1]) > 0)
        t_first = time.monotonic()
        t_last_cmd = cmd.play(4.0, lambda t: behaviour(t + 0.0))
        cmd.idle(2.0)
        chunks, frames = server.rx.snapshot()
    finally:
        err = assert_clean_exit(p)
        cmd_status = list(cmd.status)
        cmd.close()

    # Exact frames: every byte belongs to a frame, every frame carries a published value.
    assert_only_packets(chunks, frames)
    if fmt == 'thesis':
        assert sum(len(c[2]) for c in chunks) == 6 * len(frames)
    published = values_published(40.0)
    for _, _, r, w, pw in frames:
        assert (w, pw) in published[r] | {STOP}
    # Pacing while commands flow: 240 B/s in the long run, never more in any window beyond a
    # couple of frames (the bridge's documented burst plus delivery jitter).
    busy = [c for c in chunks if t_first <= c[0] <= t_last_cmd]
    rate = sum(len(c[2]) for c in busy[:-1]) / (busy[-1][0] - busy[0][0])
    # Thesis frames fill the link; packets leave it free between changes and refreshes.
    low = 0.8 if fmt == 'thesis' else 0.35
    assert low * BYTE_RATE <= rate <= 1.02 * BYTE_RATE, rate
    for w in (0.1, 0.5, 1.0, 2.0):
        assert max_bytes_in_window(busy, w) <= BYTE_RATE * w + 4 * 6, w
    # Freshness: every robot gets a frame at least every 100 ms (+ jitter slack) throughout.
    for r in range(3):
        ts = [t for t, _, rr, w, pw in frames if rr == r and t <= t_last_cmd and (w, pw) != STOP]
        g = sorted(gaps([t for t in ts if t >= t_first]))
        # Wall-clock gaps on a loaded machine: the bulk within the robot's 100 ms (+ jitter),
        # none near the point where a robot would sit still; the exact bound is tested on a
        # virtual clock.
        # the usual refresh: thesis frames 1 slot in 3, packets at most ~90 ms
        assert g[len(g) // 2] <= (0.08 if fmt == 'thesis' else 0.1), (r, g[len(g) // 2])
        assert g[int(0.95 * (len(g) - 1))] <= 0.1 + 0.03, (r, g[-10:])
        assert g[-1] <= 0.5, (r, g[-1])
    # Commands stopped: each robot gets exactly 3 stop frames, then the link is silent.
    for r in range(3):
        late = [(t, (w, pw)) for t, _, rr, w, pw in frames if rr == r and t > t_last_cmd]
        motion = [x for x in late if x[1] != STOP]
        assert all(t <= t_last_cmd + 0.15 + JITTER for t, _ in motion), motion
        assert [v for _, v in late if v == STOP] == [STOP] * 3
    assert chunks[-1][0] < t_last_cmd + 0.15 + 0.5 + JITTER  # then silence
    # /rf/status: the figures a user reads.
    assert cmd_status, 'no /rf/status'
    keys = {kv.key: kv.value for kv in cmd_status[-1].status[0].values}
    for k in ('bytes_per_s', 'link_use', 'rejects', 'reconnects', 'robot_0_refresh_max_ms',
              'robot_2_age_median_ms', 'age_p95_ms', 'triples_per_packet', 'packets_per_s'):
        assert k in keys, k
    assert keys['frame_format'] == fmt
    per_packet = [float({kv.key: kv.value for kv in s.status[0].values}['triples_per_packet'])
                  for s in cmd_status if float({kv.key: kv.value for kv in s.status[0].values}
                                               ['bytes_per_s']) > 100]
    if fmt == 'thesis':
        assert set(per_packet) == {1.0}
    else:
        assert per_packet and max(per_packet) > 1.5, per_packet
    # At least one status (one a second) shows the link in use at half the rate the far end
    # measured: packets run as low as a third of the baud rate, so no fixed figure.
    busy_status = [s for s in cmd_status
                   if float({kv.key: kv.value for kv in s.status[0].values}['bytes_per_s'])
                   > 0.5 * rate]
    assert busy_status, 'no status showed the link in use'
    assert 'rejected' not in err


def test_soccer_stop_stops_everyone_and_holds(ros_context, ros_domain, server):
    cmd = Commander(ros_context)
    p = start_bridge(ros_domain, f'socket://127.0.0.1:{server.port}')
    run = {r: [8, 10] for r in range(3)}
    try:
        assert wait_for(lambda: server.connections == 1, 20.0)
        cmd.play(30.0, lambda t: run, until=lambda: len(server.rx.snapshot()[1]) > 5)
        n_before = len(server.rx.snapshot()[1])
        cmd.stop(True)
        # Commands keep coming while stopped: none may move a robot.
        cmd.play(1.5, lambda t: run)
        t_release = time.monotonic()
        cmd.stop(False)
        cmd.play(30.0, lambda t: run, until=lambda: any(
            t > t_release and (w, pw) != STOP for t, _, _, w, pw in server.rx.snapshot()[1]))
        cmd.play(0.5, lambda t: run)
        _, frames = server.rx.snapshot()
    finally:
        assert_clean_exit(p, signal.SIGTERM)
        cmd.close()
    after = frames[n_before:]
    first_stop = next(i for i, f in enumerate(after) if (f[3], f[4]) == STOP)
    held = [f for f in after[first_stop:] if f[0] < t_release]
    # At once: the first three frames after the stop are stop frames to robots 0, 1, 2.
    assert sorted(f[2] for f in held[:3]) == [0, 1, 2]
    assert held and all((f[3], f[4]) == STOP for f in held)
    resumed = [f for f in frames if f[0] > t_release and (f[3], f[4]) != STOP]
    assert {f[2] for f in resumed} == {0, 1, 2}
    assert all((f[3], f[4]) == (8, 10) for f in resumed)


def test_invalid_commands_never_on_the_wire(ros_context, ros_domain, server):
    cmd = Commander(ros_context)
    p = start_bridge(ros_domain, f'socket://127.0.0.1:{server.port}', '-p', 'robot_ids:=[0, 1]')
    bad = [[0, 5], [10, 5], [8, 11], [8, 255], [8], [8, 5, 5]]
    try:
        assert wait_for(lambda: server.connections == 1, 20.0)
        # Robot 1 valid (so we know messages get through); robot 0 garbage; robot 2 valid
        # values but not one of robot_ids.
        plan = lambda t: {0: bad[int(t * 25) % len(bad)], 1: [6, 3], 2: [8, 8]}  # noqa: E731
        cmd.play(30.0, plan, until=lambda: len(server.rx.snapshot()[1]) > 0)
        cmd.play(3.0, plan)
        cmd.idle(0.5)
        chunks, frames = server.rx.snapshot()
    finally:
        err = assert_clean_exit(p)
        cmd.close()
    assert_only_packets(chunks, frames)
    assert frames and {(f[2], f[3], f[4]) for f in frames} <= {(1, 6, 3), (1, 5, 0)}
    warnings = [ln for ln in err.splitlines() if 'rejected' in ln]
    assert warnings, err[-1000:]
    assert len(warnings) <= 12  # throttled: 3 s of 50 bad messages a second


def test_port_missing_then_server_appears_drops_and_returns(ros_context, ros_domain):
    port = free_port()
    cmd = Commander(ros_context)
    p = start_bridge(ros_domain, f'socket://127.0.0.1:{port}')
    server = FrameServer(port, listen=False)
    run = {r: [8, 4] for r in range(3)}
    try:
        # Nothing listens: the node keeps running and retrying, and says so once.
        end = time.monotonic() + 30.0
        while 'rf_bridge' not in cmd.node.get_node_names() and time.monotonic() < end:
            cmd.idle(0.1)
        cmd.play(1.5, lambda t: run)
        assert p.poll() is None
        server.listen()
        t_up = time.monotonic()
        cmd.play(10.0, lambda t: run, until=lambda: len(server.rx.snapshot()[1]) > 10)
        assert server.connections == 1
        _, frames = server.rx.snapshot()
        assert frames[0][0] - t_up < BACK_WITHIN, 'not back within a second'
        # The simulator drops the connection: the bridge reconnects and carries on.
        server.drop()
        t_drop = time.monotonic()
        cmd.play(10.0, lambda t: run, until=lambda: any(
            f[1] == 2 for f in server.rx.snapshot()[1]))
        _, frames = server.rx.snapshot()
        second = [f for f in frames if f[1] == 2]
        assert second, 'no frames after the reconnect'
        assert second[0][0] - t_drop < BACK_WITHIN
        assert all((f[3], f[4]) in {(8, 4), STOP} for f in second)
        assert p.poll() is None
    finally:
        err = assert_clean_exit(p)
        server.close()
        cmd.close()
    assert len([ln for ln in err.splitlines() if 'cannot open' in ln]) == 1, err[-2000:]


def test_pty_exact_frames_and_adapter_pulled(ros_context, ros_domain):
    pty = PtyReader()
    cmd = Commander(ros_context)
    p = start_bridge(ros_domain, pty.path)
    plan = lambda t: {0: [4, 10], 1: [9, 10], 2: [2, 1]}  # noqa: E731  0x0A must pass unchanged
    try:
        cmd.play(30.0, plan, until=lambda: len(pty.rx.snapshot()[1]) > 0)
        t0 = time.monotonic()
        t1 = cmd.play(3.0, plan)
        chunks, frames = pty.rx.snapshot()
        pty.pull()
        cmd.play(1.0, plan)
        assert p.poll() is None  # still running, retrying the port
    finally:
        err = assert_clean_exit(p, signal.SIGTERM)
        cmd.close()
    raw = b''.join(c[2] for c in chunks)
    assert_only_packets(chunks, frames)
    # (Stop frames too if this loaded test process paused publishing for over max_age.)
    got = {(f[2], f[3], f[4]) for f in frames}
    assert {(0, 4, 10), (1, 9, 10), (2, 2, 1)} <= got <= {(0, 4, 10), (1, 9, 10), (2, 2, 1),
                                                        (0, 5, 0), (1, 5, 0), (2, 5, 0)}
    assert raw[:6] in {b'UUU' + bytes([40 + r]) + bytes(v) for r, v in plan(0).items()}
    busy = [c for c in chunks if t0 <= c[0] <= t1]
    rate = sum(len(c[2]) for c in busy[:-1]) / (busy[-1][0] - busy[0][0])
    # packets (the default) of three unchanged commands: 12 bytes about every 90 ms
    assert 0.35 * BYTE_RATE <= rate <= 1.02 * BYTE_RATE, rate
    # Read by a thread of this (busy) process: arrivals may bunch, so only a long window.
    assert max_bytes_in_window(busy, 2.0) <= 2 * BYTE_RATE + 8 * 6
    assert 'failed' in err


def test_pacing_follows_the_ros_clock(ros_context, ros_domain, server):
    """use_sim_time: the test owns /clock and runs it at half speed, 25 ms per step. A bridge
    on wall time would send two frames a step; on the ROS clock it sends one."""
    from rosgraph_msgs.msg import Clock

    from soccer_msgs_py.convert import sec_to_stamp
    cmd = Commander(ros_context)
    clock_pub = cmd.node.create_publisher(Clock, topics.CLOCK, 10)
    p = start_bridge(ros_domain, f'socket://127.0.0.1:{server.port}', '-p', 'use_sim_time:=true',
                     '-p', 'frame_format:=thesis')   # the link full: one frame per 25 ms
    sim = [100.0]
    run = {r: [8, 6] for r in range(3)}

    def step(wait_for_frame: bool) -> None:
        """25 ms of simulated time, at least 50 ms of wall time (half speed)."""
        t0 = time.monotonic()
        n = len(server.rx.snapshot()[1])
        sim[0] += 0.025
        clock_pub.publish(Clock(clock=sec_to_stamp(sim[0])))
        for r, v in run.items():
            cmd.send(r, v)
        end = t0 + 3.0
        while time.monotonic() < end:
            cmd.ex.spin_once(timeout_sec=0.005)
            elapsed = time.monotonic() - t0
            if elapsed >= 0.05 and (not wait_for_frame or len(server.rx.snapshot()[1]) > n):
                break

    try:
        for _ in range(400):
            step(False)
            if len(server.rx.snapshot()[1]) > 3:
                break
        cmd.idle(0.3)
        n0 = len(server.rx.snapshot()[1])
        for _ in range(80):  # 2 s simulated, 4 s of wall time or more
            step(True)
        cmd.idle(0.3)
        n1 = len(server.rx.snapshot()[1])
    finally:
        assert_clean_exit(p)
        cmd.close()
    # One frame per 25 ms of simulated time; wall-clock pacing would give about 160.
    assert 75 <= n1 - n0 <= 85, n1 - n0


def test_bad_parameters_one_line_and_nonzero(ros_domain):
    for args in (['-p', 'robot_ids:=[0, 5]'], ['-p', 'baud:=0'], ['-p', 'port:='],
                 ['-p', 'robot_ids:=[]'], ['-p', 'frame_format:=bogus']):
        p = start_node(SCRIPT, ros_domain, *args)
        try:
            rc = p.wait(30)
        except Exception:
            p.kill()
            raise
        err = p.stderr.read()
        assert rc != 0, args
        assert 'Traceback' not in err
        assert len([ln for ln in err.splitlines() if 'cannot start' in ln]) == 1, err


@pytest.mark.parametrize('fmt', ['thesis', 'packed'])
def test_in_process_lockstep_steps_keep_every_robot_alive(ros_context, server, fmt):
    """In-process as the lockstep runner uses it (RfBridgeNode(context=, parameter_overrides=)),
    on simulated time moving 40 ms a step (coarser than the runner, which stops at each of the
    bridge's ticks); a frame takes effect when its step's bytes arrive.
    The link stays full and no robot goes 100 ms of simulated time without a frame."""
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    from soccer_msgs_py.convert import sec_to_stamp
    from soccer_rf_bridge.node import RfBridgeNode
    bridge = RfBridgeNode(context=ros_context, parameter_overrides=[
        Parameter('port', value=f'socket://127.0.0.1:{server.port}'),
        Parameter('use_sim_time', value=True), Parameter('frame_format', value=fmt)])
    cmd = Commander(ros_context)
    cmd.ex.add_node(bridge)
    clock_pub = cmd.node.create_publisher(Clock, topics.CLOCK, 10)
    sim = 10.0
    arrivals: dict[int, list[float]] = {r: [] for r in range(3)}
    rng = __import__('random').Random(4)
    held = {r: [8, 5] for r in range(3)}
    try:
        assert wait_for(lambda: bridge.connected, 10.0)
        seen = 0
        for _ in range(200):  # 8 s simulated
            sim += 0.04
            clock_pub.publish(Clock(clock=sec_to_stamp(sim)))
            end = time.monotonic() + 5.0
            while bridge._now() < sim - 1e-6 and time.monotonic() < end:
                cmd.ex.spin_once(timeout_sec=0.01)
            for r in range(3):  # the strategy answers the image: behaviour-like changes
                if rng.random() < 0.13:
                    held[r] = [rng.choice([7, 8, 9, 4, 6]), rng.randint(1, 10)]
                cmd.send(r, held[r])
            for _ in range(5):
                cmd.ex.spin_once(timeout_sec=0.0)
            assert wait_for(lambda: server.rx.nbytes() >= bridge.link.bytes_written, 5.0)
            frames = server.rx.snapshot()[1]
            for f in frames[seen:]:
                arrivals[f[2]].append(sim)
            seen = len(frames)
    finally:
        cmd.ex.remove_node(bridge)
        bridge.destroy_node()
        cmd.close()
    steady = {r: [t for t in ts if t > 11.0] for r, ts in arrivals.items()}
    n = sum(len(ts) for ts in steady.values())
    span = sim - 11.0
    if fmt == 'thesis':
        assert n / span == pytest.approx(40.0, abs=1.5)   # the link full
    else:
        assert 30.0 <= n / span <= 80.0 + 1.5            # at most 80 triples/s fit
    for r, ts in steady.items():
        assert max(gaps(ts)) <= 0.1 + 1e-6, (r, max(gaps(ts)))


# --- timing at the node level ----------------------------------------------------------------
def _new_every_time(t: float) -> dict[int, list[int]]:
    k = int(round(t / 0.04))
    return {r: [8, (k + r) % 11] for r in range(3)}


@pytest.mark.parametrize('fmt', ['thesis', 'packed'])
def test_every_robot_fed_when_every_command_changes(ros_context, ros_domain, server, fmt):
    """Commands for robots 0, 1, 2 at 25 Hz, a new value every time (issue 17: robot 2 got one
    frame in 4 s). Every robot must get its triples at the refresh cadence throughout."""
    cmd = Commander(ros_context)
    # (max_age above this process's publishing jitter: late messages are not stale here)
    p = start_bridge(ros_domain, f'socket://127.0.0.1:{server.port}', '-p',
                     f'frame_format:={fmt}', '-p', 'max_age:=0.15')
    try:
        assert wait_for(lambda: server.connections == 1, 20.0), 'bridge never connected'
        cmd.play(30.0, _new_every_time, until=lambda: len(server.rx.snapshot()[1]) > 0)
        t0 = time.monotonic()
        t1 = cmd.play(4.0, _new_every_time)
        _, frames = server.rx.snapshot()
    finally:
        assert_clean_exit(p)
        cmd.close()
    for r in range(3):
        ts = [t for t, _, rr, w, pw in frames
              if rr == r and t0 + 0.2 <= t <= t1 and (w, pw) != STOP]
        assert len(ts) >= 4.0 / 0.1 - 2, (r, len(ts))
        g = sorted(gaps(ts))
        # Wall-clock arrivals on a loaded machine: the bulk within the 100 ms the robots run.
        assert g[int(0.95 * (len(g) - 1))] <= 0.1, (r, g[-10:])


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_every_robot_before_exit(ros_context, ros_domain, server, sig):
    """Killed while commands flow: every robot's last triple is a stop (5, 0), and no motion
    follows a robot's first stop after the signal."""
    cmd = Commander(ros_context)
    p = start_bridge(ros_domain, f'socket://127.0.0.1:{server.port}')
    go = {r: [8, 10] for r in range(3)}
    try:
        assert wait_for(lambda: server.connections == 1, 20.0), 'bridge never connected'
        cmd.play(30.0, lambda t: go, until=lambda: len(server.rx.snapshot()[1]) > 10)
        cmd.play(1.0, lambda t: go)
        t_sig = time.monotonic()
        p.send_signal(sig)
        cmd.play(0.3, lambda t: go)
    finally:
        rc, out, err = stop_node(p, sig)
        cmd.close()
    assert rc == 0 and 'Traceback' not in err, err[-2000:]
    assert wait_for(lambda: server.connections == 1 and server.rx.nbytes() > 0, 1.0)
    time.sleep(0.2)
    _, frames = server.rx.snapshot()
    for r in range(3):
        mine = [(t, (w, pw)) for t, _, rr, w, pw in frames if rr == r]
        assert mine[-1][1] == STOP, (r, mine[-5:])
        after = [v for t, v in mine if t >= t_sig]
        first = after.index(STOP)
        assert set(after[first:]) == {STOP}, (r, after)
