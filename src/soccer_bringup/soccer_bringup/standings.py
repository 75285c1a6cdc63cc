"""A tournament's tables from its match summaries. No rclpy.

Every summary's `score` is [home stack, opponent] and `home_team` the colour the home stack
played (blue unless the sides were swapped); `score_by_colour` is the simulator's own
{blue, yellow}. A colour bias (the same stack winning more often as one colour) is a bug in
the mirroring of one team's frame: `colour_table` shows it.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from soccer_msgs_py.types import Team

# The symmetry check (issue 15): neither colour may win more than this share of the decided
# matches when the same stack plays both sides.
MAX_COLOUR_SHARE = 0.60


def _ok(results: Sequence[dict]) -> list[dict]:
    return [r for r in results if not r.get('error')]


def home_team(r: dict) -> str:
    return str(r.get('home_team') or Team.BLUE.value)


def by_colour(r: dict) -> dict[str, int]:
    """{blue: goals, yellow: goals} of one match."""
    if r.get('score_by_colour'):
        return {k: int(v) for k, v in r['score_by_colour'].items()}
    home, opp = r['score']
    if home_team(r) == Team.YELLOW.value:
        return {Team.BLUE.value: opp, Team.YELLOW.value: home}
    return {Team.BLUE.value: home, Team.YELLOW.value: opp}


def row(label: dict[str, Any], rs: Sequence[dict], failed: int = 0) -> dict[str, Any]:
    """Matches, goals for/against (home stack), wins/draws/losses, free balls."""
    return {**label, 'matches': len(rs),
            'goals_for': sum(r['score'][0] for r in rs),
            'goals_against': sum(r['score'][1] for r in rs),
            'wins': sum(r['score'][0] > r['score'][1] for r in rs),
            'draws': sum(r['score'][0] == r['score'][1] for r in rs),
            'losses': sum(r['score'][0] < r['score'][1] for r in rs),
            'free_balls': sum(len(r.get('free_balls') or ()) for r in rs),
            'errors': failed}


def colour_table(results: Sequence[dict]) -> dict[str, Any]:
    """Per side of the home stack (blue, yellow) and in all: the home stack's results, and who
    won by colour; `biased` when one colour won more than MAX_COLOUR_SHARE of the decided
    matches."""
    ok = _ok(results)
    rows = []
    for team in Team:
        rs = [r for r in ok if home_team(r) == team.value]
        if not rs:
            continue
        x = row({'home_team': team.value}, rs,
                sum(1 for r in results if r.get('error') and home_team(r) == team.value))
        x.update(_colour_wins(rs))
        rows.append(x)
    total = _colour_wins(ok)
    decided = total['blue_wins'] + total['yellow_wins']
    share = max(total['blue_wins'], total['yellow_wins']) / decided if decided else 0.0
    return {'rows': rows, 'matches': len(ok), 'decided': decided, **total,
            'max_colour_share': round(share, 3), 'limit': MAX_COLOUR_SHARE,
            'biased': share > MAX_COLOUR_SHARE}


def _colour_wins(rs: Sequence[dict]) -> dict[str, int]:
    blue = yellow = 0
    goals = {Team.BLUE.value: 0, Team.YELLOW.value: 0}
    for r in rs:
        s = by_colour(r)
        for k in goals:
            goals[k] += s.get(k, 0)
        blue += s[Team.BLUE.value] > s[Team.YELLOW.value]
        yellow += s[Team.YELLOW.value] > s[Team.BLUE.value]
    return {'blue_wins': blue, 'yellow_wins': yellow, 'blue_goals': goals[Team.BLUE.value],
            'yellow_goals': goals[Team.YELLOW.value]}


def format_colour_table(t: dict[str, Any]) -> str:
    head = (f"{'home stack as':<13} {'matches':>7} {'for':>5} {'against':>7} {'wins':>5} "
            f"{'draws':>5} {'losses':>6} {'blue wins':>9} {'yellow wins':>11} "
            f"{'blue goals':>10} {'yellow goals':>12}")
    lines = [head, '-' * len(head)]
    for r in t['rows']:
        lines.append(f"{r['home_team']:<13} {r['matches']:>7} {r['goals_for']:>5} "
                     f"{r['goals_against']:>7} {r['wins']:>5} {r['draws']:>5} {r['losses']:>6} "
                     f"{r['blue_wins']:>9} {r['yellow_wins']:>11} {r['blue_goals']:>10} "
                     f"{r['yellow_goals']:>12}" + (f"   ({r['errors']} failed)"
                                                    if r['errors'] else ''))
    verdict = 'BIASED' if t['biased'] else 'ok'
    lines.append(f"decided {t['decided']} of {t['matches']}: blue won {t['blue_wins']}, yellow "
                 f"won {t['yellow_wins']} (largest share {100 * t['max_colour_share']:.0f} %, "
                 f"limit {100 * t['limit']:.0f} %): {verdict}")
    return '\n'.join(lines)
