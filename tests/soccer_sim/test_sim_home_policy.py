"""The blue team driven by a policy (SimConfig.home_policy): two scripted teams on one field."""
from __future__ import annotations

import pytest

from soccer_sim.policies import OpponentPolicy, TeamView, register
from soccer_sim.world import SimConfig, SimWorld


@register('test_to_the_ball')
class ToTheBall(OpponentPolicy):
    """Every robot drives at the ball, through the helper: no randomness, so the two teams'
    commands are mirror images when their positions are."""

    def wheels(self, view: TeamView) -> list[tuple[float, float]]:
        return [self.drive_to(r, *view.ball) for r in view.own]


def test_a_policy_against_itself_plays_the_mirror_image_of_its_own_team():
    # The kick-off is point-symmetric about the centre spot; each team's policy sees itself as
    # `own` and attacks the other goal, so with no jitter the two teams stay mirror images
    # (x, y) -> (-x, -y) until they reach the ball.
    w = SimWorld(SimConfig(seed=3, opponent='test_to_the_ball', home_policy='test_to_the_ball',
                           kickoff_jitter=0.0))
    start = [(p.x, p.y) for p in w.home_poses()]
    for _ in range(40):
        w.step(0.01)
        for h, o in zip(w.home_poses(), w.opponent_poses()):
            assert h.x == pytest.approx(-o.x, abs=1e-9) and h.y == pytest.approx(-o.y, abs=1e-9)
    moved = [((p.x - x) ** 2 + (p.y - y) ** 2) ** 0.5 for p, (x, y) in zip(w.home_poses(), start)]
    assert min(moved) > 0.05            # they drove, and toward the ball
    assert all(abs(p.x) < abs(x) for p, (x, _) in zip(w.home_poses(), start))


def test_a_home_policy_attacks_plus_x_and_ignores_the_radio():
    w = SimWorld(SimConfig(seed=1, opponent='idle', home_policy='chasers_fast'))
    x0 = w.home_poses()[1].x
    for _ in range(20):                 # half a second of full-power reverse frames to robot 1
        w.receive_frame(1, 2, 10)
        w.step(0.025)
    assert w.home_poses()[1].x > x0 + 0.05   # on the radio it would be 24 cm back by now
    for _ in range(1500):               # 60 s
        w.receive_frame(1, 2, 10)       # a radio frame to reverse: the policy drives instead
        w.step(0.04)
        if w.score != (0, 0):
            break
    assert w.score == (1, 0)


def test_an_unknown_home_policy_is_refused_by_name():
    with pytest.raises(ValueError, match='no_such_policy'):
        SimConfig(home_policy='no_such_policy')
