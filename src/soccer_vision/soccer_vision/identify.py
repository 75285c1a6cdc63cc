"""Robot recognition (thesis 3.3.2): front patch order (Table 3.5), id (Table 3.4), pose.

Angles here are in the field frame (CCW from +x, degrees for the Table 3.5 rule as in the
thesis). Seen from above, a robot's left-front patch lies counter-clockwise of its
right-front patch, about 80 degrees apart (INTERFACES.md cover geometry).
"""
from __future__ import annotations

import math

import numpy as np

from soccer_msgs_py.colors import PATTERN_ID, ColorId
from soccer_msgs_py.geometry import COVER, CoverGeometry, normalize_angle


def order_left_right(angle_a: float, angle_b: float) -> tuple[int, int]:
    """Which of two front patches is left: (left, right) as indices 0 (= A) or 1 (= B).

    Angles in degrees of each patch as seen from the centre patch, in (-180, 180]. Table 3.5:
    with C = A - B, when |C| <= 90 the patch with the larger angle is the left one (CCW);
    when |C| > 90 the pair straddles the +-180 wrap and the order flips.
    """
    c = angle_a - angle_b
    a_is_left = (c > 0) if abs(c) <= 90.0 else (c < 0)
    return (0, 1) if a_is_left else (1, 0)


def robot_id(left: ColorId, right: ColorId) -> int | None:
    """Table 3.4: yellow = 0, magenta = 1, read left-front then right-front; None if no robot."""
    return PATTERN_ID.get((ColorId(left), ColorId(right)))


def fit_pose(centre: tuple[float, float], left: tuple[float, float], right: tuple[float, float],
             weights: tuple[float, float, float] = (1.0, 1.0, 1.0),
             cover: CoverGeometry = COVER) -> tuple[float, float, float, float]:
    """Pose (x, y, theta) of the robot from its three patch centres, and the fit residual.

    A weighted least-squares rigid fit (2-D Kabsch) of the cover model's patch centres onto
    the measured ones: the heading uses all three patches, not just the front pair, and is
    well defined at any heading. The position is the fitted blue-disc centre.
    """
    model = np.array([(0.0, 0.0), cover.left_front, cover.right_front])
    meas = np.array([centre, left, right], dtype=float)
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    mc = w @ model
    pc = w @ meas
    m0 = model - mc
    p0 = meas - pc
    # rotation maximising sum w (p0 . R m0): theta = atan2(sum w (m x p), sum w (m . p))
    s = np.sum(w * (m0[:, 0] * p0[:, 1] - m0[:, 1] * p0[:, 0]))
    c = np.sum(w * (m0[:, 0] * p0[:, 0] + m0[:, 1] * p0[:, 1]))
    th = math.atan2(s, c)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    t = pc - rot @ mc
    resid = meas - (model @ rot.T + t)
    rms = float(np.sqrt(np.mean(np.sum(resid ** 2, axis=1))))
    return float(t[0]), float(t[1]), normalize_angle(th), rms
