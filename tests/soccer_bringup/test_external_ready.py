"""ExternalStack.wait_matched: another checkout's stack plays only once the simulator's image
and /clock reach it (on the graph is not yet matched)."""
from __future__ import annotations

import time
from pathlib import Path

import pytest

from soccer_bringup.external import ExternalStack
from soccer_bringup.supervisor import ChildSpec, Supervisor
from soccer_msgs_py.types import Team


def stack(tmp_path: Path, argv: list[str]) -> ExternalStack:
    """An ExternalStack whose one child is `argv` (wait_matched needs no ROS nodes)."""
    s = ExternalStack.__new__(ExternalStack)
    s.team, s.log_dir = Team.YELLOW, tmp_path
    s.sup = Supervisor(tmp_path, {})
    s.sup.start(ChildSpec('yellow-vision', argv))
    return s


def test_wait_matched_returns_once_the_readers_reach_the_need(tmp_path):
    s = stack(tmp_path, ['sleep', '30'])
    counts = iter([(1, 0), (1, 2), (2, 3), (2, 4)])
    seen = []

    def readers():
        seen.append(next(counts))
        return seen[-1]

    try:
        s.wait_matched(readers, (2, 4), lambda: None, timeout=5.0)
    finally:
        s.close()
    assert seen[-1] == (2, 4) and len(seen) == 4


def test_wait_matched_says_what_is_missing_after_the_timeout(tmp_path):
    s = stack(tmp_path, ['sleep', '30'])
    try:
        with pytest.raises(RuntimeError, match=r'readers \(2, 3\), need \(2, 4\)'):
            s.wait_matched(lambda: (2, 3), (2, 4), lambda: time.sleep(0.01), timeout=0.2)
    finally:
        s.close()


def test_wait_matched_names_a_node_that_died(tmp_path):
    s = stack(tmp_path, ['sh', '-c', 'echo no camera; exit 3'])
    try:
        with pytest.raises(RuntimeError, match='yellow-vision died .*exit status 3.*no camera'):
            s.wait_matched(lambda: (0, 0), (2, 4), lambda: time.sleep(0.05), timeout=10.0)
    finally:
        s.close()
