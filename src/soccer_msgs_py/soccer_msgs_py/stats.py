"""Small statistics shared by the nodes, the bench and the match summaries. No rclpy."""
from __future__ import annotations

import math
from collections.abc import Iterable


def percentile(values: Iterable[float | None], q: float) -> float | None:
    """The q-th percentile (0..100) with linear interpolation (numpy's default).

    None and non-finite values are left out. No values give None, not NaN: a figure that does
    not exist stays visibly absent (JSON null) instead of turning later arithmetic into NaN.
    """
    v = sorted(x for x in values if x is not None and math.isfinite(x))
    if not v:
        return None
    pos = (len(v) - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)
