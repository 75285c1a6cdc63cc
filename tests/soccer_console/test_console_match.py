"""`soccer-match --console`: the console is one of the match's children, its address printed."""
from __future__ import annotations

import json
import re
import socket
import subprocess
import threading
import urllib.request

import pytest
from rosutil import BIN, node_env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_match_starts_the_console_prints_its_address_and_stops_it(tmp_path, ros_domain):
    port = _free_port()
    summary = tmp_path / 'summary.json'
    p = subprocess.Popen([str(BIN / 'soccer-match'), '--duration', '4', '--console',
                          '--console-port', str(port), '--domain', str(ros_domain),
                          '--summary', str(summary), '--no-progress',
                          '--log-dir', str(tmp_path / 'logs')],
                         env=node_env(ros_domain), stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    got_page = threading.Event()
    pages: list[str] = []

    def read_err() -> None:
        for line in p.stderr:
            lines.append(line)
            m = re.search(r'console at (http://127\.0\.0\.1:\d+/)', line)
            if m and not got_page.is_set():
                for _ in range(200):   # the console process may still be starting
                    try:
                        pages.append(urllib.request.urlopen(m.group(1), timeout=1).read().decode())
                        break
                    except OSError:
                        got_page.wait(0.1)
                got_page.set()
    t = threading.Thread(target=read_err, daemon=True)
    t.start()
    t.join(timeout=240)    # stderr closes when soccer-match ends
    p.wait(timeout=30)
    assert p.returncode == 0, ''.join(lines)[-3000:]
    assert any(f'console at http://127.0.0.1:{port}/' in line for line in lines)
    assert pages and 'console.js' in pages[0]
    s = json.loads(summary.read_text())
    assert s['exit_codes']['console'] == 0      # stopped cleanly with the others
    assert 'console' in s['cpu_seconds']
    assert s['cpu_cores'] == pytest.approx(
        sum(v for k, v in s['cpu_seconds'].items() if k not in ('recorder', 'console'))
        / s['wall_time'], rel=0.02)
