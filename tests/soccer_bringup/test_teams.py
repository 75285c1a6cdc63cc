"""Topic names are relative (INTERFACES.md, Two teams): the root namespace has them as
INTERFACES.md spells them, a second stack in /yellow its own, with only the shared ones
remapped to the root's."""
from __future__ import annotations

from soccer_bringup.teams import SHARED_TOPICS, Team, observer_ros_args, stack_ros_args
from soccer_msgs_py import topics

# The topic names of topics.py (frames, hosts and ports are no topics).
NAMES = {k: v for k, v in vars(topics).items()
         if k.isupper() and isinstance(v, str) and '/' in v}


def test_every_topic_is_relative_but_clock():
    assert NAMES['CLOCK'] == '/clock'    # rclpy's TimeSource reads /clock in any namespace
    for k, v in NAMES.items():
        if k != 'CLOCK':
            assert not v.startswith('/'), k
    for f in (topics.robot_goal, topics.robot_path, topics.robot_command):
        assert f(2).startswith('robot_2/')


def test_absolute_names_are_those_of_interfaces_md():
    assert topics.absolute(topics.VISION_BALL) == '/vision/ball'
    assert topics.absolute(topics.robot_command(1)) == '/robot_1/command'
    assert topics.absolute(topics.STRATEGY_STATUS, '/yellow') == '/yellow/strategy/status'
    assert topics.absolute(topics.CLOCK, '/yellow') == '/clock'


def _resolved(context, ros_args: list[str]) -> dict[str, str]:
    from rclpy.node import Node
    from std_msgs.msg import Bool
    node = Node('names', context=context, cli_args=['--ros-args', *ros_args] if ros_args else None)
    try:
        out = {}
        for v in NAMES.values():
            out[v] = node.create_publisher(Bool, v, 1).topic_name
        out[topics.robot_path(0)] = node.create_publisher(Bool, topics.robot_path(0), 1).topic_name
        return out
    finally:
        node.destroy_node()


def test_a_node_in_the_root_finds_the_names_of_interfaces_md(ros_context):
    for name, full in _resolved(ros_context, stack_ros_args(Team.BLUE)).items():
        assert full == topics.absolute(name)


def test_the_yellow_stack_has_its_own_names_and_shares_the_camera_and_the_stop(ros_context):
    got = _resolved(ros_context, stack_ros_args(Team.YELLOW))
    assert got[topics.VISION_HOME] == '/yellow/vision/home_robots'
    assert got[topics.robot_path(0)] == '/yellow/robot_0/path'
    assert got[topics.STRATEGY_STATUS] == '/yellow/strategy/status'
    for name in SHARED_TOPICS:
        assert got[name] == topics.absolute(name)
    assert got[topics.CLOCK] == '/clock'
    # The simulator's own topics are not the stack's: only its observer reads them.
    assert got[topics.SIM_GROUND_TRUTH] == '/yellow/sim/ground_truth'
    seen = _resolved(ros_context, observer_ros_args(Team.YELLOW))
    assert seen[topics.SIM_GROUND_TRUTH] == '/sim/ground_truth'
    assert seen[topics.GAME_SCORE] == '/game/score'


def test_opponents_on_the_command_line():
    import pytest
    from rosutil import ROOT

    from soccer_bringup.teams import Opponent, OpponentKind
    assert Opponent.parse('chasers') == Opponent(OpponentKind.POLICY, policy='chasers')
    assert Opponent.parse('chasers').sim_opponent == 'chasers'
    stack = Opponent.parse('stack')
    assert stack.is_stack and stack.checkout is None and stack.sim_opponent == 'radio'
    assert Opponent.parse('radio').kind == OpponentKind.RADIO
    other = Opponent.parse(f'stack:{ROOT}')
    assert other.checkout == ROOT and other.label == f'stack:{ROOT}'
    assert (other.bin_dir / 'soccer-strategy').exists()
    with pytest.raises(ValueError, match='two-team support'):
        Opponent.parse('stack:/nonexistent')
    with pytest.raises(ValueError, match='unknown opponent policy'):
        Opponent.parse('nobody')


def test_match_config_and_command_lines_for_two_stacks():
    import pytest

    from soccer_bringup.config import MatchConfig, child_specs, node_parameters
    from soccer_msgs_py.topics import NodeName
    with pytest.raises(ValueError, match='only against a stack'):
        MatchConfig(opponent='chasers', home_team=Team.YELLOW)
    assert MatchConfig(opponent='radio').stacks() == {Team.BLUE: None}
    cfg = MatchConfig(opponent='stack', home_team=Team.YELLOW)
    assert cfg.stacks() == {Team.BLUE: None, Team.YELLOW: None}
    specs = {s.name: s.argv for s in child_specs(cfg, 7424, 7425)}
    assert list(specs)[-1] == 'sim'          # the camera source still starts last
    yv = ' '.join(specs['yellow_vision'])
    assert '__ns:=/yellow' in yv and 'team:=yellow' in yv
    assert 'camera/image_raw:=/camera/image_raw' in yv and 'soccer/stop:=/soccer/stop' in yv
    assert 'port:=socket://127.0.0.1:7425' in ' '.join(specs['yellow_rf_bridge'])
    assert '__ns' not in ' '.join(specs['strategy']) and 'team:=blue' in ' '.join(
        specs['strategy'])
    sim = node_parameters(cfg, 7424, 7425)[NodeName.SIM]
    assert sim['opponent'] == 'radio' and sim['rf_port_opponent'] == 7425
    # The yellow vision and monitor read the image; its four nodes and monitor /clock.
    assert sim['start_image_subscribers'] == 4 and sim['start_clock_subscribers'] == 10
    radio = node_parameters(MatchConfig(opponent='radio', radio_wait=42.0), 7424)[NodeName.SIM]
    assert radio['start_image_subscribers'] == 3 and radio['start_timeout'] == 42.0
    # One stack against a policy: the command lines as before two teams.
    one = {s.name: ' '.join(s.argv) for s in child_specs(MatchConfig(), 7424)}
    assert not any('team:=' in a or '__ns' in a for a in one.values())


def test_the_lockstep_runner_refuses_a_radio_team():
    import pytest

    from soccer_bringup.config import MatchConfig
    from soccer_bringup.lockstep import LockstepMatch
    with pytest.raises(ValueError, match='soccer-match'):
        LockstepMatch(MatchConfig(opponent='radio'))
