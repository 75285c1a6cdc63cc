"""Vision parameters <-> VisionConfig, and the parameter file the calibration writes."""
from __future__ import annotations

from typing import Any

from soccer_msgs_py.topics import NodeName

from .config import COLOR_NAMES, VisionConfig

# Scalar parameters of VisionConfig exposed as ROS parameters (name -> field).
SCALARS = ('mode', 'min_value', 'min_saturation', 'floor_check_below', 'area_lo', 'area_hi',
           'min_blob_area', 'window_m', 'lonely_m', 'opp_area_lo', 'companion_m', 'layout_tol_m',
           'ring_ratio', 'connectivity', 'subpixel', 'mask_outside_field', 'refine_margin_px')


def config_to_params(cfg: VisionConfig) -> dict[str, Any]:
    """Flat ROS parameters: '<colour>_rgb' [r, g, b], '<colour>_radius', '<colour>_paint'."""
    p: dict[str, Any] = {k: getattr(cfg, k) for k in SCALARS}
    for n in COLOR_NAMES:
        p[f'{n}_rgb'] = [int(v) for v in cfg.references[n]]
        p[f'{n}_radius'] = float(cfg.radii[n])
        p[f'{n}_paint'] = [int(v) for v in cfg.patch_rgb[n]]
    p['cover_rgb'] = [int(v) for v in cfg.cover_rgb]
    p['floor_rgb'] = [int(v) for v in cfg.floor_rgb]
    for k in ('min_saturation', 'floor_check_below', 'area_lo', 'area_hi', 'window_m',
              'lonely_m', 'opp_area_lo', 'companion_m', 'layout_tol_m', 'ring_ratio',
              'refine_margin_px'):
        p[k] = float(p[k])
    for k in ('min_value', 'min_blob_area', 'connectivity'):
        p[k] = int(p[k])
    return p


def params_to_config(p: dict[str, Any]) -> VisionConfig:
    base = VisionConfig()
    kw: dict[str, Any] = {k: type(getattr(base, k))(p[k]) for k in SCALARS if k in p}
    refs = dict(base.references)
    radii = dict(base.radii)
    paint = dict(base.patch_rgb)
    for n in COLOR_NAMES:
        if f'{n}_rgb' in p:
            refs[n] = tuple(int(v) for v in p[f'{n}_rgb'])
        if f'{n}_radius' in p:
            radii[n] = float(p[f'{n}_radius'])
        if f'{n}_paint' in p:
            paint[n] = tuple(int(v) for v in p[f'{n}_paint'])
    for k in ('cover_rgb', 'floor_rgb'):
        if k in p:
            kw[k] = tuple(int(v) for v in p[k])
    for n, v in list(refs.items()) + list(paint.items()):
        if len(v) != 3:
            raise ValueError(f'{n}: a colour needs 3 values')
    return VisionConfig(references=refs, radii=radii, patch_rgb=paint, **kw)


def write_params_file(path: str, cfg: VisionConfig, node_name: str = NodeName.VISION.value,
                      comment: str = '') -> None:
    """A ROS 2 parameter file (`--params-file`) for the vision node."""
    lines = [f'# {line}' for line in comment.splitlines()] if comment else []
    lines += [f'{node_name}:', '  ros__parameters:']
    for k, v in config_to_params(cfg).items():
        if isinstance(v, bool):
            s = 'true' if v else 'false'
        elif isinstance(v, str):
            s = f"'{v}'"
        elif isinstance(v, list):
            s = '[' + ', '.join(str(x) for x in v) + ']'
        else:
            s = repr(v)
        lines.append(f'    {k}: {s}')
    with open(path, 'w') as f:
        f.write('\n'.join(lines) + '\n')
