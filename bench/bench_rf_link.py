"""The 2400-baud RF link: thesis frames against packets, and plain round robin, in one run.

    .venv/bin/python bench/bench_rf_link.py [--quick]

The limit (thesis 2.1.2, 2.3, 4.3.1): 8N1 at 2400 baud is 240 bytes/s; a thesis frame is
UUU + one address/way/power triple, 6 bytes = 25 ms; a packet is UUU + up to three triples,
12 bytes = 50 ms for three robots; a robot stops 100 ms after its last good triple. Every
policy gets the same command streams and its ticks on a virtual clock (so the figures are
exact and repeatable, not subject to this machine's load):
- round robin: thesis frames, latest command wins, robots in turn (the reference).
- thesis: the bridge's scheduler with `frame_format:=thesis` (25 ms ticks).
- packed: the bridge's scheduler with `frame_format:=packed` (12.5 ms ticks, one triple time).

Loads, three robots, commands published with every image (25 Hz), as the strategy does:
- image: every robot's command changes on every image.
- behaviour: each robot's command holds for a random time (exponential, mean 300 ms), as
  behaviours do (thesis 5: locks of 100..700 ms).
Ticks: ideal; late by 0..8 ms (a loaded machine); lockstep: what the in-process lockstep
runner does (soccer_bringup.lockstep: time stops at each of the bridge's ticks inside a 40 ms
frame, and the strategy's commands come at the image's own instant, after a tick due then).

Figures, measured from the wire log, not from the scheduler's own bookkeeping:
- link use: bytes on the wire / (240 B/s x time commands flowed).
- keep-alive share: the link's time spent on repeated triples (a robot's unchanged command)
  with their share of their packet's preamble, over the same time.
- refresh gap: the longest time between two triples' last bytes to one robot, on the wire
  (a UART's clock) and at the receiver (the simulator's own line model fed with the writes
  at the times the ticks made them: what the simulator and the robots see through a socket).
- command age: from the arrival of a new value to the last byte of the first triple that
  carries it or a newer value, at the receiver (when the robot applies it), so that policies
  that serve different values compare fairly; "first byte" is to the first byte of the packet
  of a served value on the wire. Values replaced before they went out count as superseded.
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
for pkg in ('soccer_rf_bridge', 'soccer_msgs_py', 'soccer_sim'):
    sys.path.insert(0, os.path.join(ROOT, 'src', pkg))

from soccer_msgs_py import rf_protocol as rf  # noqa: E402
from soccer_rf_bridge.scheduler import LinkScheduler, SentPacket, default_lead, percentile  # noqa: E402
from soccer_sim.rf_receiver import VirtualLine  # noqa: E402

IMAGE_S = 0.04        # thesis 1.3: 25 Hz camera
BYTE_RATE = 1.0 / rf.BYTE_TIME_S
ROBOTS = (0, 1, 2)
POLICIES = ('round robin', 'thesis', 'packed')


class RoundRobin(LinkScheduler):
    """The reference: thesis frames, latest command wins, robots served in turn."""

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


def make_load(kind: str, rng: random.Random, duration: float, hold: float = 0.3,
              on_images: bool = False):
    """[(time, robot, (way, power))] of every command message: at a random phase to the
    ticks, or (on_images) at the image times themselves, as in the lockstep runner."""
    phase = rng.uniform(0.0, IMAGE_S)
    if on_images:
        phase = 0.0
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


def make_scheduler(policy: str, tick: float, **kw) -> LinkScheduler:
    fmt = rf.FrameFormat.THESIS if policy == 'round robin' else rf.FrameFormat(policy)
    kw.setdefault('lead', default_lead(fmt, tick))
    if policy == 'round robin':
        return RoundRobin(tick=tick, **kw)
    return LinkScheduler(tick=tick, frame_format=fmt, **kw)


def simulate(sched: LinkScheduler, load, duration: float, tick: float,
             late: Callable[[], float] = lambda: 0.0,
             tick_first: bool = False) -> list[tuple[float, SentPacket]]:
    """Feeds the load, polls at ticks; returns [(write time, packet)]. tick_first: a
    command that comes at a tick's own instant reaches the scheduler after that poll."""
    sent, i, k = [], 0, 0
    while True:
        t = k * tick + late()
        if t > duration:
            break
        while i < len(load) and (load[i][0] < t - 1e-12 if tick_first else load[i][0] <= t):
            ta, r, v = load[i]
            sched.command(r, list(v), ta)
            i += 1
        sent += [(t, p) for p in sched.poll_packets(t)]
        k += 1
    return sent


def triples(sent) -> list[dict]:
    """Every triple: robot, value, its packet's first byte on the wire, its last byte on the
    wire and at the receiver, its share of the packet's bytes."""
    line = VirtualLine()
    out: list[dict] = []
    packet: list[dict] = []     # the triples of the packet being written

    def close() -> None:
        for x in packet:        # the preamble shared by the packet's triples
            x['bytes'] += rf.PREAMBLE_MIN / len(packet)
        packet.clear()

    for t, p in sent:
        line.push(p.data, t)
        rx = [tt for tt, _ in line.due(math.inf)]
        assert len(rx) == len(p.frames), 'the receiver must decode every triple written'
        if not p.continues:
            close()
        for f, t_rx in zip(p.frames, rx):
            x = {'robot': f.robot, 'value': (f.way, f.power), 'first': f.start, 'end': f.end,
                 'rx': t_rx, 'bytes': float(rf.TRIPLE_BYTES), 'opens': not p.continues}
            out.append(x)
            packet.append(x)
    close()
    assert line.bytes_dropped == 0
    return out


def longest_gap(items, key: str, t_a: float, t_end: float) -> float:
    gap = 0.0
    for r in ROBOTS:
        ts = sorted(x[key] for x in items if x['robot'] == r and t_a < x[key] <= t_end)
        gap = max([gap] + [b - a for a, b in zip(ts, ts[1:])])
    return gap


def measure(load, sent) -> dict:
    t_end = load[-1][0]
    t_a = load[0][0] + 0.5  # after the start-up
    items = triples(sent)
    span = BYTE_RATE * (t_end - t_a)
    flow = [x for x in items if t_a <= x['first'] < t_end]
    by_robot = {r: [x for x in items if x['robot'] == r] for r in ROBOTS}
    # Each new value (a message whose value differs from the robot's previous one): served if
    # a triple carrying it started before the next new value arrived, superseded if not.
    changes: dict[int, list[tuple[float, tuple]]] = {r: [] for r in ROBOTS}
    for ta, r, v in load:
        if not changes[r] or changes[r][-1][1] != v:
            changes[r].append((ta, v))
    new_ids: set[int] = set()
    age_rx, age_first, superseded = [], [], 0
    for r, vals in changes.items():
        for j, (ta, v) in enumerate(vals[1:], start=1):
            replaced = vals[j + 1][0] if j + 1 < len(vals) else math.inf
            x = next((x for x in by_robot[r] if x['first'] >= ta - 1e-9 and x['value'] == v),
                     None)
            if x is not None and x['first'] < replaced:
                new_ids.add(id(x))
                age_rx.append(x['rx'] - ta)
                age_first.append(x['first'] - ta)
            else:
                superseded += 1
                # Its age: until the robot runs a newer value (what it waited for, served
                # or not, so that policies serving different values compare fairly).
                later = [vv for tt, vv in vals[j + 1:]]
                y = next((y for y in by_robot[r] if y['first'] >= replaced - 1e-9
                          and y['value'] in later), None)
                if y is not None:
                    age_rx.append(y['rx'] - ta)
    keep_alive = sum(x['bytes'] for x in flow if id(x) not in new_ids and x['value'] != (5, 0))
    n = len(age_rx) + superseded
    return {'use': sum(x['bytes'] for x in flow) / span, 'keep_alive': keep_alive / span,
            'gap': longest_gap(items, 'end', t_a, t_end),
            'gap_rx': longest_gap(items, 'rx', t_a, t_end),
            'age50': percentile(age_rx, 50), 'age95': percentile(age_rx, 95),
            'first50': percentile(age_first, 50),
            'superseded': superseded / n if n else math.nan,
            'per_packet': len(flow) / max(1, sum(x['opens'] for x in flow))}


def scenario(policy: str, kind: str, seeds: int, duration: float, ticks: str = 'ideal',
             **kw) -> dict:
    pooled: dict[str, list] = {}
    for seed in range(seeds):
        rng = random.Random(1000 * seed + (kind == 'image'))
        lockstep = ticks == 'lockstep'
        load = make_load(kind, rng, duration, on_images=lockstep)
        tick = rf.TRIPLE_TIME_S if policy == 'packed' else rf.FRAME_TIME_S
        sched = make_scheduler(policy, tick, **kw)
        jr = random.Random(seed + 77)
        late = (lambda g=jr: g.uniform(0, 0.008)) if ticks == 'jitter' else (lambda: 0.0)
        m = measure(load, simulate(sched, load, duration + 0.5, tick, late, tick_first=lockstep))
        for k, v in m.items():
            pooled.setdefault(k, []).append(v)
    out = {k: (max(v) if k.startswith('gap') else sum(v) / len(v)) for k, v in pooled.items()}
    out.update(policy=policy, load=kind, ticks=ticks)
    return out


def poll_cost(policy: str, n: int) -> float:
    """Wall microseconds per command+poll pair on this machine (3 robots, the policy's tick)."""
    tick = rf.TRIPLE_TIME_S if policy == 'packed' else rf.FRAME_TIME_S
    sched = make_scheduler(policy, tick)
    t0 = time.perf_counter()
    for k in range(n):
        t = k * tick
        sched.command(k % 3, [8, k % 11], t)
        sched.poll_packets(t)
    return (time.perf_counter() - t0) / n * 1e6


FIGURES = (('link use', 'use', '%', 100), ('keep-alive share', 'keep_alive', '%', 100),
           ('longest refresh gap at receiver', 'gap_rx', 'ms', 1000),
           ('median command age at robot', 'age50', 'ms', 1000),
           ('p95 command age at robot', 'age95', 'ms', 1000))


def run(quick: bool = False) -> list[dict]:
    seeds, duration = (2, 10.0) if quick else (5, 60.0)
    rows: list[dict] = []
    table = []
    for kind, ticks in (('image', 'ideal'), ('behaviour', 'ideal'), ('behaviour', 'jitter'),
                        ('behaviour', 'lockstep')):
        res = {p: scenario(p, kind, seeds, duration, ticks) for p in POLICIES}
        table += list(res.values())
        for fig, key, unit, scale in FIGURES:
            v, ref = res['packed'][key] * scale, res['thesis'][key] * scale
            rows.append({'benchmark': f'rf_link {kind} load, {ticks} ticks',
                         'figure': f'{fig} (packed vs thesis frames)',
                         'value': round(v, 2), 'unit': unit, 'reference': round(ref, 2),
                         'ratio': round(v / ref, 3) if ref else math.nan})
    n = 20000 if quick else 100000
    c_th, c_pk = poll_cost('thesis', n), poll_cost('packed', n)
    rows.append({'benchmark': 'rf_link scheduler cost',
                 'figure': 'command + poll (packed vs thesis frames)',
                 'value': round(c_pk, 2), 'unit': 'us', 'reference': round(c_th, 2),
                 'ratio': round(c_pk / c_th, 3)})
    run.table = table  # for main()
    return rows


def print_table(table: list[dict]) -> None:
    print(f'{"load":<10} {"ticks":<9} {"policy":<12} {"link use":>9} {"keep-alive":>10} '
          f'{"gap wire":>9} {"gap rx":>8} {"age p50":>8} {"age p95":>8} {"1st byte":>8} '
          f'{"superseded":>10} {"per pkt":>7}')
    for s in table:
        print(f'{s["load"]:<10} {s["ticks"]:<9} {s["policy"]:<12} {100 * s["use"]:8.1f}% '
              f'{100 * s["keep_alive"]:9.1f}% {1000 * s["gap"]:7.1f}ms {1000 * s["gap_rx"]:6.1f}ms '
              f'{1000 * s["age50"]:6.1f}ms {1000 * s["age95"]:6.1f}ms '
              f'{1000 * s["first50"]:6.1f}ms {100 * s["superseded"]:9.1f}% '
              f'{s["per_packet"]:7.2f}')


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true')
    a = ap.parse_args()
    t0 = time.perf_counter()
    rows = run(a.quick)
    print_table(run.table)
    print(f'({time.perf_counter() - t0:.1f} s, load average {os.getloadavg()[0]:.1f})\n')
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import print_rows
    print_rows(rows, f'quick={a.quick}')


if __name__ == '__main__':
    main()
