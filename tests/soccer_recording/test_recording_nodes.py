"""soccer-record / soccer-replay as real processes on a private DDS domain.

The publishing side is a node in the test process; the recorder's /record/status tells when
everything sent has been written, so nothing here waits for a guessed time.
"""
from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped
from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosutil import BIN, node_env, spin_until
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import UInt8MultiArray

from soccer_msgs_py.convert import sec_to_stamp, stamp_to_ns
from soccer_msgs_py.qos import LATCHED
from soccer_recording.bagfile import BagReader
from soccer_recording.regression import compare

pytestmark = pytest.mark.timeout(240)

DEEP = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)
WAIT = 60.0  # generous: CI is a loaded 2-core machine


def run(script: str, domain: int, *args: str) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / script), *args], env=node_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(p: subprocess.Popen, sig: int | None = signal.SIGINT, timeout: float = 30.0):
    if sig is not None and p.poll() is None:
        p.send_signal(sig)
    out, err = p.communicate(timeout=timeout)
    return p.returncode, out, err


class Harness:
    """Test-side publishers and a /record/status listener on one node."""

    def __init__(self, ctx, name: str = 'harness') -> None:
        self.node = Node(name, context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.status: dict[str, dict[str, int]] = {}
        self.node.create_subscription(DiagnosticArray, '/record/status', self._on_status, 10)

    def _on_status(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            self.status[st.hardware_id] = {kv.key: int(kv.value) for kv in st.values}

    def counts(self, bag: Path) -> dict[str, int]:
        return self.status.get(str(bag), {})

    def wait_counts(self, bag: Path, want: dict[str, int], timeout: float = WAIT) -> bool:
        return spin_until(self.ex, lambda: all(self.counts(bag).get(t, 0) >= n
                                               for t, n in want.items()), timeout)

    def wait_subscribed(self, pubs, n: int = 1, timeout: float = WAIT) -> bool:
        return spin_until(self.ex, lambda: all(p.get_subscription_count() >= n for p in pubs),
                          timeout)

    def wait_graph(self, topic: str, subscribers: int = 1, timeout: float = WAIT) -> bool:
        """Until `topic` has a publisher and `subscribers` subscriptions on the graph, then a
        settle so that the peers, not only this test's node, have matched each other."""
        ok = spin_until(self.ex, lambda: self.node.count_publishers(topic) >= 1
                        and self.node.count_subscribers(topic) >= subscribers, timeout)
        self.spin_for(1.0)
        return ok

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.005)


def image(seq: int, w: int = 160, h: int = 120) -> Image:
    m = Image(height=h, width=w, encoding='rgb8', step=w * 3)
    m.header.stamp = sec_to_stamp(seq * 0.04)
    m.header.frame_id = 'camera_optical'
    m.data = np.random.default_rng(seq).integers(0, 256, h * w * 3, dtype=np.uint8).tobytes()
    return m


def reprs(msgs) -> list[str]:
    """Messages compared by repr, where NaN equals NaN (a lost ball is NaN)."""
    return [repr(m) for m in msgs]


def seq_of(stamp: Time) -> int:
    return int(round(stamp_to_ns(stamp) / 40_000_000))


# --- live run: every message, in order, typed; images options; then the round trip -------
def test_live_record_every_message_then_replay_round_trip(ros_context, ros_domain, tmp_path):
    h = Harness(ros_context)
    n = h.node
    pub_img = n.create_publisher(Image, '/camera/image_raw', DEEP)
    pub_info = n.create_publisher(CameraInfo, '/camera/camera_info', DEEP)
    pub_ball = n.create_publisher(PointStamped, '/vision/ball', DEEP)
    pub_cmd = n.create_publisher(UInt8MultiArray, '/robot_0/command', DEEP)
    pub_pose = n.create_publisher(PoseStamped, '/camera/pose', LATCHED)
    pose = PoseStamped()
    pose.header.frame_id = 'field'
    pose.pose.position.z = 1.5
    pose.pose.orientation.x = 1.0
    pub_pose.publish(pose)  # before any recorder exists: transient-local must still get it

    a, every2, noimg = tmp_path / 'a', tmp_path / 'every2', tmp_path / 'noimg'
    recs = [run('soccer-record', ros_domain, '-o', str(a)),
            run('soccer-record', ros_domain, '-o', str(every2), '--image-every', '2',
                '--compression', 'lz4'),
            run('soccer-record', ros_domain, '-o', str(noimg), '--no-images')]
    pubs = [pub_img, pub_info, pub_ball, pub_cmd]
    assert h.wait_subscribed(pubs[1:], 3) and h.wait_subscribed([pub_img], 2), \
        [finish(r) for r in recs]
    # Irregular but known timing: rounds 40 ms apart, a 0.3 s pause after round 20.
    sent: dict[str, list] = {'/camera/image_raw': [], '/camera/camera_info': [],
                             '/vision/ball': [], '/robot_0/command': []}
    rounds = 40
    for k in range(rounds):
        img = image(k)
        info = CameraInfo(header=img.header, width=img.width, height=img.height)
        ball = PointStamped(header=img.header)
        ball.header.frame_id = 'field'
        ball.point.x, ball.point.y = 0.01 * k, float('nan') if k % 7 == 0 else -0.01 * k
        cmd = UInt8MultiArray(data=bytes([1 + k % 9, k % 11]))
        for p, m, t in ((pub_img, img, '/camera/image_raw'),
                        (pub_info, info, '/camera/camera_info'),
                        (pub_ball, ball, '/vision/ball'), (pub_cmd, cmd, '/robot_0/command')):
            p.publish(m)
            sent[t].append(m)
        h.spin_for(0.3 if k == 20 else 0.04)
    want = {t: len(v) for t, v in sent.items()}
    want['/camera/pose'] = 1
    assert h.wait_counts(a, want), h.counts(a)
    assert h.wait_counts(every2, {**want, '/camera/image_raw': rounds // 2}), h.counts(every2)
    assert h.wait_counts(noimg, {t: c for t, c in want.items() if t != '/camera/image_raw'})
    for r in recs:
        rc, _, err = finish(r)
        assert rc == 0 and 'Traceback' not in err, err

    bag = BagReader(a)
    types = {'/camera/image_raw': (Image, 'sensor_msgs/msg/Image'),
             '/camera/camera_info': (CameraInfo, 'sensor_msgs/msg/CameraInfo'),
             '/vision/ball': (PointStamped, 'geometry_msgs/msg/PointStamped'),
             '/robot_0/command': (UInt8MultiArray, 'std_msgs/msg/UInt8MultiArray'),
             '/camera/pose': (PoseStamped, 'geometry_msgs/msg/PoseStamped')}
    for t, (_, name) in types.items():
        assert bag.topics[t].msgtype == name
    got = list(bag.messages())
    assert [m.t_ns for m in got] == sorted(m.t_ns for m in got)
    for t, msgs in sent.items():
        cls = types[t][0]
        recorded = [deserialize_message(m.data, cls) for m in got if m.topic == t]
        assert reprs(recorded) == reprs(msgs), t
    poses = [deserialize_message(m.data, PoseStamped) for m in got if m.topic == '/camera/pose']
    assert poses == [pose]
    latched_qos = bag.topics['/camera/pose'].qos[0]
    assert latched_qos.durability.name == 'TRANSIENT_LOCAL'
    # Options: one image in two (the first, third, ...), none at all; both still readable.
    b2 = BagReader(every2)
    imgs = [deserialize_message(m.data, Image) for m in b2.messages(['/camera/image_raw'])]
    assert [seq_of(m.header.stamp) for m in imgs] == list(range(0, rounds, 2))
    assert '/camera/image_raw' not in BagReader(noimg).topics
    with open(next(every2.glob('*.mcap')), 'rb') as f:
        assert {c.compression for c in make_reader(f).get_summary().chunk_indexes} == {'lz4'}

    # Round trip: replay a into a recorder b; same messages, same relative timing.
    for p in (*pubs, pub_pose):
        n.destroy_publisher(p)  # from now on only the replay publishes these topics
    b = tmp_path / 'b'
    topics = list(types)
    rec_b = run('soccer-record', ros_domain, '-o', str(b), *topics)
    rep = run('soccer-replay', ros_domain, str(a), '--wait-for-subscribers', '--clock-hz', '0')
    rc, _, err = finish(rep, sig=None, timeout=120)
    assert rc == 0 and 'Traceback' not in err, err
    assert h.wait_counts(b, want), h.counts(b)
    rc, _, err = finish(rec_b)
    assert rc == 0, err
    got_b = list(BagReader(b).messages())
    for t in topics:
        cls = types[t][0]
        ma = [m for m in got if m.topic == t]
        mb = [m for m in got_b if m.topic == t]
        assert reprs(deserialize_message(m.data, cls) for m in mb) == \
               reprs(deserialize_message(m.data, cls) for m in ma), t
    # Relative timing: a message's reception time in b minus that in a is the same for all
    # (up to the tolerance): 95 % within 50 ms of the median, all within 0.5 s. The replay's
    # own pacing is ~1 ms; the rest is delivery in two runs on a loaded machine. The latched
    # pose is excluded: b got it whenever it subscribed.
    offsets = np.array([(mb.t_ns - ma.t_ns) / 1e9
                        for t in topics if t != '/camera/pose'
                        for ma, mb in zip([m for m in got if m.topic == t],
                                          [m for m in got_b if m.topic == t])])
    dev = np.abs(offsets - np.median(offsets))
    assert np.quantile(dev, 0.95) < 0.05 and dev.max() < 0.5, sorted(dev)[-10:]


# --- signals mid-run ------------------------------------------------------------------------
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_mid_run_leaves_a_complete_readable_file(ros_context, ros_domain, tmp_path, sig):
    h = Harness(ros_context)
    pub = h.node.create_publisher(Image, '/camera/image_raw', DEEP)
    pub_cmd = h.node.create_publisher(UInt8MultiArray, '/robot_1/command', DEEP)
    bag = tmp_path / 'bag'
    rec = run('soccer-record', ros_domain, '-o', str(bag))
    assert h.wait_subscribed([pub, pub_cmd]), finish(rec)
    k = 0
    # Publish until at least 20 images are written, then signal while publishing goes on.
    while h.counts(bag).get('/camera/image_raw', 0) < 20:
        pub.publish(image(k))
        pub_cmd.publish(UInt8MultiArray(data=bytes([8, k % 11])))
        k += 1
        h.spin_for(0.04)
        assert k < 2000, 'recorder never reported 20 images'
    rec.send_signal(sig)
    while rec.poll() is None and k < 5000:
        pub.publish(image(k))
        k += 1
        h.spin_for(0.04)
    rc, _, err = finish(rec, sig=None)
    assert rc == 0 and 'Traceback' not in err, err
    r = BagReader(bag)
    seqs = [seq_of(deserialize_message(m.data, Image).header.stamp)
            for m in r.messages(['/camera/image_raw'])]
    assert len(seqs) >= 20 and seqs == list(range(len(seqs)))  # nothing lost, nothing reordered
    assert r.message_count == len(list(r.messages()))
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        assert sum(1 for _ in make_reader(f).iter_messages()) == r.message_count


# --- full disk -------------------------------------------------------------------------------
def _file_size_limit() -> None:
    import resource
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # stays ignored across exec
    resource.setrlimit(resource.RLIMIT_FSIZE, (3 * 2**20, 3 * 2**20))


def test_full_disk_stops_recorder_with_one_line_and_readable_file(ros_context, ros_domain,
                                                                  tmp_path):
    """The recorder may not grow a file past 3 MB (writes fail as on a full disk)."""
    h = Harness(ros_context)
    pub = h.node.create_publisher(Image, '/camera/image_raw', DEEP)
    bag = tmp_path / 'bag'
    rec = subprocess.Popen([str(BIN / 'soccer-record'), '-o', str(bag)], env=node_env(ros_domain),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           preexec_fn=_file_size_limit)
    assert h.wait_subscribed([pub]), finish(rec)
    k = 0
    while rec.poll() is None and k < 3000:  # 57 kB of noise per image: 3 MB is ~55 images
        pub.publish(image(k))
        k += 1
        h.spin_for(0.04)
    rc, _, err = finish(rec, sig=None)
    lines = [ln for ln in err.splitlines() if ln.startswith('soccer-record:')]
    assert rc == 1 and 'Traceback' not in err, err
    assert 'disk full' in lines[0] and 'readable' in lines[0], err
    r = BagReader(bag)
    seqs = [seq_of(deserialize_message(m.data, Image).header.stamp)
            for m in r.messages(['/camera/image_raw'])]
    assert len(seqs) >= 10 and seqs == list(range(len(seqs)))
    assert r.message_count == len(list(r.messages()))


# --- replay errors --------------------------------------------------------------------------
def _one_line_error(p: subprocess.Popen) -> str:
    rc, _, err = finish(p, sig=None, timeout=60)
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith('[')]
    assert rc != 0 and 'Traceback' not in err and len(lines) == 1, (rc, err)
    return lines[0]


def test_replay_errors_are_one_line(ros_domain, tmp_path):
    from recordings import image_msg, write_bag
    good = tmp_path / 'good'
    write_bag(good, [('/camera/image_raw', i * 40_000_000, image_msg(i, 64, 48))
                     for i in range(30)])
    data = next(good.glob('*.mcap')).read_bytes()

    assert 'no recording' in _one_line_error(run('soccer-replay', ros_domain, str(tmp_path / 'x')))
    assert 'no topic /vision/ball' in _one_line_error(
        run('soccer-replay', ros_domain, str(good), '--topics', '/vision/ball'))
    cut = tmp_path / 'cut'
    cut.mkdir()
    metadata = (good / 'metadata.yaml').read_text()
    (cut / 'metadata.yaml').write_text(metadata.replace('good.mcap', 'cut.mcap'))
    (cut / 'cut.mcap').write_bytes(data[:len(data) // 2])
    assert 'truncated or corrupt' in _one_line_error(run('soccer-replay', ros_domain, str(cut)))
    killed = tmp_path / 'killed'
    killed.mkdir()
    (killed / 'killed.mcap').write_bytes(data[:len(data) // 2])
    assert '--recover' in _one_line_error(run('soccer-replay', ros_domain, str(killed)))
    bad = tmp_path / 'bad'
    bad.mkdir()
    (bad / 'metadata.yaml').write_text(metadata.replace('good.mcap', 'bad.mcap'))
    corrupt = bytearray(data)
    corrupt[len(data) // 3:len(data) // 3 + 3000] = bytes(3000)
    (bad / 'bad.mcap').write_bytes(bytes(corrupt))
    assert 'corrupt' in _one_line_error(run('soccer-replay', ros_domain, str(bad), '--delay', '0'))


# --- /clock for use_sim_time nodes -----------------------------------------------------------
def test_replay_clock_drives_use_sim_time_nodes(ros_context, ros_domain, tmp_path):
    """A recording without /clock: replay generates it from the recording's time, and a node
    with use_sim_time sees, at each image, a time close to the image's recorded time."""
    from recordings import image_msg, write_bag
    bag = tmp_path / 'bag'
    t0 = 5_000_000_000_000
    write_bag(bag, [('/camera/image_raw', t0 + i * 100_000_000, image_msg(i, 32, 24))
                    for i in range(20)])
    node = Node('sim_time_listener', context=ros_context,
                parameter_overrides=[Parameter('use_sim_time', value=True)])
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    seen: list[tuple[int, int]] = []  # (image index, node time ns)
    node.create_subscription(Image, '/camera/image_raw',
                             lambda m: seen.append((seq_of(m.header.stamp),
                                                    node.get_clock().now().nanoseconds)), DEEP)
    rep = run('soccer-replay', ros_domain, str(bag), '--wait-for-subscribers', '--clock-hz', '100')
    spin_until(ex, lambda: len(seen) >= 20 or rep.poll() is not None, 120)
    spin_until(ex, lambda: len(seen) >= 20, 10)
    rc, _, err = finish(rep, sig=None, timeout=60)
    assert rc == 0, err
    assert [i for i, _ in seen] == list(range(20))
    # Image i was recorded at t0 + i * 0.1 s (t0 = 5000 s, far from any wall time); the
    # clock ticks every 10 ms of recording time. Delivery on a loaded machine may delay one
    # message or the other: the median within [-20, +50] ms, every one within 1 s.
    lags = np.array([(ns - (t0 + i * 100_000_000)) / 1e9 for i, ns in seen[1:]])
    assert -0.02 <= np.median(lags) <= 0.05 and np.abs(lags).max() < 1.0, lags


# --- regression by replay ----------------------------------------------------------------------
STAND_IN = textwrap.dedent('''
    """A deterministic stand-in for a vision node: one /vision/ball per image, same stamp."""
    import sys
    import numpy as np
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import Image
    from soccer_msgs_py.node_runner import run_node

    class StandIn(Node):
        def __init__(self, **kw):
            super().__init__('stand_in', **kw)
            self.pub = self.create_publisher(PointStamped, '/vision/ball', QoSProfile(depth=200))
            self.create_subscription(Image, '/camera/image_raw', self.on_image,
                                     QoSProfile(depth=200))
        def on_image(self, m):
            a = np.frombuffer(m.data, np.uint8)
            out = PointStamped(header=m.header)
            out.point.x = float(a.mean()) / 255.0
            out.point.y = float(a[::7].std()) / 255.0
            self.pub.publish(out)

    sys.exit(run_node(StandIn))
''')


def test_replay_into_a_node_reproduces_its_recorded_outputs(ros_context, ros_domain, tmp_path):
    h = Harness(ros_context)
    pub = h.node.create_publisher(Image, '/camera/image_raw', DEEP)
    script = tmp_path / 'stand_in.py'
    script.write_text(STAND_IN)
    node = subprocess.Popen([sys.executable, str(script)], env=node_env(ros_domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first, second = tmp_path / 'first', tmp_path / 'second'
    rec = run('soccer-record', ros_domain, '-o', str(first), '/camera/image_raw', '/vision/ball')
    assert h.wait_subscribed([pub], 2), (finish(rec), finish(node))
    # The recorder subscribes to /vision/ball only once the stand-in's publisher is on the graph.
    assert h.wait_graph('/vision/ball'), (finish(rec), finish(node))
    for k in range(25):
        pub.publish(image(k))
        h.spin_for(0.04)
    assert h.wait_counts(first, {'/camera/image_raw': 25, '/vision/ball': 25}), h.counts(first)
    assert finish(rec)[0] == 0
    h.node.destroy_publisher(pub)

    rec = run('soccer-record', ros_domain, '-o', str(second), '/vision/ball')
    assert h.wait_graph('/vision/ball'), (finish(rec), finish(node))
    rep = run('soccer-replay', ros_domain, str(first), '--topics', '/camera/*',
              '--wait-for-subscribers', '--clock-hz', '0')
    assert finish(rep, sig=None, timeout=120)[0] == 0
    assert h.wait_counts(second, {'/vision/ball': 25}), h.counts(second)
    assert finish(rec)[0] == 0
    assert finish(node)[0] == 0
    (d,) = compare(str(first), str(second), ['/vision/ball'])
    assert d.compared == 25 and d.ok and d.only_old == d.only_new == 0


# --- replay window, rate, loop ------------------------------------------------------------------
def test_replay_window_and_loop(ros_context, ros_domain, tmp_path):
    """--start/--duration choose the messages by recorded time; --loop plays them again."""
    from recordings import image_msg, write_bag
    bag = tmp_path / 'bag'
    t0 = 7_000_000_000_000
    # Image i recorded at t0 + i * 0.1 s: a 0.5 s window from 0.25 s holds images 3..7.
    write_bag(bag, [('/camera/image_raw', t0 + i * 100_000_000, image_msg(i, 32, 24))
                    for i in range(20)])
    node = Node('window_listener', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    seen: list[int] = []
    node.create_subscription(Image, '/camera/image_raw',
                             lambda m: seen.append(seq_of(m.header.stamp)), DEEP)
    rep = run('soccer-replay', ros_domain, str(bag), '--start', '0.25', '--duration', '0.5',
              '--rate', '4', '--wait-for-subscribers', '--clock-hz', '0')
    spin_until(ex, lambda: rep.poll() is not None, 120)
    spin_until(ex, lambda: len(seen) >= 5, 10)
    rc, _, err = finish(rep, sig=None)
    assert rc == 0, err
    assert seen == [3, 4, 5, 6, 7]

    seen.clear()
    rep = run('soccer-replay', ros_domain, str(bag), '--start', '1.5', '--loop', '--rate', '2',
              '--wait-for-subscribers', '--clock-hz', '0')
    assert spin_until(ex, lambda: len(seen) >= 12, 120), seen
    rc, _, err = finish(rep, sig=signal.SIGINT)
    assert rc == 0 and 'Traceback' not in err, err
    # Images 15..19, again and again.
    assert seen[:12] == [15, 16, 17, 18, 19] * 2 + [15, 16]
