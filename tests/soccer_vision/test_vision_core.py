"""The vision's pure parts against thesis examples and independent references."""
from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from soccer_msgs_py.colors import ColorId
from soccer_vision.blobs import find_blobs, run_length_encode
from soccer_vision.classify import Classifier, classify_values, rgb_distance
from soccer_vision.config import MODE_THESIS, VisionConfig
from soccer_vision.identify import fit_pose, order_left_right, robot_id
from soccer_vision.params import config_to_params, params_to_config, write_params_file

THESIS = VisionConfig(mode=MODE_THESIS)


# --- 3.2.1 colour classification -----------------------------------------------------------
def test_thesis_distance_example_is_about_86_and_red():
    # Thesis 3.2.1: (200, 50, 45) is about 86 from full red, below R = 160: labelled red.
    assert rgb_distance((200, 50, 45), (255, 0, 0)) == pytest.approx(
        math.sqrt(55**2 + 50**2 + 45**2)
    )
    assert round(rgb_distance((200, 50, 45), (255, 0, 0))) in (86, 87)  # "found as 86"
    assert classify_values(np.array([200, 50, 45]), THESIS) == ColorId.RED
    lut = Classifier(THESIS)
    assert lut.classify(np.array([[[200, 50, 45]]], dtype=np.uint8))[0, 0] == ColorId.RED


def test_table_3_2_spheres_in_thesis_mode():
    # Just inside and just outside each Table 3.2 sphere, along a straight line from the centre.
    for ref_rgb, radius, cid in (((255, 0, 0), 160, ColorId.RED), ((0, 0, 255), 150, ColorId.BLUE),
                                 ((255, 255, 0), 170, ColorId.YELLOW),
                                 ((255, 0, 255), 160, ColorId.MAGENTA)):
        c = np.array(ref_rgb, float)
        direction = (np.array([128.0, 128.0, 128.0]) - c)
        direction /= np.linalg.norm(direction)
        inside = classify_values(c + direction * (radius - 3), THESIS)
        outside = classify_values(c + direction * (radius + 3), THESIS)
        assert inside == cid
        assert outside != cid


def test_lookup_table_agrees_with_the_exact_rule_away_from_cell_edges():
    rng = np.random.default_rng(0)
    for cfg in (THESIS, VisionConfig()):
        px = rng.integers(0, 256, (20000, 3)).astype(np.uint8)
        exact = classify_values(px.astype(float), cfg)
        table = Classifier(cfg).classify(px.reshape(1, -1, 3))[0]
        agree = np.mean(exact == table)
        # they differ only in cells that straddle a sphere's surface (below); five spheres
        # have more of those than Table 3.2's four
        assert agree > 0.985, agree
    # in thesis mode, pixels farther than a cell's half diagonal from every sphere surface agree
    px = rng.integers(0, 256, (20000, 3)).astype(float)
    d = np.stack(
        [
            np.linalg.norm(px - np.array(THESIS.references[n], float), axis=1) - THESIS.radii[n]
            for n in THESIS.references
        ],
        axis=1,
    )
    clear = np.all(np.abs(d) > 3.0, axis=1)
    exact = classify_values(px[clear], THESIS)
    table = Classifier(THESIS).classify(px[clear].astype(np.uint8).reshape(1, -1, 3))[0]
    assert np.array_equal(exact, table)


def test_the_image_classifier_is_the_table_of_every_cell_and_its_mask_keeps_only_red():
    # classify() reads a differently laid out table through the packed RGBA word: for every
    # one of the 2^18 cells it must give the cell's entry of build_lut's table
    q = np.arange(64, dtype=np.uint8) << 2
    r, g, b = np.meshgrid(q, q, q, indexing='ij')
    rng = np.random.default_rng(4)
    cells = np.stack([r, g, b], axis=-1).reshape(512, 512, 3) + rng.integers(0, 4, (512, 512, 3),
                                                                             dtype=np.uint8)
    for cfg in (THESIS, VisionConfig()):
        cl = Classifier(cfg)
        got = cl.classify(cells)
        assert np.array_equal(got, cl.lut[cl.index(cells)])
        assert np.array_equal(cl.classify(cells[:, ::-1]), got[:, ::-1])   # any strides
        red_only = rng.random(got.shape) < 0.5
        masked = cl.classify(cells, cl.word_mask(red_only))
        assert np.array_equal(masked, np.where(red_only & (got != ColorId.RED), 0, got))
        assert set(np.unique(got)) == set(range(len(ColorId)))


def test_chroma_mode_ignores_a_global_light_change_and_thesis_mode_does_not():
    # The paint of the patches at 70 % light: Table 3.2 on raw RGB loses magenta's sphere edge
    # for darker pixels, the chroma rule keeps every class.
    paint = {ColorId.RED: (230, 30, 25), ColorId.BLUE: (25, 50, 230),
             ColorId.YELLOW: (240, 220, 20), ColorId.MAGENTA: (225, 30, 210)}
    chroma = VisionConfig()
    for gain in (0.5, 0.7, 1.0, 1.1):
        for cid, rgb in paint.items():
            assert classify_values(np.array(rgb) * gain, chroma) == cid
    lost = [
        cid for cid, rgb in paint.items() if classify_values(np.array(rgb) * 0.5, THESIS) != cid
    ]
    assert lost  # the thesis's fixed spheres do not follow the light (thesis 3.3.3)
    # floor, cover and walls are never a colour
    for rgb in ((40, 70, 45), (15, 15, 15), (225, 225, 225), (28, 49, 31), (52, 91, 58)):
        assert classify_values(np.array(rgb), chroma) == ColorId.NONE


# --- 3.2.2 / 3.2.3 run-length encoding and blobs ---------------------------------------------
def test_run_length_elements_of_a_line():
    # Figure 3.4: (ColorID, StartIndex, EndIndex) per run; background is not a run.
    row = np.array([[0, 1, 1, 0, 2, 2, 2, 3, 0, 1]], dtype=np.uint8)
    runs = run_length_encode(row)
    got = list(zip(runs.color.tolist(), runs.start.tolist(), runs.end.tolist()))
    assert got == [(1, 1, 2), (2, 4, 6), (3, 7, 7), (1, 9, 9)]
    # runs never continue across rows
    two = np.array([[0, 0, 1], [1, 1, 0]], dtype=np.uint8)
    r2 = run_length_encode(two)
    assert list(zip(r2.row.tolist(), r2.start.tolist(), r2.end.tolist())) == [(0, 2, 2), (1, 0, 1)]


def test_relabelling_joins_a_u_shape_into_one_object():
    # Figure 3.6: the two arms get different ids first and are joined at the bottom row.
    u = np.array([[1, 0, 0, 1],
                  [1, 0, 0, 1],
                  [1, 1, 1, 1]], dtype=np.uint8)
    _, blobs = find_blobs(u)
    assert len(blobs) == 1 and blobs.area[0] == 8
    assert (blobs.x0[0], blobs.y0[0], blobs.x1[0], blobs.y1[0]) == (0, 0, 3, 2)


@pytest.mark.parametrize('connectivity', [4, 8])
def test_blobs_match_opencv_connected_components_on_random_masks(connectivity):
    rng = np.random.default_rng(connectivity)
    for _ in range(60):
        h, w = int(rng.integers(1, 70)), int(rng.integers(1, 90))
        labels = (
            (rng.random((h, w)) < rng.uniform(0.05, 0.7)) * rng.integers(1, 5, (h, w))
        ).astype(np.uint8)
        _, blobs = find_blobs(labels, connectivity)
        ref = []
        for c in range(1, 5):
            n, _, stats, cents = cv2.connectedComponentsWithStats((labels == c).astype(np.uint8),
                                                                  connectivity=connectivity)
            for k in range(1, n):
                ref.append(
                    (
                        c,
                        int(stats[k, 4]),
                        round(float(cents[k, 0]), 6),
                        round(float(cents[k, 1]), 6),
                        int(stats[k, 0]),
                        int(stats[k, 1]),
                        int(stats[k, 0] + stats[k, 2] - 1),
                        int(stats[k, 1] + stats[k, 3] - 1),
                    )
                )
        mine = [(int(blobs.color[k]), int(blobs.area[k]), round(float(blobs.cx[k]), 6),
                 round(float(blobs.cy[k]), 6), int(blobs.x0[k]), int(blobs.y0[k]), int(blobs.x1[k]),
                 int(blobs.y1[k])) for k in range(len(blobs))]
        assert sorted(mine) == sorted(ref)


def test_blobs_of_an_empty_image():
    _, blobs = find_blobs(np.zeros((24, 32), dtype=np.uint8))
    assert len(blobs) == 0


# --- 3.3.2 robot recognition ------------------------------------------------------------------
def test_table_3_4_ids():
    Y, M = ColorId.YELLOW, ColorId.MAGENTA
    assert robot_id(Y, Y) == 0
    assert robot_id(Y, M) == 1
    assert robot_id(M, Y) == 2
    assert robot_id(M, M) is None


def test_table_3_5_order_including_the_wrap_around():
    # |C| <= 90: the larger angle is the left (counter-clockwise) patch.
    assert order_left_right(60.0, -20.0) == (0, 1)
    assert order_left_right(-20.0, 60.0) == (1, 0)
    # |C| > 90: the pair straddles +-180 degrees, the order flips (Figure 3.13).
    assert order_left_right(170.0, -150.0) == (1, 0)   # B = -150 is 40 degrees CCW of A
    assert order_left_right(-150.0, 170.0) == (0, 1)
    # against a brute-force oracle: rotate both into the robot's frame and compare
    rng = np.random.default_rng(5)
    for _ in range(2000):
        heading = rng.uniform(-180, 180)
        spread = rng.uniform(15, 44.9)  # front patches are ~80 degrees apart (< 90, Table 3.5)
        left = math.degrees(math.remainder(math.radians(heading + spread), 2 * math.pi))
        right = math.degrees(math.remainder(math.radians(heading - spread), 2 * math.pi))
        if rng.random() < 0.5:
            assert order_left_right(left, right) == (0, 1)
        else:
            assert order_left_right(right, left) == (1, 0)


def test_pose_fit_recovers_a_rigid_motion():
    from soccer_msgs_py.geometry import COVER
    rng = np.random.default_rng(2)
    for _ in range(200):
        x, y, th = rng.uniform(-0.8, 0.8), rng.uniform(-0.6, 0.6), rng.uniform(-math.pi, math.pi)
        c, s = math.cos(th), math.sin(th)
        pts = [(x + c * px - s * py, y + s * px + c * py)
               for px, py in ((0.0, 0.0), COVER.left_front, COVER.right_front)]
        fx, fy, fth, rms = fit_pose(*pts)
        assert fx == pytest.approx(x, abs=1e-9) and fy == pytest.approx(y, abs=1e-9)
        assert math.remainder(fth - th, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        assert rms < 1e-9
    # swapped left/right is not a robot's layout
    assert fit_pose((0, 0), COVER.right_front, COVER.left_front)[3] > 0.015


def test_parameters_round_trip_and_file(tmp_path):
    cfg = VisionConfig(mode='thesis', min_value=30, references={**VisionConfig().references,
                                                                'red': (200, 10, 10)})
    back = params_to_config(config_to_params(cfg))
    assert back == cfg
    f = tmp_path / 'v.yaml'
    write_params_file(str(f), cfg)
    import yaml
    data = yaml.safe_load(f.read_text())
    assert params_to_config(data['soccer_vision']['ros__parameters']) == cfg
    with pytest.raises(ValueError):
        VisionConfig(mode='nope')


def test_split_pair_recovers_two_merged_discs():
    from soccer_vision.blobs import split_pair
    rng = np.random.default_rng(4)
    for _ in range(20):
        c = rng.uniform(20, 40, 2)
        ang = rng.uniform(0, np.pi)
        half = rng.uniform(2.0, 2.9)  # discs of radius 3 that touch or overlap
        p, q = (
            c + half * np.array([np.cos(ang), np.sin(ang)]),
            c - half * np.array([np.cos(ang), np.sin(ang)]),
        )
        yy, xx = np.mgrid[0:60, 0:60]
        mask = np.zeros((60, 60), np.uint8)
        for z in (p, q):
            mask[(xx - z[0]) ** 2 + (yy - z[1]) ** 2 <= 3.0 ** 2] = 3
        runs, blobs = find_blobs(mask)
        assert len(blobs) == 1
        a, b = split_pair(runs, 0, blobs.run_blob)
        got = sorted([tuple(a), tuple(b)])
        want = sorted([tuple(p), tuple(q)])
        assert np.allclose(got, want, atol=0.35)


def test_the_pipelines_ray_map_is_the_camera_models_projection():
    from soccer_msgs_py.camera import CameraModel
    from soccer_vision.pipeline import VisionPipeline
    c, s = math.cos(math.radians(20)), math.sin(math.radians(20))
    rng = np.random.default_rng(2)
    for cam in (CameraModel.default(320, 240),
                CameraModel.default(800, 600).with_pose((0.1, -0.2, 1.2), (c, 0.0, -s, 0.0))):
        pipe = VisionPipeline(cam)
        uv = rng.uniform(-50, 850, (500, 2))
        z = rng.choice([0.0, 0.05, 2.0], 500)          # 2 m: above the camera, no hit
        want = cam.pixel_to_plane(uv, z)
        got = pipe._to_plane(uv, z)
        assert np.array_equal(np.isnan(got), np.isnan(want)) and np.isnan(want).any()
        ok = ~np.isnan(want)
        assert np.allclose(got[ok], want[ok], rtol=0, atol=1e-12)
