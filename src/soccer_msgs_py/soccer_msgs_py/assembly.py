"""Assembles one world snapshot from the three vision topics of one image.

Vision publishes home robots, opponents and ball separately with the image's stamp; they may
arrive in any order and some may be lost. A snapshot is emitted once all three pieces of one
stamp are in. Pieces of older stamps still incomplete when a newer snapshot completes are
dropped (counted), since acting on them would be acting on the past.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from .types import Ball, RobotPose, WorldSnapshot


class Piece(StrEnum):
    """The three vision outputs of one image that make a snapshot."""
    HOME = 'home'
    OPPONENTS = 'opponents'
    BALL = 'ball'


# TODO(issue 14): soccer_planner and soccer_strategy still import these three names (BALL
# clashes with geometry.BALL); once they use Piece, delete them.
HOME, OPPONENTS, BALL = Piece.HOME, Piece.OPPONENTS, Piece.BALL
_PARTS = tuple(Piece)


@dataclass
class WorldAssembler:
    max_pending: int = 8
    dropped: int = 0
    _pending: dict[int, dict[str, object]] = field(default_factory=dict)
    _last_emitted: int | None = None

    def add(self, kind: str, stamp_ns: int, value: object) -> WorldSnapshot | None:
        """Adds one piece; returns the snapshot it completes, if any."""
        if kind not in _PARTS:
            raise ValueError(f'unknown piece {kind!r}')
        if self._last_emitted is not None and stamp_ns <= self._last_emitted:
            self.dropped += 1  # late piece of an image already used or given up
            return None
        parts = self._pending.setdefault(stamp_ns, {})
        parts[kind] = value
        if len(parts) == len(_PARTS):
            del self._pending[stamp_ns]
            stale = [s for s in self._pending if s < stamp_ns]
            for s in stale:
                del self._pending[s]
            self.dropped += len(stale)
            self._last_emitted = stamp_ns
            home: tuple[RobotPose, ...] = tuple(parts[Piece.HOME])  # type: ignore[arg-type]
            opp = tuple(parts[Piece.OPPONENTS])  # type: ignore[arg-type]
            ball: Ball = parts[Piece.BALL]  # type: ignore[assignment]
            return WorldSnapshot(stamp=stamp_ns * 1e-9, home=home, opponents=opp, ball=ball)
        while len(self._pending) > self.max_pending:
            del self._pending[min(self._pending)]
            self.dropped += 1
        return None
