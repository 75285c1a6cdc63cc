"""`soccer-tournament`: N seeded matches against each opponent, in parallel.

Each match is a lockstep in-process run (`soccer_bringup.lockstep`) in its own worker process on
its own ROS domain, so matches neither see nor slow each other's messages. Shows a progress
bar, then a table of goals for and against, wins, draws and losses per opponent.

An opponent is a simulator policy, `stack` (a second copy of this stack as yellow: a second set
of runner nodes) or `stack:DIR` (another checkout's stack, as processes). `--swap-sides` plays
the first half of each opponent's seeds with this stack as blue and the second half as yellow,
and prints the colour table: who won by colour, the symmetry check of issue 15.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path
from typing import Any

from soccer_msgs_py.types import Team

from .config import MatchConfig, claim_domains, parse_resolution
from .goal_ratio import format_ratio
from .standings import colour_table, format_colour_table
from .teams import Opponent, OpponentKind

PROG = 'soccer-tournament'
_worker_domain: int | None = None


def _init_worker(domains: Any) -> None:
    global _worker_domain
    _worker_domain = domains.get()


def _play(job: dict) -> dict:
    from .lockstep import run_match
    cfg = MatchConfig(duration=job['duration'], seed=job['seed'], opponent=job['opponent'],
                      home_team=Team(job.get('home_team', Team.BLUE)), width=job['width'],
                      height=job['height'], domain=_worker_domain, profile=False,
                      log_level='warn')
    t0 = time.monotonic()
    try:
        s = run_match(cfg).to_dict()
        s['error'] = None
    except Exception as e:  # one broken match must not end the tournament
        s = {'score': [0, 0], 'goals': [], 'error': f'{type(e).__name__}: {e}'}
    s.update(seed=job['seed'], opponent=job['opponent'], wall_time=time.monotonic() - t0,
             home_team=str(job.get('home_team', Team.BLUE)))
    return s


def table(results: list[dict], opponents: list[str]) -> list[dict]:
    """One row per opponent policy: matches, goals for/against, wins, draws, losses, free balls
    and the stuck-ball share of the time played (issue 16's measure)."""
    rows = []
    for opp in opponents:
        rs = [r for r in results if r['opponent'] == opp and not r.get('error')]
        gf = sum(r['score'][0] for r in rs)
        ga = sum(r['score'][1] for r in rs)
        rows.append({'opponent': opp, 'matches': len(rs), 'goals_for': gf, 'goals_against': ga,
                     'wins': sum(r['score'][0] > r['score'][1] for r in rs),
                     'draws': sum(r['score'][0] == r['score'][1] for r in rs),
                     'losses': sum(r['score'][0] < r['score'][1] for r in rs),
                     'free_balls': sum(_free_balls(r) for r in rs),
                     'stuck_share': _stuck_share(rs),
                     'errors': sum(1 for r in results if r['opponent'] == opp and r.get('error'))})
    return rows


def _free_balls(r: dict) -> int:
    """A match's free balls: the tournament lists them, self-play counts them."""
    f = r.get('free_balls') or ()
    return f if isinstance(f, int) else len(f)


def _stuck_share(results: list[dict]) -> float | None:
    timed = [r for r in results if r.get('stuck_s') is not None and r.get('duration')]
    if not timed:
        return None
    return sum(r['stuck_s'] for r in timed) / sum(r['duration'] for r in timed)


def format_table(rows: list[dict]) -> str:
    wo = max([10, *(len(r['opponent']) for r in rows)])
    head = (f"{'opponent':<{wo}} {'matches':>7} {'for':>5} {'against':>7} {'wins':>5} "
            f"{'draws':>5} {'losses':>6} {'free balls':>10} {'stuck %':>7} "
            f"{'for:against (95 %)':>19}")
    lines = [head, '-' * len(head)]
    for r in rows:
        lines.append(f"{r['opponent']:<{wo}} {r['matches']:>7} {r['goals_for']:>5} "
                     f"{r['goals_against']:>7} {r['wins']:>5} {r['draws']:>5} {r['losses']:>6} "
                     f"{r['free_balls']:>10} "
                     + (f"{100 * r['stuck_share']:>7.1f}" if r.get('stuck_share') is not None
                        else f"{'-':>7}")
                     + f" {format_ratio(r['goals_for'], r['goals_against']):>19}"
                     + (f"   ({r['errors']} failed)" if r['errors'] else ''))
    return '\n'.join(lines)


def progress_bar(done: int, total: int, results: list[dict], width: int = 30) -> str:
    filled = int(width * done / total) if total else width
    by_opp: dict[str, list[int]] = {}
    for r in results:
        gf_ga = by_opp.setdefault(r['opponent'], [0, 0])
        gf_ga[0] += r['score'][0]
        gf_ga[1] += r['score'][1]
    goals = '  '.join(f'vs {k} {v[0]}:{v[1]}' for k, v in by_opp.items())
    return f"[{'#' * filled}{'.' * (width - filled)}] {done}/{total} matches  {goals}"


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split('\n\n')[0])
    p.add_argument('--matches', type=int, default=5, help='matches per opponent policy')
    p.add_argument('--duration', type=float, default=120.0, help='simulated seconds per match')
    p.add_argument('--opponents', default='idle,chasers',
                   help="comma-separated opponents: simulator policies, 'stack', 'stack:DIR'")
    p.add_argument('--opponent', metavar='NAME',
                   help='one opponent (instead of --opponents), e.g. stack or stack:DIR')
    p.add_argument('--swap-sides', action='store_true',
                   help='this stack plays blue for the first half of the seeds and yellow for '
                        'the second (opponents that are stacks); prints the colour table')
    p.add_argument('--seed', type=int, default=1, help='first seed (match k has seed+k)')
    p.add_argument('--resolution', default='320x240')
    p.add_argument('--jobs', type=int, default=os.cpu_count() or 1, help='parallel matches')
    p.add_argument('--json', metavar='FILE', help='write every match summary and the table')
    a = p.parse_args(argv)
    try:
        w, h = parse_resolution(a.resolution)
    except ValueError as e:
        p.error(str(e))
    names = [a.opponent] if a.opponent else a.opponents.split(',')
    opponents = [o.strip() for o in names if o.strip()]
    if a.matches < 1 or a.jobs < 1:
        p.error('--matches and --jobs must be >= 1')
    for o in opponents:
        try:
            rival = Opponent.parse(o)
        except ValueError as e:
            p.error(f'--opponent {o}: {e}')
        if rival.kind == OpponentKind.RADIO:
            p.error('radio: the lockstep runner cannot wait for a team it does not run '
                    '(play it with soccer-match --opponent radio)')
        if a.swap_sides and not rival.is_stack:
            p.error(f"--swap-sides: {o} is not a stack (the simulator's policies play yellow)")

    def side(k: int) -> str:
        """Blue for the first half of the seeds, yellow for the second (--swap-sides)."""
        return (Team.YELLOW if a.swap_sides and k >= a.matches // 2 else Team.BLUE).value
    jobs = [{'opponent': o, 'seed': a.seed + k, 'duration': a.duration, 'width': w, 'height': h,
             'home_team': side(k)}
            for o in opponents for k in range(a.matches)]
    if a.swap_sides:
        # Played alternately from both halves, so that a tournament cut short still has both
        # sides (the seeds stay: the first half blue, the second yellow).
        half = (a.matches + 1) // 2
        order = [k for pair in zip(range(half), range(half, 2 * half)) for k in pair]
        order = [k for k in order if k < a.matches]
        jobs = [j for o in opponents for k in order
                for j in jobs if j['opponent'] == o and j['seed'] == a.seed + k]
    n_workers = min(a.jobs, len(jobs))
    ctx = mp.get_context('spawn')  # a fresh interpreter per worker: no inherited DDS state
    domains = ctx.Queue()
    free = claim_domains(n_workers, 100, 229)    # held until this run ends
    if len(free) < n_workers:
        print(f'{PROG}: not enough free ROS domains', file=sys.stderr)
        sys.exit(2)
    for d in free:
        domains.put(d)
    results: list[dict] = []
    tty = sys.stderr.isatty()
    t0 = time.monotonic()
    print(progress_bar(0, len(jobs), results), file=sys.stderr, end='\r' if tty else '\n',
          flush=True)
    try:
        with ctx.Pool(n_workers, initializer=_init_worker, initargs=(domains,)) as pool:
            for r in pool.imap_unordered(_play, jobs):
                results.append(r)
                if a.json:   # after every match: a run cut short keeps what it played
                    Path(a.json).write_text(json.dumps({'matches': results}, indent=2) + '\n')
                print(progress_bar(len(results), len(jobs), results), file=sys.stderr,
                      end='\r' if tty else '\n', flush=True)
    except KeyboardInterrupt:
        print(f'\n{PROG}: interrupted after {len(results)} matches', file=sys.stderr)
    if tty:
        print(file=sys.stderr)
    rows = table(results, opponents)
    for r in sorted(results, key=lambda r: (r['opponent'], r['seed'])):
        if r.get('error'):
            print(f"{PROG}: {r['opponent']} seed {r['seed']} failed: {r['error']}", file=sys.stderr)
    print(f'{len(results)} matches of {a.duration:.0f} s simulated, {a.resolution}, '
          f'{time.monotonic() - t0:.0f} s wall on {n_workers} workers')
    print(format_table(rows))
    out: dict[str, Any] = {'table': rows}
    stacks = [o for o in opponents if Opponent.parse(o, check=False).is_stack]
    for o in stacks:
        colours = colour_table([r for r in results if r['opponent'] == o])
        out.setdefault('colours', {})[o] = colours
        print(f'\nby colour against {o}:')
        print(format_colour_table(colours))
    if a.json:
        out['matches'] = results
        Path(a.json).write_text(json.dumps(out, indent=2) + '\n')
    sys.exit(1 if any(r.get('error') for r in results) or len(results) < len(jobs) else 0)


if __name__ == '__main__':
    main()
