"""A strategy worker for self-play: run by ANOTHER checkout's Python (a release), it plays that
checkout's Strategy and Planner on the snapshots it reads, one JSON line each, on stdin:

    {"t": 1.24, "home": [[x, y, theta], ...], "opponents": [[x, y], ...], "ball": [x, y] | null}

and answers each with one line `{"commands": {"0": [way, power], ...}}` on stdout. The
snapshots are already in its own frame (the host mirrors them: it attacks +x). The paths it
plans for this image's goals are what its strategy reads on the next one (as in self-play).

Imports only what every release has (soccer_msgs_py, soccer_planner, soccer_strategy), so it
runs unchanged under `/work/base/.venv/bin/python release_worker.py`.
"""
from __future__ import annotations

import json
import math
import sys


def main() -> int:
    from soccer_msgs_py.types import Ball, RobotPose, WorldSnapshot
    from soccer_planner.automaton import Planner
    from soccer_strategy.strategy import Strategy

    strategy = Strategy(keeper_id=int(sys.argv[1]) if len(sys.argv) > 1 else 0)
    planner = Planner()
    paths: dict = {}
    nan = math.nan
    for line in sys.stdin:
        msg = json.loads(line)
        ball = Ball(*msg['ball']) if msg.get('ball') else Ball(nan, nan)
        world = WorldSnapshot(stamp=msg['t'],
                              home=tuple(RobotPose(*p) for p in msg['home']),
                              opponents=tuple(tuple(o) for o in msg['opponents']),
                              ball=ball)
        out = strategy.update(world, paths, msg['t'])
        paths = planner.paths(world, out.goals)
        cmds = {str(i): [int(c.way), int(c.power)] for i, c in out.commands.items()}
        sys.stdout.write(json.dumps({'commands': cmds}) + '\n')
        sys.stdout.flush()
    return 0


if __name__ == '__main__':
    sys.exit(main())
