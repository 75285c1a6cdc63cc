"""Camera model and grid geometry against independent expectations (OpenCV, INTERFACES.md)."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.geometry import FIELD, GRID


def test_default_camera_spans_2_08_m_at_any_resolution():
    for w, h in ((320, 240), (640, 480), (1280, 960)):
        cam = CameraModel.default(w, h)
        left = cam.pixel_to_plane(np.array([[-0.5, (h - 1) / 2]]))[0]
        right = cam.pixel_to_plane(np.array([[w - 0.5, (h - 1) / 2]]))[0]
        assert right[0] - left[0] == pytest.approx(2.08)


def test_default_orientation_maps_image_axes_to_field():
    cam = CameraModel.default()
    uv = cam.project(np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0]]))
    assert uv[0] == pytest.approx([159.5, 119.5])
    assert uv[1][0] > uv[0][0]          # field +x -> image right
    assert uv[2][1] < uv[0][1]          # field +y -> image up


def test_projection_matches_opencv_with_distortion():
    cam = CameraModel.default(640, 480, distortion=(-0.2, 0.05, 0.002, -0.001, 0.01))
    cam = cam.with_pose((0.05, -0.03, 1.45), (0.999, 0.02, -0.03, 0.01))
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-0.9, 0.9, 200), rng.uniform(-0.7, 0.7, 200),
                           rng.uniform(0, 0.05, 200)])
    r = cam.rotation.T  # field -> camera
    rvec, _ = cv2.Rodrigues(r)
    tvec = -r @ np.array(cam.position)
    ref, _ = cv2.projectPoints(pts, rvec, tvec, cam.k_matrix, np.array(cam.distortion))
    assert np.abs(cam.project(pts) - ref.reshape(-1, 2)).max() < 1e-6


@pytest.mark.parametrize('z', [0.0, 0.0215, 0.05])
def test_pixel_to_plane_inverts_projection(z):
    cam = CameraModel.default(320, 240, distortion=(-0.25, 0.06, 0.001, 0.001, 0.0))
    rng = np.random.default_rng(2)
    xy = np.column_stack([rng.uniform(-0.9, 0.9, 300), rng.uniform(-0.7, 0.7, 300)])
    uv = cam.project(np.column_stack([xy, np.full(300, z)]))
    assert np.abs(cam.pixel_to_plane(uv, z) - xy).max() < 1e-6


def test_grid_cell_centres_of_interfaces():
    # INTERFACES.md: x = -0.90 + (i + 0.5) * 0.045, y = -0.70 + (j + 0.5) * 1.40/30.
    for i, j in ((0, 0), (39, 29), (17, 11)):
        x, y = GRID.cell_centre(i, j)
        assert x == pytest.approx(-0.90 + (i + 0.5) * 0.045)
        assert y == pytest.approx(-0.70 + (j + 0.5) * 1.40 / 30)
        assert GRID.cell_of(x, y) == (i, j)
    assert GRID.cell_of(5.0, -5.0) == (39, 0)
    assert FIELD.inside(0.89, 0.69) and not FIELD.inside(0.91, 0.0)
