"""ExternalStack.wait_matched and handshake: another checkout's stack plays only once the
simulator's image and /clock reach it (on the graph is not yet matched) and its strategy has
answered the kick-off image (its own processes matched to one another)."""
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


def test_handshake_repeats_the_kickoff_image_until_the_stack_answers_it(tmp_path):
    """The image goes out again every `repeat` seconds while unanswered (the stack's vision
    answered before its strategy was matched to it), and not once more after the answer."""
    s = stack(tmp_path, ['sleep', '30'])
    sent: list[float] = []

    def answered() -> bool:
        return len(sent) >= 3      # the third copy is the first the strategy sees

    try:
        n = s.handshake(answered, lambda: sent.append(time.monotonic()),
                        lambda: time.sleep(0.01), timeout=5.0, repeat=0.1)
    finally:
        s.close()
    assert n == len(sent) == 3
    gaps = [b - a for a, b in zip(sent, sent[1:])]
    assert all(g >= 0.1 for g in gaps), gaps


def test_handshake_sends_nothing_to_a_stack_that_has_answered(tmp_path):
    s = stack(tmp_path, ['sleep', '30'])
    sent: list[int] = []
    try:
        assert s.handshake(lambda: True, lambda: sent.append(1), lambda: None) == 0
    finally:
        s.close()
    assert sent == []


def test_handshake_gives_up_saying_how_often_it_asked(tmp_path):
    s = stack(tmp_path, ['sleep', '30'])
    sent: list[int] = []
    try:
        with pytest.raises(RuntimeError, match=r'did not answer the kick-off image in 0 s '
                                               r'\(\d+ sent'):
            s.handshake(lambda: False, lambda: sent.append(1), lambda: time.sleep(0.01),
                        timeout=0.3, repeat=0.1)
    finally:
        s.close()
    assert 2 <= len(sent) <= 4


def test_handshake_names_a_node_that_died(tmp_path):
    s = stack(tmp_path, ['sh', '-c', 'echo bad profile; exit 4'])
    try:
        with pytest.raises(RuntimeError, match='yellow-vision died .*exit status 4.*bad profile'):
            s.handshake(lambda: False, lambda: None, lambda: time.sleep(0.05), timeout=10.0,
                        repeat=0.5)
    finally:
        s.close()
