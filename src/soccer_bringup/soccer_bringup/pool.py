"""`soccer-pool`: runs on different seeds as one table, with how sure each ratio is.

Reads `soccer-tournament` or `soccer-selfplay` `--json` files (several seed sets of one
strategy), pools their matches per opponent and prints the tournament's table over all of them,
with each for:against ratio's 95 % interval (goal_ratio). Then, per opponent, how often one set
of `--set-size` matches would fall under its target by chance if the team played at the pooled
rates: the share of sets a per-set target fails on noise alone.

    .venv/bin/soccer-pool fs_501.json,fs_521.json,fs_561.json,fs_581.json --target chasers=4
"""
from __future__ import annotations

import argparse

from .compare import read_runs, run_paths
from .goal_ratio import chance_below
from .tournament import format_table, table

DEFAULT_TARGET = 2.0      # issue 16: at least 2:1 against every panel opponent ...
SET_SIZE = 20             # ... on sets of 20 matches per opponent


def parse_targets(items: list[str]) -> dict[str, float]:
    out = {}
    for it in items:
        name, sep, value = it.partition('=')
        try:
            ratio = float(value)
        except ValueError:
            ratio = -1.0
        if not sep or not name or not ratio > 0:
            raise ValueError(f'--target wants NAME=RATIO with a positive ratio, got {it!r}')
        out[name] = ratio
    return out


def chance_lines(rows: list[dict], targets: dict[str, float], set_size: int) -> list[str]:
    lines = []
    for r in rows:
        if not r['matches']:
            continue
        t = targets.get(r['opponent'], DEFAULT_TARGET)
        c = chance_below(t, r['goals_for'] / r['matches'], r['goals_against'] / r['matches'],
                         set_size)
        lines.append(f"{r['opponent']}: at these rates a set of {set_size} falls under {t:g}:1 "
                     f"by chance {100 * c:.0f} % of the time")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog='soccer-pool', description=__doc__.split('\n\n')[0])
    p.add_argument('files', help='comma-separated --json files of soccer-tournament or '
                                 'soccer-selfplay (different seeds)')
    p.add_argument('--target', action='append', default=[], metavar='NAME=RATIO',
                   help=f'an opponent\'s goal-ratio target (default {DEFAULT_TARGET:g} for all)')
    p.add_argument('--set-size', type=int, default=SET_SIZE, help='matches per set')
    a = p.parse_args(argv)
    try:
        targets = parse_targets(a.target)
        if a.set_size < 1:
            raise ValueError('--set-size must be at least 1')
        results = read_runs(run_paths(a.files))
    except (OSError, ValueError, KeyError, TypeError) as e:
        p.error(str(e))
    opponents = list(dict.fromkeys(str(m['opponent']) for m in results))
    rows = table(results, opponents)
    print(format_table(rows))
    print('\n'.join(chance_lines(rows, targets, a.set_size)))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
