"""Colour classification (thesis 3.2.1): RGB distance to each reference within its radius.

The rule is evaluated once per quantised RGB cell into a lookup table (6 bits per channel,
the cell's centre stands for its 4x4x4 values), so classifying an image is one index
computation and one table look-up per pixel, all in numpy.

The index is made from the pixel as one 32-bit word: OpenCV expands RGB to RGBA (one SIMD
pass), the word (r | g << 8 | b << 16 | a << 24) shifted right by 2 and masked with
0x3F3F3F holds the three 6-bit values in its three low bytes. The table is laid out for
that word (the unused bits between the bytes point at empty entries), so there is no
per-channel arithmetic. Keeping bit 22 (the alpha's lowest bit, always 1) in the mask picks
the table's second half: the same table with only red kept, used for the pixels beyond the
field where only the ball may be seen (one per-pixel mask instead of a pass afterwards).
"""
from __future__ import annotations

import cv2
import numpy as np

from soccer_msgs_py.colors import ColorId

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
        floor = np.asarray(config.floor_rgb, dtype=np.float64)
        floor = floor * (255.0 / max(float(floor.max()), 1e-9))
        d_floor = np.where(sat < config.floor_check_below,
                           np.sqrt(np.sum((p - floor) ** 2, axis=1)), np.inf)
    best = np.full(p.shape[0], np.inf)
    out = np.zeros(p.shape[0], dtype=np.uint8)
    for i, name in enumerate(COLOR_NAMES):
        d = np.sqrt(np.sum((p - np.asarray(config.references[name], float)) ** 2, axis=1))
        take = valid & (d <= config.radii[name]) & (d < best)
        out[take] = i + 1
        best = np.where(take, d, best)
    if config.mode == MODE_CHROMA:
        out[d_floor < best] = 0   # dull and nearer the floor than its colour: floor
    return out.reshape(shape)


def build_lut(config: VisionConfig) -> np.ndarray:
    """The table: index (r>>2)<<12 | (g>>2)<<6 | (b>>2) -> ColorId."""
    q = (np.arange(LEVELS) << SHIFT) + ((1 << SHIFT) - 1) / 2.0  # cell centres
    r, g, b = np.meshgrid(q, q, q, indexing='ij')
    cells = np.stack([r, g, b], axis=-1).reshape(-1, 3)
    return classify_values(cells, config).astype(np.uint8)


# The packed word index: r6 in bits 0-5, g6 in 8-13, b6 in 16-21, the "red only" half in 22.
WORD_MASK = 0x3F3F3F
RED_ONLY_BIT = 1 << 22
_RED = int(ColorId.RED)


class Classifier:
    """Classifies whole images through the table of a config."""

    def __init__(self, config: VisionConfig) -> None:
        self.config = config
        self.lut = build_lut(config)
        # the table for the packed word: [red only][b6][2 bits][g6][2 bits][r6]
        wide = np.zeros((2, LEVELS, 4, LEVELS, 4, LEVELS), dtype=np.uint8)
        rgb = self.lut.reshape(LEVELS, LEVELS, LEVELS)           # [r][g][b]
        wide[0, :, 0, :, 0, :] = rgb.transpose(2, 1, 0)
        wide[1, :, 0, :, 0, :] = np.where(rgb == _RED, _RED, 0).transpose(2, 1, 0)
        self._wide = wide.reshape(-1)
        self._buf: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def index(self, rgb: np.ndarray) -> np.ndarray:
        """The index of build_lut's table for every pixel (for tests and tools)."""
        q = rgb >> SHIFT
        i = q[..., 0].astype(np.int32)  # 18 bits fit; half the memory traffic of intp
        i <<= BITS
        i |= q[..., 1]
        i <<= BITS
        i |= q[..., 2]
        return i

    def word_mask(self, red_only: np.ndarray) -> np.ndarray:
        """Per-pixel mask of classify(): HxW bool (True: only red counts there) -> uint32."""
        return np.where(red_only, WORD_MASK | RED_ONLY_BIT, WORD_MASK).astype(np.uint32)

    def classify(self, rgb: np.ndarray, mask: np.ndarray | int = WORD_MASK) -> np.ndarray:
        """HxWx3 uint8 RGB -> HxW uint8 ColorId. `mask`: word_mask() of the red-only pixels."""
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError('need an HxWx3 uint8 RGB image')
        h, w = rgb.shape[:2]
        buf = self._buf.get((h, w))
        if buf is None:
            rgba = np.empty((h, w, 4), dtype=np.uint8)
            buf = self._buf[(h, w)] = (rgba, rgba.view('<u4').reshape(h, w),
                                       np.empty((h, w), dtype=np.uint32))
        rgba, word, idx = buf
        if not rgb.flags.c_contiguous:
            rgb = np.ascontiguousarray(rgb)
        cv2.cvtColor(rgb, cv2.COLOR_RGB2RGBA, dst=rgba)
        np.right_shift(word, SHIFT, out=idx)
        np.bitwise_and(idx, mask, out=idx)
        return self._wide.take(idx)
