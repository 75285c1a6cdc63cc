"""Run-length encoding and blob analysis (thesis 3.2.2, 3.2.3, Figures 3.4 to 3.10).

Each row becomes runs (ColorID, StartIndex, EndIndex); a run touching a run of the same
colour in the previous row is its neighbour (the 'Neighbors' structure of Figure 3.9), and
the second pass gives every run of a connected tree the root's object id (Figure 3.10).
All of it is vectorised: the neighbour links come from sorted run keys by binary search,
and the id propagation is a min-label relaxation over the links with pointer jumping, which
is the depth-first relabelling of Figure 3.10 done for all trees at once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_BIG = np.iinfo(np.int64).max


@dataclass
class Runs:
    """Run length elements of an image, in row-major order (Figure 3.4)."""
    row: np.ndarray    # int
    start: np.ndarray  # first column
    end: np.ndarray    # last column (inclusive)
    color: np.ndarray  # ColorId
    width: int

    def __len__(self) -> int:
        return int(self.row.size)


class Blobs:
    """One entry per blob: colour, area (pixels), centroid (pixels), bounding box.

    The bounding box (x0, y0, x1, y1, inclusive) is computed from the runs when first read:
    the pipeline does not need it.
    """

    def __init__(self, color: np.ndarray, area: np.ndarray, cx: np.ndarray, cy: np.ndarray,
                 runs: Runs | None, run_blob: np.ndarray, index: np.ndarray | None = None) -> None:
        self.color, self.area, self.cx, self.cy = color, area, cx, cy
        self.run_blob = run_blob  # blob index of each run (Figure 3.5's ObjectID, compacted)
        self._runs = runs
        self._index = index       # which blobs of run_blob these are (None: all)
        self._box: tuple[np.ndarray, ...] | None = None

    def __len__(self) -> int:
        return int(self.area.size)

    def take(self, idx) -> Blobs:
        index = np.arange(len(self))[idx] if self._index is None else self._index[idx]
        return Blobs(self.color[idx], self.area[idx], self.cx[idx], self.cy[idx], self._runs,
                     self.run_blob, index)

    def _boxes(self) -> tuple[np.ndarray, ...]:
        if self._box is None:
            runs, inv = self._runs, self.run_blob
            k = int(inv.max()) + 1 if inv.size else 0
            x0 = np.full(k, _BIG)
            y0 = np.full(k, _BIG)
            x1 = np.full(k, -1)
            y1 = np.full(k, -1)
            if runs is not None and inv.size:
                np.minimum.at(x0, inv, runs.start)
                np.maximum.at(x1, inv, runs.end)
                np.minimum.at(y0, inv, runs.row)
                np.maximum.at(y1, inv, runs.row)
            box = (x0, y0, x1, y1)
            self._box = box if self._index is None else tuple(b[self._index] for b in box)
        return self._box

    x0 = property(lambda self: self._boxes()[0])
    y0 = property(lambda self: self._boxes()[1])
    x1 = property(lambda self: self._boxes()[2])
    y1 = property(lambda self: self._boxes()[3])


def run_length_encode(labels: np.ndarray) -> Runs:
    """HxW colour ids (0 = background) -> the runs of every row."""
    h, w = labels.shape
    flat = labels.reshape(-1)
    nz = (flat != 0).nonzero()[0]  # nonzero() of a bool array is many times faster
    if nz.size == 0:
        e = np.zeros(0, dtype=np.int64)
        return Runs(e, e, e, np.zeros(0, dtype=np.uint8), w)
    col = flat[nz]
    rows = nz // w
    brk = np.empty(nz.size, dtype=bool)
    brk[0] = True
    # a new run where the pixels stop being adjacent, the colour changes, or a row begins
    np.not_equal(np.diff(nz), 1, out=brk[1:])
    brk[1:] |= col[1:] != col[:-1]
    brk[1:] |= rows[1:] != rows[:-1]
    first = brk.nonzero()[0]
    last = np.empty_like(first)
    last[:-1] = first[1:] - 1
    last[-1] = nz.size - 1
    r = rows[first]
    return Runs(r, nz[first] - r * w, nz[last] - r * w, col[first], w)


def neighbour_links(runs: Runs, connectivity: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (a, b): run a in the row above run b, same colour, touching (Figure 3.8)."""
    n = len(runs)
    if n == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e
    stride = runs.width + 2
    base = runs.row * stride + 1
    ks = base + runs.start          # sorted: runs are row-major and disjoint within a row
    ke = base + runs.end
    reach = 1 if connectivity == 8 else 0
    prev = (runs.row - 1) * stride + 1
    lo = ke.searchsorted(prev + runs.start - reach, side='left')
    hi = ks.searchsorted(prev + runs.end + reach, side='right')
    cnt = np.maximum(hi - lo, 0)
    total = int(cnt.sum())
    if total == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e
    b = np.arange(n).repeat(cnt)
    offs = (cnt.cumsum() - cnt).repeat(cnt)
    a = lo.repeat(cnt) + (np.arange(total) - offs)
    keep = runs.color[a] == runs.color[b]
    return a[keep], b[keep]


def join_runs(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Object id of each run: the smallest run index of its connected tree (Figure 3.10)."""
    label = np.arange(n)
    if a.size == 0:
        return label
    while True:
        la, lb = label[a], label[b]
        differ = la != lb
        if not differ.any():
            return label
        m = np.minimum(la[differ], lb[differ])
        np.minimum.at(label, la[differ], m)   # relabel the roots: trees merge
        np.minimum.at(label, lb[differ], m)
        while True:  # pointer jumping: every run points at its tree's root
            nxt = label[label]
            if (nxt == label).all():
                break
            label = nxt


def blob_stats(runs: Runs, object_id: np.ndarray) -> Blobs:
    """Area, centroid (centre of gravity of the runs, 3.2.3) and bounding box per object."""
    if len(runs) == 0:
        z = np.zeros(0)
        return Blobs(np.zeros(0, dtype=np.uint8), z, z, z, runs, np.zeros(0, dtype=np.int64))
    # compact the ids: roots are the runs that are their own object id (Figure 3.10's trees)
    n = object_id.size
    roots = (object_id == np.arange(n)).nonzero()[0]
    slot = np.empty(n, dtype=np.intp)
    slot[roots] = np.arange(roots.size)
    inv = slot[object_id]
    ln = (runs.end - runs.start + 1).astype(np.float64)
    area = np.bincount(inv, weights=ln)
    sx = np.bincount(inv, weights=ln * (runs.start + runs.end) * 0.5)
    sy = np.bincount(inv, weights=ln * runs.row)
    return Blobs(runs.color[roots], area, sx / area, sy / area, runs, inv)


def find_blobs(labels: np.ndarray, connectivity: int = 8) -> tuple[Runs, Blobs]:
    """The whole of 3.2.2 and 3.2.3: labels -> runs -> blobs."""
    runs = run_length_encode(labels)
    a, b = neighbour_links(runs, connectivity)
    return runs, blob_stats(runs, join_runs(len(runs), a, b))


def split_pair(
    runs: Runs, object_index: int, run_blob: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Two equal discs merged into one blob (e.g. blurred twin patches): their two centres.

    From the blob's second moments: along the major axis the variance is r^2/4 + (d/2)^2, across
    it r^2/4, so the half distance between the centres is sqrt(var_major - var_minor).
    """
    k = run_blob == object_index
    s = runs.start[k].astype(np.float64)
    e = runs.end[k].astype(np.float64)
    r = runs.row[k].astype(np.float64)
    n = e - s + 1
    sx = (s + e) * 0.5 * n
    sxx = (e * (e + 1) * (2 * e + 1) - (s - 1) * s * (2 * s - 1)) / 6.0
    a = n.sum()
    mx, my = sx.sum() / a, (r * n).sum() / a
    cxx = sxx.sum() / a - mx * mx
    cyy = (r * r * n).sum() / a - my * my
    cxy = (r * sx).sum() / a - mx * my
    evals, evecs = np.linalg.eigh(np.array([[cxx, cxy], [cxy, cyy]]))
    half = np.sqrt(max(evals[1] - evals[0], 0.0))
    axis = evecs[:, 1]
    c = np.array([mx, my])
    return c + half * axis, c - half * axis
