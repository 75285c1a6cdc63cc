"""Who plays yellow, and how a second stack runs beside the first. No rclpy.

`--opponent` of soccer-match and soccer-tournament (INTERFACES.md, Two teams):
- a policy name (`idle`, `chasers`, any name `soccer_sim.policies.load_policy` accepts): the
  simulator drives the yellow team itself;
- `stack`: a second full copy of this stack plays yellow, in the namespace /yellow;
- `stack:DIR`: the same, but the second stack's programs are DIR/.venv/bin/soccer-* of another
  checkout (one with two-team support, set up with its own ./tools/setup);
- `radio`: the yellow robots obey whatever sends RF frames to the simulator's yellow port
  (topics.RF_PORT_OPPONENT, 7425): another team's program.

A stack for either team is the same nodes with parameters only: `team:=blue|yellow` for vision
and strategy, the bridge on its team's radio port. Its topic names are relative (topics.py),
so the yellow stack runs with `-r __ns:=/yellow`; only what the two stacks share is remapped
to the root names: the camera (one simulated camera over the field) and the referee's stop.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from soccer_msgs_py import topics
from soccer_msgs_py.topics import NodeName
from soccer_msgs_py.types import Team

BIN = Path(sys.executable).parent

# The second stack's namespace; the home stack (blue by default) stays in the root.
NAMESPACES: dict[Team, str] = {Team.BLUE: '/', Team.YELLOW: '/yellow'}
# What every stack reads from the one field (relative names remapped to the root's).
SHARED_TOPICS = (topics.CAMERA_IMAGE, topics.CAMERA_INFO, topics.CAMERA_POSE, topics.STOP)
# The stack's nodes (the simulator is the field's, not a team's).
STACK_NODES = (NodeName.VISION, NodeName.PLANNER, NodeName.STRATEGY, NodeName.RF_BRIDGE)
# The console scripts another checkout must have to play as a stack.
STACK_SCRIPTS = {NodeName.VISION: 'soccer-vision', NodeName.PLANNER: 'soccer-planner',
                 NodeName.STRATEGY: 'soccer-strategy', NodeName.RF_BRIDGE: 'soccer-rf-bridge'}


class OpponentKind(StrEnum):
    POLICY = 'policy'     # scripted, inside the simulator
    STACK = 'stack'       # a second copy of a stack (this checkout's or another's)
    RADIO = 'radio'       # any program on the yellow team's RF port


RADIO_POLICY = 'radio'    # the simulator's `opponent` value for a yellow team driven by RF


@dataclass(frozen=True)
class Opponent:
    kind: OpponentKind
    policy: str = ''                  # POLICY: the simulator's policy name
    checkout: Path | None = None      # STACK from another checkout: its root

    @classmethod
    def parse(cls, text: str, check: bool = True) -> Opponent:
        """`--opponent` as given; ValueError (with the reason) when it names nothing."""
        text = text.strip()
        if text == OpponentKind.RADIO:
            return cls(OpponentKind.RADIO)
        if text == OpponentKind.STACK:
            return cls(OpponentKind.STACK)
        if text.startswith(f'{OpponentKind.STACK}:'):
            root = Path(text.partition(':')[2]).expanduser().resolve()
            opp = cls(OpponentKind.STACK, checkout=root)
            if check:
                missing = [s for s in STACK_SCRIPTS.values() if not (opp.bin_dir / s).exists()]
                if missing:
                    raise ValueError(f'{text}: no {root / ".venv/bin"}/{missing[0]} (DIR must be '
                                     'a checkout with two-team support, set up by its '
                                     './tools/setup)')
            return opp
        if check:
            check_policy(text)
        return cls(OpponentKind.POLICY, policy=text)

    @property
    def label(self) -> str:
        """As on the command line: the summary's `opponent`."""
        if self.kind == OpponentKind.POLICY:
            return self.policy
        if self.checkout is not None:
            return f'{OpponentKind.STACK}:{self.checkout}'
        return str(self.kind)

    @property
    def sim_opponent(self) -> str:
        """The simulator's `opponent` parameter: a stack or a radio team drive yellow by RF."""
        return self.policy if self.kind == OpponentKind.POLICY else RADIO_POLICY

    @property
    def is_stack(self) -> bool:
        return self.kind == OpponentKind.STACK

    @property
    def bin_dir(self) -> Path:
        """Where the second stack's programs are."""
        return BIN if self.checkout is None else self.checkout / '.venv' / 'bin'

    def checkout_commit(self) -> str | None:
        """The other checkout's commit (for the summary), None when unknown."""
        if self.checkout is None:
            return None
        return git_commit(self.checkout)


def check_policy(name: str) -> None:
    """ValueError unless the simulator knows an opponent policy of this name."""
    if name == RADIO_POLICY:
        return
    import importlib

    from soccer_sim.policies import load_policy
    # idle and chasers (registered by importing soccer_sim.builtin; only after policies: it
    # imports builtin itself in some versions)
    importlib.import_module('soccer_sim.builtin')
    load_policy(name)


def git_commit(root: Path) -> str | None:
    import subprocess
    try:
        p = subprocess.run(['git', '-C', str(root), 'rev-parse', '--short', 'HEAD'],
                           capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return p.stdout.strip() or None if p.returncode == 0 else None


def stack_ros_args(team: Team) -> list[str]:
    """The `--ros-args` rules that put a team's node in its namespace, reading the shared
    topics from the root (none for the team in the root)."""
    ns = NAMESPACES[team]
    if ns == '/':
        return []
    args = ['-r', f'__ns:={ns}']
    for name in SHARED_TOPICS:
        args += ['-r', f'{name}:={topics.absolute(name)}']
    return args


def observer_ros_args(team: Team) -> list[str]:
    """For a team's match observer: its stack's topics, the simulator's from the root."""
    args = stack_ros_args(team)
    if args:
        for name in (topics.SIM_GROUND_TRUTH, topics.GAME_SCORE):
            args += ['-r', f'{name}:={topics.absolute(name)}']
    return args


def team_parameters(team: Team, rf_port: int, host: str = topics.RF_HOST
                    ) -> dict[NodeName, dict[str, Any]]:
    """A team's own parameters of its stack: whose robots are home, which goal it attacks, and
    its radio."""
    return {NodeName.VISION: {'team': team.value}, NodeName.PLANNER: {},
            NodeName.STRATEGY: {'team': team.value},
            NodeName.RF_BRIDGE: {'port': f'socket://{host}:{rf_port}'}}


def child_label(team: Team, name: str) -> str:
    """A child's label in logs and summaries: `vision` for the root stack, `yellow_vision`."""
    return name if NAMESPACES[team] == '/' else f'{team.value}_{name}'


def tcp_clients(port: int) -> int:
    """Established TCP connections to this local port (Linux /proc/net/tcp*): whether a radio
    team has connected to the simulator's yellow receiver, seen from another process."""
    n = 0
    for table in ('/proc/net/tcp', '/proc/net/tcp6'):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            # local_address is HEXIP:HEXPORT; state 01 is ESTABLISHED.
            if len(f) > 3 and f[3] == '01' and int(f[1].rsplit(':', 1)[1], 16) == port:
                n += 1
    return n


def goal_colour(team: str) -> Team:
    """The colour that scored a goal of the simulator's list ('home' is blue there)."""
    return Team.BLUE if team in ('home', Team.BLUE.value) else Team.YELLOW


@dataclass(frozen=True)
class ColourScore:
    """The simulator's score [blue, yellow] seen from the home stack's side."""
    blue: int
    yellow: int
    home_team: Team = Team.BLUE

    @classmethod
    def of_world(cls, score: Any, home_team: Team | str = Team.BLUE) -> ColourScore:
        return cls(int(score[0]), int(score[1]), Team(home_team))

    @property
    def home_score(self) -> list[int]:
        """[home stack, opponent]: the summary's `score`."""
        b, y = self.blue, self.yellow
        return [b, y] if self.home_team == Team.BLUE else [y, b]

    def summary_keys(self) -> dict[str, Any]:
        return {'home_team': self.home_team.value,
                'score_by_colour': {Team.BLUE.value: self.blue, Team.YELLOW.value: self.yellow}}

    def goals(self, goals: Any) -> list[dict[str, Any]]:
        """The simulator's goals as the summary has them: `team` from the home stack's side
        (home / opponent) and the `colour` that scored."""
        out = []
        for g in goals:
            c = goal_colour(str(g['team']))
            out.append({'team': 'home' if c == self.home_team else 'opponent',
                        'colour': c.value, 'time': round(float(g['time']), 3)})
        return out
