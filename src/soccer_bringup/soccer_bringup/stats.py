"""Bookkeeping of a match: frames per node, dropped frames, latencies, goals. No rclpy.

Frames are matched by the image stamp, which every output made from an image carries (vision
topics, and the strategy's /strategy/status header). Compute latency is the wall time from an
image's arrival to the arrival of the strategy output made from it, both seen by the same
observer, so the two clocks are one.
"""
from __future__ import annotations

from collections import OrderedDict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from soccer_msgs_py.stats import percentile


def latency_figures(samples_s: Sequence[float]) -> dict:
    """p50/p95/max in milliseconds and the sample count."""
    def ms(x: float | None) -> float | None:
        return None if x is None else round(x * 1000.0, 3)
    return {'p50_ms': ms(percentile(samples_s, 50)), 'p95_ms': ms(percentile(samples_s, 95)),
            'max_ms': ms(max(samples_s) if samples_s else None), 'samples': len(samples_s)}


class StampMatcher:
    """Pairs source events (image arrivals) with answers (outputs made from them) by stamp."""

    def __init__(self, keep: int = 500) -> None:
        self._arrivals: OrderedDict[int, float] = OrderedDict()
        self._answered: set[int] = set()
        self.keep = keep
        self.latencies: list[float] = []
        self.answers = 0

    def source(self, stamp_ns: int, wall: float) -> None:
        if stamp_ns not in self._arrivals:
            self._arrivals[stamp_ns] = wall
            while len(self._arrivals) > self.keep:
                old, _ = self._arrivals.popitem(last=False)
                self._answered.discard(old)

    def answer(self, stamp_ns: int, wall: float) -> float | None:
        """Records an answer; returns its latency for the first answer of a known stamp."""
        if stamp_ns in self._answered:
            return None
        self._answered.add(stamp_ns)
        self.answers += 1
        t0 = self._arrivals.get(stamp_ns)
        if t0 is None:
            return None
        lat = wall - t0
        self.latencies.append(lat)
        return lat


def dropped(sources: Iterable[int], answers: Iterable[int]) -> int:
    """Source stamps with no answer, between the first and the newest answer.

    Frames before the first answer (the node was still starting) and frames still in flight
    when the match ended (newer than the last answer) are not drops.
    """
    ans = set(answers)
    if not ans:
        return 0
    first, last = min(ans), max(ans)
    return sum(1 for s in set(sources) if first <= s <= last and s not in ans)


@dataclass
class GoalLog:
    """Goals from the score topic: a rise of either count is a goal at the current time."""
    score: tuple[int, int] = (0, 0)
    goals: list[dict] = field(default_factory=list)

    def update(self, home: int, opponent: int, time_s: float) -> None:
        h0, o0 = self.score
        for _ in range(max(0, home - h0)):
            self.goals.append({'team': 'home', 'time': round(time_s, 3)})
        for _ in range(max(0, opponent - o0)):
            self.goals.append({'team': 'opponent', 'time': round(time_s, 3)})
        self.score = (home, opponent)


def result_of(score: Sequence[int]) -> str:
    home, opp = score[0], score[1]
    return 'win' if home > opp else 'loss' if home < opp else 'draw'


def progress_line(sim_time: float, duration: float, score: Sequence[int], frames: dict,
                  rtf: float | None = None) -> str:
    """One line: time, score and the frames each node has answered."""
    parts = [f't {sim_time:6.1f}/{duration:.0f} s', f'score {score[0]}:{score[1]}']
    if rtf is not None:
        parts.append(f'x{rtf:.2f}')
    parts.append('frames ' + ' '.join(f'{k} {v}' for k, v in frames.items()))
    return '  '.join(parts)
