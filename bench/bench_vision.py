"""Vision benchmark: speed against an OpenCV reference pipeline, and accuracy per disturbance.

    .venv/bin/python bench/bench_vision.py [--quick]

Speed: our pipeline (VisionPipeline.process: classification, RLE + run joining, selection,
sub-pixel centres, undistortion and height projection) against a plain OpenCV pipeline on
the same frames, timed interleaved frame by frame so both see the same machine load:
cvtColor to HSV, inRange and connectedComponentsWithStats per colour, undistortPoints of
the centroids. Accuracy: the test renderer's frames (tests/vision_render.py), scored against
its ground truth; the reference of an accuracy row is the issue's target.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'tests'))

from soccer_vision.pipeline import VisionPipeline  # noqa: E402
from vision_render import DISTURBANCES, VisionRenderer, make_camera, random_scene  # noqa: E402
from vision_score import evaluate  # noqa: E402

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


def speed(size: tuple[int, int], frames: int, repeats: int) -> list[dict]:
    cam = make_camera(*size)
    ren = VisionRenderer(cam)
    pipe = VisionPipeline(cam)
    rng = np.random.default_rng(7)
    imgs = [ren.render(random_scene(rng, n_specks=20), noise=4.0, rng=rng) for _ in range(frames)]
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
    res = f'{size[0]}x{size[1]}'
    return [
        {'benchmark': 'vision', 'figure': f'ms per frame {res} (median)', 'value': mo,
         'unit': 'ms', 'reference': mr, 'ratio': mo / mr},
        {'benchmark': 'vision', 'figure': f'ms per frame {res} vs target', 'value': mo,
         'unit': 'ms', 'reference': SPEED_TARGET_MS[size], 'ratio': mo / SPEED_TARGET_MS[size]},
    ]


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
            {'benchmark': 'vision', 'figure': f'{res} {name} false positives',
             'value': float(r['false_positives']), 'unit': 'count', 'reference': 0.0,
             'ratio': float('nan') if r['false_positives'] == 0 else float('inf')},
        ]
    return rows


def run(quick: bool = False) -> list[dict]:
    rows: list[dict] = []
    for size in ((320, 240), (640, 480)):
        rows += speed(size, frames=5 if quick else 20, repeats=3 if quick else 10)
    for size in ((320, 240), (640, 480)):
        rows += accuracy(size, frames=5 if quick else 40)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true')
    args = ap.parse_args()
    rows = run(args.quick)
    print(f'{"figure":42s} {"value":>10s} {"unit":>8s} {"reference":>10s} {"ratio":>7s}')
    for r in rows:
        print(f'{r["figure"]:42s} {r["value"]:10.4g} {r["unit"]:>8s} {r["reference"]:10.4g} '
              f'{r["ratio"]:7.3g}')


if __name__ == '__main__':
    main()
