"""The team frame (soccer_strategy.mirror): a strategy fed the mirrored world makes the same
commands and the mirrored goals, so the core plays for either team."""
from __future__ import annotations

import math

import pytest

from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot
from soccer_sim.world import SimConfig, SimWorld
from soccer_strategy.mirror import (
    TeamFrame,
    mirror_goals,
    mirror_heading,
    mirror_opponent,
    mirror_paths,
    mirror_pose,
    mirror_snapshot,
)
from soccer_strategy.strategy import Strategy

FRAME = 0.04
NAN = float('nan')


def test_the_mirror_turns_the_field_by_pi_about_the_centre_spot():
    assert mirror_pose(RobotPose(0.3, -0.2, 0.5)) == pytest.approx(
        RobotPose(-0.3, 0.2, 0.5 - math.pi))
    assert mirror_heading(0.0) == pytest.approx(math.pi)
    assert mirror_heading(math.pi) == pytest.approx(0.0)
    assert mirror_heading(-math.pi / 2) == pytest.approx(math.pi / 2)
    lost = mirror_pose(RobotPose())
    assert not lost.active
    assert mirror_opponent((0.1, 0.2)) == (-0.1, -0.2)
    assert mirror_opponent((0.1, 0.2, 0.0)) == pytest.approx((-0.1, -0.2, math.pi))
    w = WorldSnapshot(1.0, (RobotPose(0.1, 0.1, 0.0), RobotPose(), RobotPose(-0.5, 0.0, 1.0)),
                      ((0.2, -0.3),), Ball(0.4, 0.05))
    m = mirror_snapshot(w)
    assert m.stamp == 1.0
    assert (m.ball.x, m.ball.y) == (-0.4, -0.05)
    assert m.opponents == ((-0.2, 0.3),)
    assert not m.home[1].active
    assert not mirror_snapshot(WorldSnapshot(1.0, ball=Ball())).ball.active
    # Twice is the identity (up to rounding of the headings).
    back = mirror_snapshot(m)
    for a, b in zip(back.home, w.home):
        if a.active:
            assert (a.x, a.y) == (b.x, b.y)
            assert math.cos(a.theta - b.theta) == pytest.approx(1.0)
    assert mirror_paths({0: [(0.1, 0.2), (0.3, 0.4)]}) == {0: [(-0.1, -0.2), (-0.3, -0.4)]}
    assert mirror_goals({0: (0.5, -0.1), 1: None}) == {0: (-0.5, 0.1), 1: None}


def test_blue_frame_changes_nothing():
    f = TeamFrame(mirrored=False)
    w = WorldSnapshot(2.0, ball=Ball(0.1, 0.2))
    paths = {0: [(0.1, 0.2)]}
    goals = {0: (0.3, 0.4)}
    assert f.world_in(w) is w
    assert f.paths_in(paths) is paths
    assert f.goals_out(goals) is goals


@pytest.mark.parametrize('opponent', ['chasers', 'idle'])
def test_a_mirrored_match_gives_mirrored_goals_and_identical_commands(opponent):
    """Ten seconds of a simulated match: strategy A plays it as it is (blue, attacking +x);
    strategy B sees the same match through the field turned by pi (the same robots as a team
    that attacks -x in `field`) through TeamFrame(mirrored=True). Every command, label, role
    and behaviour must be the same, and B's goals in `field` the mirror of A's."""
    world = SimWorld(SimConfig(seed=4, opponent=opponent))
    a, b = Strategy(), Strategy()
    frame = TeamFrame(mirrored=True)
    paths_a: dict[int, list[tuple[float, float]]] = {}
    commands = goals = 0
    for _ in range(250):
        truth = world.ground_truth()
        field_b = mirror_snapshot(truth)   # what team B's vision reports in `field`
        out_a = a.update(truth, paths_a, world.time)
        paths_field_b = mirror_paths(paths_a)   # the planner's paths for B's goals, in `field`
        out_b = b.update(frame.world_in(field_b), frame.paths_in(paths_field_b), world.time)
        assert out_b.commands == out_a.commands
        goals_b = frame.goals_out(out_b.goals)
        assert set(goals_b) == set(out_a.goals)
        for i, g in out_a.goals.items():
            if g is None:
                assert goals_b[i] is None
            else:
                assert goals_b[i] == pytest.approx((-g[0], -g[1]), abs=1e-9)
                goals += 1
        assert out_b.status.state == out_a.status.state
        assert out_b.status.ball_region == out_a.status.ball_region
        assert out_b.status.robots == out_a.status.robots
        # Straight-line "paths" to the goals stand in for the planner.
        paths_a = {i: [(r.x, r.y), g] for i, g in out_a.goals.items()
                   if g is not None and (r := truth.home[i]).active}
        for i, cmd in out_a.commands.items():
            world.receive_frame(i, cmd.way, cmd.power)
            commands += 1
        world.step(FRAME)
    assert commands > 500 and goals > 50     # the strategy did play
    assert b.score == a.score
