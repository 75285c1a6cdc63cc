"""The alpha-beta tracking filters (soccer_strategy.tracking)."""
from __future__ import annotations

import math

import numpy as np

from soccer_msgs_py.geometry import normalize_angle
from soccer_strategy.tracking import AlphaBeta, Gains, PlanarTrack

G = Gains(alpha=0.8, beta=0.5, jump=0.05, max_gap=0.2)
DT = 0.04


def test_constant_velocity_is_tracked_without_lag_and_predicted_ahead():
    tr = PlanarTrack(G, G)
    vx, vy, w = 0.31, -0.17, 0.9
    for k in range(40):
        t = k * DT
        tr.update(t, 0.1 + vx * t, -0.2 + vy * t, normalize_angle(3.0 + w * t))
    t = 39 * DT
    assert tr.velocity == (tr.fx.v, tr.fy.v)
    assert abs(tr.fx.v - vx) < 1e-3 and abs(tr.fy.v - vy) < 1e-3
    assert abs(tr.yaw_rate - w) < 1e-3
    # 0.12 s ahead: where the body will be then.
    x, y = tr.position_at(t + 0.12)
    assert abs(x - (0.1 + vx * (t + 0.12))) < 1e-3 and abs(y - (-0.2 + vy * (t + 0.12))) < 1e-3
    th = tr.heading_at(t + 0.12)
    assert abs(normalize_angle(th - (3.0 + w * (t + 0.12)))) < 1e-3   # across the +-pi seam


def test_noisy_constant_velocity_is_smoothed():
    rng = np.random.default_rng(2)
    f = AlphaBeta(Gains(alpha=0.5, beta=0.15, jump=1.0, max_gap=0.2))
    errs, raw = [], []
    for k in range(200):
        t = k * DT
        z = 0.25 * t + rng.normal(0.0, 0.003)
        f.update(t, z)
        if k > 50:
            errs.append(f.x - 0.25 * t)
            raw.append(z - 0.25 * t)
    assert np.std(errs) < 0.8 * np.std(raw)
    assert abs(f.v - 0.25) < 0.05


def test_a_bounce_restarts_the_velocity_from_the_last_two_images():
    f = AlphaBeta(G)
    for k in range(20):
        f.update(k * DT, 0.5 * k * DT)           # +0.5 m/s
    x0 = f.x
    f.update(20 * DT, x0 - 0.5 * DT)             # bounced: -0.5 m/s (residual 4 cm)
    f.update(21 * DT, x0 - 1.0 * DT)
    f.update(22 * DT, x0 - 1.5 * DT)
    assert abs(f.v + 0.5) < 0.08


def test_a_gap_restarts_the_track_at_the_new_position():
    f = AlphaBeta(G)
    for k in range(10):
        f.update(k * DT, 0.3 * k * DT)
    f.update(10 * DT + 1.0, 5.0)
    assert f.x == 5.0 and f.v == 0.0
    assert math.isnan(AlphaBeta(G).at(1.0))
