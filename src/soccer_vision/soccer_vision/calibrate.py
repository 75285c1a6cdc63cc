"""soccer-vision-calibrate: colour references from one frame with robots and ball in view.

    soccer-vision-calibrate FRAME.png|BAG_DIR [-o vision_params.yaml] [--index N]
        [--topic /camera/image_raw] [--mode chroma|thesis] [--params-in OLD.yaml]

It finds the objects with the current parameters (chroma mode sees through light changes),
measures what each colour really looks like on this camera (reference, spread, saturation,
the cover's darkness, the floor), derives radii that keep the classes apart, checks the
result on the same frame and writes a ROS 2 parameter file for `soccer-vision --ros-args
--params-file FILE`. A bag (ROS 2 directory, mcap or sqlite3) gives its N-th image and its
CameraInfo; an image file uses the default camera of its size.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from soccer_msgs_py import topics
from soccer_msgs_py.camera import CameraModel

from .config import COLOR_NAMES, MODE_CHROMA, MODES, VisionConfig
from .params import params_to_config, write_params_file
from .pipeline import VisionPipeline


class CalibrationError(Exception):
    pass


def load_frame(path: str, index: int = 0, topic: str = topics.absolute(topics.CAMERA_IMAGE)
               ) -> tuple[np.ndarray, CameraModel]:
    import os
    if os.path.isdir(path) or path.endswith(('.mcap', '.db3')):
        return _frame_from_bag(path, index, topic)
    import cv2
    if not os.path.isfile(path):
        raise CalibrationError(f'no such file {path!r}')
    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        raise CalibrationError(f'cannot read image {path!r}')
    rgb = np.ascontiguousarray(bgr[:, :, ::-1])
    return rgb, CameraModel.default(rgb.shape[1], rgb.shape[0])


def _frame_from_bag(path: str, index: int, topic: str) -> tuple[np.ndarray, CameraModel]:
    from pathlib import Path

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    info_topic = topic.rsplit('/', 1)[0] + '/camera_info'
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([Path(path)], default_typestore=store) as reader:
        conns = [c for c in reader.connections if c.topic in (topic, info_topic)]
        if not any(c.topic == topic for c in conns):
            raise CalibrationError(f'no {topic} in {path}')
        n = 0
        info = None
        image = None
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == info_topic:
                info = msg
            elif image is None and n == index:
                img = np.frombuffer(bytes(msg.data), dtype=np.uint8)
                img = img.reshape(msg.height, msg.step)[:, : msg.width * 3].reshape(
                    msg.height, msg.width, 3
                )
                if msg.encoding == 'bgr8':
                    img = img[:, :, ::-1]
                elif msg.encoding != 'rgb8':
                    raise CalibrationError(f'unsupported encoding {msg.encoding}')
                image = np.ascontiguousarray(img)
            else:
                n += 1 if image is None else 0
            if image is not None and info is not None:
                break  # drivers publish the info right after its image
        if image is None:
            raise CalibrationError(f'{path} has only {n} images on {topic}')
    cam = CameraModel.default(image.shape[1], image.shape[0])
    if info is not None and int(info.width) == image.shape[1]:
        k = list(info.k)
        d = (list(info.d) + [0.0] * 5)[:5]
        cam = CameraModel(int(info.width), int(info.height), k[0], k[4], k[2], k[5],
                          tuple(float(v) for v in d))
    return image, cam


def _normalised(px: np.ndarray) -> np.ndarray:
    return px * (255.0 / np.maximum(px.max(axis=1, keepdims=True), 1.0))


def calibrate(rgb: np.ndarray, camera: CameraModel, base: VisionConfig | None = None,
              mode: str = MODE_CHROMA) -> tuple[VisionConfig, dict]:
    """New colour parameters from a frame with robots and ball in view, and a report."""
    if base is None:
        base = VisionConfig()
    pipe = VisionPipeline(camera, base)
    res = pipe.process(rgb)
    labels = pipe.classifier.classify(rgb)
    from .blobs import find_blobs
    _, blobs = find_blobs(labels, base.connectivity)
    # pixels of the blobs the pipeline used: those within a patch radius of a found object
    found_px = [p for p in res.home_px if p is not None] + list(res.opponents_px)
    if res.ball_px is not None:
        found_px.append(res.ball_px)
    if not found_px:
        raise CalibrationError('no robot or ball found with the current parameters: '
                               'start from a parameter file closer to this camera (--params-in)')
    px_m = 1.0 / camera.metres_per_pixel(0.05)
    reach = 0.06 * px_m  # a robot's patches are within 6 cm of its centre
    v, u = np.nonzero(labels)
    near = np.zeros(u.size, dtype=bool)
    for cu, cv in found_px:
        near |= (u - cu) ** 2 + (v - cv) ** 2 <= reach ** 2
    vals = rgb[v[near], u[near]].astype(np.float64)
    labs = labels[v[near], u[near]]
    refs = dict(base.references)
    radii = dict(base.radii)
    paint = dict(base.patch_rgb)
    report: dict = {'found': {'home': sum(1 for r in res.home if r.active),
                              'opponents': len(res.opponents), 'ball': res.ball.active}}
    sats = []
    for i, name in enumerate(COLOR_NAMES):
        cls = vals[labs == i + 1]
        if cls.shape[0] < 5:
            report[name] = 'not seen: kept'
            continue
        bright = cls[cls.sum(axis=1) >= np.median(cls.sum(axis=1))]
        paint[name] = tuple(int(round(x)) for x in np.median(bright, axis=0))
        space = _normalised(bright) if mode == MODE_CHROMA else bright
        ref = np.median(space, axis=0)
        spread = np.percentile(np.linalg.norm(space - ref, axis=1), 95)
        refs[name] = tuple(int(round(min(max(x, 0), 255))) for x in ref)
        radii[name] = float(max(40.0, 2.5 * spread + 15.0))
        vmax = bright.max(axis=1)
        sats.append(np.percentile((vmax - bright.min(axis=1)) / np.maximum(vmax, 1), 5))
        report[name] = {'reference': refs[name], 'radius': round(radii[name], 1),
                        'seen': paint[name], 'pixels': int(cls.shape[0])}
    # radii never reach half way to another class's reference, nor beyond Table 3.2's
    for a in COLOR_NAMES:
        others = [np.linalg.norm(np.subtract(refs[a], refs[b])) for b in COLOR_NAMES if b != a]
        radii[a] = float(min(radii[a], 0.5 * min(others) + 10.0, VisionConfig().radii[a]))
        if isinstance(report.get(a), dict):
            report[a]['radius'] = round(radii[a], 1)
    # the saturation gate: above the floor's (median and its noisy tail), below the patches'
    floor = np.median(rgb.reshape(-1, 3), axis=0).astype(np.float64)
    floor_sat = float((floor.max() - floor.min()) / max(floor.max(), 1.0))
    bg = rgb.reshape(-1, 3)[(labels.reshape(-1) == 0)][::7].astype(np.float64)
    bmax = bg.max(axis=1)
    bg_sat = ((bmax - bg.min(axis=1)) / np.maximum(bmax, 1))[bmax >= base.min_value]
    tail = float(np.percentile(bg_sat, 99.5)) if bg_sat.size else floor_sat
    min_sat = base.min_saturation
    if sats:
        cls_sat = float(min(sats))
        min_sat = float(np.clip(max(tail + 0.03, 0.5 * (floor_sat + cls_sat)), 0.3,
                                max(cls_sat - 0.05, 0.3)))
    # the cover: darkest tenth of the pixels around the robots
    cov = []
    for p in res.home_px:
        if p is None:
            continue
        cu, cv = int(round(p[0])), int(round(p[1]))
        r = int(0.045 * px_m)
        win = rgb[max(cv - r, 0):cv + r + 1, max(cu - r, 0):cu + r + 1].reshape(-1, 3)
        cov.append(win[win.sum(axis=1) <= np.percentile(win.sum(axis=1), 10)])
    cover = base.cover_rgb
    if cov:
        cover = tuple(int(round(x)) for x in np.median(np.concatenate(cov), axis=0))
    cfg = replace(base, mode=mode, references=refs, radii=radii, patch_rgb=paint,
                  cover_rgb=cover, min_saturation=min_sat,
                  floor_rgb=tuple(int(round(x)) for x in floor))
    check = VisionPipeline(camera, cfg).process(rgb)
    report.update(floor=tuple(int(x) for x in floor), floor_saturation=round(floor_sat, 2),
                  min_saturation=round(min_sat, 2), cover=cover,
                  after={'home': sum(1 for r in check.home if r.active),
                         'opponents': len(check.opponents), 'ball': check.ball.active,
                         'errors': check.errors})
    return cfg, report


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(
        prog='soccer-vision-calibrate', description=__doc__.splitlines()[0]
    )
    ap.add_argument('source', help='an image file (png, jpg) or a ROS 2 bag')
    ap.add_argument('-o', '--output', default='vision_params.yaml')
    ap.add_argument('--index', type=int, default=0, help='which image of the bag (0 = first)')
    ap.add_argument('--topic', default=topics.absolute(topics.CAMERA_IMAGE))
    ap.add_argument('--mode', choices=MODES, default=MODE_CHROMA)
    ap.add_argument('--params-in', help='a parameter file to start from')
    args = ap.parse_args(argv)
    try:
        base = VisionConfig()
        if args.params_in:
            import yaml
            with open(args.params_in) as f:
                data = yaml.safe_load(f) or {}
            node = next(iter(data.values())) if data else {}
            base = params_to_config(node.get('ros__parameters', {}))
        rgb, cam = load_frame(args.source, args.index, args.topic)
        cfg, report = calibrate(rgb, cam, base, args.mode)
    except (CalibrationError, OSError, ValueError) as e:
        print(f'soccer-vision-calibrate: {e}'.splitlines()[0], file=sys.stderr)
        sys.exit(1)
    write_params_file(args.output, cfg, comment=f'soccer-vision-calibrate {args.source}\n{report}')
    for k, v in report.items():
        print(f'{k}: {v}')
    after = report['after']
    print(f'wrote {args.output}: {after["home"]} home robots, {after["opponents"]} opponents, '
          f'ball {"found" if after["ball"] else "NOT found"} with the new parameters')
    sys.exit(0 if (after['home'] or after['ball']) else 1)
