"""`soccer-tournament`: seeded lockstep matches in parallel worker processes, one table."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from soccer_bringup.tournament import table

pytestmark = pytest.mark.timeout(600)


def test_table_counts_goals_wins_draws_losses():
    rs = [{'opponent': 'idle', 'score': [2, 0]},
          {'opponent': 'idle', 'score': [1, 1], 'free_balls': [{'time': 12.0}, {'time': 40.0}]},
          {'opponent': 'chasers', 'score': [0, 3]}, {'opponent': 'chasers', 'score': [0, 0],
                                                     'error': 'RuntimeError: x'}]
    rows = {r['opponent']: r for r in table(rs, ['idle', 'chasers'])}
    assert rows['idle'] == {'opponent': 'idle', 'matches': 2, 'goals_for': 3, 'goals_against': 1,
                            'wins': 1, 'draws': 1, 'losses': 0, 'free_balls': 2,
                            'stuck_share': None, 'errors': 0}   # no stuck_s in these summaries
    assert rows['chasers']['matches'] == 1 and rows['chasers']['losses'] == 1
    assert rows['chasers']['errors'] == 1


def test_tournament_plays_every_seed_against_every_policy(tmp_path):
    out = tmp_path / 't.json'
    cmd = [str(Path(sys.executable).parent / 'soccer-tournament'), '--matches', '2',
           '--duration', '2', '--jobs', '2', '--seed', '7', '--json', str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=500)
    assert p.returncode == 0, p.stderr[-3000:]
    data = json.loads(out.read_text())
    played = sorted((m['opponent'], m['seed']) for m in data['matches'])
    assert played == [('chasers', 7), ('chasers', 8), ('idle', 7), ('idle', 8)]
    for m in data['matches']:
        assert m['error'] is None and m['duration'] == pytest.approx(2.0)
        assert m['frames']['strategy'] == 50          # every frame answered, lockstep
    assert 'opponent' in p.stdout and 'idle' in p.stdout and 'chasers' in p.stdout
    assert data['table'] == table(data['matches'], ['idle', 'chasers'])
    assert '4/4 matches' in p.stderr
