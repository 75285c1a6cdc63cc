"""Alpha-beta tracking filters (ours, in place of the two-image extrapolation): position and
velocity of the ball and of each robot from its images, predicted to any time ahead.

Each image's measurement z at time t corrects the prediction p = x + v * dt by the residual
r = z - p: x = p + alpha * r, v = v + beta * r / dt. For a body at constant velocity the
estimate converges to the true motion with no lag; a jump in the residual larger than
`jump` (a bounce, a collision, a robot put back) restarts the velocity from the last two
images instead of letting the filter catch up over many.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from soccer_msgs_py.geometry import normalize_angle


@dataclass(frozen=True)
class Gains:
    alpha: float        # share of the position residual taken
    beta: float         # share of the residual per dt taken into the velocity
    jump: float         # a residual beyond this restarts the velocity (m or rad)
    max_gap: float      # images further apart than this (s) restart the track


class AlphaBeta:
    """One coordinate (or an angle, with `angular`) and its rate."""

    def __init__(self, gains: Gains, angular: bool = False) -> None:
        self.g = gains
        self.angular = angular
        self.t: float | None = None
        self.x = 0.0
        self.v = 0.0
        self._z_prev: float | None = None

    def reset(self) -> None:
        self.t, self._z_prev, self.v = None, None, 0.0

    def _diff(self, a: float, b: float) -> float:
        return normalize_angle(a - b) if self.angular else a - b

    def update(self, t: float, z: float) -> None:
        if self.t is None or not 1e-6 < t - self.t <= self.g.max_gap:
            self.t, self.x, self.v, self._z_prev = t, z, 0.0, z
            return
        dt = t - self.t
        r = self._diff(z, self.x + self.v * dt)
        if abs(r) > self.g.jump and self._z_prev is not None:
            # A bounce or a knock: the last two images say more than the history.
            self.v = self._diff(z, self._z_prev) / dt
            self.x = z
        else:
            self.x = self.x + self.v * dt + self.g.alpha * r
            self.v = self.v + self.g.beta * r / dt
        if self.angular:
            self.x = normalize_angle(self.x)
        self.t, self._z_prev = t, z

    def at(self, t: float) -> float:
        """The estimate extrapolated to time t."""
        if self.t is None:
            return math.nan
        x = self.x + self.v * (t - self.t)
        return normalize_angle(x) if self.angular else x


class PlanarTrack:
    """A body in the plane: x, y (and, with `heading`, its heading) with their rates."""

    def __init__(self, gains: Gains, heading_gains: Gains | None = None) -> None:
        self.fx, self.fy = AlphaBeta(gains), AlphaBeta(gains)
        self.fth = AlphaBeta(heading_gains, angular=True) if heading_gains else None

    def reset(self) -> None:
        for f in (self.fx, self.fy, self.fth):
            if f is not None:
                f.reset()

    @property
    def started(self) -> bool:
        return self.fx.t is not None

    def update(self, t: float, x: float, y: float, heading: float | None = None) -> None:
        self.fx.update(t, x)
        self.fy.update(t, y)
        if self.fth is not None and heading is not None:
            self.fth.update(t, heading)

    @property
    def velocity(self) -> tuple[float, float]:
        return (self.fx.v, self.fy.v)

    @property
    def yaw_rate(self) -> float:
        return self.fth.v if self.fth is not None else 0.0

    def position_at(self, t: float) -> tuple[float, float]:
        return (self.fx.at(t), self.fy.at(t))

    def heading_at(self, t: float) -> float:
        return self.fth.at(t) if self.fth is not None else math.nan
