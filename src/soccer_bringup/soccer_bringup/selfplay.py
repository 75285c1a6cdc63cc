"""Self-play for tuning the strategy: SimWorld + Planner + Strategy in one loop, no ROS.

Every 40 ms of simulated time (25 Hz, the camera rate) the strategy gets the simulator's ground
truth and the paths planned for the goals it asked for on the previous image (one image of
planner latency, as in the running stack). Its commands reach the robots through a model of
the radio (`--link`):
- `rf` (default): the RF bridge's own scheduler core (`soccer_rf_bridge.scheduler`) on its
  tick in simulated time, with the bridge's settings in `soccer-match` and its `frame_format`
  (`--frame-format`), and each triple reaching its robot when its last byte is on the air, as
  in the lockstep runner (thesis frames: three robots share 40 frames a second, so a robot's
  command is 25 to 100 ms old when it runs; packets: docs/rf_bridge.md);
- `frames`: every robot gets every command `--latency-frames` images later (a simpler
  model).
Vision errors are left out: this tunes the strategy, the full-stack table comes from
`soccer-tournament` / `soccer-match`.

Opponents (`--opponent`, comma-separated): any simulator policy name (`idle`, `chasers`, the
panel of soccer_sim.panel, `module:Class`), `panel` for the whole panel, `both` for idle and
chasers, and `release:DIR`: the strategy of another checkout (e.g. the last release) as the
yellow team, through its own radio model (soccer_bringup.release).

    .venv/bin/soccer-selfplay --opponent panel --matches 20 --duration 120 --jobs 2
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter, deque
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from enum import StrEnum
from pathlib import Path

from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_msgs_py.types import WorldSnapshot
from soccer_planner.automaton import Planner
from soccer_rf_bridge.node import DEFAULT_FORMAT, DEFAULT_TICK
from soccer_rf_bridge.scheduler import LinkScheduler, default_lead
from soccer_sim.policies import load_policy
from soccer_sim.world import SimConfig, SimWorld
from soccer_strategy import constants
from soccer_strategy.strategy import Strategy, StrategyOutput

from .config import BRIDGE_MAX_AGE_S, MatchConfig
from .release import COMMANDED, PREFIX, ReleaseWorker, mirrored
from .stuck import StuckMeter

# The full stack's image-to-air latency is about 75 ms at the median (soccer-match's summary,
# 320x240, one machine): commands reach the robots two images after the image they answer.
LATENCY_FRAMES = 2
PANEL = ('chasers', 'chasers_fast', 'chasers_defender', 'keeper_pushers', 'all_chase')
ALIASES = {'both': ('idle', 'chasers'), 'panel': PANEL}

Deliver = Callable[[int, int, int], None]
Observer = Callable[[WorldSnapshot, StrategyOutput | None], None]   # None: no strategy ran


class Link(StrEnum):
    """How commands reach the robots (see the module's docstring)."""
    RF = 'rf'
    FRAMES = 'frames'


class RfLink:
    """The radio as soccer-match has it: the bridge's scheduler on its tick, triples landing
    at the robots when their last byte is sent. `yellow` (robot, way, power) gives the yellow
    team a link of its own, with its own scheduler (as two teams on two radios)."""

    def __init__(self, world: SimWorld, yellow: Deliver | None = None,
                 frame_format: str = DEFAULT_FORMAT.value) -> None:
        self.w = world
        self.yellow = yellow
        # The bridge node's settings for this format: its tick and how early a write may go.
        fmt = rf.FrameFormat(frame_format)
        tick = DEFAULT_TICK[fmt]

        def make() -> LinkScheduler:
            return LinkScheduler(max_age=BRIDGE_MAX_AGE_S, lead=default_lead(fmt, tick),
                                 frame_format=fmt, tick=tick)
        self.sched = make()
        self.yellow_sched = make() if yellow is not None else None
        self.frame_ns = int(round(tick * 1e9))   # the scheduler's tick
        self.next_tick = 0
        self.landing: list[tuple[int, int, int, int, int]] = []   # (ns, team, robot, way, power)

    def command(self, robot: int, way: int, power: int, team: int = 0) -> None:
        """A command for robot `robot` of ours (team 0) or of the yellow team (1)."""
        sched = self.sched if team == 0 else self.yellow_sched
        assert sched is not None, 'no yellow link'
        sched.command(robot, (way, power), self.w.time)

    def advance(self, dt: float) -> None:
        """Steps the world dt seconds, ticking the schedulers and landing frames on time."""
        end = self.w.time_ns + int(round(dt * 1e9))
        while True:
            t_next = min([self.next_tick, end] + [f[0] for f in self.landing])
            self.w.advance_to_ns(t_next)
            for f in sorted(f for f in self.landing if f[0] <= t_next):
                self.landing.remove(f)
                deliver = self.w.receive_frame if f[1] == 0 else self.yellow
                assert deliver is not None
                deliver(f[2], f[3], f[4])
            if t_next == self.next_tick:
                scheds = [self.sched] + ([self.yellow_sched] if self.yellow_sched else [])
                for team, sched in enumerate(scheds):
                    for sent in sched.poll(t_next / 1e9):
                        # a triple lands when its own last byte is on the air
                        end_ns = int(round(sent.end * 1e9))
                        self.landing.append((end_ns, team, sent.robot, sent.way, sent.power))
                self.next_tick += self.frame_ns
            if t_next >= end:
                break


def play(cfg: MatchConfig, keeper_id: int = 0, trace: Counter | None = None,
         latency_frames: int = LATENCY_FRAMES, link: Link = Link.RF,
         config: dict | None = None, frame_format: str = DEFAULT_FORMAT.value,
         opponent: str | None = None, observer: Observer | None = None,
         home: str = '') -> dict:
    """One match of cfg's seed, opponent and duration (the rest of MatchConfig is the ROS
    stack's); returns score, goals, the time of the first home goal and the time the ball was
    stuck. `config`: SimConfig fields. `release:DIR` as the opponent: that checkout's strategy
    plays yellow (soccer_bringup.release); MatchConfig does not take that name, so it comes as
    `opponent`, which overrides cfg's. `observer(world, output)` sees every image's ground
    truth and the strategy's answer to it (soccer_bringup.goal_trace). `home`: a policy name
    that plays blue in place of our strategy (a reference match between scripted teams; the
    observer then gets None for the answer)."""
    seed, duration = cfg.seed, cfg.duration
    opponent = opponent or cfg.opponent
    release = opponent.startswith(PREFIX)
    if release and Link(link) != Link.RF:
        raise ValueError('a release opponent plays through the rf link')
    if release and home:
        raise ValueError('a release opponent plays against our strategy, not a home policy')
    w = SimWorld(SimConfig(seed=seed, opponent=COMMANDED if release else opponent,
                           home_policy=home, **(config or {})))
    if home:
        return _scripted(w, seed, opponent, duration, observer)
    worker = ReleaseWorker(opponent[len(PREFIX):]) if release else None
    try:
        return _play(w, worker, seed, opponent, duration, keeper_id, trace, latency_frames, link,
                     frame_format, observer)
    finally:
        if worker is not None:
            worker.close()


def _play(w: SimWorld, worker: ReleaseWorker | None, seed: int, opponent: str, duration: float,
          keeper_id: int, trace: Counter | None, latency_frames: int, link: Link,
          frame_format: str, observer: Observer | None) -> dict:
    planner = Planner()
    strategy = Strategy(keeper_id=keeper_id)
    paths: dict[int, list[tuple[float, float]]] = {}
    in_flight: deque = deque()
    yellow = None
    if worker is not None:
        team = w.opponent_policy
        yellow = lambda r, way, p: team.receive_frame(r, way, p, w.time_ns)  # noqa: E731
    radio = RfLink(w, yellow, frame_format) if Link(link) == Link.RF else None
    stuck = StuckMeter()
    while w.time < duration - 1e-9:
        world = w.ground_truth()
        stuck.add(w.time, world.ball.x, world.ball.y)
        out = strategy.update(world, paths, w.time)
        if observer is not None:
            observer(world, out)
        if radio is not None:
            for i, cmd in out.commands.items():
                radio.command(i, cmd.way, cmd.power)
            if worker is not None:
                poses = [(p.x, p.y, p.theta) for p in w.opponent_poses()]
                for i, (way, power) in worker.commands(mirrored(world, poses)).items():
                    radio.command(i, way, power, team=1)
        else:
            in_flight.append(out.commands)
            if len(in_flight) > latency_frames:
                for i, cmd in in_flight.popleft().items():
                    w.receive_frame(i, cmd.way, cmd.power)
        # The planner answers this image's goals; the strategy sees the paths next image.
        paths = planner.paths(world, out.goals)
        if trace is not None:
            for rs in out.status.robots.values():
                trace[(rs.role, rs.behaviour)] += 1
            if strategy.tracker.ball_tracker is not None and out.status.ball_region is not None:
                trace[('ball region', str(out.status.ball_region))] += 3
        if radio is not None:
            radio.advance(FRAME_PERIOD_S)
        else:
            w.step(FRAME_PERIOD_S)
    return _result(w, seed, opponent, duration, stuck) | {'strategy_score': list(strategy.score)}


def _scripted(w: SimWorld, seed: int, opponent: str, duration: float,
              observer: Observer | None = None) -> dict:
    """A match of two policies: nothing but the world, imaged (and metered) at the camera
    rate."""
    stuck = StuckMeter()
    while w.time < duration - 1e-9:
        x, y = w.ball_position
        stuck.add(w.time, x, y)
        if observer is not None:
            observer(w.ground_truth(), None)
        w.step(FRAME_PERIOD_S)
    return _result(w, seed, opponent, duration, stuck)


def _result(w: SimWorld, seed: int, opponent: str, duration: float, stuck: StuckMeter) -> dict:
    home_goals = [g['time'] for g in w.goals if g['team'] == 'home']
    return {'seed': seed, 'opponent': opponent, 'score': list(w.score), 'goals': list(w.goals),
            'first_home_goal': home_goals[0] if home_goals else None,
            'free_balls': len(w.free_balls),
            'free_ball_times': [fb['time'] for fb in w.free_balls],
            'stuck_s': round(stuck.finish(), 3), 'duration': duration}


def check_home(home: str, opponents: list[str]) -> None:
    """A ValueError unless `home` is '' or a policy that can play these opponents."""
    if not home:
        return
    load_policy(home)
    if any(o.startswith(PREFIX) for o in opponents):
        raise ValueError('--home plays policies only: a release plays against our strategy')


def opponent_list(spec: str) -> list[str]:
    """Comma-separated names and aliases, each checked (a release needs its checkout)."""
    out: list[str] = []
    for name in (s.strip() for s in spec.split(',') if s.strip()):
        for n in ALIASES.get(name, (name,)):
            if n.startswith(PREFIX):
                if not (Path(n[len(PREFIX):]).expanduser() / '.venv' / 'bin' / 'python').exists():
                    raise ValueError(f'{n}: no .venv/bin/python in that checkout')
            else:
                load_policy(n)
            out.append(n)
    if not out:
        raise ValueError('no opponent given')
    return out


def set_constants(pairs: list[str]) -> None:
    """`NAME=VALUE` overrides of soccer_strategy.constants (for tuning sweeps)."""
    for pair in pairs:
        name, _, value = pair.partition('=')
        if not hasattr(constants, name):
            raise ValueError(f'soccer_strategy.constants has no {name}')
        old = getattr(constants, name)
        setattr(constants, name, type(old)(json.loads(value)))


def match_config(seed: int, opponent: str, duration: float) -> MatchConfig:
    """The MatchConfig for `play` with any opponent name (a release goes as `opponent`)."""
    return MatchConfig(seed=seed, opponent='idle' if opponent.startswith(PREFIX) else opponent,
                       duration=duration)


def _run(job: tuple) -> dict:
    sets, seed, opp, duration, keeper_id, with_trace, latency_frames, link, fmt, home = job
    set_constants(sets)
    trace: Counter | None = Counter() if with_trace else None
    t0 = time.perf_counter()
    r = play(match_config(seed, opp, duration), keeper_id, trace, latency_frames, Link(link),
             frame_format=fmt, opponent=opp, home=home)
    r['wall_s'] = time.perf_counter() - t0
    r['trace'] = dict(trace) if trace is not None else None
    return r


def summary(results: list[dict]) -> dict:
    """Goals for and against, wins, draws, losses and the stuck-ball share of play time."""
    gf, ga = sum(r['score'][0] for r in results), sum(r['score'][1] for r in results)
    wins = sum(r['score'][0] > r['score'][1] for r in results)
    losses = sum(r['score'][0] < r['score'][1] for r in results)
    play_time = sum(r['duration'] for r in results)
    return {'for': gf, 'against': ga, 'w': wins, 'd': len(results) - wins - losses,
            'l': losses, 'stuck_share': sum(r['stuck_s'] for r in results) / max(play_time, 1e-9)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--opponent', '--opponents', default='both',
                   help='comma-separated: policy names, panel, both, release:DIR')
    p.add_argument('--matches', type=int, default=10)
    p.add_argument('--duration', type=float, default=120.0, help='simulated seconds per match')
    p.add_argument('--seed', type=int, default=1, help='first seed; match k uses seed + k')
    p.add_argument('--keeper-id', type=int, default=0)
    p.add_argument('--latency-frames', type=int, default=LATENCY_FRAMES,
                   help='with --link frames: images between a snapshot and its commands '
                        'reaching the robots')
    p.add_argument('--link', choices=[k.value for k in Link], default=Link.RF.value,
                   help='radio model: the RF bridge scheduler at 2400 baud (rf) or a fixed '
                        'delay (frames)')
    p.add_argument('--jobs', type=int, default=1, help='matches played at once (processes)')
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override a soccer_strategy.constants value (tuning)')
    p.add_argument('--frame-format', choices=[f.value for f in rf.FrameFormat],
                   default=DEFAULT_FORMAT.value, help="with --link rf: the bridge's frame_format")
    p.add_argument('--json', help='write every match result here')
    p.add_argument('--trace', action='store_true', help='print how often each role/behaviour ran')
    p.add_argument('--home', default='', metavar='POLICY',
                   help='a simulator policy plays blue instead of our strategy, at the '
                        "opponents' speed: the reference of two scripted teams (e.g. a panel "
                        "policy against itself, an even match)")
    a = p.parse_args(argv)
    try:
        opponents = opponent_list(a.opponent)
        set_constants(a.set)
        check_home(a.home, opponents)
        if a.home and a.trace:
            raise ValueError('--trace counts our roles: there are none with --home')
    except ValueError as e:
        p.error(str(e))
    jobs = [(a.set, a.seed + k, opp, a.duration, a.keeper_id, a.trace, a.latency_frames, a.link,
             a.frame_format, a.home) for opp in opponents for k in range(a.matches)]
    width = max(8, *(len(o) for o in opponents))
    print(f'{"opponent":<{width}} {"seed":>4} {"for":>4} {"against":>7} {"first goal (s)":>14} '
          f'{"stuck %":>7} {"wall (s)":>8}')
    results: list[dict] = []
    with ProcessPoolExecutor(max_workers=a.jobs) if a.jobs > 1 else Serial() as ex:
        for r in ex.map(_run, jobs):
            results.append(r)
            fg = '-' if r['first_home_goal'] is None else f'{r["first_home_goal"]:.1f}'
            print(f'{r["opponent"]:<{width}} {r["seed"]:>4} {r["score"][0]:>4} '
                  f'{r["score"][1]:>7} {fg:>14} {100 * r["stuck_s"] / r["duration"]:>7.1f} '
                  f'{r["wall_s"]:>8.1f}', flush=True)
    print()
    print(f'{"opponent":<{width}} {"for:against":>11} {"W-D-L":>8} {"stuck %":>7}')
    for opp in opponents:
        mine = [r for r in results if r['opponent'] == opp]
        s = summary(mine)
        print(f'{opp:<{width}} {s["for"]:>5}:{s["against"]:<5} '
              f'{s["w"]:>2}-{s["d"]}-{s["l"]:<3} {100 * s["stuck_share"]:>7.1f}')
        if a.trace:
            trace: Counter = Counter()
            for r in mine:
                trace.update(r['trace'])
            total = sum(trace.values())
            for (role, beh), n in trace.most_common(15):
                print(f'    {role:<11} {beh:<20} {100.0 * n / total:5.1f} %')
    if a.json:
        for r in results:
            r.pop('trace', None)
        Path(a.json).write_text(json.dumps(results, indent=1))
    return 0


class Serial:
    """ProcessPoolExecutor's map, in this process (--jobs 1)."""

    def __enter__(self) -> Serial:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def map(self, fn: Callable, items: list) -> map:
        return map(fn, items)


if __name__ == '__main__':
    sys.exit(main())
