"""Another checkout's strategy as the yellow team in self-play (`--opponent release:DIR`).

The other checkout's Strategy and Planner run in a worker process under that checkout's own
Python (`DIR/.venv/bin/python release_worker.py`), so its code never mixes with ours. Every
image it gets the ground truth mirrored into its frame (x, y -> -x, -y, heading + pi: it
attacks +x as every release does) over a pipe, and its (way, power) commands go to the yellow
robots through the same radio model as ours: `CommandedTeam`, a simulator policy that obeys
RF frames with the robots' 100 ms timeout and the blue robots' way/power table.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
from collections.abc import Sequence
from pathlib import Path

from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.geometry import normalize_angle
from soccer_msgs_py.types import WorldSnapshot
from soccer_sim.policies import OpponentPolicy, PolicyContext, TeamView

WORKER = Path(__file__).with_name('release_worker.py')
PREFIX = 'release:'
COMMANDED = 'soccer_bringup.release:CommandedTeam'   # for SimConfig(opponent=...)


class CommandedTeam(OpponentPolicy):
    """Yellow robots that obey (way, power) frames as the blue ones do: each good frame runs
    for rf.TIMEOUT_S, then the robot stops."""

    def __init__(self, ctx: PolicyContext) -> None:
        super().__init__(ctx)
        self._command = [(rf.STOP_WAY, 0)] * 3
        self._expiry_ns = [-1] * 3

    def reset(self) -> None:
        self._expiry_ns = [-1] * 3

    def receive_frame(self, robot: int, way: int, power: int, now_ns: int) -> None:
        rf.wheels(way, power)      # raises for anything a robot would reject
        self._command[robot] = (way, power)
        self._expiry_ns[robot] = now_ns + int(round(rf.TIMEOUT_S * 1e9))

    def wheels(self, view: TeamView) -> Sequence[tuple[float, float]]:
        now_ns = int(round(view.time * 1e9))
        k = self.ctx.top_speed / rf.MAX_POWER
        out = []
        for i in range(len(view.own)):
            if now_ns < self._expiry_ns[i]:
                left, right = rf.wheels(*self._command[i])
                out.append((left * k, right * k))
            else:
                out.append((0.0, 0.0))
        return out


def mirrored(snap: WorldSnapshot, yellow: Sequence[tuple[float, float, float]]) -> dict:
    """The yellow team's snapshot in its own frame, as a worker message: its robots (true
    poses) as home, ours as opponents, the ball; all turned by pi about the centre spot."""
    b = snap.ball
    ball = [-b.x, -b.y] if math.isfinite(b.x) and math.isfinite(b.y) else None
    return {'t': snap.stamp,
            'home': [[-x, -y, normalize_angle(th + math.pi)] for x, y, th in yellow],
            'opponents': [[-r.x, -r.y] for r in snap.home if r.active],
            'ball': ball}


class ReleaseWorker:
    """The worker process of another checkout; `commands(msg)` is one image's answer."""

    def __init__(self, checkout: str | Path, keeper_id: int = 0) -> None:
        root = Path(checkout).expanduser().resolve()
        python = root / '.venv' / 'bin' / 'python'
        if not python.exists():
            raise ValueError(f'{root} has no .venv/bin/python (a checkout set up with '
                             'tools/setup is needed)')
        env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
        self.proc = subprocess.Popen([str(python), str(WORKER), str(keeper_id)], cwd=root,
                                     env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, bufsize=1)

    def commands(self, msg: dict) -> dict[int, tuple[int, int]]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(json.dumps(msg) + '\n')
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f'release worker ended (exit {self.proc.poll()})')
        return {int(i): (int(c[0]), int(c[1])) for i, c in json.loads(line)['commands'].items()}

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()

    def __enter__(self) -> ReleaseWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
