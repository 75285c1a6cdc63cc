"""How sure a goal ratio is: the interval of goals for : against, and how often a set of
matches shows a ratio below a target by chance. No rclpy.

Given the total of a run's goals, the share that is ours is a binomial proportion; its exact
(Clopper-Pearson) interval turned into for:against is the ratio's interval. A set's goals
for and against are taken as Poisson counts (goals are rare, independent events) for the
chance that one set of N matches falls under a target that the team meets on average.
"""
from __future__ import annotations

import math
from collections.abc import Callable

LEVEL = 0.95
_BISECT_STEPS = 60      # halvings of [0, 1]: far below any printed digit


def binom_cdf(k: int, n: int, p: float) -> float:
    """P(X <= k) for X ~ Bin(n, p), in logs (a pooled run's thousand goals overflow floats)."""
    if k < 0:
        return 0.0
    if k >= n or p <= 0.0:
        return 1.0
    if p >= 1.0:
        return 0.0
    lp, lq, ln = math.log(p), math.log1p(-p), math.lgamma(n + 1)
    return min(1.0, sum(math.exp(ln - math.lgamma(i + 1) - math.lgamma(n - i + 1)
                                 + i * lp + (n - i) * lq) for i in range(k + 1)))


def _bisect(f: Callable[[float], float], target: float) -> float:
    """The p in [0, 1] where the decreasing function f crosses target."""
    lo, hi = 0.0, 1.0
    for _ in range(_BISECT_STEPS):
        mid = (lo + hi) / 2.0
        if f(mid) > target:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2.0


def share_interval(ours: int, total: int, level: float = LEVEL) -> tuple[float, float]:
    """Clopper-Pearson interval of a binomial proportion `ours` / `total`."""
    if total <= 0 or not 0 <= ours <= total:
        raise ValueError(f'need 0 <= ours <= total and total > 0, got {ours} of {total}')
    tail = (1.0 - level) / 2.0
    # Both CDFs fall as p grows: the lower bound is where P(X >= ours) reaches the tail, the
    # upper where P(X <= ours) falls to it.
    lo = 0.0 if ours == 0 else _bisect(lambda p: binom_cdf(ours - 1, total, p), 1.0 - tail)
    hi = 1.0 if ours == total else _bisect(lambda p: binom_cdf(ours, total, p), tail)
    return lo, hi


def ratio_interval(goals_for: int, goals_against: int,
                   level: float = LEVEL) -> tuple[float, float]:
    """The interval of for:against (inf when no goal against is in reach of the data)."""
    lo, hi = share_interval(goals_for, goals_for + goals_against, level)
    return lo / (1.0 - lo), (math.inf if hi >= 1.0 else hi / (1.0 - hi))


def _poisson(mean: float, cutoff: float = 1e-12) -> list[float]:
    """P(K = k) for k = 0.. until the tail is below cutoff."""
    out, p, k = [], math.exp(-mean), 0
    while True:
        out.append(p)
        k += 1
        p *= mean / k
        if k > mean and p < cutoff:
            return out


def chance_below(target: float, per_match_for: float, per_match_against: float,
                 matches: int) -> float:
    """P(F < target * A) for one set of `matches`, F and A Poisson with those means per match
    (a set with no goal either way counts as below: it shows no ratio)."""
    pf = _poisson(per_match_for * matches)
    pa = _poisson(per_match_against * matches)
    below = 0.0
    for a, qa in enumerate(pa):
        for f, qf in enumerate(pf):
            if f < target * a or (f == 0 and a == 0):
                below += qa * qf
    return below


def format_ratio(goals_for: int, goals_against: int) -> str:
    """'2.6 (1.4-5.3)': the ratio and its interval; '-' without goals."""
    if goals_for + goals_against == 0:
        return '-'
    lo, hi = ratio_interval(goals_for, goals_against)
    r = math.inf if goals_against == 0 else goals_for / goals_against

    def num(v: float) -> str:
        return 'inf' if math.isinf(v) else f'{v:.1f}'
    return f'{num(r)} ({num(lo)}-{num(hi)})'
