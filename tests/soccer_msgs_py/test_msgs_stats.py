"""percentile: numpy's linear interpolation, None for no values."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_msgs_py.stats import percentile


def test_percentile_matches_numpy_linear_interpolation():
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 10, 101):
        v = list(rng.normal(size=n))
        for q in (0, 5, 50, 95, 99.5, 100):
            assert percentile(v, q) == pytest.approx(float(np.percentile(v, q)))


def test_percentile_of_no_values_is_none_and_skips_missing_ones():
    assert percentile([], 50) is None
    assert percentile([None, math.nan, math.inf], 50) is None
    assert percentile([3.0, None, 1.0, math.nan, 2.0], 50) == 2.0
