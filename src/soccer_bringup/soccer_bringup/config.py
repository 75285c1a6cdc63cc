"""What `soccer-match` runs: the options, and each node's command line and parameters.

One place for the parameter names of the other nodes as the match passes them, so that the
multi-process match and the in-process runner give every node the same settings.
"""
from __future__ import annotations

import fcntl
import os
import random
import socket
import sys
import tempfile
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from soccer_msgs_py.dds import use_project_profile
from soccer_msgs_py.topics import CONSOLE_PORT, RF_HOST, RF_PORT, RF_PORT_OPPONENT, NodeName
from soccer_msgs_py.types import Team

from .supervisor import ChildSpec
from .teams import (
    STACK_NODES,
    Opponent,
    OpponentKind,
    child_label,
    git_commit,
    stack_ros_args,
    team_parameters,
)

BIN = Path(sys.executable).parent
# The bridge's `max_age` in a match: 60 ms, not the node's 0.15 s default (a safe value for a
# robot driven by hand). A node that dies must leave every robot stopped within 150 ms: the
# bridge needs up to 10 ms (its tick) to notice and 3 x 25 ms (three robots' stop frames at
# 2400 baud) to stop them all, so 150 - 10 - 75 = 65 ms; 60 ms still spans one late image.
BRIDGE_MAX_AGE_S = 0.06
# /clock at 100 Hz, not the simulator's default: the finest timer of the stack is the
# bridge's 10 ms tick, and every sim-time node takes every /clock message.
CLOCK_PERIOD_S = 0.01

# The nodes of a simulated match and of a match on real hardware (the camera source last).
SIM_NODES = (NodeName.VISION, NodeName.PLANNER, NodeName.STRATEGY, NodeName.RF_BRIDGE,
             NodeName.SIM)
HARDWARE_NODES = (NodeName.VISION, NodeName.PLANNER, NodeName.STRATEGY, NodeName.RF_BRIDGE,
                  NodeName.CAMERA_CAPTURE)

# Each node's short label: its child process and log file, and its key in the summary
# (`frames`, `cpu_seconds`, `exit_codes`, the profile), as docs/match.md lists them.
SUMMARY_LABELS: dict[NodeName, str] = {
    NodeName.SIM: 'sim', NodeName.VISION: 'vision', NodeName.PLANNER: 'planner',
    NodeName.STRATEGY: 'strategy', NodeName.RF_BRIDGE: 'rf_bridge',
    NodeName.RECORD: 'recorder', NodeName.CAMERA_CAPTURE: 'capture',
    NodeName.CONSOLE: 'console',
}


@dataclass
class Disturbances:
    """Camera disturbances passed to the simulator's renderer (None = the simulator's default)."""
    noise: float | None = None
    gain: float | None = None
    cast: tuple[float, float, float] | None = None
    blur: float | None = None
    distortion: float | None = None

    def sim_parameters(self) -> dict[str, Any]:
        p: dict[str, Any] = {}
        if self.noise is not None:
            p['noise'] = float(self.noise)
        if self.gain is not None:
            p['gain'] = float(self.gain)
        if self.cast is not None:
            p['colour_cast'] = [float(v) for v in self.cast]
        if self.blur is not None:
            p['blur'] = float(self.blur)
        if self.distortion is not None:
            p['distortion_k1'] = float(self.distortion)
        return p


class ExecutorKind(StrEnum):
    EVENTS = 'events'   # rclpy's EventsExecutor: no wait set rebuilt per spin (~3x cheaper)
    SINGLE = 'single'   # SingleThreadedExecutor


@dataclass
class MatchConfig:
    """One match, for either runner: `match.Match` (processes) or `lockstep.LockstepMatch`."""
    duration: float = 60.0          # simulated seconds (wall seconds with --hardware)
    seed: int = 1
    # As on the command line (teams.Opponent): a simulator policy, `stack`, `stack:DIR`,
    # `radio`.
    opponent: str = 'chasers'
    home_team: Team = Team.BLUE     # the colour this checkout's stack plays
    rf_port_opponent: int | None = None   # the yellow team's radio (stack, radio)
    radio_wait: float = 300.0       # --opponent radio: wall seconds to wait for that team
    width: int = 320                # thesis 1.3: 320x240 at 25 Hz
    height: int = 240
    real_time_factor: float = 1.0
    record: str | None = None
    summary: str | None = None
    domain: int | None = None
    rf_port: int | None = None
    disturbances: Disturbances = field(default_factory=Disturbances)
    hardware: bool = False
    camera_device: str = '0'
    serial_port: str = '/dev/ttyUSB0'
    params_files: dict[str, str] = field(default_factory=dict)  # NodeName value -> YAML file
    log_dir: str | None = None
    progress: bool = True
    console: bool = False           # soccer-match also starts soccer-console (docs/console.md)
    console_port: int | None = None
    max_restarts: int = 3           # soccer-match: restarts of each child before the match ends
    # The lockstep runner only.
    frame_timeout: float = 10.0     # wall seconds the stack may take to answer one frame
    executor: ExecutorKind = ExecutorKind.EVENTS   # seeded runs repeat exactly with either
    extra_parameters: dict[str, dict[str, Any]] = field(default_factory=dict)  # NodeName -> {}
    profile: bool = True            # the per-node callback times in the summary
    log_level: str = 'info'         # the nodes' log level when the runner makes the context

    def __post_init__(self) -> None:
        self.rival = Opponent.parse(self.opponent)    # ValueError with the reason
        self.home_team = Team(self.home_team)
        if self.home_team != Team.BLUE and not self.rival.is_stack:
            raise ValueError("the home stack plays yellow only against a stack (the "
                             "simulator's policies and a radio team play yellow)")
        if self.hardware and self.rival.kind != OpponentKind.POLICY:
            raise ValueError('--hardware plays one stack: run the other team yourself')
        self.executor = ExecutorKind(self.executor)

    def stacks(self) -> dict[Team, Path | None]:
        """The stacks that play, by colour: None for this checkout's, else the checkout
        whose programs play (`stack:DIR`)."""
        out: dict[Team, Path | None] = {self.home_team: None}
        if self.rival.is_stack:
            out[self.home_team.other] = self.rival.checkout
        return dict(sorted(out.items(), key=lambda kv: kv[0] != Team.BLUE))

    def node_names(self) -> tuple[NodeName, ...]:
        return HARDWARE_NODES if self.hardware else SIM_NODES


def ros_value(v: Any) -> str:
    """A parameter value as `-p name:=value` wants it (YAML)."""
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, (list, tuple)):
        return '[' + ','.join(ros_value(x) for x in v) + ']'
    if isinstance(v, float):
        return repr(v)
    return str(v)


def node_parameters(cfg: MatchConfig, rf_port: int, rf_port_opponent: int | None = None
                    ) -> dict[NodeName, dict[str, Any]]:
    """Each node's parameters for this match (node name -> {parameter: value}): the
    simulator's and the blue stack's (the yellow stack's: `stack_parameters`)."""
    sim = {'seed': int(cfg.seed), 'opponent': cfg.rival.sim_opponent, 'width': int(cfg.width),
           'height': int(cfg.height), 'real_time_factor': float(cfg.real_time_factor),
           'rf_port': int(rf_port),
           'clock_period': CLOCK_PERIOD_S,
           # Time starts when vision, the monitor (and the recorder) read the image and the
           # four sim-time nodes, the monitor (and the recorder) read /clock: the recorder
           # subscribes as topics appear, so counting it alone could leave the monitor out.
           'start_image_subscribers': 2 + bool(cfg.record),
           'start_clock_subscribers': 5 + bool(cfg.record)}
    sim.update(cfg.disturbances.sim_parameters())
    if cfg.rival.kind != OpponentKind.POLICY:
        sim['rf_port_opponent'] = int(rf_port_opponent or RF_PORT_OPPONENT)
    if cfg.rival.is_stack:
        # The yellow stack's vision and its observer read the image; its four nodes and
        # its observer /clock.
        sim['start_image_subscribers'] += 2
        sim['start_clock_subscribers'] += 5
    elif cfg.rival.kind == OpponentKind.RADIO:
        # Time waits for the other team's camera reader (any team in the simulator has one).
        sim['start_image_subscribers'] += 1
        sim['start_timeout'] = float(cfg.radio_wait)
    params = stack_parameters(cfg, Team.BLUE, rf_port)
    if cfg.hardware:
        params[NodeName.CAMERA_CAPTURE] = {'device': cfg.camera_device, 'width': int(cfg.width),
                                           'height': int(cfg.height)}
    else:
        params[NodeName.SIM] = sim
    return params


def stack_parameters(cfg: MatchConfig, team: Team, rf_port: int | None
                     ) -> dict[NodeName, dict[str, Any]]:
    """A team's stack's parameters: the same settings for either team, plus the team's own
    (whose robots are home, which goal it attacks, its radio; teams.team_parameters) when two
    stacks play or the stack plays yellow."""
    sim_time = not cfg.hardware
    port = cfg.serial_port if cfg.hardware else f'socket://{RF_HOST}:{rf_port}'
    params: dict[NodeName, dict[str, Any]] = {
        NodeName.VISION: {'use_sim_time': sim_time},
        NodeName.PLANNER: {'use_sim_time': sim_time},
        NodeName.STRATEGY: {'use_sim_time': sim_time},
        NodeName.RF_BRIDGE: {'use_sim_time': sim_time, 'port': port,
                             'max_age': BRIDGE_MAX_AGE_S},
    }
    if len(cfg.stacks()) > 1 or team != Team.BLUE:
        for name, own in team_parameters(team, rf_port or 0).items():
            params[name].update(own if name != NodeName.RF_BRIDGE or not cfg.hardware else {})
    return params


def summary_teams(cfg: MatchConfig) -> dict[str, dict[str, Any]]:
    """The summary's `teams`: what played each colour."""
    out: dict[str, dict[str, Any]] = {}
    for team, checkout in cfg.stacks().items():
        if checkout is None:
            out[team.value] = {'stack': 'this checkout', 'commit': git_commit(BIN.parents[1])}
        else:
            out[team.value] = {'stack': str(checkout), 'checkout': str(checkout),
                               'commit': git_commit(checkout)}
    if cfg.rival.kind == OpponentKind.POLICY:
        out[Team.YELLOW.value] = {'policy': cfg.rival.policy}
    elif cfg.rival.kind == OpponentKind.RADIO:
        port = cfg.rf_port_opponent or RF_PORT_OPPONENT
        out[Team.YELLOW.value] = {'radio': f'socket://{RF_HOST}:{port}'}
    return out


SCRIPTS = {NodeName.SIM: 'soccer-sim', NodeName.VISION: 'soccer-vision',
           NodeName.PLANNER: 'soccer-planner', NodeName.STRATEGY: 'soccer-strategy',
           NodeName.RF_BRIDGE: 'soccer-rf-bridge'}


def node_argv(name: NodeName, params: dict[str, Any], params_file: str | None = None,
              bin_dir: Path = BIN, ros_args: list[str] | tuple[str, ...] = ()) -> list[str]:
    """A node's command line; `bin_dir` another checkout's programs, `ros_args` its team's
    namespace rules (teams.stack_ros_args)."""
    if name == NodeName.CAMERA_CAPTURE:
        cmd = [sys.executable, '-m', 'soccer_vision.capture']
    else:
        cmd = [str(bin_dir / SCRIPTS[name])]
    # The node's name is the NodeName value, so that a parameter file's key is that name.
    cmd += ['--ros-args', '-r', f'__node:={name.value}', *ros_args]
    if params_file:
        cmd += ['--params-file', params_file]
    for k, v in params.items():
        cmd += ['-p', f'{k}:={ros_value(v)}']
    return cmd


def recorder_argv(out_dir: str, use_sim_time: bool) -> list[str]:
    cmd = [str(BIN / 'soccer-record'), '-o', out_dir]
    if use_sim_time:
        cmd += ['--ros-args', '-p', 'use_sim_time:=true']
    return cmd


def console_argv(port: int) -> list[str]:
    return [str(BIN / 'soccer-console'), '--ros-args', '-p', f'port:={port}']


def choose_console_port(requested: int | None) -> int:
    if requested is not None:
        return requested
    return CONSOLE_PORT if tcp_port_free(CONSOLE_PORT) else free_tcp_port()


def child_specs(cfg: MatchConfig, rf_port: int, rf_port_opponent: int | None = None,
                console_port: int | None = None) -> list[ChildSpec]:
    """The match's processes in start order: the recorder first, so it misses nothing; the
    camera source (simulator or capture) last, once the others listen, so that no frame of
    the match goes unanswered while a node is still starting."""
    specs = []
    if cfg.record:
        specs.append(ChildSpec(SUMMARY_LABELS[NodeName.RECORD],
                               recorder_argv(cfg.record, not cfg.hardware)))
    if console_port is not None:
        specs.append(ChildSpec(SUMMARY_LABELS[NodeName.CONSOLE], console_argv(console_port)))
    params = node_parameters(cfg, rf_port, rf_port_opponent)
    stacks = cfg.stacks()
    for name in cfg.node_names():
        if name in STACK_NODES and stacks.get(Team.BLUE) is not None:
            continue    # another checkout's stack plays blue: below
        specs.append(ChildSpec(SUMMARY_LABELS[name], node_argv(name, params[name],
                                                             cfg.params_files.get(name))))
    for team, checkout in stacks.items():
        if team == Team.BLUE and checkout is None:
            continue    # this checkout's blue stack: above
        own = stack_parameters(cfg, team, rf_port if team == Team.BLUE else rf_port_opponent)
        bin_dir = BIN if checkout is None else Opponent(OpponentKind.STACK,
                                                        checkout=checkout).bin_dir
        for name in STACK_NODES:
            specs.insert(-1, ChildSpec(child_label(team, SUMMARY_LABELS[name]), node_argv(
                name, own[name], bin_dir=bin_dir, ros_args=stack_ros_args(team))))
    return specs


def params_file_names(text: str) -> dict[str, set[str]]:
    """A ROS parameter file's parameter names per node key ('/**' and '/name' as written)."""
    import yaml
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as e:
        raise ValueError(f'not YAML: {e}'.splitlines()[0]) from None
    if not isinstance(data, dict):
        raise ValueError('not a ROS parameter file (a mapping of node names)')
    out: dict[str, set[str]] = {}
    for key, body in data.items():
        params = (body or {}).get('ros__parameters') if isinstance(body, dict) else None
        if not isinstance(params, dict):
            raise ValueError(f'{key}: no ros__parameters')
        out[str(key)] = set(_flatten(params))
    return out


def _flatten(params: dict, prefix: str = '') -> list[str]:
    names = []
    for k, v in params.items():
        if isinstance(v, dict):
            names += _flatten(v, f'{prefix}{k}.')
        else:
            names.append(f'{prefix}{k}')
    return names


def undeclared_parameters(node: str, file_names: dict[str, set[str]],
                          declared: set[str]) -> list[str]:
    """The parameters a file gives this node (its own key or '/**') that it does not declare."""
    given: set[str] = set()
    for key, names in file_names.items():
        if key.lstrip('/') in (node, '**'):
            given |= names
    return sorted(given - declared)


def match_env(domain: int) -> dict[str, str]:
    env = use_project_profile(dict(os.environ))
    env['ROS_DOMAIN_ID'] = str(domain)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env['PYTHONUNBUFFERED'] = '1'
    return env


# --- free resources ---------------------------------------------------------------------
def _udp_free(port: int) -> bool:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(('', port))
        return True
    except OSError:
        return False
    finally:
        s.close()


def domain_in_use(domain: int) -> bool:
    """True if a DDS participant of this domain lives on this machine.

    RTPS (spec 9.6.1.1): the first participant of domain d takes unicast metatraffic port
    7400 + 250 d + 10, the next ones +2 each; we look at the first few.
    """
    base = 7400 + 250 * domain + 10
    return not all(_udp_free(base + 2 * p) for p in range(4))


# Domains this process holds: an open, flock()ed file per domain in a directory every run of
# this user sees. Looking for DDS ports alone races: two runs started together both find a
# domain free before either has a participant in it, and their matches then hear each other.
_HELD: dict[int, Any] = {}


def domain_lock_dir() -> Path:
    return Path(tempfile.gettempdir()) / f'soccer-domains-{os.getuid()}'


def claim_domain(domain: int) -> bool:
    """Takes `domain` for this process until it exits (or release_domain): False when another
    process holds it or a DDS participant of it lives on this machine."""
    if domain in _HELD:
        return True
    if domain_in_use(domain):
        return False
    d = domain_lock_dir()
    d.mkdir(parents=True, exist_ok=True)
    f = open(d / f'{domain}.lock', 'w')    # noqa: SIM115 (held open: the lock is the file's)
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        return False
    _HELD[domain] = f
    return True


def release_domain(domain: int) -> None:
    f = _HELD.pop(domain, None)
    if f is not None:
        f.close()


def claim_domains(n: int, low: int, high: int, rng: random.Random | None = None) -> list[int]:
    """Up to n domains of low..high claimed for this process (in random order when rng)."""
    ids = list(range(low, high + 1))
    if rng is not None:
        rng.shuffle(ids)
    out: list[int] = []
    for d in ids:
        if len(out) == n:
            break
        if claim_domain(d):
            out.append(d)
    return out


def free_domain(rng: random.Random | None = None, low: int = 1, high: int = 200) -> int:
    """A domain id claimed for this process, which no participant on this machine uses
    (random start so parallel runs differ)."""
    got = claim_domains(1, low, high, rng or random.Random())
    if not got:
        raise RuntimeError('no free ROS domain id')
    return got[0]


def default_domain() -> int:
    env = os.environ.get('ROS_DOMAIN_ID', '').strip()
    if env:
        return int(env)
    return free_domain()


def tcp_port_free(port: int) -> bool:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind(('127.0.0.1', port))
        return True
    except OSError:
        return False
    finally:
        s.close()


def free_tcp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def choose_rf_port(requested: int | None) -> int:
    if requested is not None:
        return requested
    return RF_PORT if tcp_port_free(RF_PORT) else free_tcp_port()


def parse_resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise ValueError(f'resolution must be WxH, e.g. 320x240, got {text!r}') from None
    if w < 16 or h < 16:
        raise ValueError(f'resolution too small: {text}')
    return w, h
