"""What led to each goal: the play a few seconds before it, from a self-play match.

Plays seeded self-play matches (soccer_bringup.selfplay, ground truth, the radio model) and,
for every goal (against us by default), prints the ball, the nearest robots of each team and
every home robot's label, role and behaviour 3, 2, 1, 0.5 and 0.2 s before it. Traces like
these are how each strategy change in docs/strategy.md was found.

    .venv/bin/soccer-goal-trace --opponent keeper_pushers --seeds 1-10
"""
from __future__ import annotations

import argparse
import bisect
import math
from dataclasses import dataclass
from enum import StrEnum

from soccer_msgs_py.geometry import BALL, COVER
from soccer_msgs_py.types import WorldSnapshot
from soccer_strategy.strategy import StrategyOutput

from .selfplay import match_config, opponent_list, play, set_constants

OFFSETS_S = (3.0, 2.0, 1.0, 0.5, 0.2)
NEAREST = 3          # robots listed nearest the ball
# A robot this near the ball (centres) touches it: the radii and a centimetre of slack.
TOUCH = COVER.body_size / 2.0 + BALL.radius + 0.01


class Side(StrEnum):
    """Whose goals to trace."""
    AGAINST = 'against'
    FOR = 'for'
    BOTH = 'both'


@dataclass(frozen=True)
class Frame:
    """One image: ground truth and what each home robot was doing."""
    time: float
    ball: tuple[float, float]
    home: tuple[tuple[float, float, float], ...]
    opponents: tuple[tuple[float, float], ...]
    plays: dict[int, tuple[str, str, str]]  # robot -> (label, role, behaviour)


class Recorder:
    """selfplay.play's observer: keeps every frame."""

    def __init__(self) -> None:
        self.frames: list[Frame] = []

    def __call__(self, world: WorldSnapshot, out: StrategyOutput | None) -> None:
        plays = {} if out is None else {i: (str(s.label), str(s.role), str(s.behaviour))
                                        for i, s in out.status.robots.items()}
        self.frames.append(Frame(
            time=world.stamp, ball=(world.ball.x, world.ball.y),
            home=tuple((p.x, p.y, p.theta) for p in world.home),
            opponents=tuple(world.opponents), plays=plays))


def count_upto(frames: list[Frame], t: float) -> int:
    """How many frames (in time order) are at or before t."""
    return bisect.bisect_right(frames, t + 1e-9, key=lambda f: f.time)


def frame_before(frames: list[Frame], t: float) -> Frame | None:
    """The last frame at or before t (None before the first)."""
    k = count_upto(frames, t)
    return frames[k - 1] if k else None


def nearest(frame: Frame, n: int = NEAREST) -> list[tuple[str, float]]:
    """The n robots nearest the ball: ('H0' / 'O1', distance)."""
    bx, by = frame.ball
    robots = [(f'H{i}', math.hypot(x - bx, y - by)) for i, (x, y, _) in enumerate(frame.home)]
    robots += [(f'O{i}', math.hypot(x - bx, y - by)) for i, (x, y) in enumerate(frame.opponents)]
    robots = [r for r in robots if math.isfinite(r[1])]
    return sorted(robots, key=lambda r: r[1])[:n]


def last_touch(frames: list[Frame], t: float) -> tuple[str, float] | None:
    """The robot nearest the ball in the last frame before t where one touched it, and
    that frame's time (None: none touched it in the frames given)."""
    for f in reversed(frames[:count_upto(frames, t)]):
        name, d = (nearest(f, 1) or [('', math.inf)])[0]
        if d <= TOUCH:
            return name, f.time
    return None


def describe(frame: Frame, before: float) -> str:
    """One line per moment: ball, nearest robots, each home robot's pose and play."""
    near = ' '.join(f'{name}@{d:.2f}' for name, d in nearest(frame))
    lines = [f'  -{before:.1f}s ball ({frame.ball[0]:+.2f}, {frame.ball[1]:+.2f})  near {near}']
    for i, (x, y, th) in enumerate(frame.home):
        label, role, beh = frame.plays.get(i, ('', '', ''))
        lines.append(f'      H{i} ({x:+.2f}, {y:+.2f}, {math.degrees(th):+4.0f} deg) '
                     f'{label or "-":<3} {role or "-":<12} {beh or "-"}')
    return '\n'.join(lines)


def goals_of(result: dict, side: Side) -> list[dict]:
    """The match's goals that `side` asks for (home = ours)."""
    if side is Side.BOTH:
        return list(result['goals'])
    want_home = side is Side.FOR
    return [g for g in result['goals'] if (g['team'] == 'home') == want_home]


def trace_match(seed: int, opponent: str, duration: float, side: Side,
                offsets: tuple[float, ...] = OFFSETS_S) -> str:
    rec = Recorder()
    result = play(match_config(seed, opponent, duration), opponent=opponent, observer=rec)
    out = [f'{opponent} seed {seed}: {result["score"][0]}:{result["score"][1]}']
    for g in goals_of(result, side):
        touch = last_touch(rec.frames, g['time'])
        who = f'{touch[0]} touched it last, {g["time"] - touch[1]:.1f} s before' if touch else ''
        out.append(f' goal {"for" if g["team"] == "home" else "against"} at {g["time"]:.1f} s'
                   f'  {who}')
        for before in offsets:
            f = frame_before(rec.frames, g['time'] - before)
            if f is not None:
                out.append(describe(f, before))
    return '\n'.join(out)


def seed_range(spec: str) -> list[int]:
    """'3' or '1-10' or '1,4,7-9'."""
    seeds: list[int] = []
    for part in (p.strip() for p in spec.split(',') if p.strip()):
        lo, _, hi = part.partition('-')
        a, b = int(lo), int(hi or lo)
        if b < a:
            raise ValueError(f'{part}: empty range')
        seeds.extend(range(a, b + 1))
    if not seeds:
        raise ValueError('no seed given')
    return seeds


def trace_parser(doc: str, opponent: str) -> argparse.ArgumentParser:
    """The options every trace tool takes: opponents, seeds, duration, constants."""
    p = argparse.ArgumentParser(description=doc.split('\n\n')[0])
    p.add_argument('--opponent', default=opponent,
                   help='comma-separated: policy names, panel, release:DIR')
    p.add_argument('--seeds', default='1-10', help="e.g. '1-10' or '3,5,8'")
    p.add_argument('--duration', type=float, default=120.0)
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override a soccer_strategy.constants value')
    return p


def parse_trace(p: argparse.ArgumentParser,
                argv: list[str] | None) -> tuple[argparse.Namespace, list[str], list[int]]:
    """The arguments, the opponents and the seeds (a usage error for bad ones); the
    constants set."""
    a = p.parse_args(argv)
    try:
        opponents = opponent_list(a.opponent)
        seeds = seed_range(a.seeds)
        set_constants(a.set)
    except ValueError as e:
        p.error(str(e))
    return a, opponents, seeds


def main(argv: list[str] | None = None) -> int:
    p = trace_parser(__doc__, 'keeper_pushers')
    p.add_argument('--side', choices=[s.value for s in Side], default=Side.AGAINST.value)
    a, opponents, seeds = parse_trace(p, argv)
    for opp in opponents:
        for seed in seeds:
            print(trace_match(seed, opp, a.duration, Side(a.side)), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
