"""Colour classification (thesis 3.2.1): RGB distance to each reference within its radius.

The rule is evaluated once per quantised RGB cell into a lookup table (6 bits per channel,
the cell's centre stands for its 4x4x4 values), so classifying an image is one index
computation and one table look-up per pixel, all in numpy.
"""
from __future__ import annotations

import numpy as np

from .config import COLOR_NAMES, MODE_CHROMA, VisionConfig

BITS = 6
SHIFT = 8 - BITS
LEVELS = 1 << BITS


def rgb_distance(a, b) -> float:
    """Euclidean distance between two RGB colours (thesis 3.2.1, Figure 3.3)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.sqrt(np.sum((a - b) ** 2)))


def classify_values(rgb: np.ndarray, config: VisionConfig) -> np.ndarray:
    """The rule on float RGB values (..., 3) -> ColorId (0 = none). Exact, no table.

    A value within several references' radii goes to the nearest one.
    """
    p = np.asarray(rgb, dtype=np.float64)
    shape = p.shape[:-1]
    p = p.reshape(-1, 3)
    valid = np.ones(p.shape[0], dtype=bool)
    if config.mode == MODE_CHROMA:
        vmax = p.max(axis=1)
        vmin = p.min(axis=1)
        with np.errstate(divide='ignore', invalid='ignore'):
            sat = np.where(vmax > 0, (vmax - vmin) / np.maximum(vmax, 1e-9), 0.0)
            p = p * (255.0 / np.maximum(vmax, 1e-9))[:, None]
        valid = (vmax >= config.min_value) & (sat >= config.min_saturation)
    best = np.full(p.shape[0], np.inf)
    out = np.zeros(p.shape[0], dtype=np.uint8)
    for i, name in enumerate(COLOR_NAMES):
        d = np.sqrt(np.sum((p - np.asarray(config.references[name], float)) ** 2, axis=1))
        take = valid & (d <= config.radii[name]) & (d < best)
        out[take] = i + 1
        best = np.where(take, d, best)
    return out.reshape(shape)


def build_lut(config: VisionConfig) -> np.ndarray:
    """The table: index (r>>2)<<12 | (g>>2)<<6 | (b>>2) -> ColorId."""
    q = (np.arange(LEVELS) << SHIFT) + ((1 << SHIFT) - 1) / 2.0  # cell centres
    r, g, b = np.meshgrid(q, q, q, indexing='ij')
    cells = np.stack([r, g, b], axis=-1).reshape(-1, 3)
    return classify_values(cells, config).astype(np.uint8)


class Classifier:
    """Classifies whole images through the table of a config."""

    def __init__(self, config: VisionConfig) -> None:
        self.config = config
        self.lut = build_lut(config)

    def index(self, rgb: np.ndarray) -> np.ndarray:
        q = rgb >> SHIFT
        i = q[..., 0].astype(np.int32)  # 18 bits fit; half the memory traffic of intp
        i <<= BITS
        i |= q[..., 1]
        i <<= BITS
        i |= q[..., 2]
        return i

    def classify(self, rgb: np.ndarray) -> np.ndarray:
        """HxWx3 uint8 RGB -> HxW uint8 ColorId."""
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError('need an HxWx3 uint8 RGB image')
        return self.lut.take(self.index(rgb))
