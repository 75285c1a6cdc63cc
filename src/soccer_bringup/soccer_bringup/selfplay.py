"""Self-play for tuning the strategy: SimWorld + Planner + Strategy in one loop, no ROS.

Every 40 ms of simulated time (25 Hz, the camera rate) the strategy gets the simulator's ground
truth and the paths planned for the goals it asked for on the previous image (one image of
planner latency, as in the running stack). Its commands reach the robots through a model of
the radio (`--link`):
- `rf` (default): the RF bridge's own scheduler core (`soccer_rf_bridge.scheduler`) on a
  25 ms tick in simulated time, with the bridge's settings in `soccer-match`, and each frame
  reaching its robot when its last byte is on the air (6 bytes at 2400 baud, 25 ms after its
  first), as in the lockstep runner: three robots share 40 frames a second, so a robot's
  command is 25 to 100 ms old when it runs;
- `frames`: every robot gets every command `--latency-frames` images later (a simpler
  model).
Vision errors are left out: this tunes the strategy, the full-stack table comes from
`soccer-tournament` / `soccer-match`.

    .venv/bin/soccer-selfplay --opponent both --matches 10 --duration 120
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter, deque
from enum import StrEnum
from pathlib import Path

from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_planner.automaton import Planner
from soccer_rf_bridge.scheduler import LinkScheduler
from soccer_sim.world import OPPONENT_POLICIES, SimConfig, SimWorld
from soccer_strategy.strategy import Strategy

from .config import BRIDGE_MAX_AGE_S, MatchConfig

# The full stack's image-to-air latency is about 75 ms at the median (soccer-match's summary,
# 320x240, one machine): commands reach the robots two images after the image they answer.
LATENCY_FRAMES = 2


class Link(StrEnum):
    """How commands reach the robots (see the module's docstring)."""
    RF = 'rf'
    FRAMES = 'frames'


class RfLink:
    """The radio as soccer-match has it: the bridge's scheduler on its 25 ms tick, frames landing
    at the robots when their last byte is sent."""

    def __init__(self, world: SimWorld) -> None:
        self.w = world
        # The bridge node's settings: its tick is one frame, a frame may go half a tick early.
        self.sched = LinkScheduler(max_age=BRIDGE_MAX_AGE_S, lead=rf.FRAME_TIME_S / 2.0)
        self.frame_ns = int(round(rf.FRAME_TIME_S * 1e9))   # a frame on the wire, and a tick
        self.next_tick = 0
        self.landing: list[tuple[int, int, int, int]] = []   # (time_ns, robot, way, power)

    def command(self, robot: int, way: int, power: int) -> None:
        self.sched.command(robot, (way, power), self.w.time)

    def advance(self, dt: float) -> None:
        """Steps the world dt seconds, ticking the scheduler and landing frames on time."""
        end = self.w.time_ns + int(round(dt * 1e9))
        while True:
            t_next = min([self.next_tick, end] + [f[0] for f in self.landing])
            self.w.advance_to_ns(t_next)
            for f in sorted(f for f in self.landing if f[0] <= t_next):
                self.landing.remove(f)
                self.w.receive_frame(f[1], f[2], f[3])
            if t_next == self.next_tick:
                for sent in self.sched.poll(t_next / 1e9):
                    start_ns = int(round(sent.start * 1e9))
                    self.landing.append((start_ns + self.frame_ns, sent.robot, sent.way,
                                         sent.power))
                self.next_tick += self.frame_ns
            if t_next >= end:
                break


def play(cfg: MatchConfig, keeper_id: int = 0, trace: Counter | None = None,
         latency_frames: int = LATENCY_FRAMES, link: Link = Link.RF,
         config: dict | None = None) -> dict:
    """One match of cfg's seed, opponent and duration (the rest of MatchConfig is the ROS
    stack's); returns score, goals and the time of the first home goal. `config`: SimConfig
    fields."""
    seed, duration = cfg.seed, cfg.duration
    w = SimWorld(SimConfig(seed=seed, opponent=cfg.opponent, **(config or {})))
    planner = Planner()
    strategy = Strategy(keeper_id=keeper_id)
    paths: dict[int, list[tuple[float, float]]] = {}
    in_flight: deque = deque()
    radio = RfLink(w) if Link(link) == Link.RF else None
    while w.time < duration - 1e-9:
        world = w.ground_truth()
        out = strategy.update(world, paths, w.time)
        if radio is not None:
            for i, cmd in out.commands.items():
                radio.command(i, cmd.way, cmd.power)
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
    home_goals = [g['time'] for g in w.goals if g['team'] == 'home']
    return {'seed': seed, 'opponent': cfg.opponent, 'score': list(w.score), 'goals': list(w.goals),
            'first_home_goal': home_goals[0] if home_goals else None,
            'strategy_score': list(strategy.score), 'free_balls': len(w.free_balls)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--opponent', choices=(*OPPONENT_POLICIES, 'both'), default='both')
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
    p.add_argument('--json', help='write every match result here')
    p.add_argument('--trace', action='store_true', help='print how often each role/behaviour ran')
    a = p.parse_args(argv)
    opponents = OPPONENT_POLICIES if a.opponent == 'both' else (a.opponent,)
    results = []
    print(f'{"opponent":<8} {"seed":>4} {"for":>4} {"against":>7} {"first goal (s)":>14} '
          f'{"wall (s)":>8}')
    for opp in opponents:
        trace: Counter | None = Counter() if a.trace else None
        for k in range(a.matches):
            t0 = time.perf_counter()
            cfg = MatchConfig(seed=a.seed + k, opponent=opp, duration=a.duration)
            r = play(cfg, a.keeper_id, trace, a.latency_frames, Link(a.link))
            r['wall_s'] = time.perf_counter() - t0
            results.append(r)
            fg = '-' if r['first_home_goal'] is None else f'{r["first_home_goal"]:.1f}'
            print(f'{opp:<8} {r["seed"]:>4} {r["score"][0]:>4} {r["score"][1]:>7} {fg:>14} '
                  f'{r["wall_s"]:>8.1f}', flush=True)
        mine = [r for r in results if r['opponent'] == opp]
        gf, ga = sum(r['score'][0] for r in mine), sum(r['score'][1] for r in mine)
        firsts = [r['first_home_goal'] for r in mine if r['first_home_goal'] is not None]
        fg = (f'{max(firsts):.1f}' if len(firsts) == len(mine)
              else f'{len(mine) - len(firsts)} without')
        print(f'{opp:<8} {"all":>4} {gf:>4} {ga:>7}   latest first goal: {fg}')
        if trace:
            total = sum(trace.values())
            for (role, beh), n in trace.most_common(15):
                print(f'    {role:<11} {beh:<20} {100.0 * n / total:5.1f} %')
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
