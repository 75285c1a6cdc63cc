"""The goal ratio's interval and the chance that a set falls under a target."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from soccer_bringup import goal_ratio as g
from soccer_bringup import pool


def _tail_at_least(k: int, n: int, p: float) -> float:
    return sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in range(k, n + 1))


def test_share_interval_is_clopper_pearson():
    # The textbook value for 5 of 10 at 95 %.
    lo, hi = g.share_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.1871, 0.8129), abs=1e-4)
    # At each bound the binomial tail is exactly 2.5 % (checked by the plain sum).
    lo, hi = g.share_interval(37, 51)
    assert _tail_at_least(37, 51, lo) == pytest.approx(0.025, abs=1e-9)
    assert 1.0 - _tail_at_least(38, 51, hi) == pytest.approx(0.025, abs=1e-9)
    # No successes: the upper bound solves (1 - p)^n = 0.025.
    assert g.share_interval(0, 10) == pytest.approx((0.0, 1 - 0.025 ** 0.1))
    assert g.share_interval(10, 10)[1] == 1.0
    for bad in ((1, 0), (-1, 5), (6, 5)):
        with pytest.raises(ValueError):
            g.share_interval(*bad)


def test_ratio_interval_is_the_share_interval_as_for_to_against():
    lo, hi = g.share_interval(20, 30)
    assert g.ratio_interval(20, 10) == pytest.approx((lo / (1 - lo), hi / (1 - hi)))
    assert math.isinf(g.ratio_interval(10, 0)[1]) and g.ratio_interval(0, 4)[0] == 0.0
    assert g.format_ratio(0, 0) == '-'
    assert g.format_ratio(20, 10).startswith('2.0 (')
    assert g.format_ratio(10, 0).startswith('inf (') and g.format_ratio(10, 0).endswith('-inf)')


def test_chance_below_agrees_with_drawing_poisson_sets():
    rng = np.random.default_rng(7)
    n = 400_000
    for target, mf, ma, matches in ((2.0, 0.46, 0.18, 20), (4.0, 2.0, 0.1, 20), (2.0, 0.3, 0.3, 5)):
        f = rng.poisson(mf * matches, n)
        a = rng.poisson(ma * matches, n)
        drawn = np.mean((f < target * a) | ((f == 0) & (a == 0)))
        assert g.chance_below(target, mf, ma, matches) == pytest.approx(drawn, abs=0.004)
    # A team far above the target nearly never falls under it; one at it, about half the time.
    assert g.chance_below(2.0, 3.0, 0.3, 20) < 1e-3
    assert 0.3 < g.chance_below(2.0, 1.0, 0.5, 20) < 0.7


def _write(path, data):
    path.write_text(json.dumps(data))
    return path


def test_pool_sums_seed_sets_of_both_file_kinds_and_refuses_a_match_twice(tmp_path, capsys):
    a = _write(tmp_path / 'a.json', {'matches': [
        {'opponent': 'chasers', 'seed': 1, 'score': [3, 0], 'free_balls': [{}, {}],
         'stuck_s': 30.0, 'duration': 120.0},
        {'opponent': 'chasers', 'seed': 2, 'error': 'crashed'}]})
    b = _write(tmp_path / 'b.json', [
        {'opponent': 'chasers', 'seed': 21, 'score': [1, 1], 'free_balls': 1,
         'stuck_s': 60.0, 'duration': 120.0},
        {'opponent': 'all_chase', 'seed': 21, 'score': [0, 2], 'free_balls': 0}])
    assert pool.main([f'{a},{b}', '--target', 'chasers=4']) == 0
    out = capsys.readouterr().out.splitlines()
    row = next(line.split() for line in out if line.startswith('chasers '))
    # 2 matches, 4:1, W-D-L 1-1-0, 3 free balls, stuck 90 of 240 s; 4:1 with its interval.
    assert row[1:9] == ['2', '4', '1', '1', '1', '0', '3', '37.5']
    lo, hi = g.ratio_interval(4, 1)
    assert row[9] == '4.0' and row[10] == f'({lo:.1f}-{hi:.1f})'
    assert any(line.startswith('chasers:') and 'under 4:1' in line for line in out)
    assert any(line.startswith('all_chase:') and 'under 2:1' in line for line in out)
    with pytest.raises(SystemExit):
        pool.main([f'{a},{a}'])     # a match in two files
    for bad in ('chasers', 'chasers=x', 'chasers=0', '=2'):
        with pytest.raises(ValueError):
            pool.parse_targets([bad])
    with pytest.raises(SystemExit):
        pool.main([str(a), '--set-size', '0'])


def test_a_pooled_run_of_thousands_of_goals_has_a_narrow_interval():
    # 1500:500 (our share 3/4): the interval of the share is about 0.75 +- 1.96 * sqrt(p q / n).
    lo, hi = g.share_interval(1500, 2000)
    half = 1.96 * math.sqrt(0.75 * 0.25 / 2000)
    assert (lo, hi) == pytest.approx((0.75 - half, 0.75 + half), abs=2e-3)
