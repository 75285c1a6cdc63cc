"""Runs every benchmark of bench/ and prints one table.

    .venv/bin/python bench/run_all.py [--quick] [--only stack,vision] [--json FILE]

Each `bench/bench_<area>.py` exposes `run(quick: bool = False) -> list[dict]` with rows
{"benchmark", "figure", "value", "unit", "reference", "ratio"}: the figure measured, and the
reference it is compared against, measured in the same run. A benchmark that fails is a row
saying so; the others still run. They run one after the other (never two at once: they would
measure each other).
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
COLUMNS = ('benchmark', 'figure', 'value', 'unit', 'reference', 'ratio')


def discover(only: list[str] | None = None) -> list[Path]:
    files = sorted(HERE.glob('bench_*.py'))
    if only:
        files = [f for f in files if f.stem[len('bench_'):] in only]
    return files


def load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(HERE))
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(HERE))
    return mod


def fmt(v) -> str:
    if v is None:
        return '-'
    if isinstance(v, float):
        if v != v:
            return 'nan'
        return f'{v:.3g}' if abs(v) < 1000 else f'{v:.0f}'
    return str(v)


def format_table(rows: list[dict]) -> str:
    cells = [[fmt(r.get(c)) for c in COLUMNS] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) if cells else len(c)
              for i, c in enumerate(COLUMNS)]
    line = ' | '.join(c.ljust(w) for c, w in zip(COLUMNS, widths))
    out = [line, '-+-'.join('-' * w for w in widths)]
    out += [' | '.join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return '\n'.join(out)


def machine() -> str:
    cpu = ''
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return f'{platform.node()}: {os.cpu_count()} cores {cpu}, Python {platform.python_version()}'


def print_rows(rows: list[dict], note: str = '') -> None:
    """One benchmark's rows as `run_all` prints them all (each bench_*.py's own `main`)."""
    print(f'# {machine()}; {time.strftime("%Y-%m-%d %H:%M")}' + (f'; {note}' if note else ''))
    print(format_table([{c: r.get(c) for c in COLUMNS} for r in rows]))


def run_all(quick: bool = False, only: list[str] | None = None) -> list[dict]:
    rows: list[dict] = []
    for path in discover(only):
        name = path.stem[len('bench_'):]
        print(f'run_all: {name} ...', file=sys.stderr, flush=True)
        t0 = time.monotonic()
        try:
            mod = load(path)
            got = mod.run(quick=quick)
            for r in got:
                rows.append({c: r.get(c) for c in COLUMNS})
        except Exception as e:
            traceback.print_exc()
            rows.append({'benchmark': name, 'figure': f'FAILED: {type(e).__name__}: {e}'[:120],
                         'value': None, 'unit': '', 'reference': None, 'ratio': None})
        print(f'run_all: {name} took {time.monotonic() - t0:.0f} s', file=sys.stderr, flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description='Run every bench/bench_*.py and print one table.')
    ap.add_argument('--quick', action='store_true', help='shorter runs (rougher figures)')
    ap.add_argument('--only', help='comma-separated areas, e.g. stack,vision')
    ap.add_argument('--json', metavar='FILE', help='also write the rows as JSON')
    a = ap.parse_args()
    only = [s.strip() for s in a.only.split(',')] if a.only else None
    rows = run_all(a.quick, only)
    print(f'# {machine()}; {time.strftime("%Y-%m-%d %H:%M")}; quick={a.quick}')
    print(format_table(rows))
    if a.json:
        Path(a.json).write_text(json.dumps({'machine': machine(), 'rows': rows}, indent=2))
    sys.exit(1 if any(str(r.get('figure', '')).startswith('FAILED') for r in rows) else 0)


if __name__ == '__main__':
    main()
