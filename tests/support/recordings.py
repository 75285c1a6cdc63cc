"""Synthetic recordings for the recording tests: frames, ground truth, a small match."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image
from std_msgs.msg import UInt8MultiArray

from soccer_msgs_py import topics
from soccer_msgs_py.camera import DEFAULT_RATE_HZ, FRAME_PERIOD_S
from soccer_msgs_py.convert import pose_from_xy_yaw, sec_to_stamp
from soccer_msgs_py.geometry import NUM_OPPONENTS
from soccer_recording.bagfile import BagWriter


def image_msg(i: int, w: int = 320, h: int = 240) -> Image:
    """An rgb8 frame whose bytes depend on i (random, so compression cannot hide them)."""
    rng = np.random.default_rng(i)
    m = Image(height=h, width=w, encoding='rgb8', step=w * 3)
    m.header.stamp = sec_to_stamp(i * FRAME_PERIOD_S)
    m.header.frame_id = topics.CAMERA_FRAME
    m.data = rng.integers(0, 256, h * w * 3, dtype=np.uint8).tobytes()
    return m


def truth_msg(t: float) -> PoseArray:
    """/sim/ground_truth at time t: the ball moves along +x at 0.2 m/s from (-0.2, 0.1);
    home robot i sits at (-0.5 + 0.3 i, -0.3) heading i * 90 deg, opponents at y = +0.4."""
    m = PoseArray()
    m.header.stamp = sec_to_stamp(t)
    m.header.frame_id = topics.FIELD_FRAME
    m.poses = [pose_from_xy_yaw(-0.2 + 0.2 * t, 0.1)]
    m.poses += [pose_from_xy_yaw(-0.5 + 0.3 * i, -0.3, i * math.pi / 2)
                for i in topics.ROBOT_IDS]
    m.poses += [pose_from_xy_yaw(0.2 + 0.2 * i, 0.4) for i in range(NUM_OPPONENTS)]
    return m


def match_messages(seconds: float = 2.0,
                   rate: float = DEFAULT_RATE_HZ) -> list[tuple[str, int, object]]:
    """A small synthetic match: (topic, log time ns, message) in time order."""
    out = []
    t0 = 1_000_000_000_000
    for k in range(int(seconds * rate) + 1):
        t = k / rate
        ns = t0 + int(round(t * 1e9))
        out.append((topics.absolute(topics.SIM_GROUND_TRUTH), ns, truth_msg(t)))
        if k % 5 == 0:
            path = PathMsg()
            path.header.frame_id = 'field'
            path.poses = [PoseStamped(pose=pose_from_xy_yaw(-0.5 + 0.05 * j, -0.3 + 0.03 * j))
                          for j in range(8)]
            out.append((topics.absolute(topics.robot_path(0)), ns + 1000, path))
            status = DiagnosticArray()
            st = DiagnosticStatus(name='strategy/robot_0', hardware_id='robot_0')
            st.values = [KeyValue(key='label', value='N1'), KeyValue(key='role', value='attack')]
            status.status = [st]
            out.append((topics.absolute(topics.STRATEGY_STATUS), ns + 2000, status))
            command = UInt8MultiArray(data=bytes([8, k % 11]))
            out.append((topics.absolute(topics.robot_command(0)), ns + 3000, command))
        if k == int(rate):
            out.append((topics.absolute(topics.GAME_SCORE), ns + 4000,
                        UInt8MultiArray(data=bytes([1, 0]))))
    return out


TYPES = {PoseArray: 'geometry_msgs/msg/PoseArray', PathMsg: 'nav_msgs/msg/Path',
         DiagnosticArray: 'diagnostic_msgs/msg/DiagnosticArray',
         UInt8MultiArray: 'std_msgs/msg/UInt8MultiArray', Image: 'sensor_msgs/msg/Image',
         PointStamped: 'geometry_msgs/msg/PointStamped'}


def write_bag(path: Path, msgs, compression: str = 'zstd', **kw) -> list[bytes]:
    """Writes the messages; returns the CDR bytes written (serialisation is not byte-stable:
    CDR padding bytes are left uninitialised, so bytes are compared with these)."""
    w = BagWriter(path, compression=compression, **kw)
    datas = []
    for topic, ns, msg in msgs:
        if not w.has_topic(topic):
            w.add_topic(topic, TYPES[type(msg)])
        datas.append(serialize_message(msg))
        w.write(topic, ns, datas[-1])
    w.close()
    return datas
