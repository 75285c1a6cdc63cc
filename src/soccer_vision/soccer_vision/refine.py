"""Sub-pixel blob centres from anti-aliased patches (ours, beyond the thesis).

A binary blob's centroid of a 3-4 px patch is off by up to a few tenths of a pixel. Edge
pixels are a blend of the patch colour and what surrounds it (the black cover for robot
patches, the floor for the ball); blur spreads the patch but keeps its centre of gravity.
So each pixel near the blob gets the weight of "how much of this colour it holds", by
linear unmixing, and the centre is the weighted centroid inside a circular aperture.
All blobs of one kind are handled at once with one gathered window stack.
"""
from __future__ import annotations

import numpy as np

_OFFSETS: dict[int, np.ndarray] = {}
_sum = np.add.reduce  # ndarray.sum() without its Python wrapper (the same reduction)


def window_index(h: int, w: int, centres: np.ndarray, k: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Flat pixel indices of (2k+1)^2 windows around rounded centres: (flat (N, n, n),
    xs (N, n), ys (N, n), inside (N, n, n) or None when every window is in the image).

    Pixels beyond the image read the clipped edge and are marked not inside.
    """
    off = _OFFSETS.get(k)
    if off is None:
        off = _OFFSETS[k] = np.arange(-k, k + 1)
    c = np.rint(centres).astype(np.intp)
    x = c[:, 0:1] + off            # (N, n)
    y = c[:, 1:2] + off
    (lo_x, lo_y), (hi_x, hi_y) = np.minimum.reduce(c).tolist(), np.maximum.reduce(c).tolist()
    if lo_x >= k and lo_y >= k and hi_x < w - k and hi_y < h - k:
        return (y * w)[:, :, None] + x[:, None, :], x, y, None
    inside = ((x >= 0) & (x < w))[:, None, :] & ((y >= 0) & (y < h))[:, :, None]
    flat = (np.clip(y, 0, h - 1) * w)[:, :, None] + np.clip(x, 0, w - 1)[:, None, :]
    return flat, x, y, inside


def estimate_colours(planes: np.ndarray, keys: np.ndarray, n_keys: int,
                     fallback: np.ndarray) -> np.ndarray:
    """The full colour of every key at once: (n_keys, 3), row k the mean of the pixels of key
    k brighter than their mean (the dim edge pixels are blends); keys with fewer than 3
    pixels take fallback's row.

    planes (3, M) hold integer values (as float), so the sums (one-hot matrix products) are
    exact whatever their order. Arrays are (key, pixel), never (pixel, 3): numpy's inner
    loops then run over the pixels, not over three channels.
    """
    key = keys.reshape(-1)
    onehot = (_KEYS[:n_keys, None] == key).astype(np.float64)        # (K, M)
    cnt = _sum(onehot, axis=1)
    sums = onehot @ planes.T                                           # (K, 3)
    mean_s = _sum(sums, axis=1) / np.maximum(cnt, 1.0)
    onehot *= _sum(planes, axis=0) >= mean_s.take(key)                   # bright pixels only
    means = (onehot @ planes.T) / np.maximum(_sum(onehot, axis=1), 1.0)[:, None]
    return np.where((cnt >= 3)[:, None], means, np.asarray(fallback, dtype=np.float64))


_KEYS = np.arange(256, dtype=np.uint8)


def weighted_centres(weights: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                     centres: np.ndarray, radius: np.ndarray, floor: float = 0.12,
                     iterations: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Centroids of weights (N, n, n) inside circles of radius (N,) about centres, iterated.

    xs, ys (N, n) are the windows' columns and rows. Weights below `floor` are noise or far
    blur tails and count zero; the aperture follows the estimate so it ends centred on the
    patch. Returns (centres, total weight).
    """
    w = np.where(weights >= floor, np.minimum(weights, 1.5), 0.0)
    n_win, n = xs.shape
    xf, yf = xs.astype(np.float64), ys.astype(np.float64)
    # weight, weight * x, weight * y per pixel: each iteration's sums are one batched product
    moments = np.empty((n_win, 3, n, n))
    moments[:, 0] = w
    np.multiply(w, xf[:, None, :], out=moments[:, 1])
    np.multiply(w, yf[:, :, None], out=moments[:, 2])
    moments = moments.reshape(n_win, 3, n * n)
    c = centres.astype(np.float64)
    r2 = (radius ** 2)[:, None, None]
    tot = np.zeros(n_win)
    for _ in range(iterations):
        d2 = ((yf - c[:, 1:2]) ** 2)[:, :, None] + ((xf - c[:, 0:1]) ** 2)[:, None, :]
        s = (moments @ (d2 <= r2).astype(np.float64).reshape(n_win, n * n, 1))[:, :, 0]
        tot = s[:, 0]
        ok = tot > 0
        c = np.where(ok[:, None], s[:, 1:] / np.where(ok, tot, 1.0)[:, None], c)
    return c, tot


def unmix_weights(planes: np.ndarray, rows: np.ndarray, dark: np.ndarray) -> np.ndarray:
    """Per pixel, the fraction of its window's colour: rows (N, 3) . (pixel - dark), for
    windows planes (3, N, n, n) and dark (3,) or one per window (N, 3)."""
    r = rows[:, :, None, None]
    return (r[:, 0] * planes[0] + r[:, 1] * planes[1] + r[:, 2] * planes[2]
            - _sum(rows * dark, axis=1)[:, None, None])


def blend_weights(planes: np.ndarray, colour: np.ndarray, background: np.ndarray) -> np.ndarray:
    """Fraction of colour in a blend with a per-window background (N, 3), for windows
    planes (3, N, n, n): (N, n, n)."""
    d = np.asarray(colour, dtype=np.float64) - background   # (N, 3)
    den = np.maximum(_sum(d * d, axis=1), 1.0)
    return unmix_weights(planes, d / den[:, None], background)


def ring_median(planes: np.ndarray) -> np.ndarray:
    """Per-window median colour of the outermost ring of pixels, for windows planes
    (3, N, n, n): the local background (N, 3)."""
    ring = np.concatenate([planes[:, :, 0, :], planes[:, :, -1, :], planes[:, :, 1:-1, 0],
                           planes[:, :, 1:-1, -1]], axis=2)          # (3, N, ring)
    c, n = ring.shape[:2]
    return median_axis1(ring.reshape(c * n, -1)).reshape(c, n).T


def median_axis1(a: np.ndarray) -> np.ndarray:
    """np.median(a, axis=1), the same values, without np.median's per-call overhead."""
    n = a.shape[1]
    s = a.copy()
    s.sort(axis=1)
    mid = s[:, (n - 1) // 2:n // 2 + 1]
    return _sum(mid, axis=1) / mid.shape[1]
