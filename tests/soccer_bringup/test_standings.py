"""The tournament's colour table: the symmetry check of issue 15 on made-up summaries."""
from __future__ import annotations

from soccer_bringup.standings import by_colour, colour_table, format_colour_table


def m(score, home_team='blue', error=None):
    return {'score': list(score), 'home_team': home_team, 'error': error}


def test_by_colour_turns_the_home_stacks_score_into_the_colours():
    assert by_colour(m((2, 1))) == {'blue': 2, 'yellow': 1}
    assert by_colour(m((2, 1), 'yellow')) == {'blue': 1, 'yellow': 2}
    assert by_colour({'score': [0, 3], 'score_by_colour': {'blue': 3, 'yellow': 0},
                      'home_team': 'yellow'}) == {'blue': 3, 'yellow': 0}
    assert by_colour({'score': [1, 0]}) == {'blue': 1, 'yellow': 0}   # before two teams


def test_colour_table_counts_colour_wins_over_both_sides():
    rs = [m((1, 0)), m((0, 0)), m((2, 1)), m((0, 1)),              # home blue: 2 W, 1 D, 1 L
          m((1, 0), 'yellow'), m((0, 2), 'yellow'), m((1, 1), 'yellow'),
          m((0, 0), 'yellow', error='RuntimeError: x')]
    t = colour_table(rs)
    blue, yellow = t['rows']
    assert (blue['home_team'], blue['wins'], blue['draws'], blue['losses']) == ('blue', 2, 1, 1)
    assert (blue['blue_wins'], blue['yellow_wins']) == (2, 1)
    # As yellow, the home stack won one (a yellow win) and lost one (a blue win).
    assert (yellow['wins'], yellow['losses'], yellow['errors']) == (1, 1, 1)
    assert (yellow['blue_wins'], yellow['yellow_wins']) == (1, 1)
    assert t['matches'] == 7 and t['decided'] == 5
    assert (t['blue_wins'], t['yellow_wins']) == (3, 2)
    assert t['max_colour_share'] == 0.6 and not t['biased']
    assert 'ok' in format_colour_table(t).splitlines()[-1]


def test_a_colour_that_wins_too_often_is_a_bias():
    rs = [m((1, 0))] * 7 + [m((0, 1))] * 3
    t = colour_table(rs)
    assert t['max_colour_share'] == 0.7 and t['biased']
    assert 'BIASED' in format_colour_table(t)
    assert colour_table([])['decided'] == 0 and not colour_table([])['biased']
