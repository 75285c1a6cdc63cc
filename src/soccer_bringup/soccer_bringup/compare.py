"""Paired comparison of two runs on the same seeds: which strategy arm did better, and where.

Reads the `--json` files of `soccer-selfplay` (a list of matches) or `soccer-tournament`
(`{"matches": [...]}`), pairs matches by (opponent, seed) and prints, per opponent, both
arms' goals and the goal difference's change, with how many paired matches got better or
worse. Matches only one run played, or that failed, are left out and counted.

    .venv/bin/soccer-compare base.json arm.json
"""
from __future__ import annotations

import argparse
import json
from dataclasses import dataclass, fields
from pathlib import Path

Key = tuple[str, int]


def load_matches(path: Path) -> dict[Key, tuple[int, int]]:
    """(opponent, seed) -> (for, against) of every match that played."""
    data = json.loads(path.read_text())
    matches = data['matches'] if isinstance(data, dict) else data
    if not isinstance(matches, list):
        raise ValueError(f'{path}: neither a selfplay nor a tournament result file')
    out: dict[Key, tuple[int, int]] = {}
    for m in matches:
        if m.get('error') or 'score' not in m:
            continue
        key = (str(m['opponent']), int(m['seed']))
        if key in out:
            raise ValueError(f'{path}: {key[0]} seed {key[1]} twice')
        out[key] = (int(m['score'][0]), int(m['score'][1]))
    return out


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
    return list(rows.values()), len(base.keys() ^ arm.keys())


def total(rows: list[Row]) -> Row:
    """The rows summed (every counted field)."""
    out = Row('total')
    for f in fields(Row):
        if f.name != 'opponent':
            setattr(out, f.name, sum(getattr(r, f.name) for r in rows))
    return out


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
    p.add_argument('base', type=Path, help="the reference run's --json file")
    p.add_argument('arm', type=Path, help="the arm's --json file (same seeds)")
    a = p.parse_args(argv)
    try:
        rows, unpaired = compare(load_matches(a.base), load_matches(a.arm))
    except (OSError, ValueError, KeyError, TypeError) as e:
        p.error(str(e))
    print(format_rows(rows))
    if unpaired:
        print(f'({unpaired} matches played in only one run, left out)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
