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


def gather(img: np.ndarray, centres: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray,
                                                                    np.ndarray, np.ndarray]:
    """Windows of (2k+1)^2 pixels around rounded centres: (values, xs, ys, inside)."""
    h, w = img.shape[:2]
    off = np.arange(-k, k + 1)
    cx = np.rint(centres[:, 0]).astype(np.int64)
    cy = np.rint(centres[:, 1]).astype(np.int64)
    xs = cx[:, None, None] + off[None, None, :]
    ys = cy[:, None, None] + off[None, :, None]
    xs, ys = np.broadcast_arrays(xs, ys)
    inside = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
    vals = img[np.clip(ys, 0, h - 1), np.clip(xs, 0, w - 1)]
    return vals, xs, ys, inside


def gather_flat(img: np.ndarray, labels: np.ndarray, centres: np.ndarray, k: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """gather() of an image and its labels with one flat index: (values, labels, xs, ys, inside).

    xs is (N, 1, n) and ys (N, n, 1): they broadcast to the window, so the window stack of
    coordinates is never built. Outside pixels read the clipped edge, as in gather().
    """
    h, w = img.shape[:2]
    off = np.arange(-k, k + 1)
    cx = np.rint(centres[:, 0]).astype(np.int64)
    cy = np.rint(centres[:, 1]).astype(np.int64)
    x = cx[:, None] + off            # (N, n)
    y = cy[:, None] + off
    flat = np.clip(y, 0, h - 1)[:, :, None] * w + np.clip(x, 0, w - 1)[:, None, :]
    inside = ((x >= 0) & (x < w))[:, None, :] & ((y >= 0) & (y < h))[:, :, None]
    vals = img.reshape(-1, img.shape[2]).take(flat, axis=0)  # take: far faster than []
    labs = labels.reshape(-1).take(flat)
    return vals, labs, x[:, None, :], y[:, :, None], inside


def estimate_colours(vals: np.ndarray, keys: np.ndarray, n_keys: int,
                     fallback: np.ndarray) -> np.ndarray:
    """estimate_colour() for every key at once: (n_keys, 3), row k from the pixels of key k.

    vals (..., 3) hold integer values (as float), so the sums are exact and the result is
    the same as the masked means; keys with fewer than 3 pixels take fallback's row.
    """
    v = vals.reshape(-1, 3)
    key = keys.reshape(-1)
    s = v[:, 0] + v[:, 1] + v[:, 2]  # exact (integers); sum(axis=1) is slow over 3
    cnt = np.bincount(key, minlength=n_keys)
    mean_s = np.bincount(key, weights=s, minlength=n_keys) / np.maximum(cnt, 1)
    # the dim pixels go to an extra key that is dropped
    kb = np.where(s >= mean_s[key], key, n_keys)
    nb = np.maximum(np.bincount(kb, minlength=n_keys + 1)[:n_keys], 1)
    out = np.asarray(fallback, dtype=np.float64).copy()
    ok = cnt >= 3
    for ch in range(3):
        m = np.bincount(kb, weights=v[:, ch], minlength=n_keys + 1)[:n_keys] / nb
        out[ok, ch] = m[ok]
    return out


def weighted_centres(weights: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                     centres: np.ndarray, radius: np.ndarray, floor: float = 0.12,
                     iterations: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Centroids of weights (N, n, n) inside circles of radius (N,) about centres, iterated.

    Weights below `floor` are noise or far blur tails and count zero; the aperture follows
    the estimate so it ends centred on the patch. Returns (centres, total weight).
    """
    w = np.where(weights >= floor, np.minimum(weights, 1.5), 0.0)
    c = centres.astype(np.float64).copy()
    tot = np.zeros(len(c))
    for _ in range(iterations):
        d2 = (xs - c[:, 0, None, None]) ** 2 + (ys - c[:, 1, None, None]) ** 2
        ww = np.where(d2 <= (radius ** 2)[:, None, None], w, 0.0)
        tot = ww.sum(axis=(1, 2))
        ok = tot > 0
        c[ok, 0] = (ww * xs).sum(axis=(1, 2))[ok] / tot[ok]
        c[ok, 1] = (ww * ys).sum(axis=(1, 2))[ok] / tot[ok]
    return c, tot


def estimate_colour(vals: np.ndarray, mask: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """The full colour of a class: mean of its classified pixels brighter than their mean."""
    px = vals[mask]
    if px.shape[0] < 3:
        return np.asarray(fallback, dtype=np.float64)
    s = px.sum(axis=1)
    return px[s >= s.mean()].mean(axis=0)


def blend_weights(vals: np.ndarray, colour: np.ndarray, background: np.ndarray) -> np.ndarray:
    """Fraction of colour in a blend with a per-window background: (N, n, n)."""
    d = np.asarray(colour, dtype=np.float64) - background   # (N, 3)
    den = np.maximum(np.sum(d * d, axis=1), 1.0)
    return np.einsum('nijc,nc->nij', vals - background[:, None, None, :], d) / den[:, None, None]


def ring_median(vals: np.ndarray) -> np.ndarray:
    """Per-window median colour of the outermost ring of pixels: the local background."""
    top = vals[:, 0, :, :]
    bot = vals[:, -1, :, :]
    lef = vals[:, 1:-1, 0, :]
    rig = vals[:, 1:-1, -1, :]
    ring = np.concatenate([top, bot, lef, rig], axis=1)
    return median_axis1(ring)


def median_axis1(a: np.ndarray) -> np.ndarray:
    """np.median(a, axis=1), the same values, without np.median's per-call overhead."""
    n = a.shape[1]
    return np.sort(a, axis=1)[:, (n - 1) // 2:n // 2 + 1].mean(axis=1)
