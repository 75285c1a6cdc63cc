"""Child processes of `soccer-match`: start them, watch them, stop them in order.

No rclpy here. Each node is its own process (as a user would run it in its own terminal), in
its own process group so a Ctrl-C in the terminal reaches only the match, which then stops the
children in the order it chooses (the recorder last, so the recording is complete). A child is
also told to end if the match process dies (Linux parent-death signal).
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

# Stop escalation (seconds): SIGINT, then SIGTERM, then SIGKILL. Generous: a loaded 2-core
# machine may take a few seconds to shut a Python ROS node down.
STOP_TIMEOUTS = (8.0, 4.0, 2.0)
_PR_SET_PDEATHSIG = 1


def _child_setup() -> None:  # runs in the child between fork and exec
    with contextlib.suppress(Exception):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


@dataclass
class ChildSpec:
    name: str
    argv: list[str]
    env: dict[str, str] | None = None


@dataclass
class Child:
    spec: ChildSpec
    popen: subprocess.Popen
    log_path: Path
    started: float = field(default_factory=time.monotonic)
    stopping: bool = False
    cpu_at_exit: float | None = None
    restarts: int = 0              # how many times this child's spec was started again

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def cpu_seconds(self) -> float | None:
        """User + system CPU time of the child so far (Linux /proc), None when unknown."""
        if self.cpu_at_exit is not None:
            return self.cpu_at_exit
        try:
            fields = Path(f'/proc/{self.pid}/stat').read_text().rsplit(')', 1)[1].split()
            ticks = os.sysconf('SC_CLK_TCK')
            # fields[11], fields[12] are utime, stime (fields 14, 15 of proc(5), after the name).
            return (int(fields[11]) + int(fields[12])) / ticks
        except (OSError, IndexError, ValueError):
            return None

    def tail(self, lines: int = 6) -> str:
        """The last lines of the child's output, for saying why it died."""
        try:
            text = self.log_path.read_text(errors='replace')
        except OSError:
            return ''
        return '\n'.join(text.strip().splitlines()[-lines:])

    def why(self) -> str:
        rc = self.popen.returncode
        if rc is None:
            return 'running'
        if rc < 0:
            try:
                return f'killed by {signal.Signals(-rc).name}'
            except ValueError:
                return f'killed by signal {-rc}'
        return f'exit status {rc}'


class Supervisor:
    """Starts children with their output in log files, finds the dead, stops the rest."""

    def __init__(self, log_dir: Path, env: dict[str, str]) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = env
        self.children: list[Child] = []

    def start(self, spec: ChildSpec, append: bool = False) -> Child:
        log_path = self.log_dir / f'{spec.name}.log'
        env = dict(self.env)
        env.update(spec.env or {})
        # The child keeps its own descriptor.
        with open(log_path, 'a' if append else 'w') as log:
            p = subprocess.Popen(spec.argv, env=env, stdin=subprocess.DEVNULL, stdout=log,
                                 stderr=subprocess.STDOUT, process_group=0,
                                 preexec_fn=_child_setup)
        child = Child(spec, p, log_path)
        self.children.append(child)
        return child

    def restart(self, child: Child) -> Child:
        """Starts a dead child's spec again in its place (same stop order), its output appended
        to the same log after a line saying so."""
        with open(child.log_path, 'a') as log:
            log.write(f'--- {child.name} {child.why()}; restarted ---\n')
        new = self.start(child.spec, append=True)
        self.children.remove(new)
        self.children[self.children.index(child)] = new
        new.restarts = child.restarts + 1
        return new

    def dead(self) -> Child | None:
        """The first child that ended without being asked to, if any."""
        for c in self.children:
            if not c.stopping and not c.alive():
                return c
        return None

    def stop(self, children: Sequence[Child], timeouts: Sequence[float] = STOP_TIMEOUTS) -> None:
        """SIGINT to all of them, then SIGTERM, then SIGKILL to those still running."""
        for c in children:
            c.stopping = True
            cpu = c.cpu_seconds()
            if cpu is not None:
                c.cpu_at_exit = cpu
        for sig, wait in zip((signal.SIGINT, signal.SIGTERM, signal.SIGKILL), timeouts):
            live = [c for c in children if c.alive()]
            if not live:
                return
            for c in live:
                with contextlib.suppress(ProcessLookupError):
                    c.popen.send_signal(sig)
            end = time.monotonic() + wait
            while time.monotonic() < end and any(c.alive() for c in live):
                time.sleep(0.02)
        for c in children:
            if c.alive():
                c.popen.wait(timeout=5.0)

    def stop_all(self, last: Sequence[str] = (),
                 timeouts: Sequence[float] = STOP_TIMEOUTS) -> None:
        """Stops every child; those named in `last` after all the others."""
        first = [c for c in self.children if c.name not in last]
        self.stop(first, timeouts)
        self.stop([c for c in self.children if c.name in last], timeouts)
