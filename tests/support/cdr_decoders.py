"""Decoders of the CDR codec that only the tests use: they read back what the nodes'
encoders (soccer_msgs_py.wire.cdr) write, to check those bytes against rclpy's."""
from __future__ import annotations

from typing import NamedTuple

from soccer_msgs_py.wire.cdr import (
    CameraInfoFields,
    Pose7,
    Reader,
    Stamp,
)


def decode_camera_info(data: bytes) -> CameraInfoFields:
    r = Reader(data)
    stamp, frame = r.header()
    height, width = r.u32(), r.u32()
    model = r.string()
    d = r.doubles()
    k, rr, p = r.doubles(9), r.doubles(9), r.doubles(12)
    bx, by = r.u32(), r.u32()
    roi = (r.u32(), r.u32(), r.u32(), r.u32(), bool(r.u8()))
    return CameraInfoFields(stamp, frame, height, width, model, d, k, rr, p, bx, by, roi)


def decode_pose_stamped(data: bytes) -> tuple[Stamp, str, Pose7]:
    r = Reader(data)
    stamp, frame = r.header()
    return stamp, frame, r.pose()


class PathFields(NamedTuple):
    stamp: Stamp
    frame_id: str
    poses: list[Pose7]
    pose_stamps: list[Stamp]
    pose_frames: list[str]


def decode_path(data: bytes) -> PathFields:
    r = Reader(data)
    stamp, frame = r.header()
    n = r.u32()
    poses, stamps, frames = [], [], []
    for _ in range(n):
        s, f = r.header()
        stamps.append(s)
        frames.append(f)
        poses.append(r.pose())
    return PathFields(stamp, frame, poses, stamps, frames)
