"""soccer-stuck-trace: stuck episodes found as the match figures count them, sorted by place
and by who touched the ball."""
from __future__ import annotations

import pytest

from soccer_bringup import stuck_trace as S
from soccer_bringup.goal_trace import TOUCH, Frame
from soccer_bringup.stuck import STUCK_TIME
from soccer_msgs_py.geometry import FIELD

DT = 1.0 / 30.0
PLAY = ('N1', 'Forward', 'Go to Destination')
FAR = (-0.5, 0.0, 0.0)    # a home robot far from every ball below


def frames(script):
    """Images every DT from (seconds, ball, home, opponents) pieces."""
    out, t = [], 0.0
    for seconds, ball, home, opps in script:
        for _ in range(round(seconds / DT)):
            out.append(Frame(time=t, ball=ball, home=tuple(home), opponents=tuple(opps),
                             plays=dict.fromkeys(range(len(home)), PLAY)))
            t += DT
    return out


def test_episodes_are_sorted_by_place_and_by_who_touches_the_ball():
    hl, hw = FIELD.half_length, FIELD.half_width
    corner = (hl - 0.05, hw - 0.05)
    beside = (corner[0] - TOUCH + 0.01, corner[1], 0.0)
    script = [
        (3.0, corner, [beside, FAR, FAR], [(corner[0], corner[1] - TOUCH + 0.01)]),
        (1.0, (0.0, 0.0), [FAR] * 3, []),          # kicked off: moving on below
        (2.5, (0.2, 0.1), [FAR] * 3, [(0.6, 0.0)]),
        (STUCK_TIME - 0.5, (-0.3, -hw + 0.05), [FAR] * 3, []),   # too short to count
        (0.5, (0.3, 0.3), [FAR] * 3, []),
    ]
    fs = frames(script)
    # The middle piece moves the ball each image so that it is no episode.
    fs = [f if not (3.0 <= f.time < 4.0) else
          Frame(f.time, (f.time - 3.0, 0.0), f.home, f.opponents, f.plays) for f in fs]
    eps = S.episodes(fs, free_ball_times=[6.5 + DT])
    assert [(e.zone, e.contact) for e in eps] == [
        (S.Zone.THEIR_CORNER, S.Contact.BOTH),
        (S.Zone.OPEN, S.Contact.NOBODY)]
    assert eps[0].seconds == pytest.approx(3.0 - DT, abs=1e-6)
    assert eps[1].free_ball and not eps[0].free_ball
    # Robot 0 touched it in each of the piece's images.
    assert eps[0].plays == {('Forward', 'Go to Destination'): round(3.0 / DT)}
    tally = S.Tally()
    tally.add(fs[-1].time, eps)
    assert tally.stuck_s == pytest.approx(sum(e.seconds for e in eps))
    text = tally.table('x')
    assert 'their corner' in text and 'free ball' in text


@pytest.mark.parametrize('x, y, want', [
    (0.0, 0.0, S.Zone.OPEN), (0.85, 0.0, S.Zone.THEIR_END), (-0.85, 0.1, S.Zone.OUR_END),
    (0.2, -0.65, S.Zone.SIDE_WALL), (0.8, 0.6, S.Zone.THEIR_CORNER),
    (-0.8, -0.6, S.Zone.OUR_CORNER)])
def test_zones(x, y, want):
    assert S.zone(x, y) is want


def test_a_ball_shoved_slowly_along_a_wall_is_a_creep_and_one_held_still_is_not():
    """2 cm/s along the side wall with a robot of each team on it is an episode (under the
    meter's 5 cm in 2 s) that moved: a creep with both teams on it."""
    hw = FIELD.half_width
    fs, t = [], 0.0
    for _ in range(round(2.4 / DT)):
        x = 0.02 * t
        ball = (x, hw - 0.03)
        fs.append(Frame(time=t, ball=ball, home=((x - TOUCH + 0.01, ball[1], 0.0), FAR, FAR),
                        opponents=((x + TOUCH - 0.01, ball[1]),),
                        plays=dict.fromkeys(range(3), PLAY)))
        t += DT
    still = [Frame(f.time + t, (0.3, 0.0), (FAR,) * 3, (), f.plays) for f in fs]
    eps = S.episodes(fs + still)
    assert len(eps) == 2
    assert eps[0].creep and eps[0].contact is S.Contact.BOTH
    assert eps[0].moved == pytest.approx(0.02 * (fs[-1].time - fs[0].time), abs=1e-6)
    assert not eps[1].creep and eps[1].moved == 0.0
    tally = S.Tally()
    tally.add(fs[-1].time + t, eps)
    assert tally.creep_s == tally.creep_both_s == pytest.approx(eps[0].seconds)
    assert f'{100 * eps[0].seconds / (fs[-1].time + t):.1f} % with both teams' in tally.table('x')


def test_a_home_policy_match_is_traced_as_its_own_meter_counts_it(capsys):
    """--home: two scripted teams, no strategy. Every image reaches the trace (no plays), and
    its episodes add up to the stuck seconds the match's own meter counted."""
    seed, duration = 3, 40.0
    result, eps = S.trace_match(seed, 'all_chase', duration, home='all_chase')
    assert result['stuck_s'] > 0.0
    assert sum(e.seconds for e in eps) == pytest.approx(result['stuck_s'], abs=0.05)
    assert all(not e.plays for e in eps)
    assert S.main(['--home', 'all_chase', '--opponent', 'all_chase', '--seeds', str(seed),
                   '--duration', str(duration)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f'all_chase: 1 matches, stuck {100 * result["stuck_s"] / duration:.1f} %')
    for bad in (['--home', 'nobody'], ['--home', 'chasers', '--opponent', 'release:/nowhere']):
        with pytest.raises(SystemExit):
            S.main(bad + ['--seeds', '1'])
