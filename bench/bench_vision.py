"""Vision benchmark: speed against an OpenCV reference pipeline, and accuracy per disturbance.

    .venv/bin/python bench/bench_vision.py [--quick]
    .venv/bin/python bench/bench_vision.py --against f5d49b6   # A/B against an older version

Speed: our pipeline (VisionPipeline.process: classification, RLE + run joining, selection,
sub-pixel centres, undistortion and height projection) against a plain OpenCV pipeline on
the same frames (the test renderer's, and the simulator's as a match sees them), timed
interleaved frame by frame so both see the same machine load:
cvtColor to HSV, inRange and connectedComponentsWithStats per colour, undistortPoints of
the centroids. Accuracy: the test renderer's frames (tests/support/vision_render.py), scored against
its ground truth; the reference of an accuracy row is the issue's target.
"""
from __future__ import annotations

import argparse
import importlib
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'tests', 'support'))

from vision_render import DISTURBANCES, VisionRenderer, make_camera, random_scene  # noqa: E402
from vision_score import evaluate  # noqa: E402

from soccer_vision.pipeline import VisionPipeline  # noqa: E402

# HSV ranges (OpenCV hue 0..180) of the reference: red, blue, yellow, magenta.
HSV_RANGES = [((0, 120, 60), (8, 255, 255)), ((105, 120, 60), (130, 255, 255)),
              ((22, 120, 60), (38, 255, 255)), ((140, 120, 60), (170, 255, 255))]
SPEED_TARGET_MS = {(320, 240): 2.0, (640, 480): 6.0}
TARGETS = {(320, 240): {'pos_median_mm': 1.5, 'head_median_deg': 1.5},
           (640, 480): {'pos_median_mm': 1.0, 'head_median_deg': 1.0}}


def opencv_reference(rgb: np.ndarray, k: np.ndarray, d: np.ndarray) -> list:
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    out = []
    for lo, hi in HSV_RANGES:
        mask = cv2.inRange(hsv, lo, hi)
        n, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n > 1:
            good = stats[1:, 4] >= 2
            pts = cents[1:][good].reshape(-1, 1, 2)
            if pts.size:
                out.append(cv2.undistortPoints(pts, k, d))
    return out


def _sim_frames(size: tuple[int, int], frames: int) -> list[np.ndarray]:
    """The simulator's images (what the match's vision sees): seed 1, every 0.2 s of play."""
    from soccer_msgs_py.camera import CameraModel
    from soccer_sim.renderer import Renderer
    from soccer_sim.world import SimConfig, SimWorld
    w = SimWorld(SimConfig(seed=1, opponent='chasers'))
    ren = Renderer(CameraModel.default(*size), seed=1)
    out = []
    for _ in range(frames):
        w.step(0.2)
        out.append(ren.render(w))
    return out


def speed(size: tuple[int, int], frames: int, repeats: int, source: str = 'bench') -> list[dict]:
    """source 'bench': the test renderer's frames (noise 4, 20 specks); 'sim': the simulator's."""
    cam = make_camera(*size)
    pipe = VisionPipeline(cam)
    if source == 'sim':
        imgs = _sim_frames(size, frames)
    else:
        ren = VisionRenderer(cam)
        rng = np.random.default_rng(7)
        imgs = [ren.render(random_scene(rng, n_specks=20), noise=4.0, rng=rng)
                for _ in range(frames)]
    k, d = cam.k_matrix, np.asarray(cam.distortion)
    for im in imgs[:3]:  # warm up
        pipe.process(im)
        opencv_reference(im, k, d)
    ours, ref = [], []
    for _ in range(repeats):
        for im in imgs:
            t0 = time.perf_counter()
            pipe.process(im)
            t1 = time.perf_counter()
            opencv_reference(im, k, d)
            t2 = time.perf_counter()
            ours.append(t1 - t0)
            ref.append(t2 - t1)
    mo, mr = statistics.median(ours) * 1e3, statistics.median(ref) * 1e3
    res = f'{size[0]}x{size[1]}' + (' simulator frames' if source == 'sim' else '')
    return [
        {'benchmark': 'vision', 'figure': f'ms per frame {res} (median)', 'value': mo,
         'unit': 'ms', 'reference': mr, 'ratio': mo / mr},
        {'benchmark': 'vision', 'figure': f'ms per frame {res} vs target', 'value': mo,
         'unit': 'ms', 'reference': SPEED_TARGET_MS[size], 'ratio': mo / SPEED_TARGET_MS[size]},
    ]


def _pipeline_at(rev: str, tmp: str):
    """VisionPipeline of the soccer_vision package as it was at git revision rev, imported
    under another name (its modules import each other relatively)."""
    name = 'soccer_vision_' + ''.join(c for c in rev if c.isalnum())
    tar = subprocess.run(['git', '-C', ROOT, 'archive', rev, 'src/soccer_vision/soccer_vision'],
                         check=True, capture_output=True).stdout
    subprocess.run(['tar', '-x', '-C', tmp], input=tar, check=True)
    shutil.move(os.path.join(tmp, 'src', 'soccer_vision', 'soccer_vision'), os.path.join(tmp, name))
    sys.path.insert(0, tmp)
    return importlib.import_module(name + '.pipeline').VisionPipeline


def _poses(res) -> list[tuple[float, ...]]:
    home = [(p.x, p.y, p.theta) for p in res.home if p.active]
    ball = [(res.ball.x, res.ball.y)] if res.ball.active else []
    return home + sorted(res.opponents) + ball


def in_play(pipelines: dict, seeds=(1, 2, 3), frames: int = 1500) -> dict:
    """Robot-frames lost by each pipeline in closed-loop play against chasers at 320x240 (the
    last one's output drives the strategy): all, and those with the robot beyond 0.86 m
    (a keeper in or at its goal, patches beyond the line)."""
    from soccer_msgs_py.camera import FRAME_PERIOD_S, CameraModel
    from soccer_msgs_py.types import WorldSnapshot
    from soccer_planner.automaton import Planner
    from soccer_sim.renderer import Renderer
    from soccer_sim.world import SimConfig, SimWorld
    from soccer_strategy.strategy import Strategy
    counts = {name: [0, 0] for name in pipelines}
    robots = [0, 0]
    cam = CameraModel.default(320, 240)
    for seed in seeds:
        w = SimWorld(SimConfig(seed=seed, opponent='chasers'))
        ren = Renderer(cam, seed=seed)
        pipes = {name: cls(cam) for name, cls in pipelines.items()}
        planner, strategy, paths = Planner(), Strategy(), {}
        for _ in range(frames):
            w.step(FRAME_PERIOD_S)
            img = ren.render(w)
            truth = w.ground_truth()
            for name, pipe in pipes.items():
                res = pipe.process(img)
                for rid, t in enumerate(truth.home):
                    p = res.home[rid]
                    if t.active and not (p.active and math.hypot(p.x - t.x, p.y - t.y) < 0.02):
                        counts[name][0] += 1
                        counts[name][1] += abs(t.x) > 0.86
            for t in truth.home:
                robots[0] += t.active
                robots[1] += t.active and abs(t.x) > 0.86
            snap = WorldSnapshot(stamp=w.time, home=tuple(res.home), opponents=tuple(res.opponents),
                                 ball=res.ball)
            out = strategy.update(snap, paths, w.time)
            for i, cmd in out.commands.items():
                w.receive_frame(i, cmd.way, cmd.power)
            paths = planner.paths(snap, out.goals)
    return {'robots': robots, **counts}


def _core_loop_ab(rev: str, old_cls, frames: int = 300, rounds: int = 3) -> list[dict]:
    """Vision's ms per frame inside bench_stack.core_loop (physics, render, vision, strategy,
    planner in turn), with the pipeline of rev and the current one swapped in, alternating."""
    import bench_stack

    import soccer_vision.pipeline as current
    times: dict[str, list[float]] = {rev: [], 'now': []}
    new_cls = current.VisionPipeline
    try:
        for _ in range(rounds):
            for name, cls in ((rev, old_cls), ('now', new_cls)):
                current.VisionPipeline = cls
                times[name].append(bench_stack.core_loop(frames)['ms_per_frame']['vision'])
    finally:
        current.VisionPipeline = new_cls
    o, n = statistics.median(times[rev]), statistics.median(times['now'])
    return [{'benchmark': 'vision', 'figure': f'A/B in core_loop: vision ms now vs {rev}',
             'value': n, 'unit': 'ms', 'reference': o, 'ratio': n / o}]


def against(rev: str, frames: int = 20, repeats: int = 5) -> list[dict]:
    """A/B in one process: the pipeline of revision rev and the current one, alternating on
    the same frames (each sees the same load). Also how far their reports are apart, and
    how many robots each loses in closed-loop play (in_play)."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        old_cls = _pipeline_at(rev, tmp)
        for size in ((320, 240), (640, 480)):
            cam = make_camera(*size)
            ren = VisionRenderer(cam)
            rng = np.random.default_rng(7)
            sets = {'bench': [ren.render(random_scene(rng, n_specks=20), noise=4.0, rng=rng)
                              for _ in range(frames)],
                    'simulator': _sim_frames(size, 2 * frames)}
            old, new = old_cls(cam), VisionPipeline(cam)
            for name, imgs in sets.items():
                t_old, t_new, apart, differ = [], [], 0.0, 0
                for k in range(repeats):
                    for im in imgs:
                        t0 = time.perf_counter()
                        a = old.process(im)
                        t1 = time.perf_counter()
                        b = new.process(im)
                        t2 = time.perf_counter()
                        t_old.append(t1 - t0)
                        t_new.append(t2 - t1)
                        if k == 0:
                            pa, pb = _poses(a), _poses(b)
                            if len(pa) != len(pb) or sorted(a.errors) != sorted(b.errors):
                                differ += 1
                            else:
                                apart = max([apart] + [math.hypot(p[0] - q[0], p[1] - q[1])
                                                       for p, q in zip(pa, pb)])
                mo, mn = statistics.median(t_old) * 1e3, statistics.median(t_new) * 1e3
                res = f'{size[0]}x{size[1]} {name} frames'
                rows += [
                    {'benchmark': 'vision', 'figure': f'A/B {res}: ms now vs {rev}', 'value': mn,
                     'unit': 'ms', 'reference': mo, 'ratio': mn / mo},
                    {'benchmark': 'vision', 'figure': f'A/B {res}: frames reporting other objects',
                     'value': float(differ), 'unit': 'frames', 'reference': float(len(imgs)),
                     'ratio': differ / len(imgs)},
                    {'benchmark': 'vision', 'figure': f'A/B {res}: largest position change',
                     'value': apart * 1e3, 'unit': 'mm', 'reference': 1.0, 'ratio': apart * 1e3},
                ]
        rows += _core_loop_ab(rev, old_cls)
        play = in_play({rev: old_cls, 'now': VisionPipeline})
        n_all, n_goal = play['robots']
        for name in (rev, 'now'):
            lost, lost_goal = play[name]
            rows += [
                {'benchmark': 'vision', 'figure': f'in play, robot-frames lost ({name})',
                 'value': float(lost), 'unit': 'frames', 'reference': float(n_all),
                 'ratio': lost / max(n_all, 1)},
                {'benchmark': 'vision', 'figure': f'in play, beyond 0.86 m, lost ({name})',
                 'value': float(lost_goal), 'unit': 'frames', 'reference': float(n_goal),
                 'ratio': lost_goal / max(n_goal, 1)},
            ]
    return rows


def accuracy(size: tuple[int, int], frames: int) -> list[dict]:
    rows = []
    res = f'{size[0]}x{size[1]}'
    for name in DISTURBANCES:
        r = evaluate(*size, name, frames, seed=101)
        rows += [
            {'benchmark': 'vision', 'figure': f'{res} {name} id rate', 'value': r['id_rate'],
             'unit': 'fraction', 'reference': 0.995, 'ratio': r['id_rate'] / 0.995},
            {'benchmark': 'vision', 'figure': f'{res} {name} position median',
             'value': r['pos_median_mm'], 'unit': 'mm', 'reference': TARGETS[size]['pos_median_mm'],
             'ratio': r['pos_median_mm'] / TARGETS[size]['pos_median_mm']},
            {'benchmark': 'vision', 'figure': f'{res} {name} heading median',
             'value': r['head_median_deg'], 'unit': 'deg',
             'reference': TARGETS[size]['head_median_deg'],
             'ratio': r['head_median_deg'] / TARGETS[size]['head_median_deg']},
            {'benchmark': 'vision', 'figure': f'{res} {name} ball rate', 'value': r['ball_rate'],
             'unit': 'fraction', 'reference': 0.99, 'ratio': r['ball_rate'] / 0.99},
            {'benchmark': 'vision', 'figure': f'{res} {name} opponent headings within 5 deg',
             'value': r['opp_head_rate'], 'unit': 'fraction', 'reference': 0.99,
             'ratio': r['opp_head_rate'] / 0.99},
            {'benchmark': 'vision', 'figure': f'{res} {name} false positives',
             'value': float(r['false_positives']), 'unit': 'count', 'reference': 0.0,
             'ratio': float('nan') if r['false_positives'] == 0 else float('inf')},
        ]
    return rows


def run(quick: bool = False) -> list[dict]:
    rows: list[dict] = []
    for size in ((320, 240), (640, 480)):
        rows += speed(size, frames=5 if quick else 20, repeats=3 if quick else 10)
        rows += speed(size, frames=10 if quick else 40, repeats=3 if quick else 5, source='sim')
    for size in ((320, 240), (640, 480)):
        rows += accuracy(size, frames=5 if quick else 40)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true')
    ap.add_argument('--against', metavar='REV',
                    help='only an A/B of speed and results against the pipeline of git '
                         'revision REV')
    args = ap.parse_args()
    rows = against(args.against) if args.against else run(args.quick)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import print_rows
    print_rows(rows, f'quick={args.quick}' + (f', against {args.against}' if args.against else ''))


if __name__ == '__main__':
    main()
