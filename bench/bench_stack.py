"""Benchmark of the whole stack.

    .venv/bin/python bench/bench_stack.py [--quick]

1. The in-process lockstep runner at 320x240 with rendering and vision (target: at least 10x
   real time, i.e. 4 ms of this machine per 40 ms frame). Reference, measured in the same
   run: the same cores (SimWorld, Renderer, VisionPipeline, Planner, Strategy) in a plain
   loop with no ROS at all, so the ratio is what the nodes and the executor add. The two are
   run in turns, three rounds each, and the medians compared (a shared machine's load comes
   and goes within seconds). The runner's profile (of its median round) says where the time
   goes: per node's callbacks, the simulator's step (physics, rendering, publishing), and
   the executor and messages around them.
2. `soccer-match` (every node its own process, 25 Hz real time): compute latency p95 (image
   arrival to the strategy output made from it; target <= 10 ms) against the vision-only
   latency measured in the same match, and the CPU of all nodes (target <= one core)
   against one core.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from soccer_msgs_py.camera import FRAME_PERIOD_S

ROOT = Path(__file__).resolve().parent.parent


def core_loop(frames: int, seed: int = 1, opponent: str = 'chasers', width: int = 320,
              height: int = 240) -> dict:
    """The stack's cores with no ROS: render, vision, plan, strategy, commands to the robots."""
    from soccer_msgs_py.camera import CameraModel
    from soccer_msgs_py.types import WorldSnapshot
    from soccer_planner.automaton import Planner
    from soccer_sim.renderer import Renderer
    from soccer_sim.world import SimConfig, SimWorld
    from soccer_strategy.strategy import Strategy
    from soccer_vision.pipeline import VisionPipeline

    cam = CameraModel.default(width, height)
    w = SimWorld(SimConfig(seed=seed, opponent=opponent))
    r = Renderer(cam, seed=seed)
    vision = VisionPipeline(cam)
    planner = Planner()
    strategy = Strategy()
    paths: dict = {}
    t = {'render': 0.0, 'vision': 0.0, 'planner': 0.0, 'strategy': 0.0, 'physics': 0.0}
    clock = time.perf_counter
    t_all = clock()
    cpu0 = time.process_time()
    for _ in range(frames):
        t0 = clock()
        w.step(FRAME_PERIOD_S)
        t1 = clock()
        img = r.render(w)
        t2 = clock()
        res = vision.process(img)
        t3 = clock()
        snap = WorldSnapshot(stamp=w.time, home=tuple(res.home),
                             opponents=tuple(res.opponents), ball=res.ball)
        out = strategy.update(snap, paths, w.time)
        for i, cmd in out.commands.items():
            w.receive_frame(i, cmd.way, cmd.power)
        t4 = clock()
        paths = planner.paths(snap, out.goals)
        t5 = clock()
        t['physics'] += t1 - t0
        t['render'] += t2 - t1
        t['vision'] += t3 - t2
        t['strategy'] += t4 - t3
        t['planner'] += t5 - t4
    wall = clock() - t_all
    cpu = time.process_time() - cpu0
    return {'wall': wall, 'frames': frames, 'rtf': frames * FRAME_PERIOD_S / wall,
            'rtf_cpu': frames * FRAME_PERIOD_S / cpu,
            'ms_per_frame': {k: 1000 * v / frames for k, v in t.items()}}


def runner_loop(frames: int, seed: int = 1, opponent: str = 'chasers', width: int = 320,
                height: int = 240, executor: str = 'events') -> dict:
    from soccer_bringup.config import MatchConfig
    from soccer_bringup.lockstep import LockstepMatch
    cfg = MatchConfig(duration=frames * FRAME_PERIOD_S, seed=seed, opponent=opponent,
                      width=width, height=height, executor=executor, log_level='warn')
    with LockstepMatch(cfg) as m:
        for _ in range(10):  # warm-up: first callbacks, discovery
            m.step()
        m.timer.seconds = dict.fromkeys(m.timer.seconds, 0.0)
        m.step_seconds, m.frames_stepped, m.compute = 0.0, 0, []
        m.cpu0 = time.process_time()
        t0 = time.perf_counter()
        for _ in range(frames):
            m.step()
        return m.summary(time.perf_counter() - t0).to_dict()


def multiprocess_match(duration: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / 'summary.json'
        cmd = [str(Path(sys.executable).parent / 'soccer-match'), '--duration', str(duration),
               '--summary', str(summary), '--no-progress', '--log-dir', str(Path(tmp) / 'logs')]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=duration * 4 + 120)
        if not summary.exists():
            raise RuntimeError(f'soccer-match failed ({p.returncode}): {p.stderr[-500:]}')
        return json.loads(summary.read_text())


def _median_round(results: list[dict], key: Callable[[dict], float]) -> dict:
    return sorted(results, key=key)[len(results) // 2]


def run(quick: bool = False) -> list[dict]:
    frames = 250 if quick else 750
    rows = []
    cores, runners = [], []
    for _ in range(3):   # in turns: both see the same load
        cores.append(core_loop(frames))
        runners.append(runner_loop(frames))
    core = _median_round(cores, lambda c: c['rtf'])
    rn = _median_round(runners, lambda r: r['real_time_factor'])
    rtf = rn['real_time_factor']
    rows.append({'benchmark': 'stack',
                 'figure': 'in-process runner 320x240, x real time (target >= 10)',
                 'value': rtf, 'unit': 'x', 'reference': core['rtf'],
                 'ratio': rtf / core['rtf']})
    ms = 1000 * FRAME_PERIOD_S / rtf
    core_ms = 1000 * FRAME_PERIOD_S / core['rtf']
    rows.append({'benchmark': 'stack',
                 'figure': 'in-process runner, ms per 40 ms frame (target <= 4) vs the cores alone',
                 'value': ms, 'unit': 'ms', 'reference': core_ms, 'ratio': ms / core_ms})
    single = runner_loop(frames // 3, executor='single')
    rows.append({'benchmark': 'stack',
                 'figure': 'in-process runner: EventsExecutor vs SingleThreadedExecutor, '
                           'x real time',
                 'value': rtf, 'unit': 'x', 'reference': single['real_time_factor'],
                 'ratio': rtf / single['real_time_factor']})
    rows.append({'benchmark': 'stack',
                 'figure': 'in-process runner, x real time per CPU second of the process',
                 'value': rn['real_time_factor_cpu'], 'unit': 'x', 'reference': core['rtf_cpu'],
                 'ratio': rn['real_time_factor_cpu'] / core['rtf_cpu']})
    per = rn['profile_ms_per_frame']
    for k, v in sorted(per.items(), key=lambda kv: -kv[1]):
        rows.append({'benchmark': 'stack', 'figure': f'runner ms/frame: {k}', 'value': v,
                     'unit': 'ms', 'reference': 40.0, 'ratio': v / 40.0})
    for k, v in core['ms_per_frame'].items():
        rows.append({'benchmark': 'stack', 'figure': f'cores without ROS ms/frame: {k}',
                     'value': v, 'unit': 'ms', 'reference': 40.0, 'ratio': v / 40.0})
    mp = multiprocess_match(20.0 if quick else 60.0)
    cl, vl = mp['compute_latency'], mp['vision_latency']
    rows.append({'benchmark': 'stack',
                 'figure': 'soccer-match compute latency p95 (target <= 10 ms) vs vision p95',
                 'value': cl['p95_ms'], 'unit': 'ms', 'reference': vl['p95_ms'],
                 'ratio': (cl['p95_ms'] / vl['p95_ms']) if cl['p95_ms'] and vl['p95_ms'] else None})
    rows.append({'benchmark': 'stack', 'figure': 'soccer-match compute latency p50',
                 'value': cl['p50_ms'], 'unit': 'ms', 'reference': vl['p50_ms'],
                 'ratio': (cl['p50_ms'] / vl['p50_ms']) if cl['p50_ms'] and vl['p50_ms'] else None})
    rows.append({'benchmark': 'stack', 'figure': 'soccer-match CPU of all nodes (target <= 1 core)',
                 'value': mp['cpu_cores'], 'unit': 'cores', 'reference': 1.0,
                 'ratio': mp['cpu_cores']})
    for k, v in sorted(mp['cpu_seconds'].items()):
        rows.append({'benchmark': 'stack', 'figure': f'soccer-match CPU: {k}',
                     'value': v / mp['wall_time'], 'unit': 'cores', 'reference': 1.0,
                     'ratio': v / mp['wall_time']})
    rows.append({'benchmark': 'stack', 'figure': 'soccer-match frames dropped (vision+strategy)',
                 'value': sum(mp['dropped'].values()), 'unit': 'frames',
                 'reference': mp['frames'].get('sim'), 'ratio': None})
    return rows


def main() -> None:
    quick = '--quick' in sys.argv
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import format_table, machine
    rows = run(quick)
    print(f'# {machine()}; quick={quick}')
    print(format_table(rows))


if __name__ == '__main__':
    main()
