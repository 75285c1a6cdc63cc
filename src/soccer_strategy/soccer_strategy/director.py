"""Level 3: the director of thesis 5.3 (Figure 5.27): labels NK, N1, N2 and roles by region.

Regions are those of regions.py (Figure 5.26 as defined there).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from . import constants as C
from . import regions as R
from . import roles as Ro
from .roles import Role
from .world_model import ENEMY_GOAL, WorldModel, dist


class Label(StrEnum):
    """The director's labels (5.3): keeper, Robot Near Ball and the other player."""
    NK = 'NK'
    N1 = 'N1'
    N2 = 'N2'


class Team(StrEnum):
    HOME = 'home'
    OPPONENT = 'opponent'


@dataclass(frozen=True)
class Decision:
    labels: dict[int, Label]      # robot id -> label (active robots only)
    roles: dict[int, Role]        # robot id -> role asked for
    region: int | None            # the ball's region
    goal: Team | None = None      # the team that scored, when the ball is in a goal


def label_robots(world: WorldModel, keeper_id: int = 0,
                 previous: dict[int, Label] | None = None) -> dict[int, Label]:
    """First part of Figure 5.27. NK is always the keeper robot. In regions 8 and 9 (and in
    7, and when one player is not seen) the player nearest the ball is N1 (Robot Near Ball);
    otherwise by side: in 3 or 5 the higher-numbered player is N1, in 4 or 6 the lower.
    Within LABEL_HYSTERESIS of the centre line y = 0 the previous labels stay (ours: a ball
    rolling along y = 0 would swap N1 and N2 at every image)."""
    labels: dict[int, Label] = {}
    players = sorted(r.id for r in world.robots if r.id != keeper_id)
    active = {r.id: r for r in world.robots if r.active}
    if keeper_id in active:
        labels[keeper_id] = Label.NK
    act_players = [i for i in players if i in active]
    if not act_players:
        return labels
    region = world.ball.region
    if (
        previous
        and len(act_players) == 2
        and region in (R.HOME_UP, R.OPP_UP, R.HOME_DOWN, R.OPP_DOWN)
        and abs(world.ball.centre[1]) < C.LABEL_HYSTERESIS
        and sorted(previous.get(i, '') for i in act_players) == [Label.N1, Label.N2]
    ):
        for i in act_players:
            labels[i] = previous[i]
        return labels
    if len(act_players) == 1 or len(players) != 2:
        ordered = sorted(act_players, key=lambda i: dist(active[i].centre, world.ball.centre))
    elif region in (R.HOME_UP, R.OPP_UP):
        ordered = [players[1], players[0]]      # "Robot 2 is labeled as Robot N1"
    elif region in (R.HOME_DOWN, R.OPP_DOWN):
        ordered = [players[0], players[1]]      # "Robot 1 is labeled as Robot N1"
    else:
        ordered = sorted(act_players, key=lambda i: dist(active[i].centre, world.ball.centre))
    labels[ordered[0]] = Label.N1
    if len(ordered) > 1:
        labels[ordered[1]] = Label.N2
    return labels


def opponent_at_ball(world: WorldModel) -> bool:
    """"An opponent robot is near to ball" (5.3). Their keeper in front of its own goal does
    not count in regions 5 and 6: the Forward role deals with it (Take Score aims past it)."""
    if not world.ball.active:
        return False
    if not world.ball.stuck:
        return False  # ours: only a ball held still for BALL_STUCK_TIME
    keeper = world.opponent_keeper
    ours = min((dist(r.centre, world.ball.centre) for r in world.robots if r.active),
               default=math.inf)
    for o in world.opponents:
        d = dist(o, world.ball.centre)
        # Ours: "near" is within OPPONENT_NEAR and nearer than any of our robots.
        if d >= C.OPPONENT_NEAR or d >= ours:
            continue
        if o == keeper and world.ball.region in (R.OPP_UP, R.OPP_DOWN) and \
                dist(o, ENEMY_GOAL) < C.KEEP_AREA_DEPTH:
            continue
        return True
    return False


def decide(world: WorldModel, keeper_id: int = 0,
           previous: dict[int, Label] | None = None) -> Decision:
    """Both parts of Figure 5.27; the ball must be active."""
    labels = label_robots(world, keeper_id, previous)
    region = world.ball.region
    by_label = {lab: i for i, lab in labels.items()}
    roles: dict[int, Role] = {}
    goal = None
    if region in (R.GOAL_HOME, R.GOAL_OPPONENT):
        goal = Team.OPPONENT if region == R.GOAL_HOME else Team.HOME
        return Decision(labels, dict.fromkeys(labels, Role.FORMATION), region, goal)
    if Label.NK in by_label:
        roles[by_label[Label.NK]] = Role.KEEPER
    n1, n2 = by_label.get(Label.N1), by_label.get(Label.N2)
    if opponent_at_ball(world):
        r1, r2 = Role.TAKE_ENEMY, Role.WAIT_BALL
    elif region in (R.HOME_UP, R.HOME_DOWN, R.KEEP_AREA):
        r1, r2 = Role.DEFEND, Role.WAIT_BALL
    elif region in (R.WALL_HOME, R.WALL_OPPONENT):
        r1, r2 = Role.TAKE_CORNER, Role.WAIT_BALL
    else:  # 5 or 6
        r1, r2 = Role.FORWARD, Role.WAIT_BALL
        if n2 is not None and Ro.ball_approaching(world.robots[n2], world):
            r1, r2 = Role.WAIT_BALL, Role.WAIT_SHOOT
    if n1 is not None:
        roles[n1] = r1
    if n2 is not None:
        roles[n2] = r2
    return Decision(labels, roles, region, goal)
