"""Two stacks on one field (issue 15): this stack as blue and a second copy as yellow in the
namespace /yellow, the yellow robots on their own radio port (`opponent:=radio`).

In-process (the lockstep runner with two sets of nodes) and as separate processes
(`soccer-match --opponent stack`). Expectations come from the simulator's ground truth and the
nodes' own counters, never from the code under test's idea of the match.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from rosutil import ROOT, node_env

from soccer_bringup.config import MatchConfig
from soccer_bringup.lockstep import LockstepMatch
from soccer_bringup.teams import Team
from soccer_msgs_py.topics import NodeName

pytestmark = pytest.mark.timeout(600)
MATCH = str(Path(sys.executable).parent / 'soccer-match')


def _moved(before, after) -> list[float]:
    return [math.hypot(a.x - b.x, a.y - b.y) + abs(math.remainder(a.theta - b.theta, 2 * math.pi))
            * 0.05 for a, b in zip(after, before)]


def test_two_stacks_in_lockstep_each_drive_their_own_robots(ros_context):
    """Eight seconds, both stacks in the runner: each answers every image, and each team's
    robots move; the yellow ones only through the yellow bridge (the simulator has no policy
    for them with `radio`)."""
    cfg = MatchConfig(opponent='stack', seed=2, duration=8.0, frame_timeout=20.0)
    with LockstepMatch(cfg, context=ros_context) as m:
        assert set(m.yellow_nodes) == {NodeName.VISION, NodeName.PLANNER, NodeName.STRATEGY,
                                       NodeName.RF_BRIDGE}
        assert m.yellow_nodes[NodeName.STRATEGY].get_namespace() == '/yellow'
        assert m.sim.params['opponent'] == 'radio'
        w = m.sim_world()
        home0, opp0 = w.home_poses(), w.opponent_poses()
        s = m.run().to_dict()
        home1, opp1 = w.home_poses(), w.opponent_poses()
        yb, bb = m.yellow_nodes[NodeName.RF_BRIDGE], m.nodes[NodeName.RF_BRIDGE]
        assert yb.commands_in > 100 and bb.commands_in > 100
        assert yb.link.bytes_written > 0 and bb.link.bytes_written > 0
    frames = int(round(8.0 / 0.04))
    assert s['frames']['strategy'] >= frames - 1
    assert s['yellow']['frames']['strategy'] >= frames - 1
    assert s['dropped']['unanswered'] == 0
    assert s['opponent'] == 'stack' and s['home_team'] == 'blue'
    assert set(s['teams']) == {'blue', 'yellow'}
    assert s['score_by_colour'] == {'blue': s['score'][0], 'yellow': s['score'][1]}
    assert sum(d > 0.05 for d in _moved(home0, home1)) >= 2, 'blue robots did not play'
    assert sum(d > 0.05 for d in _moved(opp0, opp1)) >= 2, 'yellow robots did not play'


def test_two_stacks_swapped_the_home_stack_plays_yellow(ros_context):
    cfg = MatchConfig(opponent='stack', seed=5, duration=1.0, home_team=Team.YELLOW,
                      frame_timeout=20.0)
    with LockstepMatch(cfg, context=ros_context) as m:
        s = m.run().to_dict()
    assert s['home_team'] == 'yellow'
    by = s['score_by_colour']
    assert s['score'] == [by['yellow'], by['blue']]
    assert s['frames']['strategy'] >= 24 and s['yellow']['frames']['strategy'] >= 24


def test_a_yellow_stack_with_no_yellow_robot_in_view_drives_nothing(ros_context):
    """The yellow robots carried off the field (out of the camera's view): the yellow stack's
    strategy says so and sends no command; its bridge never writes a frame that would move a
    robot."""
    cfg = MatchConfig(opponent='stack', seed=3, duration=3.0, frame_timeout=20.0)
    with LockstepMatch(cfg, context=ros_context) as m:
        w = m.sim_world()
        for i in range(3):
            w.place_robot('opponent', i, 0.3 * (i - 1), 3.0, 0.0)   # 2.3 m beyond the wall
        opp0 = w.opponent_poses()
        m.run()
        ystrat = m.yellow_nodes[NodeName.STRATEGY]
        assert ystrat.last_state == 'no_robots'
        assert ystrat.last_message == 'no yellow robot in view'
        ybridge = m.yellow_nodes[NodeName.RF_BRIDGE]
        assert ybridge.commands_in == 0 and ybridge.link.bytes_written == 0
        assert max(_moved(opp0, w.opponent_poses())) < 1e-6
        assert m.yellow_observer.counts['strategy'] >= 70   # it kept answering, saying so
        assert m.nodes[NodeName.RF_BRIDGE].commands_in > 0    # blue plays on


def test_soccer_match_with_a_second_stack_as_processes(tmp_path, ros_domain):
    """`soccer-match --opponent stack:ROOT`: this checkout's programs as the second stack,
    nine processes; both stacks answer the images and the summary says who played.
    Ten seconds: nine processes starting on two cores can take the first three or four to
    match every subscription (the nodes are on the graph before their endpoints are), and
    more than half of the 250 images must be answered by each stack."""
    summary = tmp_path / 'summary.json'
    cmd = [MATCH, '--domain', str(ros_domain), '--no-progress', '--log-dir',
           str(tmp_path / 'logs'), '--summary', str(summary), '--duration', '10',
           '--opponent', f'stack:{ROOT}']
    p = subprocess.run(cmd, env=node_env(ros_domain), capture_output=True, text=True,
                       timeout=400)
    assert p.returncode == 0, (p.stdout + p.stderr)[-4000:]
    s = json.loads(summary.read_text())
    assert s['opponent'] == f'stack:{ROOT}' and s['home_team'] == 'blue'
    assert s['teams']['yellow']['checkout'] == str(ROOT)
    assert s['frames']['strategy'] >= 125 and s['yellow']['frames']['strategy'] >= 125
    assert s['frames']['rf_bridge'] > 0 and s['yellow']['frames']['rf_bridge'] > 0
    assert set(s['exit_codes']) >= {'vision', 'yellow_vision', 'yellow_strategy', 'sim'}
    assert all(c == 0 for c in s['exit_codes'].values()), s['exit_codes']


def test_tournament_against_another_checkout_with_sides_swapped(tmp_path):
    """`soccer-tournament --opponent stack:ROOT --swap-sides`: the other checkout's programs
    as processes beside the runner, blue in the first match and yellow in the second; both
    stacks answer the images and the colour table counts both sides."""
    out = tmp_path / 't.json'
    cmd = [str(Path(sys.executable).parent / 'soccer-tournament'), '--opponent', f'stack:{ROOT}',
           '--matches', '2', '--duration', '2', '--swap-sides', '--jobs', '1', '--json', str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=500)
    assert p.returncode == 0, (p.stdout + p.stderr)[-3000:]
    data = json.loads(out.read_text())
    sides = {m['seed']: m for m in data['matches']}
    assert sides[1]['home_team'] == 'blue' and sides[2]['home_team'] == 'yellow'
    for m in sides.values():
        assert m['error'] is None
        # Both stacks answer every image: the other one's processes have answered the
        # kick-off image (the runner's handshake) before the first frame, this one's in-process.
        inside, other = ((m['frames'], m['yellow']['frames']) if m['home_team'] == 'blue'
                         else (m['yellow']['frames'], m['frames']))
        assert inside['strategy'] == 50 and other['strategy'] == 50, (inside, other)
        assert inside['vision'] == 50 and other['vision'] == 50, (inside, other)
    # This checkout in-process, the other one's processes on the other colour.
    assert sides[1]['teams']['yellow']['checkout'] == str(ROOT)
    assert sides[2]['teams']['blue']['checkout'] == str(ROOT)
    colours = data['colours'][f'stack:{ROOT}']
    assert [r['home_team'] for r in colours['rows']] == ['blue', 'yellow']
    assert 'by colour against' in p.stdout
