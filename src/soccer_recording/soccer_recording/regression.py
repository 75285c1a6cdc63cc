"""Compares the outputs of two recordings message by message (regression tests by replay).

Replay the inputs of a recording into a node, record its outputs again, then:

    python -m soccer_recording.regression OLD NEW --topics /vision/ball /vision/home_robots

Messages are paired by their header stamp (the input image's stamp, for vision), so frames a
best-effort subscriber dropped in one run are reported as missing, not as different;
messages without a header (commands) are paired by their order.
No rclpy: decoded with rosbags' typestore.
"""
from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from .bagfile import BagReader, RecordingError


def _plain(v: Any) -> Any:
    """A rosbags message as nested tuples/lists of numbers and strings."""
    if hasattr(v, '__dataclass_fields__'):
        return tuple((k, _plain(getattr(v, k))) for k in v.__dataclass_fields__
                     if k != '__msgtype__')
    if hasattr(v, 'tolist'):
        return v.tolist()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _same(a: Any, b: Any, tol: float) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y, tol) for x, y in zip(a, b))
    return a == b


@dataclass
class TopicDiff:
    topic: str
    compared: int = 0
    different: list[float] = field(default_factory=list)  # stamps (s)
    only_old: int = 0
    only_new: int = 0

    @property
    def ok(self) -> bool:
        return not self.different


def _by_stamp(bag: BagReader, topic: str) -> dict[int, Any]:
    """Messages keyed by header stamp (ns); messages without a header by their position."""
    out = {}
    for i, m in enumerate(bag.messages([topic])):
        msg = bag.deserialize(m)
        h = getattr(msg, 'header', None)
        key = h.stamp.sec * 10**9 + h.stamp.nanosec if h is not None else i
        out[key] = _plain(msg)
    return out


def compare(old: str, new: str, topics: Sequence[str], tol: float = 1e-9) -> list[TopicDiff]:
    a, b = BagReader(old), BagReader(new)
    diffs = []
    for t in topics:
        for bag in (a, b):
            if t not in bag.topics:
                raise RecordingError(f'{bag.path} has no topic {t}')
        ma, mb = _by_stamp(a, t), _by_stamp(b, t)
        d = TopicDiff(t, only_old=len(ma.keys() - mb.keys()), only_new=len(mb.keys() - ma.keys()))
        for k in sorted(ma.keys() & mb.keys()):
            d.compared += 1
            if not _same(ma[k], mb[k], tol):
                d.different.append(k / 1e9)
        diffs.append(d)
    return diffs


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog='python -m soccer_recording.regression')
    ap.add_argument('old')
    ap.add_argument('new')
    ap.add_argument('--topics', nargs='+', required=True)
    ap.add_argument('--tolerance', type=float, default=1e-9, help='for floats (default 1e-9)')
    args = ap.parse_args(argv)
    try:
        diffs = compare(args.old, args.new, args.topics, args.tolerance)
    except RecordingError as e:
        print(f'regression: {e}', file=sys.stderr)
        sys.exit(2)
    for d in diffs:
        print(f'{d.topic}: {d.compared} compared, {len(d.different)} different, '
              f'{d.only_old} only in old, {d.only_new} only in new')
    sys.exit(0 if all(d.ok and d.compared for d in diffs) else 1)


if __name__ == '__main__':
    main()
