"""Issue 16's stuck ball: the share of play time the ball spends in episodes of STUCK_TIME or
more within STUCK_RADIUS of one spot, measured from every image (self-play, the lockstep
runner and so the tournament, all the same way)."""
from __future__ import annotations

import math

STUCK_RADIUS = 0.05   # m
STUCK_TIME = 2.0      # s


class StuckMeter:
    """Time the ball spends stuck: episodes of STUCK_TIME or more within STUCK_RADIUS of the
    spot where each began."""

    def __init__(self) -> None:
        self.spans: list[tuple[float, float]] = []   # (start, end) of each episode
        self._anchor: tuple[float, float, float] | None = None
        self._last_t = 0.0

    def add(self, t: float, x: float, y: float) -> None:
        a = self._anchor
        if a is None or not math.isfinite(x) or math.hypot(x - a[1], y - a[2]) > STUCK_RADIUS:
            self._close()
            self._anchor = (t, x, y) if math.isfinite(x) else None
        self._last_t = t

    def _close(self) -> None:
        if self._anchor is not None and self._last_t - self._anchor[0] >= STUCK_TIME - 1e-9:
            self.spans.append((self._anchor[0], self._last_t))
        self._anchor = None

    @property
    def stuck(self) -> float:
        """Seconds in the episodes closed so far."""
        return sum(end - start for start, end in self.spans)

    @property
    def episodes(self) -> int:
        return len(self.spans)

    def finish(self) -> float:
        """The stuck time so far, the episode under way included if long enough."""
        self._close()
        return self.stuck
