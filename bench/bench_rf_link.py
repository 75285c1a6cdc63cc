"""The 2400-baud RF link: the bridge's scheduler against plain round robin, in the same run.

    .venv/bin/python bench/bench_rf_link.py [--quick]

The limit (thesis 2.3, 4.3.1): 8N1 at 2400 baud is 240 bytes/s, a frame is 6 bytes = 25 ms,
40 frames/s for all robots; a robot stops 100 ms after its last frame. Both policies use the
same pacer and the same ticks on a virtual clock (so the figures are exact and repeatable,
not subject to this machine's load); they differ only in which robot gets the next slot.

Loads, three robots, commands published with every image (25 Hz), as the strategy does:
- image: every robot's command changes on every image.
- behaviour: each robot's command holds for a random time (exponential, mean 300 ms), as
  behaviours do (thesis 5: locks of 100..700 ms).

Figures, measured from the wire log, not from the scheduler's own bookkeeping:
- link use: bytes on the wire / (240 B/s x time commands flowed).
- longest refresh gap: the longest time between the starts of two frames to one robot.
- command age: from the arrival of a new value to the first byte of the first frame that
  carries it (values replaced before they went out are counted as superseded).
Also the bridge on jittered ticks (a loaded machine) and on 40 ms ticks (the lockstep runner),
where a frame counts as arriving at the tick that wrote it.
"""
from __future__ import annotations

import argparse
import math
import os
import random
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'src', 'soccer_rf_bridge'))
sys.path.insert(0, os.path.join(ROOT, 'src', 'soccer_msgs_py'))

from soccer_rf_bridge.scheduler import LinkScheduler, percentile  # noqa: E402

FRAME_S = 0.025       # 6 bytes at 240 B/s
IMAGE_S = 0.04        # thesis 1.3: 25 Hz camera
BYTE_RATE = 240.0
ROBOTS = (0, 1, 2)


class RoundRobin(LinkScheduler):
    """The reference: latest command wins, robots served in turn (0, 1, 2, 0, ...)."""

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self._next = 0

    def _choose(self, s0: float) -> int | None:
        ids = self.robot_ids
        for k in range(len(ids)):
            r = ids[(self._next + k) % len(ids)]
            if self._target(self.robots[r]) is not None:
                self._next = (self._next + k + 1) % len(ids)
                return r
        return None


def make_load(kind: str, rng: random.Random, duration: float, hold: float = 0.3):
    """[(time, robot, (way, power))] of every command message."""
    phase = rng.uniform(0.0, IMAGE_S)
    cur = dict.fromkeys(ROBOTS, (8, 5))
    until = dict.fromkeys(ROBOTS, 0.0)
    out = []
    t = phase
    while t < duration:
        for r in ROBOTS:
            if kind == 'image' or t >= until[r]:
                new = cur[r]
                while new == cur[r]:
                    new = (rng.choice([1, 2, 3, 4, 6, 7, 8, 9]), rng.randint(0, 10))
                cur[r] = new
                until[r] = t + rng.expovariate(1.0 / hold)
            out.append((t, r, cur[r]))
        t += IMAGE_S
    return out


def simulate(sched: LinkScheduler, load, duration: float, tick: float,
             late: Callable[[], float] = lambda: 0.0):
    """Feeds the load, polls at ticks; returns [(write time, SentFrame)]."""
    sent, i, k = [], 0, 0
    while True:
        t = k * tick + late()
        if t > duration:
            break
        while i < len(load) and load[i][0] <= t:
            ta, r, v = load[i]
            sched.command(r, list(v), ta)
            i += 1
        sent += [(t, f) for f in sched.poll(t)]
        k += 1
    return sent


def longest_gap(sent, t_end: float, arrivals: bool) -> float:
    gap = 0.0
    for r in ROBOTS:
        ts = sorted(t if arrivals else f.start for t, f in sent if f.robot == r and t <= t_end)
        ts = [x for x in ts if x > 0.3]  # after the start-up
        gap = max([gap] + [b - a for a, b in zip(ts, ts[1:])])
    return gap


def measure(load, sent, duration: float) -> dict:
    t_end = load[-1][0]
    flow = [(t, f) for t, f in sent if t <= t_end]
    t_a = load[0][0] + 0.5  # after the start-up
    use = 6 * sum(1 for t, _ in flow if t_a <= t < t_end) / (BYTE_RATE * (t_end - t_a))
    gap = longest_gap(sent, t_end, arrivals=False)   # on the wire (a UART's clock)
    gap_rx = longest_gap(sent, t_end, arrivals=True)  # at a socket: when the tick wrote it
    by_robot = {r: [(f.start, (f.way, f.power)) for _, f in sent if f.robot == r] for r in ROBOTS}
    # Each new value (a message whose value differs from the robot's previous one): served if
    # a frame carrying it started before the next new value arrived, superseded if not.
    changes: dict[int, list[tuple[float, tuple]]] = {r: [] for r in ROBOTS}
    for ta, r, v in load:
        if not changes[r] or changes[r][-1][1] != v:
            changes[r].append((ta, v))
    served, superseded = [], 0
    for r, items in changes.items():
        for j, (ta, v) in enumerate(items[1:], start=1):
            replaced = items[j + 1][0] if j + 1 < len(items) else math.inf
            first = next((s for s, val in by_robot[r] if s >= ta - 1e-9 and val == v), math.inf)
            if first < replaced:
                served.append(first - ta)
            else:
                superseded += 1
    n = len(served) + superseded
    return {'use': use, 'gap': gap, 'gap_rx': gap_rx, 'age50': percentile(served, 50),
            'age95': percentile(served, 95), 'superseded': superseded / n if n else math.nan}


def scenario(policy: str, kind: str, seeds: int, duration: float, ticks: str = 'ideal') -> dict:
    pooled: dict[str, list] = {}
    for seed in range(seeds):
        rng = random.Random(1000 * seed + (kind == 'image'))
        load = make_load(kind, rng, duration)
        lead = FRAME_S / 2
        if policy == 'round robin':
            sched = RoundRobin(lead=lead)
        elif policy == 'bridge, max_gap 0.075':
            sched = LinkScheduler(lead=lead, max_gap=0.075)
        else:
            sched = LinkScheduler(lead=lead)
        jr = random.Random(seed + 77)
        if ticks == 'jitter':
            sent = simulate(sched, load, duration + 0.5, FRAME_S, lambda: jr.uniform(0, 0.008))
        elif ticks == 'lockstep':
            sent = simulate(sched, load, duration + 0.5, IMAGE_S)
        else:
            sent = simulate(sched, load, duration + 0.5, FRAME_S)
        m = measure(load, sent, duration)
        for k, v in m.items():
            pooled.setdefault(k, []).append(v)
    out = {k: (max(v) if k.startswith('gap') else sum(v) / len(v)) for k, v in pooled.items()}
    out.update(policy=policy, load=kind, ticks=ticks)
    return out


def poll_cost(policy: str, n: int) -> float:
    """Wall microseconds per command+poll pair on this machine (3 robots, 25 ms ticks)."""
    cls = RoundRobin if policy == 'round robin' else LinkScheduler
    sched = cls(lead=FRAME_S / 2)
    t0 = time.perf_counter()
    for k in range(n):
        t = k * FRAME_S
        sched.command(k % 3, [8, k % 11], t)
        sched.poll(t)
    return (time.perf_counter() - t0) / n * 1e6


def run(quick: bool = False) -> list[dict]:
    seeds, duration = (2, 10.0) if quick else (5, 60.0)
    rows: list[dict] = []
    table = []
    for kind in ('image', 'behaviour'):
        rr = scenario('round robin', kind, seeds, duration)
        br = scenario('bridge', kind, seeds, duration)
        table += [rr, br]
        for fig, key, unit, scale in (('link use', 'use', '%', 100),
                                      ('longest refresh gap', 'gap', 'ms', 1000),
                                      ('median command age', 'age50', 'ms', 1000),
                                      ('p95 command age', 'age95', 'ms', 1000),
                                      ('superseded commands', 'superseded', '%', 100)):
            v, ref = br[key] * scale, rr[key] * scale
            rows.append({'benchmark': f'rf_link {kind} load',
                         'figure': f'{fig} (bridge vs round robin)',
                         'value': round(v, 2), 'unit': unit, 'reference': round(ref, 2),
                         'ratio': round(v / ref, 3) if ref else math.nan})
    for kind in ('behaviour',):
        for ticks in ('jitter', 'lockstep'):
            rr = scenario('round robin', kind, seeds, duration, ticks)
            br = scenario('bridge', kind, seeds, duration, ticks)
            table += [rr, br]
            for fig, key, unit, scale in (('link use', 'use', '%', 100),
                                          ('longest refresh gap at receiver', 'gap_rx', 'ms', 1000),
                                          ('median command age', 'age50', 'ms', 1000)):
                v, ref = br[key] * scale, rr[key] * scale
                rows.append({'benchmark': f'rf_link {kind} load, {ticks} ticks',
                             'figure': f'{fig} (bridge vs round robin)', 'value': round(v, 2),
                             'unit': unit, 'reference': round(ref, 2),
                             'ratio': round(v / ref, 3) if ref else math.nan})
    table.append(scenario('bridge, max_gap 0.075', 'behaviour', seeds, duration))
    n = 20000 if quick else 100000
    c_rr, c_br = poll_cost('round robin', n), poll_cost('bridge', n)
    rows.append({'benchmark': 'rf_link scheduler cost',
                 'figure': 'command + poll (bridge vs round robin)',
                 'value': round(c_br, 2), 'unit': 'us', 'reference': round(c_rr, 2),
                 'ratio': round(c_br / c_rr, 3)})
    run.table = table  # for main()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true')
    a = ap.parse_args()
    rows = run(a.quick)
    print(f'{"load":<10} {"ticks":<9} {"policy":<22} {"link use":>9} {"gap wire":>9} '
          f'{"gap rx":>8} {"age p50":>8} {"age p95":>8} {"superseded":>10}')
    for s in run.table:
        print(f'{s["load"]:<10} {s["ticks"]:<9} {s["policy"]:<22} {100 * s["use"]:8.1f}% '
              f'{1000 * s["gap"]:7.1f}ms {1000 * s["gap_rx"]:6.1f}ms {1000 * s["age50"]:6.1f}ms '
              f'{1000 * s["age95"]:6.1f}ms {100 * s["superseded"]:9.1f}%')
    print()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import print_rows
    print_rows(rows, f'quick={a.quick}')


if __name__ == '__main__':
    main()
