"""The measuring tools: the paired comparison of two runs and the goal trace."""
from __future__ import annotations

import json
import math

import pytest

from soccer_bringup import compare, goal_trace
from soccer_bringup.config import MatchConfig
from soccer_bringup.selfplay import play


def _write(path, data):
    path.write_text(json.dumps(data))
    return path


def test_compare_pairs_matches_by_opponent_and_seed_across_both_file_kinds(tmp_path):
    # selfplay writes a list; the tournament a dict with "matches" (and failed matches).
    base = _write(tmp_path / 'base.json', [
        {'opponent': 'chasers', 'seed': 1, 'score': [2, 1]},
        {'opponent': 'chasers', 'seed': 2, 'score': [0, 0]},
        {'opponent': 'all_chase', 'seed': 1, 'score': [1, 3]},
        {'opponent': 'all_chase', 'seed': 9, 'score': [5, 0]},     # unpaired
    ])
    arm = _write(tmp_path / 'arm.json', {'matches': [
        {'opponent': 'chasers', 'seed': 2, 'score': [1, 0]},
        {'opponent': 'chasers', 'seed': 1, 'score': [2, 2]},
        {'opponent': 'all_chase', 'seed': 1, 'score': [1, 3]},
        {'opponent': 'all_chase', 'seed': 2, 'error': 'crashed'},   # failed: left out
    ]})
    rows, unpaired = compare.compare(compare.load_matches(base), compare.load_matches(arm))
    by = {r.opponent: r for r in rows}
    c = by['chasers']
    assert (c.matches, c.base_for, c.base_against, c.arm_for, c.arm_against) == (2, 2, 1, 3, 2)
    # seed 1: +1 -> 0 (worse); seed 2: 0 -> +1 (better); the change in total is 0.
    assert (c.better, c.worse, c.change) == (1, 1, 0)
    a = by['all_chase']
    assert (a.matches, a.better, a.worse, a.change) == (1, 0, 0, 0)
    assert unpaired == 1
    text = compare.format_rows(rows)
    assert text.splitlines()[-1].split()[:2] == ['total', '3']


def test_compare_refuses_a_file_with_a_match_twice(tmp_path):
    twice = _write(tmp_path / 't.json', [{'opponent': 'x', 'seed': 1, 'score': [0, 0]}] * 2)
    with pytest.raises(ValueError, match='twice'):
        compare.load_matches(twice)
    with pytest.raises(SystemExit):
        compare.main([str(twice), str(twice)])


def test_seed_ranges():
    assert goal_trace.seed_range('3') == [3]
    assert goal_trace.seed_range('1-3,7') == [1, 2, 3, 7]
    for bad in ('', '5-2', 'x'):
        with pytest.raises(ValueError):
            goal_trace.seed_range(bad)


def test_goal_trace_records_every_image_and_shows_the_ball_going_in():
    rec = goal_trace.Recorder()
    # Against idle robots the first goal comes in the first minute (test_selfplay).
    r = play(MatchConfig(seed=1, opponent='idle', duration=60.0), observer=rec)
    times = [f.time for f in rec.frames]
    assert len(times) == pytest.approx(60.0 / 0.04, abs=2)
    assert all(b > a for a, b in zip(times, times[1:]))
    ours = goal_trace.goals_of(r, goal_trace.Side.FOR)
    assert ours and goal_trace.goals_of(r, goal_trace.Side.AGAINST) == []
    t = ours[0]['time']
    f = goal_trace.frame_before(rec.frames, t - 0.2)
    assert f.time <= t - 0.2 + 1e-9 and t - 0.2 - f.time < 0.04 + 1e-9
    # A fifth of a second before it counts the ball is close to the yellow goal line (x 0.9).
    assert f.ball[0] > 0.7
    # A home robot pushes it in (idle robots push nothing): one is at about touching range.
    near = goal_trace.nearest(f, n=6)
    assert len(near) == 6 and [d for _, d in near] == sorted(d for _, d in near)
    assert min(d for name, d in near if name.startswith('H')) < 0.15
    assert goal_trace.frame_before(rec.frames, -1.0) is None
    lines = goal_trace.describe(f, 0.2).splitlines()
    assert len(lines) == 1 + len(f.home)
    assert all(not math.isnan(x) for x, _, _ in f.home)


def test_last_touch_is_the_last_robot_at_the_ball_before_the_goal():
    def frame(t, ball, home, opps=()):
        return goal_trace.Frame(t, ball, tuple((x, y, 0.0) for x, y in home), tuple(opps), {})
    far = [(0.0, 0.5)] * 3
    frames = [
        frame(0.00, (0.5, 0.0), [(0.43, 0.0)] + far[1:], [(0.8, 0.0)]),    # H0 at 7 cm
        frame(0.04, (0.6, 0.0), far, [(0.67, 0.02)]),                        # O0 touches
        frame(0.08, (0.7, 0.0), far, [(0.5, 0.0)]),                          # nobody
    ]
    assert goal_trace.last_touch(frames, 0.08) == ('O0', 0.04)
    assert goal_trace.last_touch(frames, 0.02) == ('H0', 0.0)
    assert goal_trace.last_touch(frames[2:], 0.08) is None


def test_sign_test_matches_the_binomial_by_hand():
    # 8 better, 2 worse: P(X <= 2) for Bin(10, 1/2) = (1 + 10 + 45) / 1024, doubled.
    assert compare.sign_test(8, 2) == pytest.approx(2 * 56 / 1024)
    assert compare.sign_test(2, 8) == compare.sign_test(8, 2)
    assert compare.sign_test(5, 5) == 1.0 and compare.sign_test(0, 0) == 1.0
    # 10 of 10 one way: 2 / 1024.
    assert compare.sign_test(10, 0) == pytest.approx(2 / 1024)


def test_change_interval_is_the_summed_mean_with_the_sample_spread():
    # Changes 1, -1, 2, 0: mean 0.5, sample sd sqrt(5/3); the sum 2 +- 1.96 * 2 * sd.
    lo, hi = compare.change_interval([1, -1, 2, 0])
    half = compare.Z95 * 2.0 * math.sqrt(5.0 / 3.0)
    assert (lo, hi) == pytest.approx((2.0 - half, 2.0 + half))
    assert compare.change_interval([3, 3, 3]) == (9.0, 9.0)     # no spread, no doubt
    assert all(math.isnan(v) for v in compare.change_interval([1]))


def test_runs_pool_with_commas_and_the_summary_counts_every_pair(tmp_path, capsys):
    b1 = _write(tmp_path / 'b1.json', [{'opponent': 'x', 'seed': 1, 'score': [1, 0]}])
    b2 = _write(tmp_path / 'b2.json', [{'opponent': 'x', 'seed': 2, 'score': [0, 0]}])
    a1 = _write(tmp_path / 'a1.json', [{'opponent': 'x', 'seed': 1, 'score': [2, 0]},
                                       {'opponent': 'x', 'seed': 2, 'score': [0, 1]}])
    assert compare.main([f'{b1},{b2}', str(a1)]) == 0
    out = capsys.readouterr().out
    assert 'total change +0' in out and '1 better / 1 worse, p = 1.00' in out
    with pytest.raises(ValueError, match='is in'):
        compare.load_runs(f'{b1},{b1}')
    # Thousands of paired matches: the exact test in logs does not overflow.
    assert compare.sign_test(1100, 1000) == pytest.approx(0.0317, abs=0.002)
