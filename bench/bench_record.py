"""Benchmark: can soccer-record keep up with a match (25 Hz camera + every other topic)?

    .venv/bin/python bench/bench_record.py            # ten minutes, as the issue asks
    .venv/bin/python bench/bench_record.py --quick    # 20 s
    .venv/bin/python bench/bench_record.py --seconds 120 --compression lz4

Three processes on a private DDS domain: a publisher with the stack's traffic (320x240 rgb8
images and camera_info at 25 Hz, like the simulator: a drawn field plus sensor noise; the
three vision topics, ground truth and three robot commands at 25 Hz; /clock at 200 Hz with
the simulator's QoS), the
real `soccer-record`, and, as the reference measured in the same run, a subscriber that takes
the same topics as raw bytes and throws them away (the cost of just receiving). Reported: the
messages dropped (published minus recorded), the recorder's CPU against the reference's, and
the MB/s offered and written.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from soccer_msgs_py import topics
from soccer_msgs_py.camera import DEFAULT_RATE_HZ

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
IMAGE_W, IMAGE_H = 320, 240  # thesis 1.3: 320x240 at 25 Hz
FPS = DEFAULT_RATE_HZ
CLOCK_HZ = 200.0  # the simulator's default clock_period, 5 ms
TOPICS_25HZ = [topics.CAMERA_IMAGE, topics.CAMERA_INFO, topics.VISION_HOME,
               topics.VISION_OPPONENTS, topics.VISION_BALL, topics.SIM_GROUND_TRUTH,
               *(topics.robot_command(i) for i in topics.ROBOT_IDS)]


LAST_DETAILS: dict = {}  # run()'s extra figures (counts, per-topic drops) for main()'s table


def _cpu_seconds(pid: int) -> float:
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


# --- roles run as child processes ---------------------------------------------------------
def publisher(seconds: float) -> None:
    import cv2
    import numpy as np
    import rclpy
    from geometry_msgs.msg import PointStamped, PoseArray
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CameraInfo, Image
    from std_msgs.msg import UInt8MultiArray

    from soccer_msgs_py.camera import CameraModel
    from soccer_msgs_py.convert import camera_to_info, command_to_msg, ns_to_stamp, world_to_msgs
    from soccer_msgs_py.dds import use_project_profile
    from soccer_msgs_py.qos import RELIABLE, SENSOR_PUB
    from soccer_msgs_py.types import STOP_COMMAND, Ball, Command, RobotPose, WorldSnapshot
    from soccer_recording.topdown import MatchState, TopDown

    use_project_profile()
    rclpy.init()
    node = Node('bench_publisher')
    kinds = [(topics.CAMERA_IMAGE, Image), (topics.CAMERA_INFO, CameraInfo),
             (topics.VISION_HOME, PoseArray), (topics.VISION_OPPONENTS, PoseArray),
             (topics.VISION_BALL, PointStamped), (topics.SIM_GROUND_TRUTH, PoseArray),
             *((topics.robot_command(i), UInt8MultiArray) for i in topics.ROBOT_IDS),
             (topics.CLOCK, Clock)]
    # The simulator's /clock QoS (soccer_sim/node.py): reliable, keep the last 100.
    clock_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {t: node.create_publisher(cls, t, SENSOR_PUB if t.startswith(('/camera', '/vision'))
                                     else clock_qos if t == topics.CLOCK else RELIABLE)
            for t, cls in kinds}
    cam = CameraModel.default(IMAGE_W, IMAGE_H)
    drawer = TopDown(px_per_m=IMAGE_W / 2.4)
    rng = np.random.default_rng(1)
    # 4 s of frames drawn beforehand (drawing live would slow the publisher below 25 Hz):
    # the field seen from above plus sensor noise, since real frames do not compress well.
    frames = []
    for j in range(100):
        t = j / FPS
        st = MatchState(time=t, ball=(0.6 * np.sin(t / 3), 0.1),
                        home=[(-0.5 + 0.4 * i, 0.3 * np.cos(t + i), t) for i in topics.ROBOT_IDS],
                        opponents=[(0.3, 0.2), (0.5, -0.2), (0.7, 0.0)])
        rgb = cv2.resize(drawer.draw(st), (IMAGE_W, IMAGE_H), interpolation=cv2.INTER_AREA)
        frames.append(np.clip(rgb.astype(np.int16) + rng.normal(0, 3, rgb.shape).astype(np.int16),
                              0, 255).astype(np.uint8))
    # Wait until both subscribers (recorder and reference) match every topic.
    end = time.monotonic() + 60
    while time.monotonic() < end and not all(
            p.get_subscription_count() >= 2 for p in pubs.values()):
        time.sleep(0.05)
    counts = dict.fromkeys(pubs, 0)
    image_bytes = 0
    t0 = time.monotonic()
    k = 0
    clock_k = 0
    while True:
        due = t0 + k / FPS
        now = time.monotonic()
        if now - t0 >= seconds:
            break
        while clock_k / CLOCK_HZ <= now - t0:  # /clock as often as the simulator's
            pubs[topics.CLOCK].publish(Clock(clock=ns_to_stamp(int(clock_k * 1e9 / CLOCK_HZ))))
            counts[topics.CLOCK] += 1
            clock_k += 1
        if now < due:
            time.sleep(min(due - now, 0.01))
            continue
        t = k / FPS
        stamp = ns_to_stamp(int(t * 1e9))
        x = 0.6 * np.sin(t / 3)
        world = WorldSnapshot(stamp=t, home=tuple(RobotPose(-0.5 + 0.4 * i, 0.3 * np.cos(t + i), t)
                                                  for i in topics.ROBOT_IDS),
                              opponents=((0.3, 0.2), (0.5, -0.2), (0.7, 0.0)), ball=Ball(x, 0.1))
        noisy = frames[k % len(frames)]
        img = Image(height=IMAGE_H, width=IMAGE_W, encoding='rgb8', step=IMAGE_W * 3)
        img.header.stamp = stamp
        img.header.frame_id = topics.CAMERA_FRAME
        img.data = noisy.tobytes()
        home, opp, ball = world_to_msgs(world)
        truth = PoseArray(header=home.header)
        truth.poses = list(home.poses) + list(opp.poses)
        info = camera_to_info(cam, stamp)
        for topic, msg in ((topics.CAMERA_IMAGE, img), (topics.CAMERA_INFO, info),
                           (topics.VISION_HOME, home), (topics.VISION_OPPONENTS, opp),
                           (topics.VISION_BALL, ball), (topics.SIM_GROUND_TRUTH, truth),
                           (topics.robot_command(0), command_to_msg(Command(8, k % 11))),
                           (topics.robot_command(1), command_to_msg(Command(4, 5))),
                           (topics.robot_command(2), command_to_msg(STOP_COMMAND))):
            pubs[topic].publish(msg)
            counts[topic] += 1
        image_bytes += len(img.data)
        k += 1
    elapsed = time.monotonic() - t0
    time.sleep(2.0)  # let the last messages be delivered before the publishers go away
    print(json.dumps({'counts': counts, 'seconds': elapsed,
                      'image_bytes': image_bytes}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def sink() -> None:
    """The reference: subscribes raw to the same topics like the recorder, keeps nothing."""
    import rclpy
    from rclpy.node import Node

    from soccer_msgs_py.dds import use_project_profile
    from soccer_recording.rosqos import message_class, subscription_qos

    use_project_profile()
    rclpy.init()
    node = Node('bench_sink')
    received: dict[str, int] = {}
    stop = []
    signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
    subs = {}
    while not stop:
        for topic, types in node.get_topic_names_and_types():
            if topic in subs or topic in ('/rosout', '/parameter_events',
                                          topics.absolute(topics.RECORD_STATUS)):
                continue
            pubs = node.get_publishers_info_by_topic(topic)
            if pubs:
                received[topic] = 0
                subs[topic] = node.create_subscription(
                    message_class(types[0]), topic,
                    lambda d, t=topic: received.__setitem__(t, received[t] + 1),
                    subscription_qos([p.qos_profile for p in pubs], 100), raw=True)
        rclpy.spin_once(node, timeout_sec=0.1)
        for _ in range(50):
            rclpy.spin_once(node, timeout_sec=0.01)
    print(json.dumps(received), flush=True)


# --- the benchmark ------------------------------------------------------------------------
def run(quick: bool = False, seconds: float | None = None, compression: str = 'zstd') -> list[dict]:
    from soccer_msgs_py.dds import use_project_profile
    from soccer_recording.bagfile import BagReader
    seconds = seconds or (20.0 if quick else 600.0)
    env = use_project_profile(dict(os.environ))
    env['ROS_DOMAIN_ID'] = str(180 + os.getpid() % 20)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    tmp = Path(tempfile.mkdtemp(prefix='bench_record_'))
    bag = tmp / 'bag'
    me = [sys.executable, str(Path(__file__).resolve())]
    rec = subprocess.Popen([str(BIN / 'soccer-record'), '-o', str(bag),
                            '--compression', compression],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    ref = subprocess.Popen(me + ['--role', 'sink'], env=env, stdout=subprocess.PIPE, text=True)
    pub = subprocess.Popen(me + ['--role', 'publisher', '--seconds', str(seconds)], env=env,
                           stdout=subprocess.PIPE, text=True)
    # CPU is measured between the first and the last published message (publisher-reported
    # timing is not needed: sample at start of publishing and at its end).
    time.sleep(1.0)
    cpu0 = {p.pid: _cpu_seconds(p.pid) for p in (rec, ref)}
    w0 = time.monotonic()
    out, _ = pub.communicate(timeout=seconds + 300)
    wall = time.monotonic() - w0
    cpu1 = {p.pid: _cpu_seconds(p.pid) for p in (rec, ref)}
    published = json.loads(out.strip().splitlines()[-1])
    # As recorded and as the sink sees them: fully qualified names.
    published['counts'] = {topics.absolute(t): c for t, c in published['counts'].items()}
    rec.send_signal(signal.SIGINT)
    _, rec_err = rec.communicate(timeout=60)
    ref.send_signal(signal.SIGTERM)
    ref_out, _ = ref.communicate(timeout=60)
    reference_recv = json.loads(ref_out.strip().splitlines()[-1])
    r = BagReader(bag)
    recorded = {t: info.count for t, info in r.topics.items()}
    size = sum(f.stat().st_size for f in bag.iterdir())
    n_pub = sum(published['counts'].values())
    n_rec = sum(recorded.get(t, 0) for t in published['counts'])
    n_ref = sum(reference_recv.get(t, 0) for t in published['counts'])
    cpu_rec = 100 * (cpu1[rec.pid] - cpu0[rec.pid]) / wall
    cpu_ref = 100 * (cpu1[ref.pid] - cpu0[ref.pid]) / wall
    offered = published['image_bytes'] / published['seconds'] / 2**20
    written = size / published['seconds'] / 2**20
    for p in bag.iterdir():
        p.unlink()
    bag.rmdir()
    tmp.rmdir()
    name = f'record {seconds:.0f} s, {compression}'
    images = published['counts'][topics.absolute(topics.CAMERA_IMAGE)]
    LAST_DETAILS.update(published=n_pub, images=images,
                        seconds=published['seconds'],
                        dropped={t: c - recorded.get(t, 0) for t, c in published['counts'].items()
                                 if c != recorded.get(t, 0)})
    return [
        {'benchmark': name, 'figure': 'messages dropped (published - recorded)',
         'value': n_pub - n_rec, 'unit': 'messages', 'reference': n_pub - n_ref,
         'ratio': None},
        {'benchmark': name, 'figure': 'recorder CPU (reference: raw subscriber only)',
         'value': round(cpu_rec, 1), 'unit': '% of one core', 'reference': round(cpu_ref, 1),
         'ratio': round(cpu_rec / cpu_ref, 2) if cpu_ref > 0 else None},
        {'benchmark': name, 'figure': 'written to disk (reference: image bytes offered)',
         'value': round(written, 2), 'unit': 'MiB/s', 'reference': round(offered, 2),
         'ratio': round(written / offered, 3) if offered else None},
    ]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--quick', action='store_true')
    ap.add_argument('--seconds', type=float)
    ap.add_argument('--compression', default='zstd', choices=('zstd', 'lz4', 'none'))
    ap.add_argument('--role', choices=('publisher', 'sink'))
    args = ap.parse_args()
    if args.role == 'publisher':
        return publisher(args.seconds)
    if args.role == 'sink':
        return sink()
    rows = run(args.quick, args.seconds, args.compression)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import print_rows
    print_rows(rows, f'quick={args.quick}')
    d = LAST_DETAILS
    print(f'dropped per topic: {d["dropped"] or "none"}')
    print(f'published messages: {d["published"]} ({d["images"]} images, '
          f'{d["images"] / d["seconds"]:.2f} Hz); machine: {os.cpu_count()} cores')


if __name__ == '__main__':
    main()
