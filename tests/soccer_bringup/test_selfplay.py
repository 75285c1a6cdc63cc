"""Self-play's radio model against the 2400-baud link it stands for."""
from __future__ import annotations

import json

import pytest

from soccer_bringup.config import MatchConfig
from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_msgs_py.topics import ROBOT_IDS
from soccer_sim.world import SimConfig, SimWorld


def load_selfplay():
    from soccer_bringup import selfplay
    return selfplay


def test_rf_link_paces_frames_and_lands_them_when_their_last_byte_is_sent():
    sp = load_selfplay()
    w = SimWorld(SimConfig(seed=1, opponent='idle', kickoff_jitter=0.0))
    link = sp.RfLink(w, frame_format='thesis')
    landed: list[tuple[int, int, int, int]] = []
    receive = w.receive_frame
    w.receive_frame = lambda r, way, p: (landed.append((w.time_ns, r, way, p)), receive(r, way, p))
    sent = []
    poll = link.sched.poll
    link.sched.poll = lambda now: [sent.append(f) or f for f in poll(now)]
    issued = {}
    for k in range(50):                                   # 2 s of 25 Hz commands
        for r in ROBOT_IDS:
            cmd = (8, 10) if r == 1 else (4 if (k // 5) % 2 else 6, 3)
            link.command(r, *cmd)
            issued.setdefault((r, cmd), w.time)
        link.advance(FRAME_PERIOD_S)
    in_flight = [f for f in sent if f.start + rf.FRAME_TIME_S > w.time + 1e-9]
    assert sent and len(landed) + len(in_flight) == len(sent) and len(in_flight) <= 1
    # Each frame lands one frame time (6 bytes at 2400 baud) after its first byte.
    for f, (t_ns, r, way, p) in zip(sent, landed):
        assert (r, way, p) == (f.robot, f.way, f.power)
        assert t_ns * 1e-9 == pytest.approx(f.start + rf.FRAME_TIME_S, abs=1e-6)
    # Never faster than the wire: at most 40 frames in any second.
    starts = [f.start for f in sent]
    for i, s in enumerate(starts):
        assert sum(1 for x in starts[i:] if x < s + 1.0) <= 1.0 / rf.FRAME_TIME_S + 1
    # No robot waits longer than its 100 ms timeout between frames once running.
    for r in ROBOT_IDS:
        times = [t for t, q, _, _ in landed if q == r]
        assert max(b - a for a, b in zip(times, times[1:])) * 1e-9 <= rf.TIMEOUT_S + 1e-6
    # A command is never on the air before it was issued.
    for f in sent:
        assert f.start >= issued[(f.robot, (f.way, f.power))] - 1e-9
    # And the robots obey: robot 1, driven at 8/10, went forward.
    assert w.home_poses()[1].x > -0.30 + 0.6


def test_selfplay_plays_a_short_match_with_either_radio_model():
    sp = load_selfplay()
    for link in sp.Link:
        # A minute: the first goal against idle comes at 24-38 s, by the link model.
        r = sp.play(MatchConfig(seed=1, opponent='idle', duration=60.0), link=link)
        assert r['score'][0] >= 1 and r['score'][1] == 0, (link, r)


def test_a_home_policy_plays_in_place_of_our_strategy(tmp_path, capsys):
    sp = load_selfplay()
    r = sp.play(MatchConfig(seed=1, opponent='idle', duration=60.0), home='chasers_fast')
    assert r['score'][0] >= 1 and r['score'][1] == 0, r
    assert 'strategy_score' not in r           # no strategy played
    out = tmp_path / 'm.json'
    assert sp.main(['--home', 'keeper_pushers', '--opponent', 'keeper_pushers', '--matches', '2',
                    '--duration', '5', '--json', str(out)]) == 0
    results = json.loads(out.read_text())
    assert [m['seed'] for m in results] == [1, 2]
    assert all(0.0 <= m['stuck_s'] <= 5.0 for m in results)
    release = tmp_path / 'release'
    (release / '.venv' / 'bin').mkdir(parents=True)
    (release / '.venv' / 'bin' / 'python').touch()
    for bad, why in ((['--home', 'no_such_policy'], 'no_such_policy'),
                     (['--home', 'idle', '--trace'], '--trace'),
                     (['--home', 'idle', '--opponent', f'release:{release}'], 'release')):
        with pytest.raises(SystemExit):
            sp.main(bad)
        assert why in capsys.readouterr().err
