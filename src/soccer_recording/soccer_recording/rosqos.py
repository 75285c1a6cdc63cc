"""QoS and message-type helpers between rclpy and rosbags (the node side of recording)."""
from __future__ import annotations

import importlib
from collections.abc import Sequence

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

# rclpy's "infinite" durations are huge; rosbag2 writes them as this (ros2 bag's own value).
_INFINITE_NS = 9223372036854775807


def message_class(msgtype: str) -> type:
    """The rclpy class for 'pkg/msg/Name'; ImportError/AttributeError when not installed."""
    pkg, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def _time(d: Duration) -> QosTime:
    ns = d.nanoseconds
    if ns <= 0 or ns >= _INFINITE_NS:
        return QosTime(2147483647, 4294967295)  # rosbag2's "infinite"
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def _duration(t: QosTime) -> Duration:
    if t.sec >= 2147483647 or (t.sec == 0 and t.nsec == 0):
        return Duration(nanoseconds=0)  # rclpy: 0 = default (infinite)
    return Duration(seconds=t.sec, nanoseconds=t.nsec)


def to_bag_qos(p: QoSProfile) -> Qos:
    return Qos(history=QosHistory(int(p.history)), depth=int(p.depth),
               reliability=QosReliability(int(p.reliability)),
               durability=QosDurability(int(p.durability)),
               deadline=_time(p.deadline), lifespan=_time(p.lifespan),
               liveliness=QosLiveliness(int(p.liveliness)),
               liveliness_lease_duration=_time(p.liveliness_lease_duration),
               avoid_ros_namespace_conventions=bool(p.avoid_ros_namespace_conventions))


def to_rclpy_qos(q: Qos, min_depth: int = 10) -> QoSProfile:
    """A publisher profile like the one recorded (history kept, depth at least min_depth)."""
    rel = ReliabilityPolicy(q.reliability.value)
    if rel not in (ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT):
        rel = ReliabilityPolicy.RELIABLE
    dur = DurabilityPolicy(q.durability.value)
    if dur not in (DurabilityPolicy.TRANSIENT_LOCAL, DurabilityPolicy.VOLATILE):
        dur = DurabilityPolicy.VOLATILE
    depth = max(int(q.depth), 1 if dur == DurabilityPolicy.TRANSIENT_LOCAL else min_depth)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=rel,
                      durability=dur, deadline=_duration(q.deadline),
                      lifespan=_duration(q.lifespan),
                      liveliness=LivelinessPolicy.AUTOMATIC,
                      liveliness_lease_duration=_duration(q.liveliness_lease_duration))


def subscription_qos(offered: Sequence[QoSProfile], depth: int) -> QoSProfile:
    """What ros2 bag does: reliable / transient-local only if every publisher offers it, so
    the subscription matches all of them and gets everything they keep."""
    reliable = bool(offered) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                    for p in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=(ReliabilityPolicy.RELIABLE if reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))
