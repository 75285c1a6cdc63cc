"""World assembly from the three vision topics by equal stamp."""
from __future__ import annotations

import itertools

from soccer_msgs_py.assembly import Piece, WorldAssembler
from soccer_msgs_py.types import Ball, RobotPose


def pieces(stamp):
    return [(Piece.HOME, stamp, (RobotPose(stamp * 1e-9, 0, 0),) * 3),
            (Piece.OPPONENTS, stamp, ((0.1, 0.1),)), (Piece.BALL, stamp, Ball(0.0, 0.0))]


def test_every_arrival_order_gives_one_snapshot():
    for order in itertools.permutations(pieces(5_000_000)):
        a = WorldAssembler()
        out = [a.add(*p) for p in order]
        assert out[:2] == [None, None] and out[2] is not None
        assert out[2].stamp == 0.005 and out[2].opponents == ((0.1, 0.1),)


def test_interleaved_images_out_of_order():
    a = WorldAssembler()
    p1, p2 = pieces(1), pieces(2)
    got = [a.add(*p) for p in (p1[0], p2[0], p2[2], p1[1], p2[1])]
    assert [g.stamp if g else None for g in got] == [None, None, None, None, 2e-9]
    # image 1 is incomplete and older: its late ball is dropped, not emitted
    assert a.add(*p1[2]) is None
    assert a.dropped >= 2


def test_missing_piece_never_blocks_later_images():
    a = WorldAssembler()
    done = []
    for s in range(1, 30):
        for kind, stamp, v in pieces(s):
            if s % 3 == 0 and kind == Piece.BALL:
                continue  # lost message
            r = a.add(kind, stamp, v)
            if r:
                done.append(round(r.stamp * 1e9))
    assert done == [s for s in range(1, 30) if s % 3]
    assert len(a._pending) <= a.max_pending
