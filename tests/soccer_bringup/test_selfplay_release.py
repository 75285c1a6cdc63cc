"""Hosting another checkout as the yellow team in self-play: the commanded yellow robots and
the mirrored snapshot (the worker itself needs a second checkout and is not run here)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_bringup.release import CommandedTeam, ReleaseWorker, mirrored
from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot
from soccer_sim.policies import PolicyContext, RobotView, TeamView


def ctx() -> PolicyContext:
    return PolicyContext(top_speed=0.6, max_speed=0.36, track=0.08, robot_radius=0.05,
                         ball_radius=0.0215, rng=np.random.default_rng(0))


def view(t: float) -> TeamView:
    own = tuple(RobotView(0.5, 0.1 * i, math.pi) for i in range(3))
    return TeamView(time=t, own=own, others=(), ball=(0.0, 0.0), ball_velocity=(0.0, 0.0))


def test_commanded_yellow_robots_obey_frames_as_ours_do_and_time_out():
    team = CommandedTeam(ctx())
    assert team.wheels(view(0.0)) == [(0.0, 0.0)] * 3
    team.receive_frame(1, 8, 10, now_ns=1_000_000_000)
    team.receive_frame(2, 4, 5, now_ns=1_000_000_000)
    w = team.wheels(view(1.05))
    assert w[0] == (0.0, 0.0)
    assert w[1] == (0.6, 0.6)                       # power 10 is our top speed
    assert w[2] == (-0.3, 0.3)                      # turn left at power 5
    assert team.wheels(view(1.0 + rf.TIMEOUT_S + 0.001))[1] == (0.0, 0.0)   # 100 ms, then stop
    with pytest.raises(ValueError):
        team.receive_frame(0, 12, 3, now_ns=0)


def test_the_mirrored_snapshot_puts_yellow_attacking_plus_x():
    snap = WorldSnapshot(stamp=2.0, home=(RobotPose(-0.7, 0.1, 0.0), RobotPose(),
                                          RobotPose(0.2, -0.3, 1.0)),
                         opponents=((0.78, 0.0), (0.3, 0.2), (0.3, -0.2)), ball=Ball(0.1, 0.25))
    yellow = [(0.78, 0.0, math.pi), (0.3, 0.2, math.pi), (0.3, -0.2, 3.0)]
    m = mirrored(snap, yellow)
    assert m['t'] == 2.0
    assert m['ball'] == [-0.1, -0.25]
    assert m['opponents'] == [[0.7, -0.1], [-0.2, 0.3]]        # the unseen one left out
    (x, y, th), _, (_, _, th2) = m['home']
    assert (x, y) == (-0.78, -0.0) and abs(th) < 1e-12         # their keeper faces +x now
    assert abs(th2 - (3.0 - math.pi)) < 1e-12
    assert mirrored(WorldSnapshot(stamp=0.0), yellow)['ball'] is None


def test_a_checkout_without_a_venv_is_refused(tmp_path):
    with pytest.raises(ValueError, match='.venv'):
        ReleaseWorker(tmp_path)


def test_stuck_meter_counts_episodes_of_two_seconds_within_five_centimetres():
    from soccer_bringup.stuck import StuckMeter
    m = StuckMeter()
    for k in range(100):                   # 4 s jiggling within 3 cm: stuck
        m.add(0.04 * k, 0.3 + 0.015 * (k % 2), 0.1)
    for k in range(100, 130):              # rolling away
        m.add(0.04 * k, 0.3 + 0.02 * (k - 99), 0.1)
    for k in range(130, 170):              # 1.6 s still: too short
        m.add(0.04 * k, -0.2, 0.0)
    assert abs(m.finish() - 0.04 * 100) < 0.05 and m.episodes == 1


def test_opponent_lists_expand_the_panel_and_refuse_unknown_names():
    from soccer_bringup.selfplay import PANEL, opponent_list
    assert opponent_list('panel') == list(PANEL)
    assert opponent_list('idle, keeper_pushers') == ['idle', 'keeper_pushers']
    with pytest.raises(ValueError):
        opponent_list('nobody')
    with pytest.raises(ValueError, match='.venv'):
        opponent_list('release:/nonexistent/checkout')


def test_a_commanded_yellow_team_is_driven_through_its_own_link():
    from soccer_bringup.release import COMMANDED
    from soccer_bringup.selfplay import RfLink
    from soccer_sim.world import SimConfig, SimWorld
    w = SimWorld(SimConfig(seed=1, opponent=COMMANDED, kickoff_jitter=0.0))
    team = w.opponent_policy
    link = RfLink(w, lambda r, way, p: team.receive_frame(r, way, p, w.time_ns))
    x0 = [p.x for p in w.opponent_poses()]
    for _ in range(12):                    # 0.5 s of 8/10 for yellow robot 1 only
        link.command(1, 8, 10, team=1)
        link.advance(0.04)
    x1 = [p.x for p in w.opponent_poses()]
    assert x1[1] < x0[1] - 0.2             # it faces -x: forward is toward our goal
    assert abs(x1[0] - x0[0]) < 1e-6 and abs(x1[2] - x0[2]) < 1e-6
    assert all(abs(p.x - q) < 1e-6 for p, q in zip(w.home_poses(), (-0.78, -0.30, -0.30)))


def test_tournament_table_gives_the_stuck_share_of_the_time_played():
    from soccer_bringup.tournament import format_table, table
    results = [
        {'opponent': 'chasers', 'score': [2, 1], 'duration': 120.0, 'stuck_s': 30.0},
        {'opponent': 'chasers', 'score': [0, 0], 'duration': 60.0, 'stuck_s': 15.0},
        {'opponent': 'chasers', 'score': [0, 0], 'error': 'RuntimeError: x'},
        {'opponent': 'idle', 'score': [3, 0], 'duration': 120.0},   # an old summary: no figure
    ]
    rows = {r['opponent']: r for r in table(results, ['chasers', 'idle'])}
    assert rows['chasers']['stuck_share'] == pytest.approx(45.0 / 180.0)
    assert rows['chasers']['matches'] == 2 and rows['chasers']['errors'] == 1
    assert rows['idle']['stuck_share'] is None
    text = format_table(list(rows.values()))
    assert '25.0' in text and 'stuck %' in text
