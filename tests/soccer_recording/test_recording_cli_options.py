"""soccer-record and soccer-render on bad options: one line and a non-zero exit (issue 17)."""
from __future__ import annotations

import os
import subprocess

import pytest
from recordings import match_messages, write_bag
from rosutil import BIN, node_env


def run(args: list[str], domain: int, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(args, env=node_env(domain), capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize('value', ['0', '-1', 'nan'])
def test_record_chunk_seconds_must_be_positive(ros_domain, tmp_path, value):
    p = run([str(BIN / 'soccer-record'), '-o', str(tmp_path / 'r'), '--chunk-seconds', value],
            ros_domain)
    assert p.returncode != 0 and 'Traceback' not in p.stderr, p.stderr
    assert '--chunk-seconds' in p.stderr.splitlines()[-1] and 'must be > 0' in p.stderr
    assert not (tmp_path / 'r').exists()


def test_record_recover_on_random_bytes_says_so(ros_domain, tmp_path):
    d = tmp_path / 'junk'
    d.mkdir()
    (d / 'junk_0.mcap').write_bytes(os.urandom(4096))
    p = run([str(BIN / 'soccer-record'), '--recover', str(d)], ros_domain)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode != 0 and len(lines) == 1 and 'not an MCAP file' in lines[0], p.stderr
    assert not (tmp_path / 'junk-recovered').exists()


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('render') / 'match'
    write_bag(path, match_messages(2.0))
    return path


@pytest.mark.parametrize('option, message', [
    (['--px-per-m', '-1'], 'must be > 0'), (['--fps', '0'], 'must be > 0'),
    (['--scale', '0'], 'must be > 0'), (['--start', '-1'], 'must be >= 0'),
    (['--duration', '0'], 'must be > 0'), (['--start', '5'], 'past the end')])
def test_render_bad_option_is_one_line_and_non_zero(ros_domain, bag, tmp_path, option, message):
    out = tmp_path / 'x.png'
    p = run([str(BIN / 'soccer-render'), str(bag), '-o', str(out), '--no-progress', *option],
            ros_domain)
    assert p.returncode != 0 and 'Traceback' not in p.stderr, p.stderr
    assert message in p.stderr.splitlines()[-1], p.stderr
    assert not out.exists()


def test_render_start_inside_the_recording_still_works(ros_domain, bag, tmp_path):
    out = tmp_path / 'x.png'
    p = run([str(BIN / 'soccer-render'), str(bag), '-o', str(out), '--no-progress',
             '--start', '1.9'], ros_domain)
    assert p.returncode == 0 and out.exists(), p.stderr
