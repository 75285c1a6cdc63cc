"""Robot recognition (thesis 3.3.2): front patch order (Table 3.5), id (Table 3.4), pose.

Angles here are in the field frame (CCW from +x, degrees for the Table 3.5 rule as in the
thesis). Seen from above, a robot's left-front patch lies counter-clockwise of its
right-front patch, about 80 degrees apart (INTERFACES.md cover geometry).
"""
from __future__ import annotations

import math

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
    (mx0, my0), (mx1, my1), (mx2, my2) = (0.0, 0.0), cover.left_front, cover.right_front
    (px0, py0), (px1, py1), (px2, py2) = centre, left, right
    w0, w1, w2 = weights
    ws = w0 + w1 + w2
    w0, w1, w2 = w0 / ws, w1 / ws, w2 / ws
    mcx = w0 * mx0 + w1 * mx1 + w2 * mx2
    mcy = w0 * my0 + w1 * my1 + w2 * my2
    pcx = w0 * px0 + w1 * px1 + w2 * px2
    pcy = w0 * py0 + w1 * py1 + w2 * py2
    s = c = 0.0
    for w, mx, my, px, py in ((w0, mx0, my0, px0, py0), (w1, mx1, my1, px1, py1),
                              (w2, mx2, my2, px2, py2)):
        ax, ay, bx, by = mx - mcx, my - mcy, px - pcx, py - pcy
        s += w * (ax * by - ay * bx)   # rotation maximising sum w (p0 . R m0)
        c += w * (ax * bx + ay * by)
    th = math.atan2(s, c)
    ct, st = math.cos(th), math.sin(th)
    tx = pcx - (ct * mcx - st * mcy)
    ty = pcy - (st * mcx + ct * mcy)
    r2 = 0.0
    for mx, my, px, py in ((mx0, my0, px0, py0), (mx1, my1, px1, py1), (mx2, my2, px2, py2)):
        r2 += (px - (ct * mx - st * my + tx)) ** 2 + (py - (st * mx + ct * my + ty)) ** 2
    return tx, ty, normalize_angle(th), math.sqrt(r2 / 3.0)
