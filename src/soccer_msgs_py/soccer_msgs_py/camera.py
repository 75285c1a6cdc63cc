"""Pinhole camera with plumb_bob distortion, mounted above the field.

The simulator projects the world through this model and vision inverts it, so both agree by
construction (INTERFACES.md, "The camera"). Pure numpy.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

# Thesis 3.3.3 / INTERFACES.md: the camera is 1.5 m above the centre spot, looking down, and
# the 320 px image width spans 2.08 m of floor (same metres per pixel at any resolution).
DEFAULT_HEIGHT = 1.5
DEFAULT_FLOOR_SPAN = 2.08
DEFAULT_WIDTH = 320
DEFAULT_HEIGHT_PX = 240
DEFAULT_RATE_HZ = 25.0  # thesis 1.3
FRAME_PERIOD_S = 1.0 / DEFAULT_RATE_HZ  # one camera frame: 40 ms
# Optical frame looking straight down: x along field +x, y along field -y, z down.
DEFAULT_QUATERNION = (1.0, 0.0, 0.0, 0.0)


def quaternion_to_matrix(q: tuple[float, float, float, float]) -> np.ndarray:
    x, y, z, w = q
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@dataclass(frozen=True)
class CameraModel:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    # plumb_bob: k1, k2, p1, p2, k3 (OpenCV order, as in sensor_msgs/CameraInfo).
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    position: tuple[float, float, float] = (0.0, 0.0, DEFAULT_HEIGHT)
    orientation: tuple[float, float, float, float] = DEFAULT_QUATERNION
    _r: np.ndarray = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f'camera size must be positive, got {self.width}x{self.height}')
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError('focal lengths must be positive')
        object.__setattr__(self, '_r', quaternion_to_matrix(self.orientation))

    @classmethod
    def default(cls, width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT_PX,
                distortion: tuple[float, float, float, float, float] = (0.0,) * 5,
                camera_height: float = DEFAULT_HEIGHT) -> CameraModel:
        f = width * DEFAULT_HEIGHT / DEFAULT_FLOOR_SPAN
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0,
                   tuple(float(d) for d in distortion), (0.0, 0.0, camera_height))

    def with_pose(self, position, orientation) -> CameraModel:
        return replace(self, position=tuple(map(float, position)),
                       orientation=tuple(map(float, orientation)))

    @property
    def rotation(self) -> np.ndarray:
        """Optical frame -> field rotation matrix."""
        return self._r

    @property
    def k_matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def has_distortion(self) -> bool:
        return any(d != 0.0 for d in self.distortion)

    def metres_per_pixel(self, z: float = 0.0) -> float:
        """Approximate floor size of a pixel at height z (for a camera looking down)."""
        return (self.position[2] - z) / self.fx

    # --- forward: field points to pixels -------------------------------------------------
    def field_to_camera(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        return (p - np.asarray(self.position)) @ self._r  # R^T (p - t), row vectors

    def distort(self, xn: np.ndarray, yn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k1, k2, p1, p2, k3 = self.distortion
        if not self.has_distortion:
            return xn, yn
        r2 = xn * xn + yn * yn
        radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        xd = xn * radial + 2 * p1 * xn * yn + p2 * (r2 + 2 * xn * xn)
        yd = yn * radial + p1 * (r2 + 2 * yn * yn) + 2 * p2 * xn * yn
        return xd, yd

    def project(self, points: np.ndarray) -> np.ndarray:
        """Field points (N, 3) -> pixel coordinates (N, 2), distortion applied.

        Pixel (0, 0) is the centre of the top-left pixel (OpenCV and CameraInfo convention).
        """
        pc = self.field_to_camera(points)
        z = pc[:, 2]
        xn, yn = pc[:, 0] / z, pc[:, 1] / z
        xd, yd = self.distort(xn, yn)
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], axis=1)

    # --- inverse: pixels to the field plane --------------------------------------------------
    def undistort_normalized(self, uv: np.ndarray, iterations: int = 20) -> np.ndarray:
        """Pixels (N, 2) -> ideal normalised image coordinates (N, 2)."""
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        xd = (uv[:, 0] - self.cx) / self.fx
        yd = (uv[:, 1] - self.cy) / self.fy
        if not self.has_distortion:
            return np.stack([xd, yd], axis=1)
        k1, k2, p1, p2, k3 = self.distortion
        x, y = xd.copy(), yd.copy()
        for _ in range(iterations):  # fixed-point inversion, as OpenCV's undistortPoints
            r2 = x * x + y * y
            radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
            dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            x = (xd - dx) / radial
            y = (yd - dy) / radial
        return np.stack([x, y], axis=1)

    def pixel_to_plane(self, uv: np.ndarray, plane_z: float | np.ndarray = 0.0) -> np.ndarray:
        """Pixels (N, 2) -> field points (N, 2) on the horizontal plane(s) z = plane_z.

        Points whose ray does not meet the plane in front of the camera come back as NaN.
        """
        n = self.undistort_normalized(uv)
        rays = np.concatenate([n, np.ones((n.shape[0], 1))], axis=1) @ self._r.T
        t0 = np.asarray(self.position)
        dz = rays[:, 2]
        with np.errstate(divide='ignore', invalid='ignore'):
            s = (np.asarray(plane_z, dtype=float) - t0[2]) / dz
        s = np.where(s > 0, s, np.nan)
        return t0[:2] + rays[:, :2] * s[:, None]
