"""Where the ball gets stuck and who holds it there: every stuck episode of self-play matches.

Plays seeded self-play matches (soccer_bringup.selfplay, ground truth, the radio model), finds
the stuck episodes as the match figures count them (soccer_bringup.stuck: within 5 cm of one
spot for 2 s or more) and sorts their time by the place (a corner, an end or side wall, the
open field) and by who touched the ball during it (both teams, ours only, theirs only,
nobody). It also says how much of it ended in the referee's free ball and what our touching
robots were doing. This is how the stuck-ball share's causes in docs/strategy.md are found.

    .venv/bin/soccer-stuck-trace --opponent panel --seeds 1-10
    .venv/bin/soccer-stuck-trace --home chasers_fast --opponent panel --seeds 1-10

With `--home POLICY` a policy plays blue in place of our strategy (soccer-selfplay's
reference match of two scripted teams): "ours" is then that policy's team.
"""
from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from enum import StrEnum

from soccer_msgs_py.geometry import FIELD

from .goal_trace import TOUCH, Frame, Recorder, count_upto, parse_trace, trace_parser
from .selfplay import Serial, check_home, match_config, play, set_constants
from .stuck import StuckMeter

WALL_ZONE = 0.10      # m: a ball centre this near a wall is "at" it (a robot's width)
CORNER_ZONE = 0.20    # m from both walls: in the corner
CONTACT_SHARE = 0.3   # a team touching the ball in this share of an episode's images holds it
FREE_BALL_SLACK = 0.1  # s between an episode's end and the free ball that ended it
# An episode whose ball moved this far from its first image to its last is a creep (a shove
# won too slowly for the meter's 5 cm in 2 s), not a ball held still.
CREEP_MOVED = 0.03


class Zone(StrEnum):
    """Where an episode's ball lies (x > 0 is their half)."""
    THEIR_CORNER = 'their corner'
    THEIR_END = 'their end wall'
    SIDE_WALL = 'side wall'
    OPEN = 'open field'
    OUR_END = 'our end wall'
    OUR_CORNER = 'our corner'


class Contact(StrEnum):
    """Who touched the ball during an episode."""
    BOTH = 'both'
    OURS = 'ours'
    THEIRS = 'theirs'
    NOBODY = 'nobody'


def zone(x: float, y: float) -> Zone:
    end_gap = FIELD.half_length - abs(x)
    side_gap = FIELD.half_width - abs(y)
    if end_gap < CORNER_ZONE and side_gap < CORNER_ZONE:
        return Zone.THEIR_CORNER if x > 0 else Zone.OUR_CORNER
    if end_gap < WALL_ZONE:
        return Zone.THEIR_END if x > 0 else Zone.OUR_END
    if side_gap < WALL_ZONE:
        return Zone.SIDE_WALL
    return Zone.OPEN


def touching(frame: Frame) -> tuple[list[int], bool]:
    """(our robots touching the ball, whether one of theirs does)."""
    bx, by = frame.ball
    ours = [i for i, (x, y, _) in enumerate(frame.home) if math.hypot(x - bx, y - by) <= TOUCH]
    theirs = any(math.hypot(x - bx, y - by) <= TOUCH for x, y in frame.opponents)
    return ours, theirs


@dataclass(frozen=True)
class Episode:
    start: float
    end: float
    spot: tuple[float, float]
    zone: Zone
    contact: Contact
    free_ball: bool
    plays: Counter   # (role, behaviour) of our robots touching the ball, in images
    moved: float = 0.0   # m from the ball's first position to its last

    @property
    def creep(self) -> bool:
        return self.moved >= CREEP_MOVED

    @property
    def seconds(self) -> float:
        return self.end - self.start


def episodes(frames: list[Frame], free_ball_times: Sequence[float] = ()) -> list[Episode]:
    """The stuck episodes of one match's frames (time order)."""
    meter = StuckMeter()
    for f in frames:
        meter.add(f.time, *f.ball)
    meter.finish()
    out: list[Episode] = []
    for start, end in meter.spans:
        span = frames[count_upto(frames, start - 2e-9):count_upto(frames, end)]
        ours = theirs = 0
        plays: Counter = Counter()
        for f in span:
            home, opp = touching(f)
            ours += bool(home)
            theirs += opp
            plays.update(f.plays[i][1:] for i in home if i in f.plays)
        n = max(1, len(span))
        held = (ours / n >= CONTACT_SHARE, theirs / n >= CONTACT_SHARE)
        contact = {(True, True): Contact.BOTH, (True, False): Contact.OURS,
                   (False, True): Contact.THEIRS, (False, False): Contact.NOBODY}[held]
        spot = span[0].ball if span else (math.nan, math.nan)
        moved = math.dist(span[0].ball, span[-1].ball) if span else 0.0
        free = any(-FREE_BALL_SLACK <= t - end <= FREE_BALL_SLACK + 0.1 for t in free_ball_times)
        out.append(Episode(start, end, spot, zone(*spot), contact, free, plays, moved))
    return out


@dataclass
class Tally:
    """Stuck seconds of many matches of one opponent, by zone and contact."""
    play_s: float = 0.0
    matches: int = 0
    free_s: float = 0.0
    count: int = 0
    cells: dict[tuple[Zone, Contact], float] = field(default_factory=lambda: defaultdict(float))
    plays: Counter = field(default_factory=Counter)
    creep_s: float = 0.0
    creep_both_s: float = 0.0

    def add(self, duration: float, eps: list[Episode]) -> None:
        self.play_s += duration
        self.matches += 1
        for e in eps:
            self.cells[(e.zone, e.contact)] += e.seconds
            self.free_s += e.seconds if e.free_ball else 0.0
            self.count += 1
            self.plays.update(e.plays)
            if e.creep:
                self.creep_s += e.seconds
                self.creep_both_s += e.seconds if e.contact is Contact.BOTH else 0.0

    @property
    def stuck_s(self) -> float:
        return sum(self.cells.values())

    def table(self, name: str) -> str:
        """Shares of play time (%), zones as rows, contacts as columns."""
        pct = 100.0 / max(self.play_s, 1e-9)
        head = (f'{name}: {self.matches} matches, stuck {self.stuck_s * pct:.1f} % of play '
                f'({self.count} episodes; {self.free_s * pct:.1f} % in episodes ended by a '
                f'free ball)')
        lines = [head, f'  {"% of play":<16}' + ''.join(f'{c.value:>8}' for c in Contact)
                 + f'{"total":>8}']
        for z in Zone:
            row = [self.cells.get((z, c), 0.0) * pct for c in Contact]
            lines.append(f'  {z.value:<16}' + ''.join(f'{v:8.1f}' for v in row)
                         + f'{sum(row):8.1f}')
        lines.append(f'  creeping (the ball moved {100 * CREEP_MOVED:.0f} cm or more): '
                     f'{self.creep_s * pct:.1f} % of play, {self.creep_both_s * pct:.1f} % with '
                     f'both teams on it')
        total = sum(self.plays.values())
        if total:
            top = ', '.join(f'{r} / {b} {100 * n / total:.0f} %'
                            for (r, b), n in self.plays.most_common(5))
            lines.append(f'  our robots touching a stuck ball: {top}')
        return '\n'.join(lines)


def trace_match(seed: int, opponent: str, duration: float, sets: Sequence[str] = (),
                home: str = '') -> tuple[dict, list[Episode]]:
    """One match's result and stuck episodes; `home`: a policy in place of our strategy (then
    "ours" is that policy's team)."""
    set_constants(list(sets))    # again here: a worker process does not inherit them
    rec = Recorder()
    result = play(match_config(seed, opponent, duration), opponent=opponent, observer=rec,
                  home=home)
    return result, episodes(rec.frames, result.get('free_ball_times', ()))


def _trace_job(job: tuple) -> tuple[dict, list[Episode]]:
    return trace_match(*job)


def main(argv: list[str] | None = None) -> int:
    p = trace_parser(__doc__, 'panel')
    p.add_argument('--episodes', action='store_true', help='list every episode too')
    p.add_argument('--jobs', type=int, default=1, help='matches played at once (processes)')
    p.add_argument('--home', default='', metavar='POLICY',
                   help='a policy plays blue in place of our strategy (the reference)')
    a, opponents, seeds = parse_trace(p, argv)
    try:
        check_home(a.home, opponents)
    except ValueError as e:
        p.error(str(e))
    jobs = [(seed, opp, a.duration, a.set, a.home) for opp in opponents for seed in seeds]
    with ProcessPoolExecutor(max_workers=a.jobs) if a.jobs > 1 else Serial() as ex:
        traced = list(ex.map(_trace_job, jobs))
    for opp in opponents:
        tally = Tally()
        for (seed, o, *_), (_, eps) in zip(jobs, traced):
            if o != opp:
                continue
            tally.add(a.duration, eps)
            if a.episodes:
                for e in eps:
                    print(f'{opp} seed {seed} {e.start:6.1f}-{e.end:6.1f} s '
                          f'({e.spot[0]:+.2f}, {e.spot[1]:+.2f}) {e.zone.value}, '
                          f'{e.contact.value}, moved {100 * e.moved:.0f} cm'
                          f'{", free ball" if e.free_ball else ""}')
        print(tally.table(opp), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
