"""`soccer-match`: the whole stack in one command.

Starts the recorder, simulator, vision, planner, strategy and RF bridge as separate processes
on simulated time, in one DDS domain, the bridge wired to the simulator's `socket://` receiver
as it would be to a serial port. Shows time and score while it runs; at the end (or Ctrl-C)
stops every child cleanly, the recorder last, and prints the summary (also written as JSON).
A node that dies during the match is started again (one line says so; the robots stop
meanwhile: the bridge stops stale commands, the robots their own 100 ms timeout), at most
`--max-restarts` times each; then, or when the simulator or the recorder dies, or a node dies
while starting, the match ends: it says which and why, and exits non-zero.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from soccer_msgs_py import topics
from soccer_msgs_py.camera import DEFAULT_RATE_HZ as CAMERA_RATE_HZ
from soccer_msgs_py.topics import RF_HOST, RF_PORT, RF_PORT_OPPONENT
from soccer_msgs_py.types import Team

from .config import (
    HARDWARE_NODES,
    SIM_NODES,
    Disturbances,
    MatchConfig,
    child_specs,
    choose_console_port,
    choose_rf_port,
    default_domain,
    free_tcp_port,
    match_env,
    params_file_names,
    parse_resolution,
    summary_teams,
    tcp_port_free,
    undeclared_parameters,
)
from .stats import latency_figures, progress_line, result_of
from .summary import MatchSummary, air_latency, format_summary
from .supervisor import Supervisor
from .teams import ColourScore, OpponentKind, observer_ros_args, tcp_clients

PROG = 'soccer-match'
# A stack that produces no sim time for this long (wall seconds) has hung.
STALL_TIMEOUT_S = 60.0
# Nodes starting on a loaded 2-core machine may take a while (imports, discovery).
READY_TIMEOUT_S = 60.0
# Children not restarted when they die: a new simulator would start its world, score and
# clock over, and a new recorder cannot write into the recording the dead one left.
NOT_RESTARTED = ('sim', 'recorder')


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split('\n\n')[0])
    p.add_argument('--duration', type=float, default=60.0,
                   help='match length in simulated seconds (wall seconds with --hardware)')
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--opponent', default='chasers', metavar='NAME',
                   help="the yellow team: a simulator policy (idle, chasers, any plug-in or "
                        "module:Class), 'stack' (a second copy of this stack), 'stack:DIR' "
                        "(the stack of another checkout with two-team support, set up by its "
                        "./tools/setup), 'radio' (any program on the yellow radio port)")
    p.add_argument('--home-team', choices=[t.value for t in Team], default=Team.BLUE.value,
                   help="the colour this checkout's stack plays (yellow: only against a stack)")
    p.add_argument('--rf-port-opponent', type=int,
                   help=f'TCP port of the yellow radio (default {RF_PORT_OPPONENT}; with a '
                        'stack, a free one if taken)')
    p.add_argument('--radio-wait', type=float, default=300.0, metavar='S',
                   help='--opponent radio: wall seconds simulated time waits for that team')
    p.add_argument('--resolution', default='320x240', help='camera WxH (default 320x240)')
    p.add_argument('--real-time-factor', type=float, default=1.0,
                   help='simulated seconds per wall second the simulator aims for')
    p.add_argument('--record', metavar='DIR', help='record every topic to this rosbag2 (MCAP) dir')
    p.add_argument('--summary', metavar='FILE', help='write the summary as JSON here')
    p.add_argument('--domain', type=int,
                   help='ROS domain id (default: ROS_DOMAIN_ID or a free one)')
    p.add_argument('--rf-port', type=int,
                   help=f'TCP port of the simulated radio (default {RF_PORT} or a free one)')
    g = p.add_argument_group('camera disturbances (simulator)')
    g.add_argument('--noise', type=float, help='pixel noise standard deviation (grey levels)')
    g.add_argument('--gain', type=float, help='lighting gain (1.0 = none, 0.7 = 30%% darker)')
    g.add_argument('--cast', help='colour cast as R,G,B gains, e.g. 1.1,1.0,0.9')
    g.add_argument('--blur', type=float, help='blur sigma in pixels')
    g.add_argument('--distortion', type=float, help='radial distortion k1 of the lens')
    h = p.add_argument_group('real hardware')
    h.add_argument('--hardware', action='store_true',
                   help='no simulator: camera from OpenCV capture, bridge on a serial port')
    h.add_argument('--camera-device', default='0', help='OpenCV capture device index or URL')
    h.add_argument('--serial-port', default='/dev/ttyUSB0', help="the radio's serial port")
    p.add_argument('--params', action='append', default=[], metavar='NODE=FILE',
                   help='a --params-file for one node: '
                        + ', '.join(n.value for n in dict.fromkeys(SIM_NODES + HARDWARE_NODES)))
    p.add_argument('--console', action='store_true',
                   help='also start soccer-console and print its address (docs/console.md)')
    p.add_argument('--console-port', type=int,
                   help='its port (default 8080, or a free one when that is taken)')
    p.add_argument('--log-dir', help="where the children's output goes (default: a temp dir)")
    p.add_argument('--no-progress', action='store_true', help='no progress line')
    p.add_argument('--max-restarts', type=int, default=3, metavar='N',
                   help='restart a node that dies at most N times, then end the match '
                        '(default 3; the simulator and the recorder are never restarted)')
    return p


def config_from_args(a: argparse.Namespace) -> MatchConfig:
    w, h = parse_resolution(a.resolution)
    cast = None
    if a.cast:
        cast = tuple(float(v) for v in a.cast.split(','))
        if len(cast) != 3:
            raise ValueError('--cast needs three numbers R,G,B')
    nodes = HARDWARE_NODES if a.hardware else SIM_NODES
    params = {}
    for item in a.params:
        name, _, path = item.partition('=')
        if not path:
            raise ValueError(f'--params wants NODE=FILE, got {item!r}')
        if name not in [n.value for n in nodes]:
            raise ValueError(f'--params {item}: no node {name!r} in this match; the nodes are '
                             + ', '.join(n.value for n in nodes))
        try:
            params_file_names(Path(path).read_text())
        except (OSError, ValueError) as e:
            raise ValueError(f'--params {item}: {e}') from None
        params[name] = path
    if a.duration <= 0:
        raise ValueError('--duration must be positive')
    if a.real_time_factor <= 0:
        raise ValueError('--real-time-factor must be positive')
    if a.max_restarts < 0:
        raise ValueError('--max-restarts must be 0 or more')
    if a.radio_wait < 0:
        raise ValueError('--radio-wait must be 0 or more')
    return MatchConfig(duration=a.duration, seed=a.seed, opponent=a.opponent, width=w, height=h,
                       home_team=Team(a.home_team), rf_port_opponent=a.rf_port_opponent,
                       radio_wait=a.radio_wait,
                       real_time_factor=a.real_time_factor, record=a.record, summary=a.summary,
                       domain=a.domain, rf_port=a.rf_port,
                       disturbances=Disturbances(a.noise, a.gain, cast, a.blur, a.distortion),
                       hardware=a.hardware, camera_device=a.camera_device,
                       serial_port=a.serial_port, params_files=params, log_dir=a.log_dir,
                       progress=not a.no_progress, max_restarts=a.max_restarts,
                       console=a.console or a.console_port is not None,
                       console_port=a.console_port)


def recorded_messages(record: str | None) -> int | None:
    """Messages in the finished recording (from its metadata.yaml), None if unreadable."""
    if not record:
        return None
    try:
        import yaml
        meta = yaml.safe_load((Path(record) / 'metadata.yaml').read_text())
        return int(meta['rosbag2_bagfile_information']['message_count'])
    except Exception:
        return None


class Match:
    """One multi-process match; `run()` returns the process exit status."""

    def __init__(self, cfg: MatchConfig, out=sys.stderr) -> None:
        self.cfg = cfg
        self.out = out
        self.stop_requested = threading.Event()
        self.end_reason = ''
        self.failed_child: str | None = None
        self.refused = False   # a --params file the nodes refuse: its one line says all
        self.summary: dict[str, Any] = {}
        self.hw_start: float | None = None
        self.played = 0.0
        self.play_start: float | None = None
        self.cpu_start: dict[str, float | None] = {}
        self.startup_s: float | None = None
        self.clock_start: float | None = None   # wall time at which simulated time first moved
        self.yellow_monitor: Any = None
        self.radio_port: int | None = None      # --opponent radio: the port to watch
        self.radio_connected = False
        self.restarts: dict[str, int] = {}      # child name -> times restarted

    def say(self, text: str) -> None:
        print(f'{PROG}: {text}', file=self.out, flush=True)

    def run(self) -> int:
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental import EventsExecutor

        from .monitor import MatchMonitor

        cfg = self.cfg
        domain = cfg.domain if cfg.domain is not None else default_domain()
        rf_port = choose_rf_port(cfg.rf_port)
        rf_port_opponent = self._opponent_port(rf_port)
        if rf_port_opponent == -1:
            return 2
        if cfg.rival.kind == OpponentKind.RADIO:
            self.radio_port = rf_port_opponent
        console_port = choose_console_port(cfg.console_port) if cfg.console else None
        if cfg.record and Path(cfg.record).exists():
            self.say(f'cannot start: recording directory {cfg.record} exists already')
            return 2
        if cfg.record:
            Path(cfg.record).parent.mkdir(parents=True, exist_ok=True)
        log_dir = Path(cfg.log_dir or tempfile.mkdtemp(prefix='soccer-match-'))
        env = match_env(domain)
        os.environ.update({k: env[k] for k in ('FASTRTPS_DEFAULT_PROFILES_FILE',
                                               'RMW_IMPLEMENTATION') if k in env})
        os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        sup = Supervisor(log_dir, env)
        ctx = Context()
        rclpy.init(context=ctx, domain_id=domain)
        monitor = MatchMonitor(context=ctx)
        # The second stack's own monitor, in its namespace (the field's topics from the root).
        yellow = (MatchMonitor(context=ctx, cli_args=['--ros-args',
                                                      *observer_ros_args(Team.YELLOW)])
                  if len(cfg.stacks()) > 1 else None)
        self.yellow_monitor = yellow
        # The events executor: the monitor shares the 2 cores with the nodes it measures, and
        # it rebuilds no wait set per message (a third of the CPU of the plain executor).
        executor = EventsExecutor(context=ctx)
        executor.add_node(monitor)
        if yellow is not None:
            executor.add_node(yellow)
        self.say(f'domain {domain}, logs in {log_dir}'
                 + (f', recording to {cfg.record}' if cfg.record else ''))
        wall0 = time.monotonic()
        cpu0 = os.times()
        rc = 0
        try:
            try:
                specs = child_specs(cfg, rf_port, rf_port_opponent, console_port)
                if cfg.rival.kind == OpponentKind.RADIO:
                    self.say(f'the yellow team is whatever connects to socket://{RF_HOST}:'
                             f'{rf_port_opponent} and reads {topics.absolute(topics.CAMERA_IMAGE)}'
                             f': simulated time waits for it (at most {cfg.radio_wait:g} s)')
                self.say('starting ' + ', '.join(sp.name for sp in specs))
                if console_port is not None:
                    self.say(f'console at http://127.0.0.1:{console_port}/')
                for spec in specs[:-1]:
                    sup.start(spec)
                rc = self._wait_ready(sup, monitor, executor, len(specs) - 1)
                if rc == 0:
                    spec = specs[-1]
                    # The match's wall time and CPU count from here (the camera source's
                    # start, its own start-up included; the others' start-up not).
                    self.cpu_start = {c.name: c.cpu_seconds() for c in sup.children}
                    self.play_start = time.monotonic()
                    sup.start(spec)
                    if cfg.params_files:
                        rc = self._check_params(sup, monitor, executor)
            except OSError as e:  # a console script missing: the install is broken
                self.end_reason = f'cannot start {spec.name}: {e}'
                self.failed_child = spec.name
                self.say(self.end_reason)
                rc = 2
            if rc == 0 and not self.stop_requested.is_set():
                rc = self._watch(sup, monitor, executor, wall0)
                if cfg.progress and getattr(self.out, 'isatty', lambda: False)():
                    print(file=self.out)  # end the progress line
            t_end = time.monotonic()
        finally:
            self.say('stopping' + (f' ({self.end_reason})'
                                   if self.end_reason and not self.refused else ''))
            cpu_final = {c.name: c.cpu_seconds() for c in sup.children}
            sup.stop_all(last=('recorder',))
            # Last messages in flight.
            for _ in range(5):
                executor.spin_once(timeout_sec=0.01)
        codes = {c.name: c.popen.returncode for c in sup.children}
        unclean = [c for c in sup.children if c.popen.returncode not in (0, None)
                   and c.name != self.failed_child]
        if unclean and rc == 0:
            self.say('children that did not stop cleanly: '
                     + ', '.join(f'{c.name} ({c.why()})' for c in unclean))
            rc = 1
        # CPU and wall time of the match itself: from its first image (the nodes' start-up,
        # imports and discovery, is not the stack's running cost).
        start = self.play_start if self.play_start is not None else wall0
        wall = t_end - start
        cpu = {n: round(v - (self.cpu_start.get(n) or 0.0), 3) for n, v in cpu_final.items()
               if v is not None}
        # The stack's own: a recorder and a console only watch it.
        stack_cpu = sum(v for n, v in cpu.items() if n not in ('recorder', 'console'))
        if self.play_start is not None:
            self.startup_s = self.play_start - wall0
        self.summary = self._summary(monitor, wall, cpu, stack_cpu, codes, domain, log_dir,
                                     rf_port, os.times().user - cpu0.user)
        self.summary.update(self._two_team_summary(rf_port_opponent))
        executor.shutdown()
        monitor.destroy_node()
        if yellow is not None:
            yellow.destroy_node()
        rclpy.try_shutdown(context=ctx)
        self._report()
        return rc

    def _restart(self, sup: Supervisor, dead) -> None:
        t = self.played
        new = sup.restart(dead)
        self.restarts[dead.name] = new.restarts
        # The new process's CPU counts from its own start (the dead one's is gone with it).
        self.cpu_start[dead.name] = 0.0
        self.say(f'{dead.name} died ({dead.why()}) at {t:.1f} s; restarted '
                 f'({new.restarts} of {self.cfg.max_restarts})')

    def _opponent_port(self, rf_port: int) -> int | None:
        """The yellow team's radio port (None: no radio team; -1: cannot start). A radio team
        expects 7425 (or --rf-port-opponent); a stack of ours takes a free one if need be."""
        cfg = self.cfg
        if cfg.rival.kind == OpponentKind.POLICY:
            return None
        port = cfg.rf_port_opponent or RF_PORT_OPPONENT
        if port != rf_port and tcp_port_free(port):
            return port
        if cfg.rival.kind == OpponentKind.RADIO or cfg.rf_port_opponent:
            self.say(f'cannot start: the yellow radio port {port} is taken')
            return -1
        return free_tcp_port()

    def _two_team_summary(self, rf_port_opponent: int | None) -> dict[str, Any]:
        """Who played which colour, the score by colour, and the yellow stack's figures."""
        cfg, s = self.cfg, self.summary
        colours = ColourScore.of_world(s['score'], cfg.home_team)
        out: dict[str, Any] = {'score': colours.home_score, 'goals': colours.goals(s['goals']),
                               'result': result_of(colours.home_score),
                               **colours.summary_keys(), 'teams': summary_teams(cfg)}
        if rf_port_opponent is not None:
            out['rf_port_opponent'] = rf_port_opponent
        if cfg.rival.kind == OpponentKind.RADIO:
            out['teams'][Team.YELLOW.value].update(connected=self.radio_connected)
        y = self.yellow_monitor
        if y is not None:
            compute = latency_figures(y.compute_lat.latencies)
            out['yellow'] = {'frames': y.frames(), 'dropped': y.dropped(),
                             'compute_latency': compute,
                             'vision_latency': latency_figures(y.vision_lat.latencies),
                             'air_latency': air_latency(y.rf_history, compute)}
        return out

    def _report_dead(self, dead) -> int:
        self.failed_child = dead.name
        self.end_reason = f'{dead.name} died ({dead.why()})'
        self.say(f'{dead.name} died ({dead.why()}); its last output:')
        for line in (dead.tail().splitlines() or ['(none)']):
            print(f'  {dead.name}| {line}', file=self.out)
        return 1

    def _check_params(self, sup: Supervisor, monitor, executor) -> int:
        """Every parameter of a --params file is one its node declares (rclpy would ignore the
        others without a word): asks each node for its parameter names."""
        from rclpy.parameter_client import AsyncParameterClient
        for name, path in self.cfg.params_files.items():
            client = AsyncParameterClient(monitor, name)
            end = time.monotonic() + READY_TIMEOUT_S
            while not client.services_are_ready() and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
                dead = sup.dead()
                if dead is not None:
                    return self._report_dead(dead)
            future = client.list_parameters()
            while not future.done() and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            if not future.done():
                self.say(f'{name} did not list its parameters: {path} not checked')
                continue
            declared = set(future.result().result.names)
            bad = undeclared_parameters(name, params_file_names(Path(path).read_text()),
                                        declared)
            if bad:
                self.end_reason = (f'--params {name}={path}: {name} has no parameter '
                                   + ', '.join(bad))
                self.say(self.end_reason)
                self.refused = True
                return 2
        return 0

    def _wait_ready(self, sup: Supervisor, monitor, executor, count: int) -> int:
        """Waits until `count` nodes besides the monitor are on the graph (DDS discovery)."""
        end = time.monotonic() + READY_TIMEOUT_S
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
            dead = sup.dead()
            if dead is not None:
                return self._report_dead(dead)
            if self.stop_requested.is_set():
                self.end_reason = 'interrupted'
                return 0
            others = [n for n in monitor.get_node_names() if n != monitor.get_name()]
            if len(others) >= count:
                return 0
        self.say(f'nodes not all up after {READY_TIMEOUT_S:.0f} s: starting anyway')
        return 0

    def _watch(self, sup: Supervisor, monitor, executor, wall0: float) -> int:
        cfg = self.cfg
        last_progress = 0.0
        last_sim, last_advance = -1.0, time.monotonic()
        tty = self.out.isatty() if hasattr(self.out, 'isatty') else False
        while True:
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            dead = sup.dead()
            if dead is not None:
                if cfg.progress and tty:
                    print(file=self.out)
                if dead.name in NOT_RESTARTED or dead.restarts >= cfg.max_restarts:
                    rc = self._report_dead(dead)
                    if dead.name not in NOT_RESTARTED:
                        self.end_reason += (f' after {dead.restarts} restarts '
                                            f'(--max-restarts {cfg.max_restarts})')
                        self.say(f'ending the match: {self.end_reason}')
                    return rc
                self._restart(sup, dead)
                continue
            if self.stop_requested.is_set():
                self.end_reason = 'interrupted'
                return 0
            if cfg.hardware:
                # Wall time, counted from the stack's first answer (starting takes seconds).
                if self.hw_start is None and (monitor.counts['strategy'] > 0
                                              or now - wall0 > STALL_TIMEOUT_S):
                    self.hw_start = now
                t = 0.0 if self.hw_start is None else now - self.hw_start
            else:
                t = monitor.sim_time
                if t > 0 and self.clock_start is None:
                    # The simulator holds time until its readers are matched (docs/sim.md).
                    self.clock_start = now
            self.played = t
            if t >= cfg.duration:
                self.end_reason = 'duration reached'
                return 0
            if t > last_sim:
                last_sim, last_advance = t, now
            elif now - last_advance > STALL_TIMEOUT_S:
                self.end_reason = f'no simulated time for {STALL_TIMEOUT_S:.0f} s'
                self.say(f'stack stalled: {self.end_reason}')
                return 1
            if self.radio_port is not None and not self.radio_connected and tcp_clients(
                    self.radio_port):
                self.radio_connected = True
                self.say(f'the yellow team is on the radio (port {self.radio_port})')
            if cfg.progress and now - last_progress >= (0.5 if tty else 10.0):
                last_progress = now
                t0 = self.clock_start or self.play_start or wall0
                rtf = t / (now - t0) if now > t0 else None
                line = progress_line(t, cfg.duration, monitor.goals.score, monitor.frames(), rtf)
                print(('\r' + line + '   ') if tty else line, end='' if tty else '\n',
                      file=self.out, flush=True)
        # not reached

    def _summary(self, monitor, wall: float, cpu: dict, stack_cpu: float, codes: dict,
                 domain: int, log_dir: Path, rf_port: int, own_cpu: float) -> dict[str, Any]:
        cfg = self.cfg
        sim_time = monitor.sim_time if not cfg.hardware else self.played
        played_wall = wall - (self.clock_start - self.play_start
                              if self.clock_start is not None and self.play_start is not None
                              else 0.0)
        frames = monitor.frames()
        if cfg.hardware:  # the images came from the capture node
            frames = {('capture' if k == 'sim' else k): v for k, v in frames.items()}
        else:
            # The simulator renders one image per camera period of simulated time; the
            # monitor may discover it a little after its first images.
            frames['monitor_images'] = frames['sim']
            frames['sim'] = max(frames['sim'], int(sim_time * CAMERA_RATE_HZ + 1e-6))
        rec_msgs = recorded_messages(cfg.record)
        if rec_msgs is not None:
            frames['recorder'] = rec_msgs
        compute = latency_figures(monitor.compute_lat.latencies)
        clock_wait = (self.clock_start - self.play_start
                      if self.clock_start is not None and self.play_start is not None else None)
        return MatchSummary(
            cfg=cfg, mode='hardware' if cfg.hardware else 'multi-process',
            score=list(monitor.goals.score), goals=monitor.goals.goals,
            duration=round(sim_time, 3), frames=frames, dropped=monitor.dropped(),
            compute_latency=compute, air_latency=air_latency(monitor.rf_history, compute),
            wall_time=round(wall, 3),
            # Simulated seconds per wall second from the moment simulated time started (after
            # the simulator's wait for its readers, `clock_wait_s`).
            real_time_factor=round(sim_time / played_wall, 3) if played_wall > 0 else None,
            record=str(Path(cfg.record).resolve()) if cfg.record else None,
            end=self.end_reason, domain=domain,
            extra={
                'vision_latency': latency_figures(monitor.vision_lat.latencies),
                'cpu_seconds': cpu,
                'cpu_cores': round(stack_cpu / wall, 3) if wall > 0 else None,
                'monitor_cpu_seconds': round(own_cpu, 3),
                'startup_s': round(self.startup_s, 3) if self.startup_s is not None else None,
                'clock_wait_s': round(clock_wait, 3) if clock_wait is not None else None,
                'failed': self.failed_child,
                'restarts': dict(self.restarts),
                'exit_codes': codes,
                'rf_port': rf_port,
                'logs': str(log_dir),
            }).to_dict()

    def _report(self) -> None:
        s = self.summary
        if self.cfg.summary:
            Path(self.cfg.summary).parent.mkdir(parents=True, exist_ok=True)
            Path(self.cfg.summary).write_text(json.dumps(s, indent=2) + '\n')
        if not self.refused:
            print(file=self.out)
            print(format_summary(s), file=self.out, flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        cfg = config_from_args(args)
    except ValueError as e:
        print(f'{PROG}: {e}', file=sys.stderr)
        sys.exit(2)
    match = Match(cfg)

    def on_signal(signum: int, _frame: Any) -> None:
        match.stop_requested.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        rc = match.run()
    except KeyboardInterrupt:
        rc = 130
    sys.exit(rc)


if __name__ == '__main__':
    main()
