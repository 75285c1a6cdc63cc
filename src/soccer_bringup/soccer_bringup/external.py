"""A team's stack as processes beside the lockstep runner: another checkout's programs.

The lockstep runner plays this checkout's nodes in its own process; another checkout's code
must not mix with ours, so its nodes run as their own processes (DIR/.venv/bin/soccer-*) on
the runner's ROS domain, on simulated time through /clock, in their team's namespace. The
runner then waits, each frame, for that team's strategy to answer (its observer sees it).
"""
from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from soccer_msgs_py import topics
from soccer_msgs_py.topics import NodeName

from .config import SUMMARY_LABELS, match_env, node_argv
from .supervisor import ChildSpec, Supervisor
from .teams import NAMESPACES, STACK_NODES, Team, child_label, stack_ros_args

READY_TIMEOUT_S = 90.0     # a loaded 2-core machine: imports and discovery of four processes
MATCH_TIMEOUT_S = 20.0     # from on the graph to matched: discovery's last step
HANDSHAKE_REPEAT_S = 0.5   # the kick-off image again when the stack has not answered it


class ExternalStack:
    """Starts a team's four nodes from `bin_dir`; `wait_ready` until they are on the graph."""

    def __init__(self, team: Team, bin_dir: Path, params: dict[NodeName, dict[str, Any]],
                 domain: int, log_dir: str | None = None) -> None:
        self.team = team
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix=f'soccer-{team.value}-stack-'))
        self.sup = Supervisor(self.log_dir, match_env(domain))
        for name in STACK_NODES:
            label = child_label(team, SUMMARY_LABELS[name])
            argv = node_argv(name, params[name], bin_dir=bin_dir,
                             ros_args=stack_ros_args(team))
            self.sup.start(ChildSpec(label, argv))

    def wait_ready(self, node: Any, spin: Callable[[], Any],
                   timeout: float = READY_TIMEOUT_S) -> None:
        """Spins (`spin()`) until the four nodes are on the graph as seen from `node` and their
        strategy publishes its status; RuntimeError if one dies or they are not up in time."""
        ns = NAMESPACES[self.team]
        status = topics.absolute(topics.STRATEGY_STATUS, ns)
        want = {n.value for n in STACK_NODES}

        def up() -> bool:
            names = {n for n, space in node.get_node_names_and_namespaces() if space == ns}
            return want <= names and node.count_publishers(status) > 0

        self._spin_until(up, spin, timeout, lambda: f'is not up after {timeout:.0f} s')

    def wait_matched(self, readers: Callable[[], tuple[int, ...]], need: tuple[int, ...],
                     spin: Callable[[], Any], timeout: float = MATCH_TIMEOUT_S) -> None:
        """Spins until `readers()` (counts of matched endpoints between the runner and this
        stack) reach `need`; RuntimeError if a node dies or they do not in time."""
        self._spin_until(lambda: all(h >= n for h, n in zip(readers(), need)), spin, timeout,
                         lambda: f'is not matched to the runner after {timeout:.0f} s: '
                                 f'readers {readers()}, need {need}')

    def handshake(self, answered: Callable[[], bool], publish: Callable[[], Any],
                  spin: Callable[[], Any], timeout: float = MATCH_TIMEOUT_S,
                  repeat: float = HANDSHAKE_REPEAT_S) -> int:
        """Before the match clock starts: `publish()` (the kick-off image) every `repeat`
        seconds until `answered()` (its strategy has answered it), so that the stack's own
        processes are matched to one another (vision to strategy, which the runner cannot
        see) before the first frame counts; RuntimeError if a node dies or it never answers.
        Returns how many times the image went out."""
        end = time.monotonic() + timeout
        sent = 0
        while not answered():
            if time.monotonic() >= end:
                raise RuntimeError(f'the {self.team.value} stack did not answer the kick-off '
                                   f'image in {timeout:.0f} s ({sent} sent; logs in '
                                   f'{self.log_dir})')
            publish()
            sent += 1
            again = time.monotonic() + repeat
            self._spin_until(lambda t=again: answered() or time.monotonic() >= t, spin,
                             repeat + 1.0, lambda: 'did not answer the kick-off image')
        return sent

    def _spin_until(self, done: Callable[[], bool], spin: Callable[[], Any], timeout: float,
                    why: Callable[[], str]) -> None:
        end = time.monotonic() + timeout
        while not done():
            if time.monotonic() >= end:
                raise RuntimeError(f'the {self.team.value} stack {why()} '
                                   f'(logs in {self.log_dir})')
            spin()
            dead = self.sup.dead()
            if dead is not None:
                raise RuntimeError(f'{dead.name} died ({dead.why()}): {dead.tail()[-500:]}')

    def exit_codes(self) -> dict[str, int | None]:
        return {c.name: c.popen.returncode for c in self.sup.children}

    def close(self) -> None:
        self.sup.stop_all()
