"""The documented example plug-in (examples/wall_opponent.py), loaded as `module:Class`."""
from __future__ import annotations

import sys

import pytest
from rosutil import ROOT

from soccer_msgs_py.geometry import FIELD
from soccer_sim.policies import OpponentPolicy, load_policy
from soccer_sim.world import SimConfig, SimWorld

NAME = 'wall_opponent:WallOpponent'


@pytest.fixture
def examples_on_path(monkeypatch):
    monkeypatch.setattr(sys, 'path', [str(ROOT / 'examples'), *sys.path])


def test_it_loads_by_module_and_class(examples_on_path):
    cls = load_policy(NAME)
    assert issubclass(cls, OpponentPolicy) and cls.__name__ == 'WallOpponent'


def test_a_bad_name_is_one_clear_error():
    with pytest.raises(ValueError, match='cannot load opponent policy'):
        load_policy('no_such_module:Nothing')
    with pytest.raises(ValueError, match='not an OpponentPolicy'):
        load_policy('math:pi')
    with pytest.raises(ValueError, match='unknown opponent policy'):
        load_policy('no-such-name')


def test_the_wall_covers_the_mouth_and_the_chaser_goes_for_the_ball(examples_on_path):
    w = SimWorld(SimConfig(seed=3, opponent=NAME, kickoff_jitter=0.0))
    w.place_ball(0.3, 0.15)
    for _ in range(100):                       # 4 s; our robots stand still
        w.step(0.04)
    opp = w.opponent_poses()
    x_wall = FIELD.half_length - 0.12           # yellow defends +x
    for p in opp[:2]:
        assert p.x == pytest.approx(x_wall, abs=0.03)
        assert abs(p.y) < FIELD.goal_width / 2.0
    assert opp[0].y > opp[1].y                  # side by side, robot 0 on the +y side
    bx, by = w.ball_position
    start = (0.3, 0.15)
    # The chaser reached the ball and pushed it toward our goal (-x).
    assert bx < start[0] - 0.1, (bx, by)
