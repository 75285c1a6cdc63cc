"""Paired comparison of two runs on the same seeds: which strategy arm did better, and where.

Reads the `--json` files of `soccer-selfplay` (a list of matches) or `soccer-tournament`
(`{"matches": [...]}`), pairs matches by (opponent, seed) and prints, per opponent, both
arms' goals and the goal difference's change, with how many paired matches got better or
worse. Matches only one run played, or that failed, are left out and counted.

Below the table, how sure the total is: the 95 % interval of the total change (from the
spread of the paired matches' changes, normal approximation) and the sign test's two-sided
p-value on better against worse (exact binomial, ties left out). Several runs on different
seeds pool with commas (each side's files must not repeat a match).

    .venv/bin/soccer-compare base.json arm.json
    .venv/bin/soccer-compare base_1.json,base_601.json arm_1.json,arm_601.json
"""
from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

from .goal_ratio import binom_cdf

Key = tuple[str, int]


def read_results(path: Path) -> list[dict]:
    """Every match of a selfplay (a list) or tournament (`{"matches": [...]}`) result file
    that played (failed ones left out); a match twice is refused."""
    data = json.loads(path.read_text())
    matches = data['matches'] if isinstance(data, dict) else data
    if not isinstance(matches, list):
        raise ValueError(f'{path}: neither a selfplay nor a tournament result file')
    out, seen = [], set()
    for m in matches:
        if m.get('error') or 'score' not in m:
            continue
        key = match_key(m)
        if key in seen:
            raise ValueError(f'{path}: {key[0]} seed {key[1]} twice')
        seen.add(key)
        out.append(m)
    return out


def match_key(m: dict) -> Key:
    return (str(m['opponent']), int(m['seed']))


def scores(results: list[dict]) -> dict[Key, tuple[int, int]]:
    """(opponent, seed) -> (for, against)."""
    return {match_key(m): (int(m['score'][0]), int(m['score'][1])) for m in results}


def load_matches(path: Path) -> dict[Key, tuple[int, int]]:
    """(opponent, seed) -> (for, against) of every match that played."""
    return scores(read_results(path))


@dataclass
class Row:
    opponent: str
    matches: int = 0
    base_for: int = 0
    base_against: int = 0
    arm_for: int = 0
    arm_against: int = 0
    better: int = 0     # paired matches whose goal difference grew
    worse: int = 0
    changes: list[int] = field(default_factory=list, repr=False)   # per paired match

    @property
    def change(self) -> int:
        return (self.arm_for - self.arm_against) - (self.base_for - self.base_against)


def compare(base: dict[Key, tuple[int, int]],
            arm: dict[Key, tuple[int, int]]) -> tuple[list[Row], int]:
    """Rows per opponent (by name) over the pairs; and how many were unpaired."""
    rows: dict[str, Row] = {}
    for key in sorted(base.keys() & arm.keys()):
        (bf, ba), (af, aa) = base[key], arm[key]
        r = rows.setdefault(key[0], Row(key[0]))
        r.matches += 1
        r.base_for += bf
        r.base_against += ba
        r.arm_for += af
        r.arm_against += aa
        d = (af - aa) - (bf - ba)
        r.better += d > 0
        r.worse += d < 0
        r.changes.append(d)
    return list(rows.values()), len(base.keys() ^ arm.keys())


def total(rows: list[Row]) -> Row:
    """The rows summed (every counted field)."""
    out = Row('total')
    for f in fields(Row):
        if f.name == 'changes':
            out.changes = [c for r in rows for c in r.changes]
        elif f.name != 'opponent':
            setattr(out, f.name, sum(getattr(r, f.name) for r in rows))
    return out


def read_runs(paths: list[Path]) -> list[dict]:
    """The matches of several result files (different seeds), pooled; a match (opponent,
    seed) in two of them is refused."""
    out, where = [], {}
    for p in paths:
        for m in read_results(p):
            key = match_key(m)
            if key in where:
                raise ValueError(f'{key[0]} seed {key[1]} is in {where[key]} and {p}')
            where[key] = p
            out.append(m)
    return out


def run_paths(spec: str) -> list[Path]:
    """The files of a comma-separated list."""
    return [Path(s) for s in spec.split(',') if s]


def load_runs(paths: str) -> dict[Key, tuple[int, int]]:
    """(opponent, seed) -> (for, against) of one or more comma-separated result files."""
    return scores(read_runs(run_paths(paths)))


Z95 = 1.959964      # the two-sided 95 % point of the normal distribution


def change_interval(changes: list[int]) -> tuple[float, float]:
    """The 95 % interval of the summed change: n * mean +- z * sqrt(n) * sample sd."""
    n = len(changes)
    if n < 2:
        return (math.nan, math.nan)
    mean = sum(changes) / n
    sd = math.sqrt(sum((c - mean) ** 2 for c in changes) / (n - 1))
    half = Z95 * math.sqrt(n) * sd
    return (n * mean - half, n * mean + half)


def sign_test(better: int, worse: int) -> float:
    """Two-sided exact sign test: how likely a split at least this uneven is by chance."""
    n = better + worse
    if n == 0:
        return 1.0
    return min(1.0, 2.0 * binom_cdf(min(better, worse), n, 0.5))


def format_summary(rows: list[Row]) -> str:
    t = total(rows)
    lo, hi = change_interval(t.changes)
    p = sign_test(t.better, t.worse)
    return (f'total change {t.change:+d}, 95 % interval {lo:+.0f} to {hi:+.0f}; '
            f'sign test {t.better} better / {t.worse} worse, p = {p:.2f}')


def format_rows(rows: list[Row]) -> str:
    w = max([8, *(len(r.opponent) for r in rows)])
    head = f"{'opponent':<{w}} {'matches':>7} {'base':>9} {'arm':>9} {'change':>6} {'+/-':>7}"
    lines = [head, '-' * len(head)]
    for r in [*rows, total(rows)]:
        lines.append(f'{r.opponent:<{w}} {r.matches:>7} {r.base_for:>4}:{r.base_against:<4} '
                     f'{r.arm_for:>4}:{r.arm_against:<4} {r.change:>+6} '
                     f'{r.better:>3}/{r.worse:<3}')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('base', help="the reference run's --json file (comma-separated: pooled)")
    p.add_argument('arm', help="the arm's --json file(s), on the same seeds")
    a = p.parse_args(argv)
    try:
        rows, unpaired = compare(load_runs(a.base), load_runs(a.arm))
    except (OSError, ValueError, KeyError, TypeError) as e:
        p.error(str(e))
    print(format_rows(rows))
    print(format_summary(rows))
    if unpaired:
        print(f'({unpaired} matches played in only one run, left out)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
