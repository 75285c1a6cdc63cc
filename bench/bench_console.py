"""What the live console costs the stack: the same simulated match with and without it.

    .venv/bin/python bench/bench_console.py [--quick] [--duration S] [--pairs N]

Plays `soccer-match` (every node its own process, real time) in pairs, in turns: without the
console, then with `soccer-console` and a headless Chromium page connected to it (Debian's
/usr/bin/chromium, driven by Playwright; the page's default view: field and camera). Prints
the stack's compute latency (image to strategy output) and CPU (all nodes) with the console
over without, the console's and the browser's own CPU, and what the page measured itself:
frames drawn per second and the delay from an image reaching the console to its JPEG drawn
on the page. Costs go in ratios against the run without, in the same run, as the machine is
shared.
"""
from __future__ import annotations

import contextlib
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent
CHROMIUM = '/usr/bin/chromium'
CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic',
                 '--no-first-run', '--disable-background-networking',
                 '--disable-component-update', '--disable-sync']
TICKS = os.sysconf('SC_CLK_TCK')


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _proc_table() -> dict[int, tuple[int, float]]:
    """pid -> (parent pid, CPU seconds so far) of every process we can read."""
    out = {}
    for d in os.listdir('/proc'):
        if not d.isdigit():
            continue
        try:
            with open(f'/proc/{d}/stat') as f:
                rest = f.read().rsplit(')', 1)[1].split()
        except OSError:
            continue
        out[int(d)] = (int(rest[1]), (int(rest[11]) + int(rest[12])) / TICKS)
    return out


def _tree_cpu(root: int, exclude: set[int] = frozenset()) -> float:
    """CPU seconds of root's descendants (not root), skipping the subtrees in exclude."""
    table = _proc_table()
    kids: dict[int, list[int]] = {}
    for pid, (ppid, _) in table.items():
        kids.setdefault(ppid, []).append(pid)
    total, todo = 0.0, list(kids.get(root, []))
    while todo:
        pid = todo.pop()
        if pid in exclude:
            continue
        total += table[pid][1]
        todo += kids.get(pid, [])
    return total


def _cpu_of(pid: int) -> float:
    return _proc_table().get(pid, (0, 0.0))[1]


def _match_cmd(duration: float, domain: int, tmp: Path, tag: str) -> tuple[list[str], Path]:
    summary = tmp / f'{tag}.json'
    return ([str(BIN / 'soccer-match'), '--duration', str(duration), '--domain', str(domain),
             '--summary', str(summary), '--no-progress', '--log-dir', str(tmp / f'{tag}-logs')],
            summary)


def _env(domain: int) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('PYTHONUNBUFFERED', '1')
    return env


def match_without(duration: float, domain: int, tmp: Path, tag: str) -> dict:
    cmd, summary = _match_cmd(duration, domain, tmp, tag)
    subprocess.run(cmd, env=_env(domain), capture_output=True, text=True,
                   timeout=duration * 4 + 180, check=False)   # the summary says how it went
    if not summary.exists():
        raise RuntimeError(f'soccer-match ({tag}) wrote no summary')
    return json.loads(summary.read_text())


def _renice_tree(root: int, exclude: set[int], nice: int) -> None:
    table = _proc_table()
    kids: dict[int, list[int]] = {}
    for pid, (ppid, _) in table.items():
        kids.setdefault(ppid, []).append(pid)
    todo = list(kids.get(root, []))
    while todo:
        pid = todo.pop()
        if pid in exclude:
            continue
        with contextlib.suppress(OSError):   # gone already
            os.setpriority(os.PRIO_PROCESS, pid, nice)
        todo += kids.get(pid, [])


def match_with_console(duration: float, domain: int, tmp: Path, tag: str,
                       browser_nice: int = 0) -> dict:
    from playwright.sync_api import sync_playwright
    port = _free_port()
    console = subprocess.Popen([str(BIN / 'soccer-console'), '--ros-args', '-p', f'port:={port}'],
                               env=_env(domain), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    page_figures: list[dict] = []
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch_persistent_context(
                tempfile.mkdtemp(dir=tmp), executable_path=CHROMIUM, headless=True,
                args=CHROMIUM_ARGS, viewport={'width': 1400, 'height': 760})
            page = browser.new_page()
            for _ in range(60):
                try:
                    page.goto(f'http://127.0.0.1:{port}/', timeout=2000)
                    break
                except Exception:   # the console still starting  # noqa: BLE001
                    time.sleep(0.5)
            if browser_nice:
                _renice_tree(os.getpid(), {console.pid}, browser_nice)
            cmd, summary = _match_cmd(duration, domain, tmp, tag)
            match = subprocess.Popen(cmd, env=_env(domain), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
            # CPU of the console and of the browser while the match plays (the simulator's
            # start, from its summary, is when the stack's CPU is counted from too).
            cpu0 = (_cpu_of(console.pid), _tree_cpu(os.getpid(), {match.pid, console.pid}))
            t0 = time.monotonic()
            while match.poll() is None:
                page.wait_for_timeout(1000)
                got = page.evaluate('({fps: window.consoleView.fps, t: window.consoleView.state'
                                    ' && window.consoleView.state.time})')
                page_figures.append(got)
            wall = time.monotonic() - t0
            cpu1 = (_cpu_of(console.pid), _tree_cpu(os.getpid(), {match.pid, console.pid}))
            delays = json.loads(page.evaluate('JSON.stringify(window.consoleView.allDelays)'))
            browser.close()
    finally:
        console.terminate()
        console.wait(timeout=20)
    if not summary.exists():
        raise RuntimeError(f'soccer-match ({tag}) wrote no summary')
    s = json.loads(summary.read_text())
    # Page seconds while the match ran (sim time moving), not its start-up.
    playing = [f['fps'] for f in page_figures if f['t'] is not None and f['t'] > 1.0][1:-1]
    s['console'] = {'console_cores': (cpu1[0] - cpu0[0]) / wall,
                    'browser_cores': (cpu1[1] - cpu0[1]) / wall,
                    'fps': playing, 'image_delays_ms': delays}
    return s


def _stack_cores(s: dict) -> float:
    return float(s['cpu_cores'])


def run(quick: bool = False, duration: float | None = None, pairs: int | None = None,
        browser_nice: int = 0) -> list[dict]:
    from soccer_bringup.config import free_domain
    duration = duration or (10.0 if quick else 30.0)
    pairs = pairs or (1 if quick else 2)
    off, on = [], []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for k in range(pairs):   # in turns: both see the same load
            off.append(match_without(duration, free_domain(), tmp, f'off{k}'))
            on.append(match_with_console(duration, free_domain(), tmp, f'on{k}',
                                         browser_nice=browser_nice))
    how = 'a page' + (f' at nice {browser_nice}' if browser_nice else '')
    return _rows(off, on, how)


def _rows(off: list[dict], on: list[dict], how: str) -> list[dict]:

    def mean(runs: list[dict], f) -> float:
        return statistics.fmean(f(s) for s in runs)

    b_name = f'console ({how})'
    rows = []
    for q in ('p95_ms', 'p50_ms'):
        a = mean(on, lambda s, q=q: s['compute_latency'][q])
        b = mean(off, lambda s, q=q: s['compute_latency'][q])
        rows.append({'benchmark': b_name,
                     'figure': f'soccer-match compute latency {q[:3]} with the console and a page '
                               f'vs without' + (' (target ratio <= 1.10)' if q == 'p95_ms' else ''),
                     'value': a, 'unit': 'ms', 'reference': b, 'ratio': a / b})
    a, b = mean(on, _stack_cores), mean(off, _stack_cores)
    rows.append({'benchmark': b_name,
                 'figure': 'soccer-match CPU of all nodes with the console vs without '
                           '(target ratio <= 1.10)',
                 'value': a, 'unit': 'cores', 'reference': b, 'ratio': a / b})
    for k in ('console_cores', 'browser_cores'):
        v = mean(on, lambda s, k=k: s['console'][k])
        rows.append({'benchmark': b_name,
                     'figure': f'{k.split("_")[0]} CPU (its own process'
                               f'{"es" if "browser" in k else ""}) vs the stack\'s',
                     'value': v, 'unit': 'cores', 'reference': b, 'ratio': v / b})
    fps = [f for s in on for f in s['console']['fps']]
    if fps:
        rows.append({'benchmark': b_name, 'figure': 'page frames drawn per second, median '
                     '(target >= 20)', 'value': statistics.median(fps), 'unit': '1/s',
                     'reference': 20.0, 'ratio': statistics.median(fps) / 20.0})
        rows.append({'benchmark': b_name, 'figure': 'page frames drawn per second, worst second',
                     'value': min(fps), 'unit': '1/s', 'reference': 20.0, 'ratio': min(fps) / 20.0})
    delays = sorted(x for s in on for x in s['console']['image_delays_ms'])
    if delays:
        p50 = delays[len(delays) // 2]
        p95 = delays[min(len(delays) - 1, int(0.95 * len(delays)))]
        for name, v in (('median', p50), ('p95', p95)):
            rows.append({'benchmark': b_name,
                         'figure': f'image at the console to drawn on the page, {name} '
                                   '(target < 100 ms)',
                         'value': v, 'unit': 'ms', 'reference': 100.0, 'ratio': v / 100.0})
    rows.append({'benchmark': b_name, 'figure': 'frames dropped by the stack with / without',
                 'value': mean(on, lambda s: sum(s['dropped'].values())), 'unit': 'frames',
                 'reference': mean(off, lambda s: sum(s['dropped'].values())), 'ratio': None})
    return rows


def main() -> None:
    import argparse
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--quick', action='store_true')
    p.add_argument('--duration', type=float)
    p.add_argument('--pairs', type=int)
    p.add_argument('--browser-nice', type=int, default=0,
                   help='run the browser at this niceness (default 0: as a user would)')
    a = p.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import print_rows
    load0 = os.getloadavg()[0]
    rows = run(a.quick, a.duration, a.pairs, a.browser_nice)
    print_rows(rows, f'load average {load0:.1f} -> {os.getloadavg()[0]:.1f}')


if __name__ == '__main__':
    main()
