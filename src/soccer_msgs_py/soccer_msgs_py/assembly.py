"""Assembles one world snapshot from the three vision topics of one image.

Vision publishes home robots, opponents and ball separately with the image's stamp; they may
arrive in any order and some may be lost. A snapshot is emitted once all three pieces of one
stamp are in. Pieces of older stamps still incomplete when a newer snapshot completes are
dropped (counted), since acting on them would be acting on the past.

Stamps are not trusted: one from further ahead of the reader's clock than `max_future_s` is
refused (RefusedInput), else a single bad stamp would hide every true image behind it; one
further behind the last snapshot than `jump_back_s` means time restarted (a restarted
simulator, a replay): the assembler starts afresh (`resets` counts it) instead of waiting
for its old time to come back.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from .node_runner import RefusedInput
from .types import Ball, RobotPose, WorldSnapshot

MAX_FUTURE_S = 1.0   # a stamp this far ahead of the clock is no image of ours
JUMP_BACK_S = 0.5    # late pieces are at most max_pending frames (0.32 s) old: a new time


class Piece(StrEnum):
    """The three vision outputs of one image that make a snapshot."""
    HOME = 'home'
    OPPONENTS = 'opponents'
    BALL = 'ball'


_PARTS = tuple(Piece)


@dataclass
class WorldAssembler:
    max_pending: int = 8
    max_future_s: float = MAX_FUTURE_S
    jump_back_s: float = JUMP_BACK_S
    dropped: int = 0
    resets: int = 0
    _pending: dict[int, dict[str, object]] = field(default_factory=dict)
    _last_emitted: int | None = None

    def reset(self) -> None:
        """Forgets every pending piece and the last snapshot's stamp."""
        self._pending.clear()
        self._last_emitted = None

    def add(self, kind: str, stamp_ns: int, value: object,
            now_ns: int | None = None) -> WorldSnapshot | None:
        """Adds one piece; returns the snapshot it completes, if any.

        `now_ns` is the reader's clock (None or 0: no clock yet, the stamp is not checked).
        Raises RefusedInput for a stamp too far in the future, ValueError for an unknown kind.
        """
        if kind not in _PARTS:
            raise ValueError(f'unknown piece {kind!r}')
        if now_ns and stamp_ns - now_ns > self.max_future_s * 1e9:
            raise RefusedInput(f'{kind} stamped {(stamp_ns - now_ns) * 1e-9:.3g} s ahead of '
                               f'the clock (at most {self.max_future_s:g} s)')
        last = self._last_emitted
        if last is not None and stamp_ns < last - self.jump_back_s * 1e9:
            self.reset()
            self.resets += 1
        elif last is not None and stamp_ns <= last:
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
