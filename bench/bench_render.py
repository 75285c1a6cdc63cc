"""Simulator render (and physics) speed.

    .venv/bin/python bench/bench_render.py [--quick]
    .venv/bin/python bench/bench_render.py --against REV   # A/B against render.py of git REV

Times Renderer.render() on a playing world (chasers, the ball and six robots moving) for a
few camera set-ups. The reference, measured in the same run on the same frames, is a naive
renderer of the same scene: the static field redrawn every frame and fresh Gaussian noise
drawn every frame (what the pre-rendered background and pre-computed noise save). The
issue's target is under 1.5 ms at 320x240 with noise. The physics row compares one 40 ms
world step with the 40 ms it simulates (the ratio is the fraction of real time it takes).
"""
from __future__ import annotations

import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from soccer_msgs_py.camera import FRAME_PERIOD_S, CameraModel
from soccer_sim.renderer import Renderer
from soccer_sim.world import SimConfig, SimWorld

TARGET_MS = 1.5


def _worlds(n: int) -> list[SimWorld]:
    """n snapshots of a game in play (rendering reads only the poses)."""
    w = SimWorld(SimConfig(seed=1, opponent='chasers'))
    out = []
    for i in range(n):
        for k in range(3):
            w.receive_frame(k, (8, 7, 9, 4)[(i // 10 + k) % 4], 7)
        w.step(FRAME_PERIOD_S)
        out.append((w.home_poses(), w.opponent_poses(), w.ball_position))
    return out


class NaiveRenderer(Renderer):
    """The same drawing, without the savings: background redrawn, noise drawn, every frame."""

    def render_poses(self, home, opponents, ball):
        self._background = self._draw_background()
        noise, self._noise = self._noise, []
        img = super().render_poses(home, opponents, ball)
        self._noise = noise
        if self.noise > 0:
            n = self._rng.normal(0.0, self.noise, img.shape)
            img = np.clip(img + n, 0, 255).astype(np.uint8)
        return img


def _time_ms(r: Renderer, states, rounds: int, clock=time.perf_counter) -> float:
    best = []
    for _ in range(rounds):
        t0 = clock()
        for h, o, b in states:
            r.render_poses(h, o, b)
        best.append((clock() - t0) / len(states) * 1000.0)
    return statistics.median(best)


def _renderer_at(rev: str, tmp: str):
    """The Renderer class of soccer_sim as it was at git revision rev (renderer.py; render.py
    in revisions before the package split)."""
    root = Path(__file__).resolve().parent.parent
    for name in ('renderer.py', 'render.py'):
        shown = subprocess.run(['git', '-C', str(root), 'show',
                                f'{rev}:src/soccer_sim/soccer_sim/{name}'],
                               capture_output=True, text=True)
        if shown.returncode == 0:
            break
    shown.check_returncode()
    src = shown.stdout
    path = Path(tmp) / 'render_at_rev.py'
    path.write_text(src.replace('from .world import', 'from soccer_sim.world import'))
    spec = importlib.util.spec_from_file_location('render_at_rev', path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.Renderer


def against(rev: str, frames: int = 200, rounds: int = 9) -> list[dict]:
    """A/B in one process: render.py of revision rev and the current one, rounds alternating."""
    states = _worlds(frames)
    setups = [('320x240 noise 2 (default)', CameraModel.default(320, 240), {'noise': 2.0}),
              ('320x240 no noise', CameraModel.default(320, 240), {'noise': 0.0}),
              ('640x480 noise 2', CameraModel.default(640, 480), {'noise': 2.0})]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        old_cls = _renderer_at(rev, tmp)
        for name, cam, kw in setups:
            old, new = old_cls(cam, **kw), Renderer(cam, **kw)
            t_old, t_new = [], []
            for _ in range(rounds):
                t_old.append(_time_ms(old, states, 1))
                t_new.append(_time_ms(new, states, 1))
            o, n = statistics.median(t_old), statistics.median(t_new)
            rows.append({'benchmark': 'render', 'figure': f'A/B {name}: now vs {rev}',
                         'value': round(n, 4), 'unit': 'ms/frame',
                         'reference': round(o, 4), 'ratio': round(n / o, 4)})
    return rows


def run(quick: bool = False) -> list[dict]:
    frames = 50 if quick else 200
    rounds = 3 if quick else 9
    states = _worlds(frames)
    setups = [
        ('320x240 noise 2 (default)', CameraModel.default(320, 240), {'noise': 2.0}),
        ('320x240 no noise', CameraModel.default(320, 240), {'noise': 0.0}),
        ('320x240 noise+distortion+blur',
         CameraModel.default(320, 240, distortion=(-0.2, 0.04, 0, 0, 0)),
         {'noise': 2.0, 'blur': 0.8}),
        ('640x480 noise 2', CameraModel.default(640, 480), {'noise': 2.0}),
    ]
    # Rounds interleave the set-ups so that a machine shared with others loads them alike.
    fast = [Renderer(cam, **kw) for _, cam, kw in setups]
    naive = [NaiveRenderer(cam, **kw) for _, cam, kw in setups]
    t_fast = [[] for _ in setups]
    t_naive = [[] for _ in setups]
    few = states[:10]
    for _ in range(rounds):
        for i in range(len(setups)):
            t_fast[i].append(_time_ms(fast[i], states, 1))
            t_naive[i].append(_time_ms(naive[i], few, 1))
    rows = []
    for i, (name, _, _) in enumerate(setups):
        f, n = statistics.median(t_fast[i]), statistics.median(t_naive[i])
        rows.append({'benchmark': 'render', 'figure': name, 'value': round(f, 4),
                     'unit': 'ms/frame', 'reference': round(n, 4), 'ratio': round(f / n, 4)})
    rows.append({'benchmark': 'render', 'figure': '320x240 default vs 1.5 ms target',
                 'value': rows[0]['value'], 'unit': 'ms/frame', 'reference': TARGET_MS,
                 'ratio': round(rows[0]['value'] / TARGET_MS, 4)})
    # CPU time of this process: what the frame costs, less sensitive to other loads.
    cpu = _time_ms(fast[0], states, rounds, time.process_time)
    rows.append({'benchmark': 'render', 'figure': '320x240 default, CPU time vs 1.5 ms target',
                 'value': round(cpu, 4), 'unit': 'ms/frame', 'reference': TARGET_MS,
                 'ratio': round(cpu / TARGET_MS, 4)})
    w = SimWorld(SimConfig(seed=1, opponent='chasers'))
    n = 100 if quick else 750
    t0 = time.perf_counter()
    for i in range(n):
        w.receive_frame(i % 3, 8, 6)
        w.step(FRAME_PERIOD_S)
    step_ms = (time.perf_counter() - t0) / n * 1000.0
    rows.append({'benchmark': 'physics', 'figure': 'SimWorld.step(0.04), chasers (8 substeps)',
                 'value': round(step_ms, 4), 'unit': 'ms/frame', 'reference': 40.0,
                 'ratio': round(step_ms / 40.0, 4)})
    return rows


def main() -> None:
    quick = '--quick' in sys.argv
    if '--against' in sys.argv:
        rows = against(sys.argv[sys.argv.index('--against') + 1])
    else:
        rows = run(quick)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run_all import print_rows
    print_rows(rows, f'quick={quick}')


if __name__ == '__main__':
    main()
